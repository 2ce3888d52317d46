"""Scene files (docs/scene.md) from the pipeline config.

The config's `scene:` section holds everything a scene (format 2) says except what varies between
runs: `systems.<walls>` gives the grain count and the front/rear friction (surfaces.front.mu,
surfaces.rear.mu; the config's scene.surfaces.front/rear may give their other contact parameters),
and may override any other key
of `scene:` for that system alone (its optional `scene:` mapping, deep-merged over the config's:
`system_scene`); the run's h_o places the obstacle and names the scene (free text that the solver
copies into its output). The scenes of one system differ only in the obstacle and the name, so that
`silo equilibrate` accepts the fill state made with the no-obstacle scene.
"""
from __future__ import annotations

import copy

import yaml

from .sampling import fill_seed

# Key order of docs/scene.md, so that a scene file reads like the contract.
SECTIONS = ("name", "grains", "silo", "recirculation", "surfaces", "obstacle", "contact", "gravity",
            "integration", "fill", "equilibrate", "sample", "output")


def h_o_label(h_o) -> str:
    """Path label of a placement: 'none', '5', '7.5'."""
    if h_o is None or h_o == "none":
        return "none"
    v = float(h_o)
    return str(int(v)) if v.is_integer() else repr(v)


def h_o_value(label: str):
    """Inverse of h_o_label: None for 'none', else an int or float."""
    if label == "none":
        return None
    v = float(label)
    return int(v) if v.is_integer() else v


# Scene keys a system's `scene:` override cannot set: the system itself, the run and h_o set them.
SET_ELSEWHERE = {"name": "run", "grains.count": "systems.<walls>.count",
                 "surfaces.front.mu": "systems.<walls>.front", "surfaces.rear.mu": "systems.<walls>.rear",
                 "obstacle.h_o": "h_o"}
# The scene's surfaces (docs/scene.md, format 2), in its order.
SURFACES = ("front", "rear", "left", "right", "base")


def deep_merge(base: dict, over: dict) -> dict:
    """A copy of `base` with `over` merged in: a mapping into a mapping key by key, anything else
    replacing what was there (new keys come last, in their order)."""
    merged = copy.deepcopy(base)
    for key, value in (over or {}).items():
        if isinstance(value, dict) and isinstance(merged.get(key), dict):
            merged[key] = deep_merge(merged[key], value)
        else:
            merged[key] = copy.deepcopy(value)
    return merged


def system_scene(config: dict, walls: str) -> dict:
    """The config's `scene:` section as system `walls` sees it: its `scene:` overrides merged in."""
    return deep_merge(config["scene"], config["systems"][walls].get("scene") or {})


def build_scene(config: dict, walls: str, h_o, fill: int = 0) -> dict:
    """The scene of run (walls, h_o) on fill `fill` (analysis/sampling.py): fill 0 is the config's
    seed and name, fill f > 0 the seed grains.seed + f and the name's suffix -fill=f."""
    base = system_scene(config, walls)
    system = config["systems"][walls]
    h_o = h_o_value(h_o) if isinstance(h_o, str) else h_o
    fill = int(fill)
    scene = {"name": f"{config['run']}-{walls}-h_o={h_o_label(h_o)}" + (f"-fill={fill}" if fill else "")}
    for key in SECTIONS[1:]:
        if key == "obstacle":
            if h_o is not None:
                scene["obstacle"] = obstacle_section(base["obstacle"], h_o)
            continue
        scene[key] = copy.deepcopy(base[key])
    # a key no scene has (an override's typo) goes to the solver, whose check refuses it by name
    scene.update({k: copy.deepcopy(v) for k, v in base.items() if k not in SECTIONS})
    # what the system and h_o set comes first and wins (check_config refuses an override of it)
    scene["grains"] = {"count": system["count"], **_without(scene["grains"], "count")}
    if fill:   # grains.seed is required (the schema)
        scene["grains"]["seed"] = fill_seed(scene["grains"]["seed"], fill)
    scene["surfaces"] = surfaces_section(scene["surfaces"], system)
    return scene


def surfaces_section(surfaces: dict, system: dict) -> dict:
    """The scene's five surfaces in docs/scene.md's order: front and rear with the system's mu (and
    any other contact parameter the config's scene.surfaces.front/rear give), left, right and base
    as the config gives them (a surface the config lacks is left out: the solver refuses that scene,
    naming it)."""
    out = {}
    for name in SURFACES:
        given = copy.deepcopy(surfaces.get(name) or {})
        if name in ("front", "rear"):
            given = {"mu": system[name], **_without(given, "mu")}
        elif name not in surfaces:
            continue
        out[name] = given
    out.update({k: copy.deepcopy(v) for k, v in surfaces.items() if k not in SURFACES})   # a typo: the solver names it
    return out


def obstacle_section(obstacle: dict, h_o) -> dict:
    """The scene's obstacle at this h_o, keys in docs/scene.md's order: shape, diameter, height,
    h_o, then the rest as the config gives them (h_o_reference, rotation, bump_diameter, mu, ...)."""
    rest = {k: copy.deepcopy(v) for k, v in obstacle.items() if k != "h_o"}
    head = {k: rest.pop(k) for k in ("shape", "diameter", "height") if k in rest}
    return {**head, "h_o": h_o, **rest}


def _without(section: dict, *keys) -> dict:
    return {k: v for k, v in section.items() if k not in keys}


def dump_scene(scene: dict) -> str:
    return yaml.safe_dump(scene, sort_keys=False, default_flow_style=False)

"""Scene files (docs/scene.md) from the pipeline config.

The config's `scene:` section holds everything a scene says except what varies between runs:
`systems.<walls>` gives the grain count and the front/rear friction, the run's h_o places the obstacle
and names the scene (free text that the solver copies into its output). The scenes of one wall type
differ only in the obstacle and the name, so that `silo equilibrate` accepts the fill state made with
the no-obstacle scene.
"""
from __future__ import annotations

import copy

import yaml

# Key order of docs/scene.md, so that a scene file reads like the contract.
SECTIONS = ("name", "grains", "silo", "recirculation", "walls", "obstacle", "contact", "gravity",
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


def build_scene(config: dict, walls: str, h_o) -> dict:
    base = config["scene"]
    system = config["systems"][walls]
    h_o = h_o_value(h_o) if isinstance(h_o, str) else h_o
    scene = {"name": f"{config['run']}-{walls}-h_o={h_o_label(h_o)}"}
    for key in SECTIONS[1:]:
        if key == "obstacle":
            if h_o is not None:
                obstacle = copy.deepcopy(base["obstacle"])
                # h_o sits right after the diameter, as in docs/scene.md
                scene["obstacle"] = {"diameter": obstacle.pop("diameter"), "h_o": h_o, **obstacle}
            continue
        scene[key] = copy.deepcopy(base[key])
    scene["grains"] = {"count": system["count"], **scene["grains"]}
    scene["walls"] = {"front": system["front"], "rear": system["rear"], **scene["walls"]}
    return scene


def dump_scene(scene: dict) -> str:
    return yaml.safe_dump(scene, sort_keys=False, default_flow_style=False)

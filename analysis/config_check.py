"""What the schema cannot say: refusals of a pipeline config before any job (issue 9).

The Snakefile calls these right after `validate(...)`; each refusal is a `ConfigError` whose text is
one line naming the config key, e.g. `config h_o[1]: expected a finite number, got nan`.

- `load_yaml`: a YAML syntax error as `FILE, line L, column C: ...`; `load_config_file`: that, and an
  empty file or one that is no mapping of keys.
- `check_schema`: the schema (workflow/schemas/config.schema.yaml) with its defaults filled in, as
  Snakemake's validate(set_default=True) does, a violation as one line naming the key path and what
  is expected, e.g. `config/x.yaml: sampling.sets: expected an integer >= 2, got 'ten'`.
- `check_changed_keys`: a key whose meaning changed (scene format 2, issue 8: `scene.walls`), refused
  before the schema sees it, naming the key and what to write instead.
- `check_config`: every number finite (jsonschema lets NaN through every bound), h_o path labels
  (`h_o_label`) that are plain decimals at the placement resolution and distinct, `snapshot.runs`
  among the runs and systems, a system's `scene:` overrides not setting what the system, the run or
  h_o set, the claims' roles (`resolve_roles`), the coarse-graining kernel inside the exit region the
  sample sets of every system record.
- `check_validation`, `check_accuracy_cost`: the same for those optional sections, after their defaults.
- `check_scenes`: every scene the DAG builds, checked by the solver itself (`silo check --scene`,
  exit 2 with `FILE: key: what`), the scene key mapped back to the config key that set it (a key a
  system's `scene:` overrides: `systems.<walls>.scene.<key>`). Scenes the solver accepted are
  remembered by content (and solver) hash, so a repeated call costs only the hashing.
- `author_env`: the environment (H5MD_AUTHOR, H5MD_EMAIL) of the config's `author:`.

`python3 -m analysis.config_check FILE...` runs the checks that need neither the DAG nor the solver
(YAML syntax, changed keys, the schema, finite numbers, labels, coarse graining) on config files, one
line per refusal.
"""
from __future__ import annotations

import copy
import functools
import hashlib
import json
import math
import os
import re
import shutil
import subprocess
import sys
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import yaml

from . import scene as _scene_module
from .scene import SET_ELSEWHERE, dump_scene, h_o_label, h_o_value, system_scene
from .sampling import sets_per_fill

# h_o path labels (results/.../h_o=<label>/...): the Snakefile's wildcard constraint is "none|" + this.
H_O_LABEL_PATTERN = r"\d+(\.\d+)?"
# Placements are given to a thousandth of a grain diameter: a finer h_o would be a label like
# 1e-09 (no path matches it) or a digit string nobody can read back from a results folder.
H_O_DECIMALS = 3


# The roles of the claims that compare two systems (analysis/claims.py): the paper's smooth and rough
# front/rear walls. `claims.roles.<role>` names the system that plays each (schema default: the system
# of the same name).
ROLES = ("smooth", "rough")


class ConfigError(ValueError):
    """A refused config; str() is the one line to print."""


SCHEMA = Path(__file__).resolve().parents[1] / "workflow" / "schemas" / "config.schema.yaml"


# ---------------------------------------------------------------------------------------------- YAML

def load_yaml(path):
    """The parsed file; a syntax error as one line with the file, line and column."""
    try:
        with open(path, encoding="utf-8") as f:
            return yaml.full_load(f)   # the loader Snakemake 7.21 uses for config files
    except OSError as e:
        raise ConfigError(f"{path}: cannot read the config file: {e.strerror}") from None
    except yaml.MarkedYAMLError as e:
        mark = e.problem_mark or e.context_mark
        where = f", line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        what = e.problem or e.context or "syntax error"
        context = ""
        if e.context and e.context_mark and e.problem:
            context = f" ({e.context} at line {e.context_mark.line + 1}, column {e.context_mark.column + 1})"
        raise ConfigError(f"{path}{where}: not valid YAML: {what}{context}") from None
    except yaml.YAMLError as e:
        raise ConfigError(f"{path}: not valid YAML: {' '.join(str(e).split())}") from None


def load_config_file(path):
    """load_yaml, and a mapping of keys: an empty file (None) or a list refused in one line."""
    cfg = load_yaml(path)
    if cfg is None:
        raise ConfigError(f"{path}: the config file is empty, expected a mapping of keys (config/ci.yaml is one)")
    if not isinstance(cfg, dict):
        raise ConfigError(f"{path}: expected a mapping of keys at the top level, got a {type(cfg).__name__}")
    return cfg


# ------------------------------------------------------------------------------------------- schema

_TYPE_NAMES = {"integer": "an integer", "number": "a number", "string": "a string", "boolean": "true or false",
               "array": "a list", "object": "a mapping", "null": "null"}


def _short(value, limit=60) -> str:
    text = " ".join(repr(value).split())
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _num(v) -> str:
    return f"{v:g}" if isinstance(v, (int, float)) and not isinstance(v, bool) else repr(v)


def describe(schema, resolver=None, depth=0) -> str:
    """What a (sub)schema accepts, in words: 'an integer >= 2', 'one of 'heaviside', 'gaussian''."""
    if depth > 8 or not isinstance(schema, dict):
        return "a value the schema accepts"
    if "$ref" in schema and resolver is not None:
        _, target = resolver.resolve(schema["$ref"])
        return describe(target, resolver, depth + 1)
    if "const" in schema:
        return repr(schema["const"])
    if "enum" in schema:
        return "one of " + ", ".join(map(repr, schema["enum"]))
    alternatives = schema.get("anyOf") or schema.get("oneOf")
    if alternatives:
        return " or ".join(describe(a, resolver, depth + 1) for a in alternatives)
    kinds = schema.get("type")
    kinds = kinds if isinstance(kinds, list) else [kinds] if kinds else []
    text = " or ".join(_TYPE_NAMES.get(k, k) for k in kinds) or "a value"
    bounds = [f"{op} {_num(schema[k])}" for k, op in (("minimum", ">="), ("exclusiveMinimum", ">"),
                                                     ("maximum", "<="), ("exclusiveMaximum", "<"))
              if k in schema]
    if bounds:
        text += " " + " and ".join(bounds)
    if schema.get("minLength"):
        text = f"{text} of at least {schema['minLength']} character{'s' * (schema['minLength'] > 1)}"
    if "pattern" in schema:
        text += f" matching {schema['pattern']}"
    if "minItems" in schema or "maxItems" in schema:
        lo, hi = schema.get("minItems"), schema.get("maxItems")
        items = lambda n: f"{n} item{'s' * (n != 1)}"   # noqa: E731
        text += (f" of {items(lo)}" if lo == hi else f" of at least {items(lo)}" if hi is None
                 else f" of at most {items(hi)}" if lo is None else f" of {lo} to {items(hi)}")
    return text


def schema_refusal(error, source="config", resolver=None) -> str:
    """One line from a jsonschema ValidationError: the file, the key path, what is expected, what is there."""
    where = ""
    for k in error.absolute_path:
        where = _key(where, k)
    key = lambda name: _key(where, name)   # noqa: E731  (a key below the failing mapping)
    kind, schema, instance = error.validator, error.schema, error.instance
    if kind == "required":
        missing = [k for k in error.validator_value if not (isinstance(instance, dict) and k in instance)]
        return f"{source}: {key(missing[0] if missing else '?')}: missing (a required key)"
    if kind == "additionalProperties" and isinstance(instance, dict):
        known = set(schema.get("properties", {}))
        patterns = list(schema.get("patternProperties", {}))
        extra = [k for k in instance if k not in known and not any(re.search(p, str(k)) for p in patterns)]
        allowed = f" (expected one of: {', '.join(sorted(known))})" if known else ""
        return f"{source}: {key(extra[0] if extra else '?')}: unknown key{allowed}"
    if kind == "propertyNames":
        return f"{source}: {where or '(top level)'}: {instance!r} is not a usable name: expected " \
               f"{describe(error.validator_value, resolver)}"
    if kind == "uniqueItems":
        return f"{source}: {where}: expected no repeated items, got {_short(instance)}"
    if kind in ("type", "minimum", "maximum", "exclusiveMinimum", "exclusiveMaximum", "enum", "const",
                "anyOf", "oneOf", "pattern", "minLength", "minItems", "maxItems", "minProperties"):
        return f"{source}: {where or '(top level)'}: expected {describe(schema, resolver)}, got {_short(instance)}"
    return f"{source}: {where or '(top level)'}: {' '.join(error.message.split())}"


@functools.lru_cache(maxsize=4)
def _schema(path, mtime_ns):
    """The parsed schema, read again when the file changes (check_schema runs once per config)."""
    return yaml.safe_load(Path(path).read_text())


def check_schema(config, source="config", schema_path=SCHEMA, set_default=True):
    """The config against the schema, filling in its defaults where set_default (the algorithm of
    Snakemake 7.21's snakemake.utils.validate, so the filled config is the same); the first violation
    (jsonschema's best match) as a ConfigError of one line (schema_refusal)."""
    import jsonschema
    from jsonschema import validators

    schema_path = Path(schema_path)
    schema = copy.deepcopy(_schema(str(schema_path.resolve()), schema_path.stat().st_mtime_ns))
    resolver = jsonschema.RefResolver(schema_path.resolve().as_uri(), schema)
    Validator = validators.validator_for(schema)
    if set_default:
        properties = Validator.VALIDATORS["properties"]

        def set_defaults(validator, props, instance, sub):
            for name, subschema in props.items():
                if "default" in subschema and isinstance(instance, dict):
                    instance.setdefault(name, subschema["default"])
            yield from properties(validator, props, instance, sub)

        Validator = validators.extend(Validator, {"properties": set_defaults})
    error = jsonschema.exceptions.best_match(Validator(schema, resolver=resolver).iter_errors(config))
    if error is not None:
        raise ConfigError(schema_refusal(error, source, resolver))


# ------------------------------------------------------------------------------------- changed keys

def _walls_instead(walls):
    """What to write for a format-1 `walls:` mapping (docs/scene.md): side gives left and right."""
    walls = walls if isinstance(walls, dict) else {}
    parts = [f"{name}: {{mu: {walls[old]!r}}}" if old in walls else f"{name}: {{mu: MU}}"
             for name, old in (("left", "side"), ("right", "side"), ("base", "base"))]
    return "surfaces: {" + ", ".join(parts) + "}"


def check_changed_keys(config):
    """Keys of an older config whose meaning changed, refused before the schema (whose message would
    only say 'unexpected'): `walls: {side, base}` became `surfaces: {left, right, base}` with one
    mapping per surface (scene format 2); the front/rear friction stays in systems.<walls>.front/rear."""
    if not isinstance(config, dict):
        return
    places = [("scene", config.get("scene"))]
    systems = config.get("systems")
    if isinstance(systems, dict):
        places += [(f"systems.{w}.scene", s.get("scene")) for w, s in systems.items() if isinstance(s, dict)]
    # a system named by `walls:` (issue 22: the config speaks of systems)
    runs = (config.get("snapshot") or {}).get("runs") if isinstance(config.get("snapshot"), dict) else None
    named = [(f"snapshot.runs[{i}]", r) for i, r in enumerate(runs if isinstance(runs, list) else [])
             if isinstance(r, dict)]
    acc = config.get("accuracy_cost")
    if isinstance(acc, dict) and isinstance(acc.get("reference"), dict):
        named.append(("accuracy_cost.reference", acc["reference"]))
    for where, entry in named:
        if "walls" in entry:
            raise ConfigError(f"config {where}.walls: renamed {where}.system (it names one of `systems:`): write "
                              f"system: {entry['walls']}")
    for where, section in places:
        if not isinstance(section, dict):
            continue
        if "walls" in section:
            raise ConfigError(
                f"config {where}.walls: replaced by {where}.surfaces (scene format 2, docs/scene.md): write "
                f"{where}.{_walls_instead(section['walls'])} (the front/rear friction stays in "
                "systems.<walls>.front/rear)")
        surfaces = section.get("surfaces")
        if where == "scene" and isinstance(surfaces, dict):
            for name in ("front", "rear"):
                if isinstance(surfaces.get(name), dict) and "mu" in surfaces[name]:
                    raise ConfigError(f"config scene.surfaces.{name}.mu: set by systems.<walls>.{name} "
                                      f"(each system's own); scene.surfaces.{name} may give k_n, gamma_n, k_t, gamma_t")


# ------------------------------------------------------------------------------------------ numbers

def _key(path, k):
    return f"{path}[{k}]" if isinstance(k, int) else (f"{path}.{k}" if path else str(k))


def check_finite(obj, path=""):
    """Every number finite: YAML's .nan and .inf pass jsonschema's bounds (NaN compares False)."""
    if isinstance(obj, dict):
        for k, v in obj.items():
            check_finite(v, _key(path, k))
    elif isinstance(obj, (list, tuple)):
        for i, v in enumerate(obj):
            check_finite(v, _key(path, i))
    elif isinstance(obj, float) and not math.isfinite(obj):
        raise ConfigError(f"config {path}: expected a finite number, got {obj!r}")


# ------------------------------------------------------------------------------------------- labels

def check_h_o_label(value, key):
    """The path label of one placement: a plain decimal that names exactly this value."""
    if value is None or value == "none":
        return "none"
    v = float(value)
    if round(v, H_O_DECIMALS) != v:
        raise ConfigError(
            f"config {key}: {value!r} is not a multiple of the placement resolution "
            f"{10.0 ** -H_O_DECIMALS:g} d (give h_o with at most {H_O_DECIMALS} decimals)")
    label = h_o_label(value)
    if not re.fullmatch(H_O_LABEL_PATTERN, label) or h_o_value(label) != v:
        raise ConfigError(f"config {key}: {value!r} has no usable path label (h_o={label})")
    return label


def _labels(values, key):
    """Labels of a list of placements, refusing two that name the same folder."""
    seen = {}
    for i, v in enumerate(values):
        label = check_h_o_label(v, f"{key}[{i}]")
        if label in seen:
            raise ConfigError(f"config {key}[{i}]: {v!r} gives the same path label h_o={label} as "
                              f"{key}[{seen[label]}]")
        seen[label] = i
    return list(seen)


# --------------------------------------------------------------------------------- coarse graining

def kernel_reach(kernel, width, gaussian_cutoff):
    """analysis.coarse.Kernel.reach (that module imports numpy and h5py: too slow for every parse)."""
    return width / 2.0 if kernel == "heaviside" else gaussian_cutoff * width / 2.0


def outermost_bins(aperture, spacing, x_range):
    """(bins tiling the aperture, bins coarse_grain_set weighs): n of the centres k * spacing, |k| <= n,
    as analysis.coarse.aperture_bins and bin_centres count them (tests/python/test_config_refusals.py
    holds the two in step)."""
    n_full = int(math.ceil(aperture / 2.0 / spacing - 0.5 - 1e-9))
    n_shown = int(math.floor(x_range * aperture / 2.0 / spacing + 1e-9))
    return n_full, max(n_full, n_shown)


def check_kernel(cg, scene, width, key, where=lambda k: f"scene.{k}"):
    """The kernel of width `width` against the exit region the solver writes (scene.sample.exit_region):
    the bound analysis.coarse.check_support applies to every set at coarse-graining time, with the
    bins coarse_grain_set uses (those shown, and those tiling the whole aperture); and no wider than
    the aperture, whose profile it is. where(scene key): the config key that set it."""
    aperture = float(scene["silo"]["aperture"])
    region = scene["sample"]["exit_region"]
    half_height, margin = float(region["half_height"]), float(region["margin"])
    width = float(width)
    if not width > 0:
        raise ConfigError(f"config {key}: expected a positive kernel width, got {width:g}")
    if width > aperture:
        raise ConfigError(f"config {key}: {width:g} is wider than the aperture ({where('silo.aperture')} = {aperture:g})")
    reach = kernel_reach(cg["kernel"], width, float(cg["gaussian_cutoff"]))
    if reach > half_height:
        raise ConfigError(
            f"config {key}: {width:g}: the kernel reaches |y| = {reach:g}, beyond the exit region the "
            f"sample sets record ({where('sample.exit_region.half_height')} = {half_height:g})")
    spacing, x_range = float(cg["spacing"]), float(cg["x_range"])
    n_full, n = outermost_bins(aperture, spacing, x_range)
    edge = aperture / 2.0 + margin
    for bins, culprit in ((n_full, key), (n, "coarse_graining.x_range")):
        reach_x = bins * spacing + reach
        if reach_x > edge + 1e-12:
            raise ConfigError(
                f"config {culprit}: the outermost bin reaches |x| = {reach_x:g}, beyond the exit region the "
                f"sample sets record (|x| <= aperture/2 + {where('sample.exit_region.margin')} = {edge:g})")


# ---------------------------------------------------------------------------------------- sections

def overridden(overrides, scene_key):
    """Whether a system's `scene:` overrides (a mapping) set scene_key, a part of it or a key in it."""
    node = overrides or {}
    for part in scene_key.split("."):
        if not isinstance(node, dict) or part not in node:
            return False
        node = node[part]
        if not isinstance(node, dict):
            return True
    return True


def scene_config_key(config, walls, scene_key):
    """The config key that sets scene_key of the scenes of system `walls`: its override, else `scene:`."""
    if overridden(config["systems"][walls].get("scene"), scene_key):
        return f"systems.{walls}.scene.{scene_key}"
    return f"scene.{scene_key}"


def _leaves(mapping, prefix=""):
    for k, v in mapping.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict) and v:
            yield from _leaves(v, f"{key}.")
        else:
            yield key


def check_system_overrides(config):
    """A system's `scene:` may set any key of the scene but those the system, the run and h_o set."""
    for walls, system in config["systems"].items():
        for leaf in _leaves(system.get("scene") or {}):
            for key, by in SET_ELSEWHERE.items():
                if leaf == key or leaf.startswith(f"{key}."):
                    raise ConfigError(f"config systems.{walls}.scene.{leaf}: set by {by.replace('<walls>', walls)}, "
                                      "not by a scene override")


def check_system(config, walls, key):
    """`walls` names a system of the config."""
    if walls not in config["systems"]:
        raise ConfigError(f"config {key}: {walls!r} is not a system of the config "
                          f"(systems: {', '.join(config['systems'])})")


def resolve_roles(config, given=None):
    """{role: the system that plays it, or None} for the claims' roles (ROLES). `claims.roles.<role>`
    names a system; null, or a default (the system of the role's name) that the config lacks, leaves
    the role unplayed: the claims that need it are not resolved. A role the config itself names
    (`given`: the roles the user's file gives; None: all of those in it) must be one of its systems,
    and the two roles must be two systems."""
    roles = (config.get("claims") or {}).get("roles") or {}
    given = set(roles) if given is None else set(given)
    resolved = {}
    for role in ROLES:
        name = roles.get(role, role)
        if name is None:
            resolved[role] = None
        elif name in config["systems"]:
            resolved[role] = name
        elif role in given:
            raise ConfigError(f"config claims.roles.{role}: {name!r} is not a system of the config "
                              f"(systems: {', '.join(config['systems'])}; null: no system plays the role)")
        else:
            resolved[role] = None
    played = [r for r in ROLES if resolved[r] is not None]
    for i, a in enumerate(played):
        for b in played[i + 1:]:
            if resolved[a] == resolved[b]:
                raise ConfigError(f"config claims.roles.{b}: {resolved[b]!r} already plays the {a} role "
                                  "(the claims compare two systems)")
    return resolved


def author_env(author):
    """The environment of the sample sets' author (docs/output-format.md): `author:` as "Name <email>",
    "Name" or {name, email} -> {"H5MD_AUTHOR": name[, "H5MD_EMAIL": email]}; {} for none (the solver
    then takes the passwd entry)."""
    if not author:
        return {}
    if isinstance(author, dict):
        name, email = str(author.get("name") or "").strip(), str(author.get("email") or "").strip()
    else:
        m = re.fullmatch(r"\s*(.*?)\s*<\s*([^<>]*?)\s*>\s*", str(author))
        name, email = (m.group(1), m.group(2)) if m else (str(author).strip(), "")
    if not name:
        raise ConfigError(f"config author: {author!r} gives no name")
    return {"H5MD_AUTHOR": name, **({"H5MD_EMAIL": email} if email else {})}


def check_config(config, given_roles=None):
    """What validate() cannot see in the config itself. Returns the h_o labels. given_roles: the
    `claims.roles` the user's file gives (before the schema's defaults; None: those in `config`)."""
    check_finite(config)
    labels = _labels(config["h_o"], "h_o")
    runs = ["none"] + labels
    for i, s in enumerate(config["snapshot"]["runs"]):
        check_system(config, s["system"], f"snapshot.runs[{i}].system")
        label = check_h_o_label(s["h_o"], f"snapshot.runs[{i}].h_o")
        if label not in runs:
            raise ConfigError(f"config snapshot.runs[{i}].h_o: h_o={label} is not one of the runs "
                              f"(none and h_o: {', '.join(labels)})")
    check_system_overrides(config)
    smp = config["sampling"]
    try:
        sets_per_fill(int(smp["sets"]), int(smp["fills"]))
    except ValueError as e:
        raise ConfigError(f"config sampling.fills: {e}: expected fills dividing sets") from None
    ext = (config.get("claims") or {}).get("extend") or {}
    if int(ext.get("rounds", 0)) > 0 and int(smp["fills"]) < 2:
        raise ConfigError(f"config claims.extend.rounds = {ext['rounds']}: the extension adds fills to a design "
                          f"of several (its errors are over the fills): expected sampling.fills >= 2, got {smp['fills']}")
    resolve_roles(config, given_roles)
    author_env(config.get("author"))
    cg = config["coarse_graining"]
    for walls in config["systems"]:   # each system's exit region and aperture (a scene override may change them)
        check_kernel(cg, system_scene(config, walls), cg["width"], "coarse_graining.width",
                     lambda k, w=walls: scene_config_key(config, w, k))
    return labels


def check_validation(config, val_cfg):
    for i, (walls, h) in enumerate(val_cfg["runs"]):
        check_system(config, walls, f"validation.runs[{i}][0]")
        check_h_o_label(h, f"validation.runs[{i}][1]")


def check_accuracy_cost(config, acc_cfg):
    walls = acc_cfg["reference"]["system"]
    check_system(config, walls, "accuracy_cost.reference.system")
    runs = ["none"] + [h_o_label(h) for h in config["h_o"]]
    label = check_h_o_label(acc_cfg["reference"]["h_o"], "accuracy_cost.reference.h_o")
    if label not in runs:
        raise ConfigError(f"config accuracy_cost.reference.h_o: h_o={label} is not one of the runs of the main "
                          f"DAG (none and h_o: {', '.join(runs[1:])}), whose sets it analyses")
    for knob in ("dt", "k_n", "fill"):
        seen = {}   # the value's label names its folders (knob=K/value=V)
        for i, v in enumerate(acc_cfg[knob]):
            label = repr(float(v))
            if label in seen:
                raise ConfigError(f"config accuracy_cost.{knob}[{i}]: {v!r} repeats "
                                  f"accuracy_cost.{knob}[{seen[label]}]")
            seen[label] = i
    cg = config["coarse_graining"]
    for i, w in enumerate(acc_cfg["w"]):
        check_kernel(cg, system_scene(config, walls), w, f"accuracy_cost.w[{i}]",
                     lambda k: scene_config_key(config, walls, k))


# ------------------------------------------------------------------------------------------ scenes

@dataclass
class SceneCheck:
    """One scene the DAG builds: where it goes, what it says, and which config keys set its keys."""
    label: str                 # the scene file's path in the DAG
    scene: dict
    walls: str
    h_o_key: str = "h_o"       # the config key that placed the obstacle
    keys: dict = field(default_factory=dict)   # scene key -> config key, where not the usual one
    overrides: dict = field(default_factory=dict)   # the system's `scene:` overrides (systems.<walls>.scene)


def config_key(item: SceneCheck, scene_key: str) -> str:
    """The config key that produced scene_key (the item's own mapping, then build_scene's: the
    system, h_o, the run, the system's `scene:` overrides, the config's `scene:`)."""
    if scene_key in item.keys:
        return item.keys[scene_key]
    if scene_key == "grains.count":
        return f"systems.{item.walls}.count"
    if scene_key in ("surfaces.front.mu", "surfaces.rear.mu", "surfaces.front", "surfaces.rear"):
        return f"systems.{item.walls}.{scene_key.split('.')[1]}"
    if scene_key == "obstacle.h_o":
        return item.h_o_key
    if scene_key == "name":
        return "run"
    if overridden(item.overrides, scene_key):
        return f"systems.{item.walls}.scene.{scene_key}"
    return f"scene.{scene_key}"


_SOLVER_MESSAGE = re.compile(r"^(?:silo: error: )?(?P<file>.*?): (?P<key>[A-Za-z_][A-Za-z0-9_.]*): (?P<what>.*)$")


def _stat_id(path):
    st = os.stat(path)
    return f"{os.path.realpath(path)}:{st.st_mtime_ns}:{st.st_size}"


def check_scenes(items, solver, cache_dir=None, jobs=2):
    """Run `solver check --scene` on every scene not already accepted by this same solver binary.
    Raises ConfigError (one line) for the first scene refused, naming the config key where the
    solver's message names a scene key. Returns (checked, cached) counts.

    Cache: cache_dir/<solver>/<scene>, empty files named by the hash of the solver binary (path,
    mtime, size) with analysis/scene.py (which writes the scene files), and of the scene's content
    (JSON: hashing it is much cheaper than writing the YAML). Another solver's entries are dropped."""
    solver_key = hashlib.sha256(f"{_stat_id(solver)}\0{_stat_id(_scene_module.__file__)}".encode()).hexdigest()[:16]
    cache = os.path.join(cache_dir, solver_key) if cache_dir else None
    seen, todo = set(), []
    for item in items:
        h = hashlib.sha256(json.dumps(item.scene, sort_keys=True).encode()).hexdigest()
        if h in seen:
            continue
        seen.add(h)
        if not (cache and os.path.exists(os.path.join(cache, h))):
            todo.append((h, item))
    if not todo:
        return 0, len(seen)
    if cache:
        try:
            os.makedirs(cache, exist_ok=True)
            for old in os.listdir(cache_dir):
                if old != solver_key:
                    shutil.rmtree(os.path.join(cache_dir, old), ignore_errors=True)
        except OSError:
            cache = None
    failures = []
    with tempfile.TemporaryDirectory(prefix="silo-check.") as tmp:
        running = []

        def finish(proc, h, item, path):
            _, out = proc.communicate()
            if proc.returncode == 0:
                if cache:
                    try:
                        Path(cache, h).touch()
                    except OSError:
                        pass
            else:
                failures.append((item, path, proc.returncode, out))

        for n, (h, item) in enumerate(todo):
            path = os.path.join(tmp, f"scene{n}.yaml")
            Path(path).write_text(dump_scene(item.scene))
            try:
                proc = subprocess.Popen([solver, "check", "--scene", path], stdout=subprocess.DEVNULL,
                                        stderr=subprocess.PIPE, text=True)
            except OSError as e:   # e.g. the binary being relinked right now
                raise ConfigError(f"cannot run {solver} check on {item.label}: {e.strerror}") from None
            running.append((proc, h, item, path))
            if len(running) >= jobs:
                finish(*running.pop(0))
        for r in running:
            finish(*r)
    if failures:
        order = {id(item): i for i, (_, item) in enumerate(todo)}
        failures.sort(key=lambda f: order[id(f[0])])
        item, path, rc, out = failures[0]
        more = len(failures) - 1
        raise ConfigError(solver_refusal(item, path, rc, out, solver,
                                         f"; {more} more scene{'s' * (more > 1)} refused" if more else ""))
    return len(todo), len(seen) - len(todo)


def solver_refusal(item, path, rc, stderr, solver="silo", more=""):
    """One line from the solver's `silo: error: FILE: key: what`."""
    lines = [line for line in (stderr or "").splitlines() if line.strip()]
    line = next((s for s in lines if s.startswith("silo: error:")), lines[-1] if lines else "")
    line = line.replace(path, item.label)
    m = _SOLVER_MESSAGE.match(line)
    if rc == 2 and m and m.group("file") == item.label:
        key = m.group("key")
        return (f"config {config_key(item, key)}: {m.group('what')} "
                f"({os.path.basename(solver)} check of {item.label}, key {key}{more})")
    return (f"config: {os.path.basename(solver)} check refused {item.label} (exit {rc}{more}): "
            f"{line or 'no message'}")


# --------------------------------------------------------------------------------------------- CLI

def check_file(path):
    """The checks of main() on one file; ConfigError for the first refusal."""
    cfg = load_config_file(path)
    check_changed_keys(cfg)
    given_roles = frozenset((cfg.get("claims") or {}).get("roles") or {}) \
        if isinstance(cfg.get("claims"), dict) and isinstance(cfg["claims"].get("roles"), dict) else frozenset()
    check_schema(cfg, str(path))
    check_config(cfg, given_roles)
    check_validation(cfg, cfg["validation"])
    check_accuracy_cost(cfg, cfg["accuracy_cost"])
    return cfg


def main(argv=None):
    """Check config files without Snakemake: YAML syntax, changed keys, the schema (with its defaults),
    finite numbers, labels, coarse graining (the solver's scene checks run with `snakemake -n
    --configfile FILE`). One line per refused file, exit status 1 if any."""
    argv = sys.argv[1:] if argv is None else argv
    if not argv or argv[0] in ("-h", "--help"):
        print(f"usage: python3 -m analysis.config_check CONFIG.yaml...\n{main.__doc__}")
        return 0 if argv else 2
    bad = 0
    for path in argv:
        try:
            check_file(path)
        except ConfigError as e:
            print(f"{path}: {e}" if not str(e).startswith(path) else str(e), file=sys.stderr)
            bad += 1
        except Exception as e:   # noqa: BLE001  a check that fails on what the schema let through: still one line
            print(f"{path}: cannot be checked ({type(e).__name__}: {' '.join(str(e).split())}); a bug of "
                  "analysis/config_check.py: please report it with the file", file=sys.stderr)
            bad += 1
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())

"""The scenes of the pipeline's studies, as functions of the config: the main runs, the LAMMPS
cross-validation (validation.smk; docs/lammps.md) and the accuracy-cost variants (accuracy.smk;
docs/performance.md, "What accuracy costs"), and the list of every scene the DAG builds for the solver's
check before any job (`SceneCheck`, analysis/config_check.py). The rule files call these; nothing here
knows Snakemake (tests/python/test_studies.py)."""
from __future__ import annotations

import math

from analysis.accuracy import SIMULATED_KNOBS
from analysis.config_check import SceneCheck
from analysis.scene import build_scene, h_o_label

# Where a variant's scenes go under the study's folder (accuracy.smk)
ACCURACY_DIR = "knob={knob}/value={value}"


def system_overrides(config, walls):
    """The `scene:` overrides of system `walls` (a refusal of a key they set names systems.<walls>.scene.<key>)."""
    return config["systems"][walls].get("scene") or {}


# ----------------------------------------------------------------------------- the main runs
def main_runs(config):
    """(system, h_o label) of every run of the main DAG, the no-obstacle reference first for each system."""
    return [(w, h) for w in config["systems"] for h in ["none"] + [h_o_label(h) for h in config["h_o"]]]


def main_checks(config, scene_pattern):
    """The main DAG's scenes for the solver's check, every fill's; scene_pattern: their path, with
    {system}, {h_o} and {fill}."""
    labels = [h_o_label(h) for h in config["h_o"]]
    return [SceneCheck(scene_pattern.format(system=w, h_o=h, fill=f), build_scene(config, w, h, f), w,
                       "h_o" if h == "none" else f"h_o[{labels.index(h)}]",
                       keys={"grains.seed": "scene.grains.seed (+ the fill's index, sampling.fills)"} if f else {},
                       overrides=system_overrides(config, w))
            for w, h in main_runs(config) for f in range(int(config["sampling"]["fills"]))]


# ------------------------------------------------------------------ the cross-validation (LAMMPS)
def validation_runs(config):
    """(system, h_o label) of the cross-validation's runs (validation.runs)."""
    return [(str(w), h_o_label(h)) for w, h in config["validation"]["runs"]]


def validation_scene(config, walls, h_o):
    """A run of the cross-validation: the main scene with a lower fill and its own sampling."""
    val = config["validation"]
    sc = build_scene(config, walls, h_o)
    sc["grains"]["count"] = int(round(float(val["count_fraction"]) * sc["grains"]["count"]))
    sc["recirculation"]["top_y"] = val["top_y"]
    sc["name"] = f"{sc['name']}-validation"
    sc["sample"]["frames"] = int(val["frames"])
    if val["frame_interval"]:
        sc["sample"]["frame_interval"] = int(val["frame_interval"])
    sc["sample"]["snapshot_every"] = 0
    return sc


# the scene keys the validation section sets itself, by the config key that sets them
VALIDATION_KEYS = {"grains.count": "validation.count_fraction (of systems.{walls}.count)",
                   "recirculation.top_y": "validation.top_y", "sample.frames": "validation.frames",
                   "sample.frame_interval": "validation.frame_interval"}


def validation_checks(config, scene_pattern):
    """The cross-validation's scenes for the solver's check: the fill scene (h_o=none) of each system
    it runs, then its runs, each once; scene_pattern: their path, with {system} and {h_o}."""
    runs = validation_runs(config)
    checks = []
    for w, h in dict.fromkeys([(w, "none") for w, _ in runs] + runs):
        h_key = next((f"validation.runs[{j}][1]" for j, r in enumerate(runs) if r == (w, h)), "validation.runs")
        checks.append(SceneCheck(scene_pattern.format(system=w, h_o=h), validation_scene(config, w, h), w, h_key,
                                 {k: v.format(walls=w) for k, v in VALIDATION_KEYS.items()},
                                 system_overrides(config, w)))
    return checks


# ------------------------------------------------------------------------- what accuracy costs
def accuracy_reference(config):
    """(system, h_o label) of the accuracy-cost study's reference run."""
    ref = config["accuracy_cost"]["reference"]
    return str(ref["system"]), h_o_label(ref["h_o"])


def accuracy_variants(config):
    """(knob, value as its path label) of every simulated variant, in the config's order."""
    acc = config["accuracy_cost"]
    return [(k, repr(float(v))) for k in SIMULATED_KNOBS for v in acc[k]]


# The k_n knob's exponents per contact law (accuracy_scene): dt and the overlap bound scale as s^-a,
# the dampings as s^b, for a stiffness k_n x s.
KN_KNOB_EXPONENTS = {"linear_spring_dashpot": (0.5, 0.5), "hertz_history": (0.4, 0.6)}


def accuracy_scene(config, knob, value, h_o=None):
    """The accuracy-cost reference scene with one knob set to `value` (h_o="none": its fill)."""
    walls, ref_h_o = accuracy_reference(config)
    sc = build_scene(config, walls, h_o or ref_h_o)
    v = float(value)
    integ, c = sc["integration"], sc["contact"]
    if knob == "dt":
        # a coarser step must not be refused by the solver's guard (the knob is what we measure): the
        # reference passes it (silo check), and t_c / dt falls by dt_ref / dt, so the guard does too;
        # never below one step per collision (no collision is resolved by less)
        guard = float(integ["min_steps_per_collision"])
        integ["min_steps_per_collision"] = min(guard, max(1.0, guard * float(integ["dt"]) / v))
        integ["dt"] = v
    elif knob == "k_n":
        # every law (contact:, and a surface's or the obstacle's own): k x s, gamma x s^b, dt x s^-a,
        # so that e_n is kept and t_c / dt (the guard holds as for the reference). The spring-dashpot:
        # t_c ~ sqrt(m / k), so a = b = 1/2. The Hertzian law (m x'' = -sqrt(R x) (k x + m gamma x')):
        # t_c ~ (m^2 / (R k^2 v))^(1/5), so a = 2/5, and e_n is kept with gamma t_c^(3/2): b = 3/5.
        s = v / float(c["k_n"])
        law_name = c.get("law", "linear_spring_dashpot")
        if law_name not in KN_KNOB_EXPONENTS:
            raise ValueError(f"accuracy_scene: knob k_n: no rule that keeps e_n and t_c / dt for contact.law "
                             f"{law_name!r} (analysis/studies.py: KN_KNOB_EXPONENTS)")
        a, b = KN_KNOB_EXPONENTS[law_name]
        integ["dt"] = float(integ["dt"]) / s ** a
        integ["max_overlap"] = float(integ["max_overlap"]) / s ** a
        for law in [c, *sc["surfaces"].values(), sc.get("obstacle") or {}]:
            for key, factor in (("k_n", s), ("k_t", s), ("gamma_n", s ** b), ("gamma_t", s ** b)):
                if key in law:
                    law[key] = float(law[key]) * factor
        c["k_n"] = v   # exactly the knob's value (not v / k_ref x k_ref)
    elif knob == "fill":
        sc["grains"]["count"] = int(round(v * sc["grains"]["count"]))
        rc = sc["recirculation"]
        rc["top_y"] = float(rc["exit_y"]) + v * (float(rc["top_y"]) - float(rc["exit_y"])) + 20.0
    else:
        raise ValueError(f"accuracy_scene: knob {knob!r}: expected one of {', '.join(SIMULATED_KNOBS)}")
    sc["name"] = f"{sc['name']}-acc-{knob}"
    return sc


def accuracy_keys(knob, key, system):
    """The scene keys a knob's value `key` (e.g. accuracy_cost.dt[0]) sets, for a refusal's message."""
    return {"dt": {"integration.dt": key, "integration.min_steps_per_collision": key},
            "k_n": {k: f"{key} (scene.{k} scaled with it)" for k in
                    ("contact.k_n", "contact.k_t", "contact.gamma_n", "contact.gamma_t",
                     "integration.dt", "integration.max_overlap")},
            "fill": {"grains.count": f"{key} (of systems.{system}.count)",
                     "recirculation.top_y": f"{key} (scene.recirculation.top_y scaled with it)"},
            }[knob]


def accuracy_checks(config, scene_dir):
    """The accuracy-cost variants' scenes (each with its fill scene) for the solver's check; scene_dir:
    the study's scene folder."""
    system = accuracy_reference(config)[0]
    checks = []
    for knob in SIMULATED_KNOBS:
        for i, v in enumerate(config["accuracy_cost"][knob]):
            keys = accuracy_keys(knob, f"accuracy_cost.{knob}[{i}]", system)
            value = repr(float(v))
            for h_o, name in ((None, f"{ACCURACY_DIR}.yaml"), ("none", f"{ACCURACY_DIR}.fill.yaml")):
                checks.append(SceneCheck(f"{scene_dir}/{name}".format(knob=knob, value=value),
                                         accuracy_scene(config, knob, value, h_o=h_o), system,
                                         "accuracy_cost.reference.h_o", keys, system_overrides(config, system)))
    return checks

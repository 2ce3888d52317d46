"""The studies' scenes (analysis/studies.py) against numbers: the validation's reduced fill and its own
sampling; the accuracy-cost knobs (a k_n variant keeps e_n and t_c / dt as the solver computes them, a
dt variant's guard never below one step per collision, a fill variant's grains and height); and the
list of scenes the solver checks, with the config key each refusal would name."""
import os
import subprocess

import pytest
import yaml
from snakemake.utils import validate

from analysis import studies
from analysis.config_check import config_key
from analysis.contacts import contact
from analysis.scene import build_scene, dump_scene
from conftest import REPO

SILO = os.environ.get("SILO_BINARY", str(REPO / "build" / "bin" / "silo"))
needs_solver = pytest.mark.skipif(not os.path.exists(SILO), reason="build/bin/silo not built")


@pytest.fixture
def config():
    cfg = yaml.safe_load((REPO / "config" / "ci.yaml").read_text())
    validate(cfg, str(REPO / "workflow/schemas/config.schema.yaml"), set_default=True)
    return cfg


def test_validation_scene_is_the_main_scene_reduced(config):
    config["validation"].update(count_fraction=0.5, top_y=28.0, frames=40, frame_interval=300)
    main, val = build_scene(config, "rough", "3"), studies.validation_scene(config, "rough", "3")
    assert val["grains"]["count"] == round(0.5 * main["grains"]["count"])
    assert val["recirculation"]["top_y"] == 28.0 and val["recirculation"]["exit_y"] == main["recirculation"]["exit_y"]
    assert (val["sample"]["frames"], val["sample"]["frame_interval"], val["sample"]["snapshot_every"]) == (40, 300, 0)
    assert val["name"] == f"{main['name']}-validation"
    for same in ("silo", "contact", "surfaces", "obstacle", "integration"):
        assert val[same] == main[same]
    config["validation"]["frame_interval"] = 0   # 0: the main scene's own interval
    assert studies.validation_scene(config, "rough", "3")["sample"]["frame_interval"] == main["sample"]["frame_interval"]


def test_validation_checks_fill_scenes_first_then_each_run_once(config):
    config["validation"]["runs"] = [["smooth", "none"], ["rough", 3], ["rough", 3.0]]
    checks = studies.validation_checks(config, "V/scenes/walls={system}/h_o={h_o}.yaml")
    assert [c.label for c in checks] == ["V/scenes/walls=smooth/h_o=none.yaml", "V/scenes/walls=rough/h_o=none.yaml",
                                         "V/scenes/walls=rough/h_o=3.yaml"]
    assert config_key(checks[1], "grains.count") == "validation.count_fraction (of systems.rough.count)"
    assert config_key(checks[2], "obstacle.h_o") == "validation.runs[1][1]"
    assert config_key(checks[1], "obstacle.h_o") == "validation.runs"


def test_main_checks_name_the_h_o_that_placed_each_obstacle(config):
    checks = studies.main_checks(config, "S/walls={system}/h_o={h_o}/fill={fill}.yaml")
    fills = config["sampling"]["fills"]
    assert fills == 2 and len(checks) == len(config["systems"]) * (1 + len(config["h_o"])) * fills
    by_label = {c.label: c for c in checks}
    h = config["h_o"][-1]
    last = by_label[f"S/walls=smooth/h_o={h:g}/fill=0.yaml"]
    assert last.h_o_key == f"h_o[{len(config['h_o']) - 1}]" and last.scene == build_scene(config, "smooth", f"{h:g}")
    assert by_label["S/walls=rough/h_o=none/fill=0.yaml"].h_o_key == "h_o"
    # fill 1: the same scene but the seed (+ 1) and the name, its seed key named as the fill's
    other = by_label[f"S/walls=smooth/h_o={h:g}/fill=1.yaml"]
    assert other.scene["grains"]["seed"] == last.scene["grains"]["seed"] + 1
    assert {k: v for k, v in other.scene.items() if k not in ("grains", "name")} == \
        {k: v for k, v in last.scene.items() if k not in ("grains", "name")}
    assert "sampling.fills" in other.keys["grains.seed"]


def test_dt_knob_relaxes_the_guard_by_dt_ratio_never_below_one(config):
    ref = build_scene(config, *studies.accuracy_reference(config))
    dt, guard = float(ref["integration"]["dt"]), float(ref["integration"]["min_steps_per_collision"])
    sc = studies.accuracy_scene(config, "dt", repr(2 * dt))
    assert sc["integration"]["dt"] == 2 * dt
    assert sc["integration"]["min_steps_per_collision"] == pytest.approx(guard / 2)
    assert studies.accuracy_scene(config, "dt", repr(1000 * guard * dt))["integration"]["min_steps_per_collision"] == 1.0
    assert studies.accuracy_scene(config, "dt", repr(dt / 2))["integration"]["min_steps_per_collision"] == guard
    assert sc["name"] == f"{ref['name']}-acc-dt"


def test_fill_knob_scales_the_grains_and_the_column_above_the_exit(config):
    ref = build_scene(config, *studies.accuracy_reference(config))
    sc = studies.accuracy_scene(config, "fill", "0.5")
    rc, rc0 = sc["recirculation"], ref["recirculation"]
    assert sc["grains"]["count"] == round(0.5 * ref["grains"]["count"])
    assert rc["top_y"] == pytest.approx(rc0["exit_y"] + 0.5 * (rc0["top_y"] - rc0["exit_y"]) + 20.0)


def test_unknown_knob_refused(config):
    with pytest.raises(ValueError, match="knob 'skin': expected one of dt, k_n, fill"):
        studies.accuracy_scene(config, "skin", "1.0")


@needs_solver
@pytest.mark.parametrize("law, dt_factor", [("linear_spring_dashpot", 1 / 2), ("hertz_history", 4 ** -0.4)])
def test_k_n_knob_keeps_restitution_and_steps_per_collision(config, tmp_path, law, dt_factor):
    """k x s and gamma x s^b for every law, dt x s^-a: the solver's own e_n is unchanged and its t_c
    falls as dt does, for grain pairs, the obstacle's bumps and every surface; the spring-dashpot
    (a = b = 1/2) and the Hertzian law (a = 2/5, b = 3/5, at its impact speed)."""
    if law == "hertz_history":
        config["scene"]["contact"].update(law=law, impact_speed=3.0)
    ref = build_scene(config, *studies.accuracy_reference(config))
    k_ref = float(ref["contact"]["k_n"])
    var = studies.accuracy_scene(config, "k_n", repr(4 * k_ref))
    assert var["contact"]["k_n"] == 4 * k_ref
    assert var["integration"]["dt"] == pytest.approx(ref["integration"]["dt"] * dt_factor)

    def check(scene, name):
        path = tmp_path / f"{name}.yaml"
        path.write_text(dump_scene(scene))
        r = subprocess.run([SILO, "check", "--scene", str(path), "--format", "json"], capture_output=True, text=True)
        assert r.returncode == 0, r.stderr
        return yaml.safe_load(r.stdout)

    a, b = check(ref, "ref"), check(var, "var")
    pairs = [c["between"] for c in a["contacts"]]
    assert "grain-grain" in pairs and len(pairs) >= 3
    for between in pairs:
        ca, cb = contact(a, between), contact(b, between)
        assert cb["e_n"] == pytest.approx(ca["e_n"], rel=1e-9), between
        assert cb["t_c"] / var["integration"]["dt"] == pytest.approx(ca["t_c"] / ref["integration"]["dt"], rel=1e-9), between


def test_accuracy_checks_each_variant_and_its_fill(config):
    checks = studies.accuracy_checks(config, "A/scenes")
    variants = studies.accuracy_variants(config)
    assert len(checks) == 2 * len(variants)
    k, v = variants[0]
    assert [c.label for c in checks[:2]] == [f"A/scenes/knob={k}/value={v}.yaml", f"A/scenes/knob={k}/value={v}.fill.yaml"]
    assert "obstacle" not in checks[1].scene and "obstacle" in checks[0].scene
    kn = next(c for c in checks if c.label.startswith("A/scenes/knob=k_n"))
    assert config_key(kn, "contact.gamma_n") == "accuracy_cost.k_n[0] (scene.contact.gamma_n scaled with it)"


def test_a_vibrating_base_from_the_config_reaches_the_solver(config, tmp_path):
    """scene.surfaces.base.motion in a pipeline config: in every scene the DAG writes, and the solver
    takes it (silo check --format json gives the base's motion)."""
    config["scene"]["surfaces"]["base"]["motion"] = {"amplitude": 0.02, "frequency": 3.0}
    validate(config, str(REPO / "workflow/schemas/config.schema.yaml"), set_default=True)
    scene = build_scene(config, "smooth", "3")
    assert scene["surfaces"]["base"]["motion"] == {"amplitude": 0.02, "frequency": 3.0}
    path = tmp_path / "s.yaml"
    path.write_text(dump_scene(scene))
    r = subprocess.run([SILO, "check", "--scene", str(path), "--format", "json"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    base = next(s for s in yaml.safe_load(r.stdout)["surfaces"] if s["name"] == "base")
    assert base["motion"] == {"amplitude": 0.02, "frequency": 3.0}
    config["scene"]["surfaces"]["left"]["motion"] = {"amplitude": 0.02, "frequency": 3.0}
    path.write_text(dump_scene(build_scene(config, "smooth", "3")))
    r = subprocess.run([SILO, "check", "--scene", str(path)], capture_output=True, text=True)
    assert r.returncode == 2 and "surfaces.left.motion: only the base moves" in r.stderr

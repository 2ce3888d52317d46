"""Nothing silently accepted (issue 9): configs that pass the schema but cannot run are refused before
any job, in one line naming the config key (analysis/config_check.py, the Snakefile, docs/pipeline.md)."""
import math
import re
import subprocess
import sys

import numpy as np
import pytest
import yaml

from analysis import coarse, config_check
from analysis.config_check import ConfigError, SceneCheck, check_config, check_kernel, check_scenes
from analysis.scene import build_scene
from conftest import REPO, dry_run_lines, workflow_copy

SOLVER = REPO / "build" / "bin" / "silo"
needs_solver = pytest.mark.skipif(not SOLVER.exists(), reason="needs build/bin/silo (built before pytest in CI)")


def ci():
    return yaml.safe_load((REPO / "config" / "ci.yaml").read_text())


def changed(edit):
    cfg = ci()
    edit(cfg)
    return cfg


def dry_run(tmp_path, config, snakefile=REPO / "Snakefile"):
    """snakemake -n in a fresh working directory; (exit status, output, working directory)."""
    path = tmp_path / "config.yaml"
    if isinstance(config, str):
        path.write_text(config)
    else:
        path.write_text(yaml.safe_dump(config, sort_keys=False))   # the systems in the config's order
    work = tmp_path / "work"
    work.mkdir()
    r = subprocess.run([sys.executable, "-m", "snakemake", "-n", "-s", str(snakefile), "--configfile", str(path),
                        "-d", str(work)], capture_output=True, text=True, timeout=120)
    return r.returncode, r.stdout + r.stderr, work


def assert_refused(rc, out, work, *expected):
    lines = [line for line in out.splitlines() if line.strip()]
    assert rc == 1, out
    assert lines, out
    for text in expected:
        assert text in lines[-1], out           # the refusal is the last line, and names the key
    assert "Traceback" not in out and 'File "' not in out, out
    assert not (work / "results").exists()


# -------------------------------------------------------------------------------- without the solver

def _set(path, value):
    def edit(cfg):
        *keys, last = path
        d = cfg
        for k in keys:
            d = d[k]
        d[last] = value
    return edit


PYTHON_SIDE = {
    "h_o NaN": (_set(["h_o"], [3, math.nan]), ["config h_o[1]: expected a finite number, got nan"]),
    "h_o inf": (_set(["h_o"], [3, math.inf]), ["config h_o[1]: expected a finite number, got inf"]),
    "h_o 1e-9": (_set(["h_o"], [3, 1e-9]), ["config h_o[1]: 1e-09 is not a multiple of the placement resolution"]),
    "cg width NaN": (_set(["coarse_graining", "width"], math.nan),
                     ["config coarse_graining.width: expected a finite number, got nan"]),
    "cg width 50": (_set(["coarse_graining", "width"], 50), ["config coarse_graining.width: 50", "aperture"]),
    "gravity inf": (_set(["scene", "gravity"], math.inf), ["config scene.gravity: expected a finite number, got inf"]),
    "snapshot h_o": (_set(["snapshot", "runs"], [{"system": "smooth", "h_o": 5}]),
                     ["config snapshot.runs[0].h_o: h_o=5 is not one of the runs"]),
}


@pytest.mark.parametrize("case", list(PYTHON_SIDE))
def test_dry_run_refuses_in_one_line_naming_the_key(tmp_path, case):
    edit, expected = PYTHON_SIDE[case]
    assert_refused(*dry_run(tmp_path, changed(edit)), *expected)


def test_old_walls_key_refused_naming_it_and_what_to_write(tmp_path):
    """Scene format 2 (issue 8): scene.walls {side, base} became scene.surfaces {left, right, base}; a
    config with the old key stops before the schema (which would only call it unexpected), in one line
    naming the key and the replacement with the config's own numbers."""
    def old_walls(cfg):
        cfg["scene"].pop("surfaces")
        cfg["scene"]["walls"] = {"side": 0.3, "base": 0.5}
    want = ("config scene.walls: replaced by scene.surfaces (scene format 2, docs/scene.md): write "
            "scene.surfaces: {left: {mu: 0.3}, right: {mu: 0.3}, base: {mu: 0.5}} (the front/rear friction "
            "stays in systems.<walls>.front/rear)")
    with pytest.raises(ConfigError) as e:
        config_check.check_changed_keys(changed(old_walls))
    assert str(e.value) == want
    assert_refused(*dry_run(tmp_path, changed(old_walls)), want)
    override = changed(lambda c: c["systems"]["rough"].update(scene={"walls": {"side": 0.1}}))
    with pytest.raises(ConfigError, match=re.escape("config systems.rough.scene.walls: replaced by "
                                                    "systems.rough.scene.surfaces (scene format 2")):
        config_check.check_changed_keys(override)
    front = changed(lambda c: c["scene"]["surfaces"].update(front={"mu": 0.2}))
    with pytest.raises(ConfigError, match=re.escape("config scene.surfaces.front.mu: set by systems.<walls>.front")):
        config_check.check_changed_keys(front)
    config_check.check_changed_keys(changed(lambda c: c["scene"]["surfaces"].update(front={"k_n": 2.0e6})))
    r = subprocess.run([sys.executable, "-m", "analysis.config_check", str(_write(tmp_path, changed(old_walls)))],
                       capture_output=True, text=True, cwd=REPO, timeout=60)
    assert r.returncode == 1 and r.stderr.strip().endswith(want)


def _write(tmp_path, cfg):
    path = tmp_path / "old.yaml"
    path.write_text(yaml.safe_dump(cfg, sort_keys=False))
    return path


def test_check_config_accepts_the_shipped_configs():
    for name in ("config.yaml", "ci.yaml", "paper.yaml"):
        check_config(yaml.safe_load((REPO / "config" / name).read_text()))


@pytest.mark.parametrize("values, message", [
    ([3, 3.0], "config h_o[1]: 3.0 gives the same path label h_o=3 as h_o[0]"),
    ([3, 0.0004], "config h_o[1]: 0.0004 is not a multiple"),
    ([3, 1 / 3], "config h_o[1]: 0.3333333333333333 is not a multiple"),
])
def test_h_o_labels_must_name_one_placement_each(values, message):
    with pytest.raises(ConfigError, match=message.replace("[", r"\[").replace("]", r"\]")):
        check_config(changed(_set(["h_o"], values)))


def test_h_o_at_the_resolution_keeps_a_plain_label():
    assert check_config(changed(_set(["h_o"], [2.5, 3, 7.125]))) == ["2.5", "3", "7.125"]


def test_kernel_bound_is_the_one_coarse_graining_applies():
    """check_kernel refuses exactly what analysis.coarse.check_support would refuse in the first
    coarse-graining job (with the bins coarse_grain_set uses), plus a kernel wider than the aperture."""
    cfg = ci()
    scene = cfg["scene"]
    region = scene["sample"]["exit_region"]
    for kernel in ("heaviside", "gaussian"):
        for width in (0.25, 0.5, 1.0, 2.0, 3.0, 4.0, 4.5, 6.0):
            for spacing, x_range in ((1.0, 0.7), (0.5, 1.0), (1.0, 1.7), (2.0, 2.5)):
                cg = {**cfg["coarse_graining"], "kernel": kernel, "width": width, "spacing": spacing,
                      "x_range": x_range}
                aperture = float(scene["silo"]["aperture"])
                n_full = coarse.aperture_bins(aperture, spacing)
                n = max(n_full, (len(coarse.bin_centres(aperture, spacing, x_range)) - 1) // 2)
                assert config_check.outermost_bins(aperture, spacing, x_range) == (n_full, n)
                centres = spacing * np.arange(-n, n + 1, dtype=float)
                try:
                    coarse.check_support(coarse.Kernel(kernel, width, cg["gaussian_cutoff"]), centres,
                                         {"aperture": aperture, "exit_half_height": region["half_height"],
                                          "exit_margin": region["margin"]})
                    coarse_ok = True
                except ValueError:
                    coarse_ok = False
                try:
                    check_kernel(cg, scene, width, "coarse_graining.width")
                    ours = True
                except ConfigError:
                    ours = False
                assert ours == (coarse_ok and width <= aperture), (kernel, width, spacing, x_range)


def test_syntax_error_in_a_config_file_is_one_line(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("run: ci\nh_o: [3, 6\nsolver: {threads: 1}\n")
    r = subprocess.run([sys.executable, "-m", "analysis.config_check", str(bad)], capture_output=True,
                       text=True, cwd=REPO, timeout=60)
    assert r.returncode == 1
    assert r.stderr.strip().splitlines() == [
        f"{bad}, line 3, column 7: not valid YAML: expected ',' or ']', but got ':' "
        "(while parsing a flow sequence at line 2, column 6)"]


def test_snakemake_configfile_syntax_error_stops_before_any_job(tmp_path):
    # Snakemake 7.21 reads --configfile before the Snakefile runs and prints its own traceback
    # (docs/pipeline.md, "Refusals"); what it says still names the line and column.
    rc, out, work = dry_run(tmp_path, "run: ci\nh_o: [3, 6\nsolver: {threads: 1}\n")
    assert rc != 0
    assert "config.yaml\", line 2, column 6" in out and "line 3, column 7" in out
    assert not (work / "results").exists()


def test_syntax_error_in_the_default_config_is_one_line(tmp_path):
    """The default config is read by the Snakefile itself: one line with file, line and column."""
    copy_ = workflow_copy(tmp_path / "repo")
    cfg = copy_ / "config" / "config.yaml"
    text = cfg.read_text()
    assert "h_o: [5, 10, 15, 20, 25]" in text, "the default's h_o line changed: update this test"
    cfg.write_text(text.replace("h_o: [5, 10, 15, 20, 25]", "h_o: [5, 10, 15, 20, 25", 1))
    work = tmp_path / "work"
    r, lines = dry_run_lines(copy_, work)
    assert r.returncode == 1
    assert len(lines) == 1 and lines[0].startswith(f"{cfg}, line ") and "column" in lines[0], lines
    assert not (work / "results").exists()


# ------------------------------------------------------------------ the solver's check, with a stand-in

def stub_solver(tmp_path, message=None):
    """A `silo` that counts its calls and refuses every scene with `message` (scene key: what)."""
    calls = tmp_path / "calls"
    body = f'echo x >> {calls}\n' + (f'echo "silo: error: $3: {message}" >&2; exit 2\n' if message else "exit 0\n")
    path = tmp_path / "silo"
    path.write_text("#!/bin/sh\n" + body)
    path.chmod(0o755)
    return str(path), calls


def test_solver_message_is_mapped_to_the_config_key(tmp_path):
    cfg = ci()
    item = SceneCheck("results/ci/scenes/walls=rough/h_o=6.yaml", build_scene(cfg, "rough", "6"), "rough", "h_o[1]")
    for scene_key, config_key in (("obstacle.h_o", "h_o[1]"), ("grains.count", "systems.rough.count"),
                                  ("surfaces.front.mu", "systems.rough.front"), ("surfaces.rear", "systems.rough.rear"),
                                  ("surfaces.base.k_n", "scene.surfaces.base.k_n"),
                                  ("silo.aperture", "scene.silo.aperture")):
        solver, _ = stub_solver(tmp_path, f"{scene_key}: too big")
        with pytest.raises(ConfigError) as e:
            check_scenes([item], solver)
        assert str(e.value) == (f"config {config_key}: too big (silo check of {item.label}, key {scene_key})")


def test_accepted_scenes_are_cached_by_content(tmp_path):
    cfg = ci()
    items = [SceneCheck(f"s{h}", build_scene(cfg, "smooth", h), "smooth") for h in ("none", "3", "6")]
    solver, calls = stub_solver(tmp_path)
    cache = str(tmp_path / "cache")
    assert check_scenes(items, solver, cache) == (3, 0)
    assert check_scenes(items + items[:1], solver, cache) == (0, 3)
    other = SceneCheck("s9", build_scene(changed(_set(["h_o"], [9])), "smooth", "9"), "smooth")
    assert check_scenes(items + [other], solver, cache) == (1, 3)
    assert len(calls.read_text().split()) == 4


# ----------------------------------------------------------------------------------- the real solver

def _obstacle_diameter(cfg):
    cfg["scene"]["obstacle"]["diameter"] = 30


SOLVER_SIDE = {
    "aperture 30 in W 20": (_set(["scene", "silo", "aperture"], 30),
                            ["config scene.silo.aperture:", "not narrower than the silo width 20",
                             "walls=smooth/h_o=none"]),
    "obstacle d_o 30": (_obstacle_diameter, ["config scene.obstacle.diameter:", "side walls", "h_o=3/fill=0.yaml"]),
    "diameter_min > diameter_max": (_set(["scene", "grains", "diameter_min"], 1.2),
                                    ["config scene.grains.diameter_max:", "diameter_min"]),
    "dt 1e-2": (_set(["scene", "integration", "dt"], 1e-2),
                ["config scene.integration.dt:", "min_steps_per_collision"]),
    # the CI fill's loose lattice (rows of 17 and 16 sites centred on x = 0) reaches y = 24.4
    "h_o above the fill": (_set(["h_o"], [3, 25]), ["config h_o[1]:", "key obstacle.h_o"]),
    "h_o above top_y": (_set(["h_o"], [3, 40]), ["config h_o[1]:", "top_y"]),
    "too many grains": (_set(["systems", "rough", "count"], 4000), ["config systems.rough.count:"]),
}


@needs_solver
@pytest.mark.parametrize("case", list(SOLVER_SIDE))
def test_dry_run_refuses_what_the_solver_refuses(tmp_path, case):
    edit, expected = SOLVER_SIDE[case]
    assert_refused(*dry_run(tmp_path, changed(edit)), *expected)


@needs_solver
def test_accuracy_cost_variant_refusal_names_its_knob(tmp_path):
    # a step the collision cannot be resolved with, even by the knob's lowered guard (accuracy.smk)
    cfg = changed(lambda c: c["accuracy_cost"].update(dt=[2.0e-4, 1.0e-2]))
    assert_refused(*dry_run(tmp_path, cfg), "config accuracy_cost.dt[1]:", "knob=dt/value=0.01")

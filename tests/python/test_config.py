"""Configs against the schema and the scene contract (docs/scene.md)."""
import re
import subprocess
import sys

import jsonschema
import pytest
import yaml

from analysis.scene import build_scene, dump_scene
from conftest import REPO

CONFIGS = ["config.yaml", "ci.yaml", "paper.yaml", "claims.yaml"]
SCHEMA = yaml.safe_load((REPO / "workflow/schemas/config.schema.yaml").read_text())


def load(name):
    return yaml.safe_load((REPO / "config" / name).read_text())


def contract_scene():
    """The example scene of docs/scene.md, which lists every key."""
    text = (REPO / "docs/scene.md").read_text()
    return yaml.safe_load(re.search(r"```yaml\n(.*?)```", text, re.S).group(1))


def key_tree(d, optional=(), path=""):
    """The nested keys of d, without the optional ones (dotted paths, * for any key at that level)."""
    def skip(key):
        return any(re.fullmatch(o.replace(".", r"\.").replace("*", r"[^.]+"), key) for o in optional)
    return {k: key_tree(v, optional, f"{path}{k}.") if isinstance(v, dict) else None
            for k, v in d.items() if not skip(f"{path}{k}")}


# Scene keys a scene may leave out (docs/scene.md): each has a default there.
OPTIONAL = ("contact.law", "obstacle.height", "obstacle.rotation", "obstacle.k_n", "obstacle.gamma_n", "obstacle.k_t",
            "obstacle.gamma_t", "surfaces.*.k_n", "surfaces.*.gamma_n", "surfaces.*.k_t", "surfaces.*.gamma_t",
            "fill.max_grain_speed")


@pytest.mark.parametrize("name", CONFIGS)
def test_configs_follow_the_schema(name):
    jsonschema.Draft7Validator(SCHEMA).validate(load(name))


@pytest.mark.parametrize("name", CONFIGS)
def test_scenes_have_exactly_the_contract_keys(name):
    cfg = load(name)
    want = key_tree(contract_scene(), OPTIONAL)
    for walls in ("smooth", "rough"):
        with_obstacle = build_scene(cfg, walls, str(cfg["h_o"][0]))
        assert key_tree(with_obstacle, OPTIONAL) == want
        assert yaml.safe_load(dump_scene(with_obstacle)) == with_obstacle
        without = build_scene(cfg, walls, "none")
        assert "obstacle" not in without
        assert key_tree(without, OPTIONAL) == {k: v for k, v in want.items() if k != "obstacle"}


def test_config_chooses_the_obstacle_shape():
    """scene.obstacle.shape (and height, rotation where given) reach the scene as given, in the order of
    docs/scene.md; the schema takes the four shapes, fills in circle and rotation 0, refuses others."""
    from snakemake.utils import validate

    cfg = load("ci.yaml")
    cfg["scene"]["obstacle"] = {"shape": "triangle_up", "diameter": 6, "h_o_reference": "lowest_point",
                                "rotation": 15, "bump_diameter": 0.3, "mu": 0.4}
    jsonschema.Draft7Validator(SCHEMA).validate(cfg)
    ob = build_scene(cfg, "rough", "3")["obstacle"]
    assert list(ob.items()) == [("shape", "triangle_up"), ("diameter", 6), ("h_o", 3), ("h_o_reference", "lowest_point"),
                                ("rotation", 15), ("bump_diameter", 0.3), ("mu", 0.4)]
    assert "obstacle" not in build_scene(cfg, "rough", "none")
    cfg["scene"]["obstacle"] = {"mu": 0.4, "bump_diameter": 0.3, "h_o_reference": "centre", "height": 2,
                                "diameter": 8, "shape": "bar", "k_n": 2.0e6}
    assert list(build_scene(cfg, "smooth", "7.5")["obstacle"].items()) == [
        ("shape", "bar"), ("diameter", 8), ("height", 2), ("h_o", 7.5), ("mu", 0.4), ("bump_diameter", 0.3),
        ("h_o_reference", "centre"), ("k_n", 2.0e6)]
    cfg = load("ci.yaml")
    del cfg["scene"]["obstacle"]["shape"]
    validate(cfg, str(REPO / "workflow/schemas/config.schema.yaml"), set_default=True)
    assert cfg["scene"]["obstacle"]["shape"] == "circle" and cfg["scene"]["obstacle"]["rotation"] == 0
    cfg["scene"]["obstacle"]["shape"] = "square"
    with pytest.raises(jsonschema.ValidationError, match="'square' is not one of"):
        jsonschema.Draft7Validator(SCHEMA).validate(cfg)


def test_surfaces_of_the_scene():
    """The five surfaces in docs/scene.md's order: front/rear mu from the system, their other contact
    parameters and left, right, base from scene.surfaces."""
    cfg = load("ci.yaml")
    cfg["scene"]["surfaces"] = {"base": {"mu": 0.5, "k_n": 2.0e6}, "left": {"mu": 0.3}, "right": {"mu": 0.4},
                                "rear": {"gamma_n": 150}}
    jsonschema.Draft7Validator(SCHEMA).validate(cfg)
    sc = build_scene(cfg, "rough", "none")["surfaces"]
    assert list(sc.items()) == [("front", {"mu": 0.4}), ("rear", {"mu": 0.4, "gamma_n": 150}), ("left", {"mu": 0.3}),
                                ("right", {"mu": 0.4}), ("base", {"mu": 0.5, "k_n": 2.0e6})]
    assert build_scene(cfg, "smooth", "3")["surfaces"]["front"] == {"mu": 0.0}
    for bad, message in (({"left": {"mu": 0.4}, "right": {"mu": 0.4}}, "'base' is a required property"),
                         ({**cfg["scene"]["surfaces"], "side": {"mu": 0.4}}, "'side' was unexpected"),
                         ({**cfg["scene"]["surfaces"], "left": {"k_n": 1.0e6}}, "'mu' is a required property")):
        cfg["scene"]["surfaces"] = bad
        with pytest.raises(jsonschema.ValidationError, match=message):
            jsonschema.Draft7Validator(SCHEMA).validate(cfg)


def test_scenes_of_one_wall_type_differ_only_in_the_obstacle_and_name():
    # silo equilibrate accepts a fill state whose scene differs from the given one only in the obstacle
    # (and the free-text name)
    cfg = load("config.yaml")
    a, b = build_scene(cfg, "smooth", "none"), build_scene(cfg, "smooth", "10")
    assert (a.pop("name"), b.pop("name")) == ("default-smooth-h_o=none", "default-smooth-h_o=10")
    b.pop("obstacle")
    assert a == b
    assert build_scene(cfg, "rough", "none")["grains"]["count"] == 18560


def broken(kind):
    cfg = load("ci.yaml")
    if kind == "missing":
        del cfg["coarse_graining"]["width"]
    elif kind == "negative":
        cfg["coarse_graining"]["width"] = -1.0
    elif kind == "kernel":
        cfg["coarse_graining"]["kernel"] = "box"
    elif kind == "unknown":
        cfg["coarse_graining"]["widht"] = 1.0
    return cfg


EXPECTED = {"missing": "'width' is a required property", "negative": "-1.0", "kernel": "'box' is not one of",
            "unknown": "'widht' was unexpected"}


@pytest.mark.parametrize("kind", list(EXPECTED))
def test_schema_rejects_bad_configs_naming_the_key(kind):
    with pytest.raises(jsonschema.ValidationError) as e:
        jsonschema.Draft7Validator(SCHEMA).validate(broken(kind))
    assert EXPECTED[kind] in str(e.value)
    assert "coarse_graining" in str(e.value)


ONE_LINE = {"missing": "coarse_graining.width: missing (a required key)",
            "negative": "coarse_graining.width: expected a number > 0, got -1.0",
            "kernel": "coarse_graining.kernel: expected one of 'heaviside', 'gaussian', got 'box'"}


@pytest.mark.parametrize("kind", ["missing", "negative", "kernel"])
def test_snakemake_stops_before_any_job_naming_the_key(tmp_path, kind):
    bad = tmp_path / "bad.yaml"
    bad.write_text(yaml.safe_dump(broken(kind)))
    r = subprocess.run([sys.executable, "-m", "snakemake", "-n", "-s", str(REPO / "Snakefile"), "--configfile",
                        str(bad), "-d", str(tmp_path / "work")], capture_output=True, text=True, timeout=120)
    lines = [line for line in (r.stdout + r.stderr).splitlines() if line.strip() and "Creating specified" not in line]
    assert r.returncode == 1
    assert lines == [f"{bad}: {ONE_LINE[kind]}"]   # one line (analysis.config_check.check_schema)
    assert not (tmp_path / "work" / "results").exists()


def test_ci_config_dry_run_plans_the_whole_dag(tmp_path):
    r = subprocess.run([sys.executable, "-m", "snakemake", "-n", "-q", "-s", str(REPO / "Snakefile"),
                        "--configfile", str(REPO / "config/ci.yaml"), "-d", str(tmp_path)],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stdout + r.stderr
    for rule in ("fill", "equilibrate", "sample", "coarse_grain", "combine_sets", "claims", "report_md",
                 "export_vtu", "figure_fig1", "figure_fig5"):
        assert re.search(rf"^{rule}\s+\d+", r.stdout, re.M), rule


def test_one_figure_makes_only_what_it_needs(tmp_path):
    target = "results/ci/figures/fig3.pdf"
    r = subprocess.run([sys.executable, "-m", "snakemake", "-n", "-q", "-s", str(REPO / "Snakefile"),
                        "--configfile", str(REPO / "config/ci.yaml"), "-d", str(tmp_path), target],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stdout + r.stderr
    assert re.search(r"^figure_fig3\s+1", r.stdout, re.M)
    for rule in ("figure_fig1", "figure_fig2", "snapshot", "claims", "report_md", "export_vtu"):
        assert not re.search(rf"^{rule}\s+\d+", r.stdout, re.M), rule


def test_optional_sections_take_their_defaults_from_the_schema():
    """validate(..., set_default=True), as the Snakefile does: the defaults live in the schema alone."""
    from snakemake.utils import validate
    schema = str(REPO / "workflow/schemas/config.schema.yaml")
    cfg = load("config.yaml")
    assert not {"validation", "accuracy_cost", "resources"} & set(cfg)
    validate(cfg, schema, set_default=True)
    assert cfg["validation"] == {"count_fraction": 0.3, "top_y": 150, "sets": 5, "frames": 100,
                                 "frame_interval": None, "lammps_ranks": 1, "nsigma": 2.0,
                                 "runs": [["smooth", "none"], ["smooth", 5], ["rough", "none"], ["rough", 5]]}
    assert cfg["accuracy_cost"] == {"reference": {"system": "smooth", "h_o": 5}, "dt": [5.0e-5, 2.0e-4],
                                    "k_n": [1.0e5, 1.0e4], "fill": [0.43, 0.7], "frames": [0.1, 0.25, 0.5],
                                    "interval": [2, 5], "w": [0.5, 2.0], "targets": [0.10, 0.03, 0.01]}
    assert cfg["resources"]["solver_ns_per_particle_step"] == 150 and cfg["resources"]["margin"] == 1.5
    ci = load("ci.yaml")
    validate(ci, schema, set_default=True)
    assert ci["validation"]["sets"] == 3 and ci["validation"]["lammps_ranks"] == 1   # given, and filled in
    assert ci["accuracy_cost"]["dt"] == [2.0e-4]


def test_the_snakefile_includes_every_rule_file_by_name():
    text = (REPO / "Snakefile").read_text()
    included = re.findall(r'^include: "workflow/rules/([\w.]+)"', text, re.M)
    assert included[:2] == ["config.smk", "common.smk"]
    assert sorted(included) == sorted(p.name for p in (REPO / "workflow/rules").glob("*.smk"))
    assert "glob" not in text


def test_the_extension_config_is_the_default_with_its_rounds():
    # config/extension.yaml reuses the default run as its round 0 (same `run:`): any other difference
    # would make Snakemake simulate the base design again, under the default's name
    default, extension = load("config.yaml"), load("extension.yaml")
    assert extension["claims"].pop("extend")["rounds"] >= 1
    assert extension["report"].pop("publish") != default["report"].pop("publish")
    assert extension == default

"""Systems as named entries of the config (issue 10): any number of them, each with its grain count,
front/rear friction, an optional label and scene overrides; the claims take theirs from claims.roles;
the sample sets' author from the config (docs/pipeline.md, "Systems, roles and the author")."""
import copy
import re
import subprocess
import sys
from types import SimpleNamespace

import jinja2
import jsonschema
import pandas as pd
import pytest
import yaml
from test_config_refusals import assert_refused, ci, dry_run, needs_solver, stub_solver
from test_stats_claims import paper_like_sets

from analysis.claims import Settings, evaluate, long_frame, summary_frame
from analysis.config_check import (ConfigError, SceneCheck, author_env, check_accuracy_cost, check_config,
                                   check_scenes, check_validation, resolve_roles, scene_config_key)
from analysis.scene import build_scene, deep_merge, system_scene

from conftest import REPO

SCHEMA = yaml.safe_load((REPO / "workflow/schemas/config.schema.yaml").read_text())
MU02 = {"count": 400, "front": 0.2, "rear": 0.2, "label": "walls at mu = 0.2"}


def with_third(**extra):
    cfg = ci()
    cfg["systems"]["mu02"] = {**copy.deepcopy(MU02), **extra}
    return cfg


def defaults(cfg):
    from snakemake.utils import validate
    validate(cfg, str(REPO / "workflow/schemas/config.schema.yaml"), set_default=True)
    return cfg


# ----------------------------------------------------------------------------------------- schema

def test_schema_takes_any_number_of_named_systems_with_label_and_scene():
    jsonschema.Draft7Validator(SCHEMA).validate(with_third(scene={"contact": {"mu": 0.2}, "gravity": 0.5}))
    one = ci()
    del one["systems"]["rough"]
    jsonschema.Draft7Validator(SCHEMA).validate(one)


@pytest.mark.parametrize("name", ["a/b", "walls=x", "1x", "mu.2", "", "x y"])
def test_schema_refuses_system_names_that_are_no_path_wildcard(name):
    cfg = ci()
    cfg["systems"][name] = dict(MU02)
    with pytest.raises(jsonschema.ValidationError, match="does not match"):
        jsonschema.Draft7Validator(SCHEMA).validate(cfg)


@pytest.mark.parametrize("edit, message", [
    (lambda s: s.update(label=3), "is not of type 'string'"),
    (lambda s: s.update(scene={"grain": {"seed": 2}}), "'grain' was unexpected"),
    (lambda s: s.update(scene={"contact": 0.2}), "is not of type 'object'"),
    (lambda s: s.update(colour="red"), "'colour' was unexpected"),
])
def test_schema_refuses_bad_system_entries(edit, message):
    cfg = with_third()
    edit(cfg["systems"]["mu02"])
    with pytest.raises(jsonschema.ValidationError, match=re.escape(message)):
        jsonschema.Draft7Validator(SCHEMA).validate(cfg)


def test_schema_defaults_of_roles_and_author():
    cfg = defaults(ci())
    assert cfg["claims"]["roles"] == {"smooth": "smooth", "rough": "rough"} and cfg["author"] is None
    cfg = ci()
    cfg["claims"]["roles"] = {"smooth": "mu02"}
    cfg["author"] = {"name": "A", "email": "a@b"}
    assert defaults(cfg)["claims"]["roles"] == {"smooth": "mu02", "rough": "rough"}
    for bad in ("", {"email": "a@b"}, 3):
        cfg = ci()
        cfg["author"] = bad
        with pytest.raises(jsonschema.ValidationError):
            jsonschema.Draft7Validator(SCHEMA).validate(cfg)


# ----------------------------------------------------------------------------------------- scenes

def test_scene_overrides_are_deep_merged_for_that_system_alone():
    cfg = with_third(scene={"contact": {"mu": 0.2}, "obstacle": {"mu": 0.1}, "gravity": 0.5})
    sc = build_scene(cfg, "mu02", "3")
    assert sc["contact"] == {**cfg["scene"]["contact"], "mu": 0.2} and sc["gravity"] == 0.5
    assert list(sc["obstacle"])[:3] == ["shape", "diameter", "h_o"] and sc["obstacle"]["mu"] == 0.1
    assert sc["surfaces"] == {"front": {"mu": 0.2}, "rear": {"mu": 0.2}, **cfg["scene"]["surfaces"]}
    assert list(sc["surfaces"]) == ["front", "rear", "left", "right", "base"] and sc["grains"]["count"] == 400
    assert "label" not in yaml.safe_dump(sc) and "scene" not in sc
    assert build_scene(cfg, "smooth", "3") == build_scene(ci(), "smooth", "3")   # the others unchanged
    fill = build_scene(cfg, "mu02", "none")
    assert "obstacle" not in fill and fill["contact"]["mu"] == 0.2
    assert cfg["scene"]["contact"]["mu"] == 0.4      # the config itself untouched
    assert deep_merge({"a": {"b": 1, "c": 2}}, {"a": {"c": 3}, "d": 4}) == {"a": {"b": 1, "c": 3}, "d": 4}
    assert system_scene(cfg, "rough") == cfg["scene"]


def test_override_of_what_the_system_or_h_o_sets_is_refused():
    for scene, key, by in (({"grains": {"count": 3}}, "grains.count", "systems.mu02.count"),
                           ({"surfaces": {"front": {"mu": 0.3}}}, "surfaces.front.mu", "systems.mu02.front"),
                           ({"obstacle": {"h_o": 3}}, "obstacle.h_o", "h_o")):
        with pytest.raises(ConfigError, match=re.escape(f"config systems.mu02.scene.{key}: set by {by}")):
            check_config(with_third(scene=scene))
    check_config(with_third(scene={"surfaces": {"left": {"mu": 0.1}, "front": {"k_n": 2.0e6}}}))


def test_kernel_against_a_system_own_exit_region():
    cfg = with_third(scene={"sample": {"exit_region": {"half_height": 0.2}}})
    with pytest.raises(ConfigError, match=re.escape("(systems.mu02.scene.sample.exit_region.half_height = 0.2)")):
        check_config(cfg)
    assert scene_config_key(cfg, "mu02", "sample.exit_region.half_height").startswith("systems.mu02.scene.")
    assert scene_config_key(cfg, "smooth", "sample.exit_region.half_height") == "scene.sample.exit_region.half_height"


def test_snapshot_validation_and_accuracy_runs_name_systems():
    cfg = ci()
    cfg["snapshot"]["runs"] = [{"system": "mu02", "h_o": 3}]
    with pytest.raises(ConfigError, match=re.escape("config snapshot.runs[0].system: 'mu02' is not a system")):
        check_config(cfg)
    check_config(with_third() | {"snapshot": {**ci()["snapshot"], "runs": [{"system": "mu02", "h_o": 3}]}})
    cfg = defaults(ci())
    with pytest.raises(ConfigError, match=re.escape("config validation.runs[1][0]: 'mu02' is not a system")):
        check_validation(cfg, {**cfg["validation"], "runs": [["smooth", "none"], ["mu02", 3]]})
    with pytest.raises(ConfigError, match=re.escape("config accuracy_cost.reference.system: 'mu02' is not a system")):
        check_accuracy_cost(cfg, {**cfg["accuracy_cost"], "reference": {"system": "mu02", "h_o": 3}})
    cfg = defaults(with_third())
    check_validation(cfg, {**cfg["validation"], "runs": [["mu02", 3]]})
    check_accuracy_cost(cfg, {**cfg["accuracy_cost"], "reference": {"system": "mu02", "h_o": 3}})


def test_solver_refusal_of_an_overridden_key_names_the_system(tmp_path):
    cfg = with_third(scene={"contact": {"mu": -1.0}, "grains": {"colour": 1}})
    label = "results/ci/scenes/walls=mu02/h_o=3.yaml"
    item = SceneCheck(label, build_scene(cfg, "mu02", "3"), "mu02", "h_o[0]", overrides=cfg["systems"]["mu02"]["scene"])
    for scene_key, config_key in (("contact.mu", "systems.mu02.scene.contact.mu"),
                                  ("grains.colour", "systems.mu02.scene.grains.colour"),
                                  ("contact.k_n", "scene.contact.k_n"), ("grains.count", "systems.mu02.count"),
                                  ("surfaces.front.mu", "systems.mu02.front"),
                                  ("surfaces.left.k_n", "scene.surfaces.left.k_n")):
        solver, _ = stub_solver(tmp_path, f"{scene_key}: refused")
        with pytest.raises(ConfigError) as e:
            check_scenes([item], solver)
        assert str(e.value).startswith(f"config {config_key}: refused (silo check of {label}, key {scene_key}")


@needs_solver
def test_dry_run_refuses_an_unknown_override_key_naming_it(tmp_path):
    cfg = with_third(scene={"grains": {"colour": 1}})
    assert_refused(*dry_run(tmp_path, cfg), "config systems.mu02.scene.grains.colour: unknown key",
                   "walls=mu02/h_o=none/fill=0.yaml")


# ----------------------------------------------------------------------------------------- the DAG

def planned_paths(tmp_path, cfg):
    path = tmp_path / "config.yaml"
    path.write_text(yaml.safe_dump(cfg, sort_keys=False))
    r = subprocess.run([sys.executable, "-m", "snakemake", "-n", "-s", str(REPO / "Snakefile"), "--configfile",
                        str(path), "-d", str(tmp_path / "work")], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stdout + r.stderr
    return r.stdout


def test_dag_expands_every_system_of_the_config(tmp_path):
    cfg = with_third()
    cfg["report"] = {"validation": False, "accuracy_cost": False}
    out = planned_paths(tmp_path, cfg)
    assert set(re.findall(r"walls=(\w+)", out)) == {"smooth", "rough", "mu02"}
    for h in ("none", "3", "6"):
        assert f"results/ci/frames/walls=mu02/h_o={h}/set=9.h5" in out
    # 2 fills (config/ci.yaml) of each system, each placement equilibrated on each
    assert re.search(r"^fill\s+6\b", out, re.M) and re.search(r"^equilibrate\s+18\b", out, re.M)


def test_dag_with_one_system_runs_to_the_report(tmp_path):
    cfg = ci()
    del cfg["systems"]["rough"]
    cfg["report"] = {"validation": False, "accuracy_cost": False}
    del cfg["validation"], cfg["accuracy_cost"]
    out = planned_paths(tmp_path, cfg)
    assert set(re.findall(r"walls=(\w+)", out)) == {"smooth"}
    for rule in ("claims", "report_md", "figure_fig3"):
        assert re.search(rf"^{rule}\s+1\b", out, re.M), rule


@pytest.mark.parametrize("name", ["config.yaml", "paper.yaml"])
def test_shipped_configs_keep_their_results_paths(tmp_path, name):
    r = subprocess.run([sys.executable, "-m", "snakemake", "-n", "-s", str(REPO / "Snakefile"), "--configfile",
                        str(REPO / "config" / name), "-d", str(tmp_path)], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stdout + r.stderr
    assert set(re.findall(r"/walls=(\w+)", r.stdout)) == {"smooth", "rough"}


def test_a_misspelt_role_is_refused_before_any_job(tmp_path):
    cfg = with_third()
    cfg["claims"]["roles"] = {"rough": "mu2"}
    assert_refused(*dry_run(tmp_path, cfg), "config claims.roles.rough: 'mu2' is not a system of the config")


# ----------------------------------------------------------------------------------------- roles

def test_roles_resolve_to_systems_or_none():
    assert resolve_roles(ci()) == {"smooth": "smooth", "rough": "rough"}
    one = ci()
    del one["systems"]["rough"]
    assert resolve_roles(defaults(one), given=set()) == {"smooth": "smooth", "rough": None}
    cfg = with_third()
    cfg["claims"]["roles"] = {"smooth": "mu02", "rough": None}
    assert resolve_roles(cfg) == {"smooth": "mu02", "rough": None}
    cfg["claims"]["roles"] = {"smooth": "mu02", "rough": "mu02"}
    with pytest.raises(ConfigError, match="already plays the smooth role"):
        resolve_roles(cfg)
    cfg["claims"]["roles"] = {"smooth": "nope"}
    with pytest.raises(ConfigError, match=re.escape("config claims.roles.smooth: 'nope' is not a system")):
        check_config(cfg)


def tables(**kw):
    sets, prof = paper_like_sets(**kw)
    return sets, prof


def frames(sets, prof):
    return sets, prof


def test_an_extra_system_changes_no_claim():
    sets, prof = tables()
    base = long_frame(evaluate(*frames(sets, prof), Settings()), Settings())
    extra = (pd.concat([sets, sets[sets.walls == "smooth"].assign(walls="mu02")]),
             pd.concat([prof, prof[prof.walls == "smooth"].assign(walls="mu02")]))
    assert long_frame(evaluate(*frames(*extra), Settings()), Settings()).equals(base)


def test_roles_played_by_other_systems_give_the_same_verdicts():
    sets, prof = tables()
    base = summary_frame(evaluate(*frames(sets, prof), Settings()), Settings())
    names = {"smooth": "mu0", "rough": "mu04"}
    claims = evaluate(*frames(sets.assign(walls=sets.walls.map(names)), prof.assign(walls=prof.walls.map(names))),
                      Settings(), roles={"smooth": "mu0", "rough": "mu04"})
    s = summary_frame(claims, Settings())
    assert list(s["verdict"]) == list(base["verdict"]) == ["holds"] * 7
    assert s.loc[0, "roles"] == "smooth: mu0; rough: mu04"
    assert set(long_frame(claims, Settings())["walls"].dropna()) <= {"mu0", "mu04", "all"}   # all: pooled tests


def test_a_claim_without_a_system_for_its_role_is_not_resolved():
    sets, prof = tables()
    claims = evaluate(*frames(sets[sets.walls == "rough"], prof[prof.walls == "rough"]), Settings(),
                      roles={"smooth": "smooth", "rough": "rough"})
    s = summary_frame(claims, Settings())
    assert set(s["verdict"]) == {"not resolved: no system plays the smooth role"}
    assert (s["tests"] == 1).all() and (s["tests_unresolved"] == 1).all()
    assert s.loc[0, "reason"] == "no system plays the smooth role (config claims.roles.smooth)"
    t = long_frame(claims, Settings())
    assert list(t["outcome"]) == ["unresolved"] * 7 and list(t["label"]) == ["no system plays the smooth role"] * 7
    none = summary_frame(evaluate(*frames(sets, prof), Settings(), roles={"smooth": None, "rough": None}), Settings())
    assert none.loc[0, "verdict"] == "not resolved: no system plays the smooth and rough roles"
    assert none.loc[2, "verdict"] == "not resolved: no system plays the smooth role"


# ----------------------------------------------------------------------------------------- author

@pytest.mark.parametrize("author, env", [
    (None, {}),
    ("Jane Doe <jane@example.org>", {"H5MD_AUTHOR": "Jane Doe", "H5MD_EMAIL": "jane@example.org"}),
    ("Jane Doe", {"H5MD_AUTHOR": "Jane Doe"}),
    ({"name": "Jane Doe", "email": "jane@example.org"}, {"H5MD_AUTHOR": "Jane Doe", "H5MD_EMAIL": "jane@example.org"}),
    ({"name": "Jane Doe"}, {"H5MD_AUTHOR": "Jane Doe"}),
])
def test_author_becomes_the_solver_environment(author, env):
    assert author_env(author) == env


def test_author_without_a_name_is_refused():
    with pytest.raises(ConfigError, match="config author: '<a@b>' gives no name"):
        check_config(ci() | {"author": "<a@b>"})


# ----------------------------------------------------------------------------------------- captions

@pytest.mark.parametrize("name", ["fig1", "fig2", "fig3", "fig4", "fig5", "claims", "runs", "workflow"])
def test_captions_name_the_systems_of_the_config(name):
    """The captions are Jinja templates (Snakemake's report renders them; report_md.py the same way)."""
    cfg = defaults(with_third())
    env = jinja2.Environment(trim_blocks=True, lstrip_blocks=True)
    sm = SimpleNamespace(config=cfg, params=SimpleNamespace(roles={"smooth": "smooth", "rough": None}))
    text = " ".join(env.from_string((REPO / "workflow/report" / f"{name}.rst").read_text()).render(snakemake=sm).split())
    assert "{" not in text and "%" not in text, text
    want = {"fig1": ["smooth walls with the obstacle at h_o = 3 d"],
            "fig2": ["smooth walls (front/rear mu = 0 / 0)", "walls at mu = 0.2 (front/rear mu = 0.2 / 0.2)"],
            "fig3": ["(a) smooth walls, (b) rough walls, (c) walls at mu = 0.2"],
            "fig4": ["(a) smooth walls, (b) rough walls, (c) walls at mu = 0.2"],
            "fig5": ["smooth walls, rough walls, walls at mu = 0.2"],
            "claims": ["the smooth role: smooth; the rough role: no system of the config", "claims_tests.csv"],
            "runs": ["systems: smooth, rough, mu02"],
            "workflow": ["walls at mu = 0.2 (front/rear mu = 0.2 / 0.2)"]}[name]
    for w in want:
        assert w in text, text


def test_a_system_named_by_walls_is_refused_with_the_new_key():
    """snapshot.runs[i].walls and accuracy_cost.reference.walls became .system (issue 22): one line
    saying what to write, before the schema (which would only call the key unexpected)."""
    from analysis.config_check import check_changed_keys

    cfg = ci()
    cfg["snapshot"]["runs"] = [{"walls": "smooth", "h_o": 3}]
    with pytest.raises(ConfigError, match=re.escape("config snapshot.runs[0].walls: renamed snapshot.runs[0].system "
                                                    "(it names one of `systems:`): write system: smooth")):
        check_changed_keys(cfg)
    cfg = ci()
    cfg["accuracy_cost"]["reference"] = {"walls": "rough", "h_o": 3}
    with pytest.raises(ConfigError, match=re.escape("config accuracy_cost.reference.walls: renamed "
                                                    "accuracy_cost.reference.system")):
        check_changed_keys(cfg)
    check_changed_keys(ci())

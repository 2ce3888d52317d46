"""A results folder bound to its config (issue 21, item 4): results/<run>/config.yaml records the resolved
config and its fingerprint when jobs run; a different config under the same run: is refused in one line
naming the keys that differ unless --config replace=true; a read-only or full folder is refused before
any job (analysis/results_binding.py, docs/pipeline.md "One run, one config")."""
import importlib.util
import resource
import shutil
import subprocess
import sys

import pytest
import yaml

from analysis.config_check import ConfigError, check_schema
from analysis.results_binding import (IGNORED, check_bound, counted, differing_keys, fingerprint, replace_flag,
                                      write_bound)
from conftest import REPO

SCENE = "results/ci/scenes/walls=smooth/h_o=none/fill=0.yaml"   # a cheap real target: one Python job


def ci():
    cfg = yaml.safe_load((REPO / "config/ci.yaml").read_text())
    check_schema(cfg)
    return cfg


def smk(work, config, *args, limit=None):
    """snakemake in `work` with `config` (a dict, written next to work); (exit status, non-empty lines)."""
    path = work.parent / "config-under-test.yaml"
    path.write_text(yaml.safe_dump(config, sort_keys=False))
    preexec = (lambda: resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))) if limit else None
    r = subprocess.run([sys.executable, "-m", "snakemake", *args, "-s", str(REPO / "Snakefile"), "--configfile",
                        str(path), "-d", str(work)], capture_output=True, text=True, timeout=300, preexec_fn=preexec)
    return r.returncode, [line for line in (r.stdout + r.stderr).splitlines() if line.strip()]


def changed(path, value):
    cfg = ci()
    d = cfg
    for k in path[:-1]:
        d = d[k]
    d[path[-1]] = value
    return cfg


# ------------------------------------------------------------------------------------------ pure parts

def test_keys_that_change_no_result_are_not_counted():
    base = ci()
    for path, value in ((["solver", "threads"], 2), (["solver", "build_jobs"], 8), (["author"], "A <a@b.c>"),
                        (["scene", "output", "progress_seconds"], 60), (["figures", "dpi"], 300),
                        (["resources"], {"margin": 3.0}), (["report", "publish"], "elsewhere")):
        other = changed(path, value)
        assert differing_keys(base, other) == [] and fingerprint(base) == fingerprint(other), path
    for path, value in ((["sampling", "sets"], 3), (["scene", "gravity"], 2.0), (["coarse_graining", "width"], 2.0),
                        (["claims", "alpha"], 0.1), (["solver", "build_type"], "Debug")):
        assert fingerprint(base) != fingerprint(changed(path, value)), path
    assert "resources" not in counted(base) and "threads" not in counted(base)["solver"]
    assert set(IGNORED) >= {"resources", "author", "figures"}


def test_differing_keys_name_each_change_once():
    base, other = ci(), ci()
    other["systems"]["mu02"] = {"count": 400, "front": 0.2, "rear": 0.2}
    other["h_o"] = [3]
    other["sampling"]["sets"] = 3
    del other["snapshot"]
    assert differing_keys(base, other) == ["systems.mu02 (new)", "h_o ([3, 6], now [3])", "sampling.sets (10, now 3)",
                                           "snapshot (gone)"]   # in the recorded config's order


def test_replace_flag_takes_true_or_false_only():
    assert replace_flag(True) and replace_flag("true") and not replace_flag(False) and not replace_flag("false")
    with pytest.raises(ConfigError, match=r"^config replace: expected true or false, got 'maybe'$"):
        replace_flag("maybe")


def test_a_folder_is_bound_and_compared(tmp_path):
    res = tmp_path / "results" / "ci"
    assert check_bound(res, ci()) == "new"
    assert write_bound(res, ci()) and not write_bound(res, ci())   # written once, then unchanged
    text = (res / "config.yaml").read_text()
    assert text.splitlines()[1] == f"# fingerprint: sha256:{fingerprint(ci())} (the keys that change results)"
    assert yaml.safe_load(text) == ci()
    assert check_bound(res, changed(["solver", "threads"], 2)) == "same"
    with pytest.raises(ConfigError) as e:
        check_bound(res, changed(["scene", "gravity"], 2.0))
    assert str(e.value) == (f"{res}: made with another config ({res}/config.yaml): scene.gravity (1.0, now 2.0); "
                            "give this config its own run: (now 'ci'), or replace those results with --config "
                            "replace=true")
    assert check_bound(res, changed(["scene", "gravity"], 2.0), replace=True) == "replace"


def test_a_default_added_to_the_schema_later_is_no_difference(tmp_path):
    """The recorded config gets today's defaults before the comparison: a folder made before an optional
    key existed is not refused for lacking it."""
    res = tmp_path / "results" / "ci"
    old = ci()
    del old["validation"]["lammps_ranks"]   # as if recorded before the key had a default
    write_bound(res, old)
    assert check_bound(res, ci()) == "same"


# ------------------------------------------------------------------------------------ through Snakemake

def test_the_binding_through_snakemake(tmp_path):
    work = tmp_path / "work"
    rc, lines = smk(work, ci(), "-n")
    assert rc == 0 and not (work / "results/ci/config.yaml").exists()      # a dry run writes nothing
    rc, lines = smk(work, ci(), SCENE, "-c1")
    assert rc == 0, lines
    bound = work / "results/ci/config.yaml"
    assert yaml.safe_load(bound.read_text()) == ci()
    mtime = bound.stat().st_mtime_ns
    # another config under the same run: refused in one line, in a dry run and a real one
    three = changed(["sampling", "sets"], 4)
    message = ("results/ci: made with another config (results/ci/config.yaml): sampling.sets (10, now 4); give "
               "this config its own run: (now 'ci'), or replace those results with --config replace=true")
    for args in (["-n"], [SCENE, "-c1", "--forcerun", "scene"]):
        rc, lines = smk(work, three, *args)
        assert (rc, lines) == (1, [message]), lines
    assert bound.stat().st_mtime_ns == mtime
    # keys that count for nothing: accepted, no replacement needed
    rc, lines = smk(work, changed(["solver", "threads"], 2), "-n")
    assert rc == 0, lines
    # the replacement asked for: accepted; a real run records the new config
    rc, lines = smk(work, three, "-n", "--config", "replace=true")
    assert rc == 0 and yaml.safe_load(bound.read_text()) == ci(), lines
    rc, lines = smk(work, three, SCENE, "-c1", "--config", "replace=true")
    assert rc == 0 and yaml.safe_load(bound.read_text()) == three, lines
    rc, lines = smk(work, three, "-n", "--config", "replace=maybe")
    assert (rc, lines) == (1, ["config replace: expected true or false, got 'maybe'"])


def _immutable(path, on):
    return subprocess.run(["chattr", "+i" if on else "-i", str(path)], capture_output=True).returncode == 0


def test_a_read_only_results_folder_is_refused_before_any_job(tmp_path):
    work = tmp_path / "work"
    assert smk(work, ci(), SCENE, "-c1")[0] == 0
    (work / SCENE).unlink()
    res = work / "results/ci"
    if shutil.which("chattr") is None or not _immutable(res, True):
        pytest.skip("needs chattr +i (root on ext4) to make a folder read-only for root")
    try:
        rc, lines = smk(work, ci(), SCENE, "-c1")
    finally:
        _immutable(res, False)
    assert rc == 1 and lines[-1] == "results/ci: read-only (Operation not permitted): the jobs write there; nothing was run"
    assert not any("Traceback" in line or "Error in rule" in line for line in lines), lines
    assert not (work / SCENE).exists()
    assert not list((work / ".snakemake/incomplete").glob("*")) and not list((work / ".snakemake/locks").glob("*"))
    assert smk(work, ci(), SCENE, "-c1")[0] == 0                  # the lock was released: the next run works


def test_a_full_results_folder_is_refused_before_any_job(tmp_path):
    """A file size limit stands in for a full disk (both end a write: EFBIG, ENOSPC)."""
    work = tmp_path / "work"
    rc, lines = smk(work, ci(), SCENE, "-c1", limit=256 * 1024)
    assert rc == 1 and lines[-1] == "results/ci: full (File too large): the jobs write there; nothing was run", lines
    assert not (work / SCENE).exists() and not (work / "results/ci/config.yaml").exists()
    assert not list((work / "results/ci").glob(".write-probe.*"))


def test_the_pipeline_tests_third_system_asks_for_the_replacement():
    """tests/pipeline/run_ci.py runs a derived config on a copy of the CI folder under the same run:
    that config differs in counted keys, so its call must say --config replace=true."""
    spec = importlib.util.spec_from_file_location("run_ci", REPO / "tests/pipeline/run_ci.py")
    run_ci = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(run_ci)
    third = run_ci.third_config(yaml.safe_load((REPO / "config/ci.yaml").read_text()))
    check_schema(third)
    assert differing_keys(ci(), third)
    assert '"--config", "replace=true"' in (REPO / "tests/pipeline/run_ci.py").read_text()
    assert third["run"] == ci()["run"]

"""Stale results (docs/pipeline.md, "What reruns when something changes"): the solver's sources are keyed by
content (analysis/solver_key.py), and a changed source rebuilds the solver AND redoes what ran it,
in one invocation of Snakemake 7.21. The real DAG is checked by dry runs in tests/pipeline/run_ci.py; here
the same construction (key -> build_solver -> binary + stamp; a simulation on ancient(binary) + stamp)
runs for real on a stand-in "solver" (a shell script copied from its source), in a few seconds."""
import importlib.util
import os
import subprocess
import sys
import time

from conftest import REPO

_spec = importlib.util.spec_from_file_location("solver_key", REPO / "analysis/solver_key.py")
solver_key = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(solver_key)

SNAKEFILE = f"""
import importlib.util
_spec = importlib.util.spec_from_file_location("solver_key", {str(REPO / "analysis/solver_key.py")!r})
solver_key = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(solver_key)

rule all:
    input: "results/out.txt"

rule build_solver:
    input: key="results/solver.sha256"
    output: solver="build/bin/silo", stamp="build/bin/silo.sha256"
    shell: "cp solver/src/silo.sh {{output.solver}} && chmod +x {{output.solver}} && cp {{input.key}} {{output.stamp}}"
        " && echo built >> build.log"

rule fill:
    input: solver=ancient("build/bin/silo"), solver_stamp="build/bin/silo.sha256"
    output: "results/out.txt"
    shell: "{{input.solver}} > {{output}} && echo ran >> fill.log"

solver_key.refresh("results/solver.sha256", workflow.basedir)
"""


def tree(tmp_path):
    (tmp_path / "solver" / "src").mkdir(parents=True)
    (tmp_path / "solver" / "src" / "silo.sh").write_text("#!/bin/sh\necho version 1\n")
    (tmp_path / "CMakeLists.txt").write_text("project(silo)\n")
    (tmp_path / "docs").mkdir()
    (tmp_path / "docs" / "cli.md").write_text("# cli\n")
    (tmp_path / "Snakefile").write_text(SNAKEFILE)
    return tmp_path


def run(path, *args):
    r = subprocess.run([sys.executable, "-m", "snakemake", "-c1", *args], cwd=path, capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 0, r.stdout + r.stderr
    return r.stdout + r.stderr


def counts(path):
    return tuple(len((path / f).read_text().split()) if (path / f).exists() else 0 for f in ("build.log", "fill.log"))


def later(path):
    """Let the file system's clock move on (mtimes are compared)."""
    time.sleep(0.05)
    return path


def test_key_lists_the_sources_by_content(tmp_path):
    t = tree(tmp_path)
    text = solver_key.key_text(t)
    assert [line.split()[1] for line in text.splitlines()[1:]] == ["CMakeLists.txt", "solver/src/silo.sh"]
    (t / "docs" / "cli.md").write_text("# other\n")
    (t / "solver" / "src" / "x.cpp~").write_text("backup")
    assert solver_key.key_text(t) == text
    (t / "solver" / "src" / "silo.sh").write_text("#!/bin/sh\necho version 1\n# a comment\n")
    assert solver_key.key_text(t) != text


def test_refresh_keeps_the_mtime_of_an_unchanged_key(tmp_path):
    t = tree(tmp_path)
    key = t / "results" / "solver.sha256"
    assert solver_key.refresh(key, t)
    newest = max(p.stat().st_mtime_ns for p in solver_key.source_files(t))
    assert key.stat().st_mtime_ns == newest          # a new key: the time of the newest source
    os.utime(key, ns=(1, 1))
    assert not solver_key.refresh(key, t) and key.stat().st_mtime_ns == 1
    (t / "CMakeLists.txt").write_text("project(silo CXX)\n")
    before = time.time_ns()
    assert solver_key.refresh(key, t) and key.stat().st_mtime_ns >= before - 10**7   # changed: now


def test_a_changed_source_rebuilds_and_reruns_in_one_invocation(tmp_path):
    t = tree(tmp_path)
    run(t)
    assert counts(t) == (1, 1) and (t / "results/out.txt").read_text() == "version 1\n"
    run(t)
    assert counts(t) == (1, 1)                       # nothing to do
    # a touch, a checkout with the same content, docs: nothing
    for p in (t / "solver/src/silo.sh", t / "CMakeLists.txt", t / "docs/cli.md"):
        os.utime(later(p))
    (t / "docs" / "cli.md").write_text("# more\n")
    run(t)
    assert counts(t) == (1, 1)
    # the binary rebuilt by hand from the same sources: no simulation redone
    os.utime(later(t / "build/bin/silo"))
    run(t)
    assert counts(t) == (1, 1)
    # a changed source: rebuilt and redone with the new binary, in this one invocation
    later(t).joinpath("solver/src/silo.sh").write_text("#!/bin/sh\necho version 2\n")
    out = run(t)
    assert counts(t) == (2, 2), out
    assert (t / "results/out.txt").read_text() == "version 2\n"
    run(t)
    assert counts(t) == (2, 2)


def test_a_missing_binary_is_built_before_the_job_that_needs_it(tmp_path):
    t = tree(tmp_path)
    run(t)
    (t / "build/bin/silo").unlink()
    run(t)
    assert counts(t) == (1, 1)                       # nothing needs the solver: nothing built
    (t / "results/out.txt").unlink()
    run(t)
    assert counts(t) == (2, 2) and (t / "results/out.txt").read_text() == "version 1\n"

#!/usr/bin/python3
"""Run the whole CI-config DAG (config/ci.yaml) in a temporary folder and check what it made:
every figure and table exists, every number is finite, every error bar is positive, the ten sample
sets of each run are distinct consecutive stretches, the claims table is complete, the report, its
offline HTML (REPORT.html, figures inside) and the VTU export are there, and `snakemake --report`
builds (offline: without the scripts it downloads). Then, on that finished DAG, what reruns when
something changes (docs/pipeline.md): nothing for docs or tests, the scenes and what follows for
analysis/scene.py, the build and every simulation for a solver source.

    /usr/bin/python3 tests/pipeline/run_ci.py [--keep] [--workdir DIR] [--cores N]

The DAG runs on a CI copy of the repository (its tracked and untracked-but-not-ignored files, as
`git ls-files` lists them, in DIR/repo; the run itself in DIR/run), so that the stale-result checks
can edit sources there. build/bin/silo is copied into it and taken as built from those sources (the
test builds nothing; tests/run.sh builds the solver first). Without build/bin/silo the DAG's
build_solver rule builds one in the copy. Exit status 0 when every check passes; the failures are
listed otherwise.
"""
import argparse
import importlib.util
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
import xml.etree.ElementTree as ET
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO))

import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
import yaml  # noqa: E402

from analysis.claims import VERDICT  # noqa: E402
from analysis.h5md import read_state_info  # noqa: E402
from analysis.tables import read  # noqa: E402

CONFIG = REPO / "config" / "ci.yaml"
FIGURES = [f"fig{i}" for i in range(1, 6)]
SIGNATURES = {".png": b"\x89PNG", ".pdf": b"%PDF"}
TABLES = ["sets", "profiles_sets", "runs", "profiles", "claims"]
NAN_ALLOWED = {"h_o"}   # NaN marks the no-obstacle runs
# A set's velocity is undefined in a bin no grain entered (solid fraction 0 there); nowhere else.
EMPTY_BIN = {"sets": {"v_c": "phi_c"}, "profiles_sets": {"v_y": "phi"}}


class Checks:
    def __init__(self):
        self.failures, self.passed = [], 0

    def __call__(self, ok, what):
        if ok:
            self.passed += 1
        else:
            self.failures.append(what)
        return ok


# `snakemake --report` without network: Snakemake 7.21 downloads the report's scripts, styles and
# licenses while it writes the page; here every remote resource is empty text, so the rest (report()
# markers, captions, categories) is built and checked. The page is for this check only: the offline
# report to read is results/<run>/REPORT.html (pandoc).
OFFLINE_REPORT = """
import sys
import snakemake, snakemake.report
from snakemake.common import is_local_file
from snakemake.report.data import common, packages
_fetch = common.get_resource_as_string
def _offline(path_or_uri):
    return _fetch(path_or_uri) if is_local_file(path_or_uri) else ""
for module in (common, packages, snakemake.report):
    module.get_resource_as_string = _offline
sys.argv[0] = "snakemake"
snakemake.main()
"""


def snakemake(copy, run, *args, log, offline_report=False):
    entry = ["-c", OFFLINE_REPORT] if offline_report else ["-m", "snakemake"]
    cmd = [sys.executable, *entry, "-s", str(copy / "Snakefile"), "--configfile", str(copy / "config" / CONFIG.name),
           "-d", str(run), *args]
    with open(log, "w") as f:
        return subprocess.run(cmd, stdout=f, stderr=subprocess.STDOUT).returncode


def ci_copy(dest):
    """The repository's files as git lists them (tracked, and untracked but not ignored), with their
    mtimes, and build/bin/silo with a stamp saying it was built from these sources (SOLVER_STAMP in
    workflow/rules/common.smk), newer than every source: the DAG builds nothing."""
    if dest.exists():
        shutil.rmtree(dest)
    files = subprocess.run(["git", "-C", str(REPO), "ls-files", "-z", "--cached", "--others", "--exclude-standard"],
                           capture_output=True, text=True, check=True).stdout.split("\0")
    for rel in filter(None, files):
        src = REPO / rel
        if src.is_file():
            (dest / rel).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, dest / rel)
    binary = REPO / "build" / "bin" / "silo"
    if not binary.exists():
        print("pipeline: build/bin/silo missing: the DAG builds the solver in the copy")
        return
    key = load_solver_key()
    newest = max(p.stat().st_mtime for p in key.source_files(REPO))
    if binary.stat().st_mtime < newest:
        stale = [str(p.relative_to(REPO)) for p in key.source_files(REPO) if p.stat().st_mtime > binary.stat().st_mtime]
        print(f"pipeline: warning: build/bin/silo is older than {', '.join(stale[:3])}{' ...' if len(stale) > 3 else ''};"
              " the test runs it as if built from them (cmake --build build first for a faithful test)")
    (dest / "build" / "bin").mkdir(parents=True, exist_ok=True)
    shutil.copy(binary, dest / "build" / "bin" / "silo")
    (dest / "build" / "bin" / "silo.sha256").write_text(key.key_text(dest))


def load_solver_key():
    spec = importlib.util.spec_from_file_location("solver_key", REPO / "workflow/scripts/solver_key.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def planned(copy, run, log):
    """{rule: jobs} of a dry run on the finished DAG (empty: nothing to be done)."""
    rc = snakemake(copy, run, "-n", log=log)
    text = log.read_text()
    if rc != 0:
        raise RuntimeError(f"dry run failed (exit {rc}): {text[-3000:]}")
    stats = text.split("Job stats:", 1)
    if len(stats) < 2:
        return {}
    table = stats[1].split("\n\n", 1)[0]
    return {m[1]: int(m[2]) for m in re.finditer(r"^(\w+)\s+(\d+)\s", table, re.M) if m[1] != "total"}


def append(path, text):
    path.write_text(path.read_text() + text)


def check_stale(check, copy, run, cfg, logs):
    """What a change reruns, by dry runs on the finished DAG in the CI copy (the last edit, a solver
    source, is left in place: the copy is thrown away or kept for inspection)."""
    first = planned(copy, run, logs / "dry-nothing.log")
    check(first == {}, f"a second invocation on the finished DAG plans {first}")
    # docs and tests: another content, a touch; nothing reruns
    append(copy / "docs" / "pipeline.md", "\n<!-- an edit -->\n")
    append(copy / "tests" / "python" / "test_vtu.py", "\n# an edit\n")
    for p in (copy / "README.md", copy / "tests" / "run.sh"):
        os.utime(p)
    docs = planned(copy, run, logs / "dry-docs.log")
    check(docs == {}, f"an edit of docs/ or tests/ plans {docs}")
    runs = 2 * (len(cfg["h_o"]) + 1)
    sets = runs * cfg["sampling"]["sets"]
    # the scene builder: every scene and what follows, no rebuild; its old content back: nothing
    scene_py = copy / "analysis" / "scene.py"
    original = scene_py.read_text()
    append(scene_py, "\n# an edit\n")
    scenes = planned(copy, run, logs / "dry-scene.log")
    check(scenes.get("scene") == runs and scenes.get("fill") == 2 and scenes.get("sample") == sets
          and "build_solver" not in scenes, f"an edit of analysis/scene.py plans {scenes}")
    scene_py.write_text(original)
    back = planned(copy, run, logs / "dry-scene-back.log")
    check(back == {}, f"analysis/scene.py with its old content (a newer mtime) plans {back}")
    # a solver source: the build and every simulation, in this one invocation
    source = sorted((copy / "solver" / "src").glob("*.cpp"))[0]
    append(source, "\n// an edit\n")
    solver = planned(copy, run, logs / "dry-solver.log")
    want = {"build_solver": 1, "fill": 2, "equilibrate": runs, "sample": sets, "snapshot": len(cfg["snapshot"]["runs"]),
            "coarse_grain": sets, "report_md": 1}
    if cfg["report"]["validation"] and shutil.which("lmp"):
        want.update(validation_fill=len({w for w, _ in cfg["validation"]["runs"]}))
    if cfg["report"]["accuracy_cost"]:
        want.update(acc_fill=sum(len(cfg["accuracy_cost"][k]) for k in ("dt", "k_n", "fill")), accuracy_cost=1)
    missing = {k: (v, solver.get(k)) for k, v in want.items() if solver.get(k) != v}
    check(not missing, f"an edit of {source.relative_to(copy)} plans {solver}; expected (jobs, planned): {missing}")


def check_numbers(check, name, df):
    numeric = df.select_dtypes(include=[np.number])
    for col in numeric.columns:
        if col in NAN_ALLOWED:
            continue
        bad = ~np.isfinite(numeric[col])
        if col in EMPTY_BIN.get(name, {}):
            bad &= numeric[EMPTY_BIN[name][col]] != 0
        check(not bad.any(), f"{name}.csv: non-finite values in {col}")
    for col in (c for c in numeric.columns if c.endswith("_sem")):
        check(np.all(numeric[col] > 0), f"{name}.csv: error bar {col} not positive")


def check_sets(check, sets, n_sets, states):
    for (walls, h), g in sets.groupby(["walls", "h_o_label"]):
        g = g.sort_values("set")
        run = f"walls={walls} h_o={h}"
        state_dir = states / f"walls={walls}" / f"h_o={h}"
        steps = [read_state_info(state_dir / f"set={k}.h5")["step"] for k in range(n_sets)]
        check(steps == list(g["step_end"]), f"{run}: the state after each set is not where the set ended")
        check(read_state_info(state_dir / "equilibrate.h5")["step"] == g["step_start"].iloc[0],
              f"{run}: set 0 does not start from the equilibrated state")
        check(list(g["set"]) == list(range(n_sets)), f"{run}: sets {list(g['set'])}, expected 0..{n_sets - 1}")
        check(np.all(g["t_end"].to_numpy() > g["t_start"].to_numpy()), f"{run}: a set ends before it starts")
        # consecutive stretches: each set starts where the previous one ended
        check(np.array_equal(g["step_start"].to_numpy()[1:], g["step_end"].to_numpy()[:-1]),
              f"{run}: sets are not consecutive in steps")
        check(np.allclose(g["outflow_start"].to_numpy()[1:], g["outflow_end"].to_numpy()[:-1]),
              f"{run}: outflow counter does not continue across sets")
        check(g["Q"].nunique() > 1, f"{run}: all sets have the same Q (identical stretches?)")


def check_validation(check, path, cfg):
    """Both engines ran every run of validation.runs (or the table says why LAMMPS was skipped)."""
    if not check(path.exists(), f"missing {path}"):
        return
    df = pd.read_csv(path)
    if shutil.which("lmp") is None:
        check(list(df["status"]) == ["skipped"], f"{path}: lmp is not installed, but the table is not 'skipped'")
        return
    check(set(df["status"]) == {"compared"}, f"{path}: status {set(df['status'])}, expected 'compared'")
    runs = {f"walls={w}/h_o={h}" for w, h in cfg["validation"]["runs"]}
    check(set(df["variant"]) == runs, f"{path}: runs {set(df['variant'])}, expected {runs}")
    key = df[df["quantity"].isin(["Q", "v_c", "phi_c"])]
    check(len(key) == 3 * len(runs), f"{path}: expected Q, v_c, phi_c for every run")
    check(np.isfinite(key[["ours", "lammps", "ours_err", "lammps_err"]].to_numpy(float)).all(),
          f"{path}: non-finite key quantities")
    # grains leave downward: Q > 0, v_c < 0, phi_c > 0 in both engines
    sign = key["quantity"].map({"Q": 1.0, "v_c": -1.0, "phi_c": 1.0})
    check(((key["ours"] * sign) > 0).all() and ((key["lammps"] * sign) > 0).all(),
          f"{path}: a flow rate, exit velocity or solid fraction has the wrong sign")


def check_accuracy(check, acc, cfg):
    """One row per knob value (plus the reference), finite deviations, CPU seconds from benchmark files."""
    p = acc / "accuracy-cost.csv"
    for f in (p, acc / "accuracy-cost.png"):
        check(f.exists(), f"missing {f}")
    if not p.exists():
        return
    df = pd.read_csv(p)
    a = cfg["accuracy_cost"]
    expected = 1 + sum(len(a[k]) for k in ("dt", "k_n", "fill", "frames", "interval", "w"))
    check(len(df) == expected, f"{p}: {len(df)} rows, expected {expected}")
    check((df["cpu_s"] > 0).all(), f"{p}: a setting without CPU seconds")
    for q in ("Q", "v_c", "phi_c"):
        check(np.isfinite(df[f"{q}_rel_dev"]).all(), f"{p}: non-finite deviation of {q}")
    ref = df[df["knob"] == "reference"]
    check(len(ref) == 1 and float(ref["Q_rel_dev"].iloc[0]) == 0.0, f"{p}: the reference deviates from itself")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workdir", help="run here instead of a fresh temporary folder")
    ap.add_argument("--keep", action="store_true", help="keep the temporary folder")
    ap.add_argument("--cores", type=int, default=2)
    args = ap.parse_args()

    work = Path(args.workdir or tempfile.mkdtemp(prefix="silo-ci-pipeline-"))
    work.mkdir(parents=True, exist_ok=True)
    copy, run = work / "repo", work / "run"
    run.mkdir(exist_ok=True)
    cfg = yaml.safe_load(CONFIG.read_text())
    res = run / "results" / cfg["run"]
    check = Checks()
    ci_copy(copy)

    t0 = time.time()
    rc = snakemake(copy, run, f"-c{args.cores}", "--rerun-incomplete", log=work / "snakemake.log")
    elapsed = time.time() - t0
    print(f"pipeline: snakemake exited {rc} after {elapsed:.0f} s (workdir {work})")
    if not check(rc == 0, f"snakemake failed (exit {rc}); see {work / 'snakemake.log'}"):
        print((work / "snakemake.log").read_text()[-6000:])
    else:
        if (REPO / "build" / "bin" / "silo").exists():
            check("build_solver" not in (work / "snakemake.log").read_text(),
                  "the DAG rebuilt the solver it was given (SOLVER_STAMP)")
        rc = snakemake(copy, run, "--report", str(work / "report.html"), log=work / "report.log", offline_report=True)
        html = work / "report.html"
        check(rc == 0 and html.exists() and "Front view" in html.read_text(), "snakemake --report failed")
        page = res / "REPORT.html"
        if check(page.exists(), f"missing {page}"):
            text = page.read_text()
            images = re.findall(r'<img[^>]*src="([^"]*)"', text)
            check(len(images) >= len(FIGURES) and all(i.startswith("data:image/png;base64,") for i in images),
                  f"{page}: figures not embedded ({[i[:40] for i in images]})")
            check("Front view" in text and "<table" in text, f"{page}: no captions or tables")
            check(not re.search(r'<(?:script|link)[^>]*(?:src|href)="https?:', text), f"{page}: loads remote resources")

        for fig in FIGURES:
            for ext, sig in SIGNATURES.items():
                p = res / "figures" / f"{fig}{ext}"
                check(p.exists() and p.read_bytes()[:4] == sig, f"missing or broken figure {p}")
        tables = {}
        for name in TABLES:
            p = res / "tables" / f"{name}.csv"
            if check(p.exists(), f"missing table {p}"):
                tables[name] = read(p)
        for name in ("sets", "profiles_sets", "runs", "profiles"):
            if name in tables:
                check(len(tables[name]) > 0, f"{name}.csv is empty")
                check_numbers(check, name, tables[name])
        if "sets" in tables:
            check_sets(check, tables["sets"], cfg["sampling"]["sets"], res / "states")
            expected_runs = 2 * (len(cfg["h_o"]) + 1)
            check(tables["sets"].groupby(["walls", "h_o_label"]).ngroups == expected_runs,
                  f"expected {expected_runs} runs in sets.csv")
        if "claims" in tables:
            c = tables["claims"]
            check(list(c["claim"]) == list(range(1, 8)), "claims.csv does not list claims 1..7")
            check(set(c["verdict"]) <= set(VERDICT.values()), f"unknown verdicts {set(c['verdict'])}")
        report = res / "REPORT.md"
        if check(report.exists(), "missing REPORT.md"):
            text = report.read_text()
            for needle in ["## Setup", "## Cost of each stage", "## Claims", *(f"figures/{f}.png" for f in FIGURES)]:
                check(needle in text, f"REPORT.md lacks {needle!r}")
            if cfg["report"]["validation"]:
                check("## Cross-validation against LAMMPS" in text, "REPORT.md lacks the LAMMPS cross-validation")
            if cfg["report"]["accuracy_cost"]:
                check("## What accuracy costs" in text and "accuracy-cost/accuracy-cost.png" in text,
                      "REPORT.md lacks the accuracy-cost section")
        if cfg["report"]["validation"]:
            check_validation(check, res / "validation" / "lammps.csv", cfg)
        if cfg["report"]["accuracy_cost"]:
            check_accuracy(check, res / "accuracy-cost", cfg)
        for s in cfg["snapshot"]["runs"]:
            pvd = res / "vtu" / f"walls={s['walls']}" / f"h_o={s['h_o']}" / "run.pvd"
            if check(pvd.exists(), f"missing {pvd}"):
                files = [e.get("file") for e in ET.parse(pvd).getroot().iter("DataSet")]
                check(files and all((pvd.parent / f).exists() for f in files), f"{pvd} names missing files")

        if not check.failures:
            check_stale(check, copy, run, cfg, work)

    print(f"pipeline: {check.passed} checks passed, {len(check.failures)} failed")
    for f in check.failures:
        print(f"  FAIL {f}")
    if not args.workdir and not args.keep and not check.failures:
        shutil.rmtree(work, ignore_errors=True)
    return 1 if check.failures else 0


if __name__ == "__main__":
    sys.exit(main())

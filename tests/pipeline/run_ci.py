#!/usr/bin/python3
"""Run the whole CI-config DAG (config/ci.yaml) in a temporary folder and check what it made:
every figure and table exists, every number is finite, every error bar is positive, the ten sample
sets of each run are distinct consecutive stretches, the claims table is complete, the report and the
VTU export are there, and `snakemake --report` works (offline: without the downloaded scripts).

    /usr/bin/python3 tests/pipeline/run_ci.py [--keep] [--workdir DIR] [--cores N]

Needs build/bin/silo (the DAG's build rule makes it if it is missing or older than the sources).
Exit status 0 when every check passes; the failures are listed otherwise.
"""
import argparse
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


def snakemake(workdir, *args, log, offline=False):
    # offline: Snakemake 7.21 downloads the report's scripts and styles; see offline_report.py
    entry = [str(REPO / "workflow/scripts/offline_report.py")] if offline else ["-m", "snakemake"]
    cmd = [sys.executable, *entry, "-s", str(REPO / "Snakefile"), "--configfile", str(CONFIG),
           "-d", str(workdir), *args]
    with open(log, "w") as f:
        return subprocess.run(cmd, stdout=f, stderr=subprocess.STDOUT).returncode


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
    cfg = yaml.safe_load(CONFIG.read_text())
    res = work / "results" / cfg["run"]
    check = Checks()

    t0 = time.time()
    rc = snakemake(work, f"-c{args.cores}", "--rerun-incomplete", log=work / "snakemake.log")
    elapsed = time.time() - t0
    print(f"pipeline: snakemake exited {rc} after {elapsed:.0f} s (workdir {work})")
    if not check(rc == 0, f"snakemake failed (exit {rc}); see {work / 'snakemake.log'}"):
        print((work / "snakemake.log").read_text()[-6000:])
    else:
        rc = snakemake(work, "--report", str(work / "report.html"), log=work / "report.log", offline=True)
        html = work / "report.html"
        check(rc == 0 and html.exists() and "Front view" in html.read_text(), "snakemake --report failed")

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

    print(f"pipeline: {check.passed} checks passed, {len(check.failures)} failed")
    for f in check.failures:
        print(f"  FAIL {f}")
    if not args.workdir and not args.keep and not check.failures:
        shutil.rmtree(work, ignore_errors=True)
    return 1 if check.failures else 0


if __name__ == "__main__":
    sys.exit(main())

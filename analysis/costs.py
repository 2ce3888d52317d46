"""What each stage of a run cost, from Snakemake's `benchmark:` files (one per job).

One place for the numbers REPORT.md's "Cost of each stage" shows and tables/costs.csv holds (the
published reproduction's measured time per stage, docs/tables.md). A benchmark file is written when its
job ends, so its mtime minus the job's wall time is when the job started; the elapsed time of a run is
from the first job's start to the last job's end (pauses between invocations of Snakemake included).
"""
from __future__ import annotations

import os

import pandas as pd

COLUMNS = ["stage", "jobs", "wall_s", "wall_s_max_job", "cpu_s", "max_rss_mb", "first_start", "last_end"]


def read_benchmark(path) -> pd.Series:
    """The last row of a benchmark file (s, cpu_time, max_rss, ...) as numbers."""
    b = pd.read_csv(path, sep="\t")
    if b.empty or "s" not in b:
        raise ValueError(f"{path}: not a Snakemake benchmark file (no row with a column 's')")
    return b.apply(pd.to_numeric, errors="coerce").iloc[-1]


def stage_costs(files_by_stage: dict) -> pd.DataFrame:
    """One row per stage (in the given order): jobs, wall s summed and of the longest job, CPU s summed,
    the largest max RSS, and the first job's start and last job's end (Unix seconds)."""
    rows = []
    for stage, files in files_by_stage.items():
        files = list(files)
        if not files:
            continue
        b = pd.DataFrame([read_benchmark(p) for p in files])
        ends = [os.path.getmtime(p) for p in files]
        starts = [e - s for e, s in zip(ends, b["s"])]
        rows.append({"stage": stage, "jobs": len(b), "wall_s": float(b["s"].sum()),
                     "wall_s_max_job": float(b["s"].max()), "cpu_s": float(b["cpu_time"].sum()),
                     "max_rss_mb": float(b["max_rss"].max()), "first_start": min(starts), "last_end": max(ends)})
    return pd.DataFrame(rows, columns=COLUMNS)


def elapsed_s(costs: pd.DataFrame) -> float:
    """From the start of the first priced job to the end of the last."""
    return float(costs["last_end"].max() - costs["first_start"].min())

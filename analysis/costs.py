"""What each stage of a run cost, from Snakemake's `benchmark:` files (one per job), and the one reader
of those files the analysis uses (the stage costs, the power analysis' cost model, the accuracy-cost
study).

One place for the numbers REPORT.md's "Cost of each stage" shows and tables/costs.csv holds (the
published reproduction's measured time per stage, docs/tables.md). A benchmark file is written when its
job ends, so its mtime minus the job's wall time is when the job started; the elapsed time of a run is
from the first job's start to the last job's end (pauses between invocations of Snakemake included).

A job's CPU seconds (docs/performance.md, "CPU seconds of a job"): Snakemake 7.21 records the CPU time
of the job's process tree at its last poll, so the last stretch (up to 30 s) is missing; job_cpu
extrapolates it at the job's own CPU rate.
"""
from __future__ import annotations

import math
import os

import numpy as np
import pandas as pd

COLUMNS = ["stage", "jobs", "wall_s", "wall_s_max_job", "cpu_s", "cpu_s_recorded", "max_rss_mb", "first_start",
           "last_end"]

# Snakemake 7's benchmark: polls a job's process tree every 0.5 s for its first 31 polls (0 to 15 s),
# then every 30 s; the file keeps the CPU seconds of the last poll (snakemake/benchmark.py)
POLL_SHORT, POLLS_SHORT, POLL_LONG = 0.5, 31, 30.0


def read_benchmark(path) -> pd.Series:
    """The last row of a benchmark file (s, cpu_time, max_rss, ...) as numbers (NaN where not a number)."""
    b = pd.read_csv(path, sep="\t")
    if b.empty:
        raise ValueError(f"{path}: empty benchmark file (not a Snakemake benchmark file)")
    if "s" not in b.columns:
        raise ValueError(f"{path}: benchmark file without the column 's' (has {list(b.columns)}): "
                         "not a Snakemake benchmark file")
    return b.apply(pd.to_numeric, errors="coerce").iloc[-1]


def last_poll_time(wall_s: float) -> float:
    """When Snakemake's benchmark last polled a job that ran wall_s seconds (nominal schedule)."""
    short_end = POLL_SHORT * (POLLS_SHORT - 1)
    if wall_s < short_end:
        return POLL_SHORT * math.floor(wall_s / POLL_SHORT)
    return short_end + POLL_LONG * math.floor((wall_s - short_end) / POLL_LONG)


def job_cpu(wall_s: float, cpu_time: float, threads: int = 1) -> tuple[float, str]:
    """A job's CPU seconds from its benchmark row and which clock they come from ('cpu_time' or 's').
    Snakemake records the CPU time at its last poll, so the job's last stretch (up to 30 s; for a job
    of 1 s, half of it) is missing; it is extrapolated at the job's measured CPU rate up to that poll,
    and capped at wall_s x threads. A job that ended before the second poll, or whose cpu_time is 0 or
    missing (children psutil did not see), has no rate: its wall time (one busy core) is taken ('s')."""
    wall_s, cpu_time = float(wall_s), float(cpu_time)
    if not (np.isfinite(wall_s) and wall_s >= 0):
        raise ValueError(f"benchmark wall time {wall_s!r} s: not a duration")
    t = last_poll_time(wall_s)
    if not np.isfinite(cpu_time) or t <= 0 or cpu_time <= 0:
        return wall_s, "s"
    return min(cpu_time * wall_s / t, wall_s * max(int(threads), 1)), "cpu_time"


def job_cpu_seconds(wall_s: float, cpu_time: float, threads: int = 1) -> float:
    """A job's CPU seconds, corrected for the last-poll undercount (job_cpu)."""
    return job_cpu(wall_s, cpu_time, threads)[0]


def benchmark_cpu_seconds(paths, threads: int = 1) -> float:
    """The CPU seconds of the jobs whose benchmark files these are (job_cpu_seconds, summed)."""
    total = 0.0
    for p in paths:
        b = read_benchmark(p)
        total += job_cpu_seconds(b["s"], b.get("cpu_time", math.nan), threads)
    return total


def stage_costs(files_by_stage: dict, threads: int = 1) -> pd.DataFrame:
    """One row per stage (in the given order): jobs, wall s summed and of the longest job, CPU s summed
    (cpu_s corrected by job_cpu_seconds, cpu_s_recorded as the files say), the largest max RSS, and
    the first job's start and last job's end (Unix seconds). threads: a job's threads (the cap of the
    correction)."""
    rows = []
    for stage, files in files_by_stage.items():
        files = list(files)
        if not files:
            continue
        b = pd.DataFrame([read_benchmark(p) for p in files])
        cpu_time = b["cpu_time"] if "cpu_time" in b else pd.Series(math.nan, index=b.index)
        ends = [os.path.getmtime(p) for p in files]
        starts = [e - s for e, s in zip(ends, b["s"])]
        rows.append({"stage": stage, "jobs": len(b), "wall_s": float(b["s"].sum()),
                     "wall_s_max_job": float(b["s"].max()),
                     "cpu_s": float(sum(job_cpu_seconds(s, c, threads) for s, c in zip(b["s"], cpu_time))),
                     "cpu_s_recorded": float(cpu_time.sum()),
                     "max_rss_mb": float(b["max_rss"].max()) if "max_rss" in b else math.nan,
                     "first_start": min(starts), "last_end": max(ends)})
    return pd.DataFrame(rows, columns=COLUMNS)


def elapsed_s(costs: pd.DataFrame) -> float:
    """From the start of the first priced job to the end of the last."""
    return float(costs["last_end"].max() - costs["first_start"].min())

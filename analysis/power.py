"""Statistics sized for the claims: how long the sample sets must be for each test of analysis/claims.py
to resolve, and what that costs in CPU time (docs/statistics.md, "Power analysis").

A test is not resolved when its interval (Student t at its Holm level, analysis/claims.py) straddles an
edge of its criterion. Every set k times longer (same number of sets, so the same degrees of freedom)
shrinks every error by sqrt(k). At a truth theta, the test resolves with probability `power` (config
claims.power) once the gap between theta and the edge it must clear is at least c s_k, with
c = t_{1-level, dof} + t_{power, dof} and s_k = s / sqrt(k):

  theta inside the region (expected yes): every finite edge cleared: k = max over edges (c s / |theta - e|)^2
  theta outside (expected no): the edge it lies beyond cleared:      k = (c s / |theta - e|)^2

A distance (D^2, decided on the scale of sqrt(D^2 + noise), analysis/claims.py Test.decision) has its noise
falling as 1/k too: at k the decision scale reads sqrt(theta + b/k) against the edge sqrt(e + b/k), error
s_root / sqrt(k), b the noise of the present sets; k is the smallest factor with gap >= c s_k (bisection:
the gap in errors grows with k).

The truth is not known. k is given at the estimate (`k`) and over the plausible truths within one error of
it (`k_low`, `k_high`: infinite where that band holds an edge, i.e. the expected verdict itself is
uncertain; the note says so). k = NaN where there is nothing to scale (no estimate, a role no system
plays). Tests already resolved get their k too (below 1: how much shorter their sets could be).

A claim's k is where each of its deciding tests resolves with probability `power`, not the claim as a
whole (which, needing several tests, resolves with less).

More fills. With F fills a test's error is over the fills (analysis/inference.py): longer sets do not
shrink its fill-to-fill part nor raise its degrees of freedom, so k is then only indicative. What does
scale is the number of fills: F' fills of the same m sets each give s' = s sqrt(F / F') and
dof' = dof (F' - 1) / (F - 1) (exact where every system has F fills), and a distance's noise b' = b F / F'.
`fills_needed` is the smallest F' >= 2 at which the test resolves with probability `power` (the same
clearance with c at dof'), over the truths within one error too (`fills_low`, `fills_high`), and
`cpu_hours_fills` what the F' - F more fills cost for the runs the test reads alone: per system, a fill
and, for each of its runs, an equilibration and m sets, at this run's measured costs.

Cost. CPU seconds per simulated time unit of a sample set, per system, from the benchmark files of the
sample jobs (cpu_time corrected for Snakemake's last poll, analysis/costs.py:job_cpu; the wall time s
where cpu_time is 0 or missing, said in the tables' `clock`),
divided by the set length frames x frame_interval x dt. The whole config's main DAG at factor k costs
  fill + equilibrate (measured, independent of k) + k x runs x sets x (T x cost + coarse graining per set)
(coarse graining reads k times as many frames). Not priced: snapshot, tables, figures, report (small,
fixed) and the optional LAMMPS and accuracy-cost studies. The cost of the runs a test reads alone is
`cpu_hours_runs` (the sets of those runs only).
"""
from __future__ import annotations

import math
import re

import numpy as np
import pandas as pd

from .claims import NO, UNRESOLVED, VERDICT, YES, all_of
from .costs import job_cpu, read_benchmark

# The columns of claims_tests.csv the power analysis reads (docs/tables.md)
NEEDED = ["claim", "test", "label", "criterion_key", "runs", "estimate", "error", "dof", "region_lower",
          "region_upper", "level", "decision_error", "noise", "squared_distance", "outcome"]

POWER_COLUMNS = ["claim", "test", "label", "outcome", "expected", "k", "k_low", "k_high", "power",
                 "set_length_now", "set_length_needed", "frames_now", "frames_needed", "runs", "cpu_hours",
                 "cpu_hours_runs", "fills_now", "fills_needed", "fills_low", "fills_high", "cpu_hours_fills",
                 "method", "note"]
CLAIM_COLUMNS = ["claim", "verdict_now", "resolved_now", "expected_verdict", "k", "k_low", "k_high", "k_all_tests",
                 "deciding_tests",
                 "power", "set_length_now", "set_length_needed", "frames_now", "frames_needed", "cpu_hours",
                 "wall_hours", "fills_now", "fills_needed", "fills_low", "fills_high", "fills_deciding_tests",
                 "cpu_hours_fills", "wall_hours_fills", "note"]
COST_COLUMNS = ["walls", "runs", "sets", "fills", "set_length", "frames", "sample_jobs", "sample_cpu_s", "clock",
                "cpu_s_per_time_unit", "coarse_grain_cpu_s_per_set", "fill_cpu_s", "equilibrate_cpu_s"]
F_MAX = 10**6        # fills_needed beyond this: inf
BENCH_COLUMNS = ["s", "cpu_time"]    # Snakemake's benchmark columns the cost reads (docs/tables.md)
SAMPLE_PATH = re.compile(r"walls=(?P<walls>[^/]+)/h_o=(?P<h_o>[^/]+)/set=(?P<set>\d+)\.tsv$")
FILL_PATH = re.compile(r"walls=(?P<walls>[^/]+)/fill=\d+\.tsv$")     # one file per system and fill
RUN_PATH = re.compile(r"walls=(?P<walls>[^/]+)/h_o=(?P<h_o>[^/]+)(?:/set=\d+|/fill=\d+)?\.tsv$")
K_MIN, K_MAX = 1e-6, 1e8           # the bisection's bracket; beyond K_MAX: inf
# Several fills: the errors are over the fills' means (analysis/inference.py), which this model of longer sets
# does not describe; said beside the table rather than modelled (docs/statistics.md, "Two levels").
FILLS_CAVEAT = ("**With {fills} fills the set-length sizing above is indicative only.** Each error is over the fills' "
                "means and holds the fill-to-fill spread, which longer sets do not shrink, and its degrees of freedom "
                "are the fills', which longer sets do not raise. What does resolve a test is more fills (same sets per "
                "fill): per claim, the fills per system at which each deciding test resolves with probability "
                "{power:g}, at the estimate and over the truths within one error (∞: an edge lies in that band), and "
                "the CPU hours of the further fills for the runs those tests read alone (a fill, and per run an "
                "equilibration and its sets, at this run's measured costs; docs/statistics.md, \"Power analysis\"):\n\n")
UNCERTAIN = "an edge of the criterion lies within one error of the estimate: the expected verdict is uncertain"


# -- the statistics ------------------------------------------------------------------------------
def check_power(power: float) -> float:
    power = float(power)
    if not 0.5 <= power < 1:
        raise ValueError(f"claims.power must lie in [0.5, 1), not {power:g}")
    return power


def clearance(level: float, dof: float, power: float) -> float:
    """c = t_{1-level, dof} + t_{power, dof}: the errors a gap must span to resolve with that power."""
    from scipy import stats

    return float(stats.t.isf(level, dof) + stats.t.ppf(power, dof))


def edges_to_clear(theta: float, lower: float, upper: float) -> tuple[list[float], str]:
    """The edges a test at truth theta must clear, and its expected outcome: inside the region every
    finite edge (yes); outside, the edge it lies beyond (no)."""
    inside = lower < theta < upper
    if inside:
        return [e for e in (lower, upper) if math.isfinite(e)], YES
    return [lower if theta <= lower else upper], NO


def factor_plain(theta, s, lower, upper, c) -> tuple[float, str]:
    """k at truth theta for a test of error s now."""
    edges, expected = edges_to_clear(theta, lower, upper)
    gaps = [abs(theta - e) for e in edges]
    if not gaps or min(gaps) == 0:
        return math.inf, expected
    return (c * s / min(gaps)) ** 2, expected


def factor_distance(theta, s_root, noise, lower, upper, c) -> tuple[float, str]:
    """k at truth theta (D^2) for a distance: the smallest k with |sqrt(theta + b/k) - sqrt(e + b/k)| >=
    c s_root / sqrt(k) for every edge e it must clear (b = noise)."""
    theta = max(theta, 0.0)
    edges, expected = edges_to_clear(theta, lower, upper)
    if not edges or any(theta == e for e in edges):
        return math.inf, expected
    b = max(noise, 0.0)

    def ok(k):
        return all(abs(math.sqrt(theta + b / k) - math.sqrt(max(e + b / k, 0.0))) * math.sqrt(k) >= c * s_root
                   for e in edges)

    if not ok(K_MAX):
        return math.inf, expected
    lo, hi = math.log(K_MIN), math.log(K_MAX)
    if ok(K_MIN):
        return K_MIN, expected
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if ok(math.exp(mid)) else (mid, hi)
    return math.exp(hi), expected


def factor_of(row, power):
    """(k, k_low, k_high, expected, method, note) of one row of claims_tests.csv."""
    try:
        theta, s, dof, level = (float(row[c]) for c in ("estimate", "error", "dof", "level"))
        lower, upper = float(row["region_lower"]), float(row["region_upper"])
    except (TypeError, ValueError):
        theta = math.nan
    if not (math.isfinite(theta) and math.isfinite(s) and s > 0 and dof > 0 and 0 < level < 0.5):
        return math.nan, math.nan, math.nan, "", "", "nothing to scale (no estimate, or a role no system plays)"
    c = clearance(level, dof, power)
    distance = str(row["squared_distance"]).lower() == "true"
    if distance:
        s_root, noise = float(row["decision_error"]), float(row["noise"])
        k_at = lambda th: factor_distance(th, s_root, noise, lower, upper, c)  # noqa: E731
        method = "distance: |sqrt(D^2 + b/k) - sqrt(e + b/k)| >= c s_root / sqrt(k)"
    else:
        k_at = lambda th: factor_plain(th, s, lower, upper, c)  # noqa: E731
        method = "(c s / |theta - edge|)^2"
    k, expected = k_at(theta)
    _, k_low, k_high, straddles = over_band(lambda th: k_at(th)[0], theta, s, lower, upper)
    return k, k_low, k_high, expected, method, UNCERTAIN if straddles else ""


def over_band(at, theta, s, lower, upper) -> tuple[float, float, float, bool]:
    """A sizing `at(truth)` at the estimate and over the truths within one error of it: (at theta, the
    smallest, the largest: inf where an edge of the region lies in that band, whether one does)."""
    straddles = any(theta - s <= e <= theta + s for e in (lower, upper) if math.isfinite(e))
    values = [at(th) for th in (theta - s, theta, theta + s)]
    return values[1], min(values), (math.inf if straddles else max(values)), straddles


def fills_at(theta, row, power, fills, expected_edges=None) -> float:
    """The smallest F' >= 2 fills per system (same sets per fill) at which a test at truth theta resolves
    with probability `power` (module text, "More fills"); inf beyond F_MAX or with an edge at theta."""
    s, dof, level = (float(row[c]) for c in ("error", "dof", "level"))
    lower, upper = float(row["region_lower"]), float(row["region_upper"])
    distance = str(row["squared_distance"]).lower() == "true"
    if distance:
        theta = max(theta, 0.0)
        s_root, b = float(row["decision_error"]), max(float(row["noise"]), 0.0)
    edges, _ = edges_to_clear(theta, lower, upper)
    if not edges or any(theta == e for e in edges):
        return math.inf

    def ok(f):
        r = f / fills
        c = clearance(level, dof * (f - 1) / (fills - 1), power)
        if distance:
            return all(abs(math.sqrt(theta + b / r) - math.sqrt(max(e + b / r, 0.0))) * math.sqrt(r) >= c * s_root
                       for e in edges)
        return min(abs(theta - e) for e in edges) * math.sqrt(r) >= c * s

    if not ok(F_MAX):
        return math.inf
    lo, hi = 1, 2          # ok(lo) false by convention (one fill has no error), ok(hi) sought
    while not ok(hi):
        lo, hi = hi, min(2 * hi, F_MAX)
    while hi - lo > 1:
        mid = (lo + hi) // 2
        lo, hi = (lo, mid) if ok(mid) else (mid, hi)
    return float(hi)


def fills_of(row, power, fills) -> tuple[float, float, float]:
    """(fills_needed, fills_low, fills_high) of one row of claims_tests.csv; NaN with one fill or nothing
    to scale."""
    try:
        theta, s, dof, level = (float(row[c]) for c in ("estimate", "error", "dof", "level"))
    except (TypeError, ValueError):
        theta = math.nan
    if fills < 2 or not (math.isfinite(theta) and math.isfinite(s) and s > 0 and dof > 0 and 0 < level < 0.5):
        return math.nan, math.nan, math.nan
    lower, upper = float(row["region_lower"]), float(row["region_upper"])
    return over_band(lambda th: fills_at(th, row, power, fills), theta, s, lower, upper)[:3]


def fills_cpu_hours(f_needed, runs, cost: pd.DataFrame) -> float:
    """CPU hours of f_needed - F more fills for these runs (walls/h_o_label) alone: per system, one fill and,
    for each of its runs, an equilibration and m = sets / F sets (module text)."""
    if not np.isfinite(f_needed):
        return float(f_needed)
    total = 0.0
    by = cost.set_index("walls")
    for w in dict.fromkeys(r.split("/")[0] for r in runs):
        if w not in by.index:
            continue
        c = by.loc[w]
        fills = int(c["fills"])
        extra = max(float(f_needed) - fills, 0.0)
        mine = sum(1 for r in runs if r.split("/")[0] == w)
        per_set = float(c["set_length"]) * float(c["cpu_s_per_time_unit"]) + float(c["coarse_grain_cpu_s_per_set"])
        per_fill = (float(c["fill_cpu_s"]) / fills
                    + mine * (float(c["equilibrate_cpu_s"]) / (int(c["runs"]) * fills) + int(c["sets"]) / fills * per_set))
        total += extra * per_fill
    return total / 3600.0


def test_runs(row) -> list[str]:
    """The runs (walls/h_o_label) whose sets enter a test (claims_tests.csv's `runs`)."""
    runs = row["runs"] if isinstance(row["runs"], str) else ""
    return [r.strip() for r in runs.split(";") if r.strip()]


# -- cost --------------------------------------------------------------------------------------
def benchmark_frame(paths, pattern=SAMPLE_PATH, threads: int = 1) -> pd.DataFrame:
    """One row per benchmark file: walls, h_o_label, set (where the path names them), s, cpu_time (as
    recorded), cpu_s (analysis.costs.job_cpu: cpu_time corrected for Snakemake's last-poll undercount,
    docs/performance.md "CPU seconds of a job") and clock (which of cpu_time and s cpu_s comes from).
    threads: a job's threads (the correction's cap)."""
    rows = []
    for p in paths:
        m = pattern.search(str(p))
        if not m:
            raise ValueError(f"{p}: not a benchmark path of the pattern {pattern.pattern}")
        row = read_benchmark(p)
        b = {"s": float(row["s"]), "cpu_time": float(row.get("cpu_time", math.nan))}
        cpu, clock = job_cpu(b["s"], b["cpu_time"], threads)
        keys = m.groupdict()
        rows.append({"walls": keys["walls"], "h_o_label": keys.get("h_o"),
                     "set": int(keys["set"]) if keys.get("set") is not None else None,
                     **b, "cpu_s": cpu, "clock": clock})
    return pd.DataFrame(rows, columns=["walls", "h_o_label", "set", "s", "cpu_time", "cpu_s", "clock"])


def _clock_text(stages: dict) -> str:
    """'cpu_time' or, where some jobs fell back to the wall time, by stage: 'cpu_time; s (wall) for
    coarse_grain 20 of 30 jobs' (stages: {stage: the jobs' clocks})."""
    wall = [f"{stage} {sum(c == 's' for c in clocks)} of {len(clocks)}"
            for stage, clocks in stages.items() if any(c == "s" for c in clocks)]
    return "cpu_time" + (f"; s (wall: cpu_time 0 or missing) for {', '.join(wall)} jobs" if wall else "")


def cost_frame(sample: pd.DataFrame, systems: dict, coarse_grain=None, fill=None, equilibrate=None) -> pd.DataFrame:
    """Per system: CPU seconds per time unit of a sample set (cost), coarse graining per set and the
    measured fill and equilibrate CPU seconds. systems: {walls: {set_length, frames, runs, sets}} (the
    config's; set_length = frames x frame_interval x dt). The other frames are benchmark_frame()s."""
    if sample is None or sample.empty:
        raise ValueError("no sample benchmark files: the cost per time unit cannot be measured")
    empty = pd.DataFrame(columns=["walls", "cpu_s", "clock"])
    rows = []
    for w, sc in systems.items():
        T = float(sc["set_length"])
        if not T > 0:
            raise ValueError(f"system {w}: set length {T} is not positive")
        jobs = sample[sample.walls == w]
        if jobs.empty:
            raise ValueError(f"system {w}: no sample benchmark file")
        cg = (coarse_grain if coarse_grain is not None else empty)
        cg = cg[cg.walls == w]
        fl = (fill if fill is not None else empty)
        eq = (equilibrate if equilibrate is not None else empty)
        rows.append({"walls": w, "runs": int(sc["runs"]), "sets": int(sc["sets"]), "fills": int(sc.get("fills", 1)),
                     "set_length": T,
                     "frames": int(sc["frames"]), "sample_jobs": len(jobs), "sample_cpu_s": jobs.cpu_s.sum(),
                     "clock": _clock_text({"sample": list(jobs.clock), "coarse_grain": list(cg.clock),
                                           "fill": list(fl[fl.walls == w].clock),
                                           "equilibrate": list(eq[eq.walls == w].clock)}),
                     "cpu_s_per_time_unit": jobs.cpu_s.mean() / T,
                     "coarse_grain_cpu_s_per_set": cg.cpu_s.mean() if len(cg) else 0.0,
                     "fill_cpu_s": fl[fl.walls == w].cpu_s.sum(), "equilibrate_cpu_s": eq[eq.walls == w].cpu_s.sum()})
    return pd.DataFrame(rows, columns=COST_COLUMNS)


def dag_cpu_hours(k, cost: pd.DataFrame) -> float:
    """CPU hours of the config's main DAG with every set k times longer: the measured fill and
    equilibrate, plus runs x sets x k x (set length x cost per time unit + coarse graining per set)."""
    if not np.isfinite(k):
        return float(k)
    fixed = (cost.fill_cpu_s + cost.equilibrate_cpu_s).sum()
    per_k = (cost.runs * cost.sets * (cost.set_length * cost.cpu_s_per_time_unit + cost.coarse_grain_cpu_s_per_set)).sum()
    return float(fixed + k * per_k) / 3600.0


# -- the tables ----------------------------------------------------------------------------------
def check_tests(tests: pd.DataFrame) -> pd.DataFrame:
    if tests is None or tests.empty:
        raise ValueError("claims_tests.csv has no rows: run the claims rule first")
    missing = [c for c in NEEDED if c not in tests.columns]
    if missing:
        raise ValueError(f"claims_tests.csv lacks the columns {missing} (docs/tables.md)")
    return tests


def runs_cpu_hours(k, runs, cost: pd.DataFrame) -> float:
    """CPU hours of the sets of these runs alone (walls/h_o_label) at factor k: what extending only the
    runs a test reads costs."""
    if not np.isfinite(k):
        return float(k)
    per = {r.walls: r.sets * (r.set_length * r.cpu_s_per_time_unit + r.coarse_grain_cpu_s_per_set)
           for r in cost.itertuples()}
    return float(k * sum(per.get(r.split("/")[0], 0.0) for r in runs)) / 3600.0


def power_frame(tests: pd.DataFrame, cost: pd.DataFrame, power: float) -> pd.DataFrame:
    """One row per test of claims_tests.csv: the factor k at which it is expected to resolve with
    probability `power` (at the estimate, and its range over the truths within one error), the set length
    then, the runs it reads and the CPU hours: the config's whole DAG, and those runs' sets alone."""
    check_tests(tests)
    power = check_power(power)
    T = dict(zip(cost.walls, cost.set_length))
    F = dict(zip(cost.walls, cost.frames))
    fills = int(cost.fills.min()) if "fills" in cost and len(cost) else 1
    rows = []
    for _, r in tests.iterrows():
        k, k_low, k_high, expected, method, note = factor_of(r, power)
        f_need, f_low, f_high = fills_of(r, power, fills)
        runs = test_runs(r)
        systems = [w for w in dict.fromkeys(x.split("/")[0] for x in runs) if w in T] or list(T)
        t_now, f_now = max(T[w] for w in systems), max(F[w] for w in systems)
        rows.append({"claim": int(r["claim"]), "test": int(r["test"]), "label": r["label"],
                     "outcome": r["outcome"], "expected": expected, "k": k, "k_low": k_low, "k_high": k_high,
                     "power": power, "set_length_now": t_now,
                     "set_length_needed": k * t_now if np.isfinite(k) else k,
                     "frames_now": f_now, "frames_needed": math.ceil(k * f_now) if np.isfinite(k) else k,
                     "runs": "; ".join(runs), "cpu_hours": dag_cpu_hours(k, cost),
                     "cpu_hours_runs": runs_cpu_hours(k, runs, cost), "fills_now": fills, "fills_needed": f_need,
                     "fills_low": f_low, "fills_high": f_high, "cpu_hours_fills": fills_cpu_hours(f_need, runs, cost),
                     "method": method, "note": note})
    return pd.DataFrame(rows, columns=POWER_COLUMNS)


def _nanmax(values) -> float:
    v = [float(x) for x in values]
    return math.nan if not v or any(math.isnan(x) for x in v) else max(v)


# Wall hours are priced on the project's machine (2 cores, one solver job a core), where the README's
# times are measured; not on the invoking -c, which would make the table depend on how it was run.
MACHINE_CORES = 2


def claim_need(needs, expected) -> tuple[float, list[int]]:
    """A claim's need from its tests' (fills or k, expected outcome): expected to fail, one "no" decides
    it, so the fewest of those expected no; else it holds only with every test, so the most. Returns the
    need and the indices of the tests that set it."""
    needs, expected = [float(x) for x in needs], list(expected)
    fail = [i for i, e in enumerate(expected) if e == NO]
    pool = fail or list(range(len(needs)))
    if not pool:
        return math.inf, []
    known = [needs[i] for i in pool if not math.isnan(needs[i])]   # as pandas' min and max: NaN skipped
    if not known:
        return math.nan, []
    need = min(known) if fail else max(known)
    return need, [i for i in pool if needs[i] == need]


def _claim_fills(g: pd.DataFrame, cost: pd.DataFrame, cores) -> dict:
    """A claim's fills: as its k (claim_frame), with fills_needed in the place of k: a claim expected to
    hold needs every test (the most fills), one expected to fail one "no" (the fewest of those expected
    no); the CPU hours of the more fills for the runs of its deciding tests."""
    nan = {"fills_now": int(g.fills_now.iloc[0]) if "fills_now" in g else 1, "fills_needed": math.nan,
           "fills_low": math.nan, "fills_high": math.nan, "fills_deciding_tests": "", "cpu_hours_fills": math.nan,
           "wall_hours_fills": math.nan}
    if "fills_needed" not in g or g.fills_needed.isna().any():
        return nan
    f, idx = claim_need(g.fills_needed, g.expected)
    deciding = g.iloc[idx]
    low, high = claim_need(g.fills_low, g.expected)[0], claim_need(g.fills_high, g.expected)[0]
    runs = list(dict.fromkeys(r for rs in deciding.runs for r in str(rs).split("; ") if r))
    cpu = fills_cpu_hours(f, runs, cost)
    return {**nan, "fills_needed": f, "fills_low": low, "fills_high": high,
            "fills_deciding_tests": ", ".join(f"#{t}" for t in deciding.test), "cpu_hours_fills": cpu,
            "wall_hours_fills": cpu / cores}


def claim_frame(pw: pd.DataFrame, cost: pd.DataFrame, verdicts=None, cores=MACHINE_CORES) -> pd.DataFrame:
    """One row per claim from power_frame's rows. k_all_tests: the largest k of its tests (every test
    resolved). k: the factor at which each of its deciding tests resolves with probability `power` (not
    the probability that the claim as a whole is decided: a claim that needs several tests resolves with
    less): a claim expected to hold needs every test (the largest k); one expected to fail
    needs one "no" (the smallest k of the tests expected no). A claim with a "no" now is resolved (fails) at the present length. verdicts: {claim:
    verdict} of claims.csv (else from the outcomes); cores: wall hours = CPU hours / cores."""
    rows = []
    for c, g in pw.groupby("claim", sort=True):
        now = all_of(g.outcome)
        verdict = (verdicts or {}).get(int(c), VERDICT[now])
        exp = list(g.expected.fillna(""))
        nothing = g[g.expected.fillna("") == ""]
        # k_low, k_high: the same choice with every test's truth at the cheap or the dear end of its band
        band = {c: (g[c] if c in g.columns else g.k) for c in ("k_low", "k_high")}
        if len(nothing):        # a role no system plays (or no data): longer sets do not help
            k, deciding, expected = math.nan, nothing, verdict
            k_low = k_high = math.nan
        elif NO in exp:
            fail = g[g.expected == NO]
            k = float(fail.k.min())
            deciding = fail[fail.k == k]
            expected = VERDICT[NO]
            k_low, k_high = (float(band[c][fail.index].min()) for c in ("k_low", "k_high"))
        else:
            k = _nanmax(g.k)
            deciding = g[g.k == k]
            expected = VERDICT[YES]
            k_low, k_high = (_nanmax(band[c]) for c in ("k_low", "k_high"))
        k_all = _nanmax(g.k)
        notes = []
        if now == NO:
            no = g[g.outcome == NO]
            notes.append("fails now: resolved at the present set length by test " + ", ".join(f"#{t}" for t in no.test))
        if len(nothing):
            notes += [f"#{r.test}: {r.note}" for r in deciding.itertuples() if r.note]
        t_now = float(g.set_length_now.max())
        f_now = int(g.frames_now.max())
        cpu = dag_cpu_hours(k, cost)
        fills = _claim_fills(g, cost, cores)
        rows.append({"claim": int(c), "verdict_now": verdict, "resolved_now": now != UNRESOLVED,
                     "expected_verdict": expected, "k": k, "k_low": k_low, "k_high": k_high, "k_all_tests": k_all,
                     "deciding_tests": ", ".join(f"#{t}" for t in deciding.test),
                     "power": float(g.power.iloc[0]), "set_length_now": t_now,
                     "set_length_needed": k * t_now if np.isfinite(k) else k,
                     "frames_now": f_now, "frames_needed": math.ceil(k * f_now) if np.isfinite(k) else k,
                     "cpu_hours": cpu, "wall_hours": cpu / cores, **fills, "note": "; ".join(notes)})
    return pd.DataFrame(rows, columns=CLAIM_COLUMNS)


# -- REPORT.md -----------------------------------------------------------------------------------
def _num(x, fmt="{:.3g}") -> str:
    x = float(x)
    return "∞" if x == math.inf else "—" if not np.isfinite(x) else fmt.format(x)


def _hours(h) -> str:
    """A duration for a reader: '12 min', '2.5 h', '3.1 days'."""
    h = float(h)
    if not np.isfinite(h):
        return _num(h)
    return f"{60 * h:.0f} min" if h < 1 else f"{h:.1f} h" if h < 48 else f"{h / 24:.0f} days"


def fills_markdown(claims: pd.DataFrame, fills: int, power: float) -> str:
    """The report's table of the fills each claim needs (claim_frame's fills_* columns; a claim with
    nothing to scale, e.g. a role no system plays, has dashes)."""
    rows = ["| claim | verdict now | fills per system needed | over the truths within one error | deciding tests | "
            "CPU h of their runs' further fills | wall time on this machine |",
            "| --- | --- | --- | --- | --- | --- | --- |"]
    for r in claims.itertuples():
        if math.isnan(float(getattr(r, "fills_needed", math.nan))):
            rows.append(f"| {r.claim} | {r.verdict_now} | — | — | — | — | — |")
            continue
        rows.append(f"| {r.claim} | {r.verdict_now} | {_num(r.fills_needed, '{:.0f}')} | "
                    f"{_num(r.fills_low, '{:.0f}')} – {_num(r.fills_high, '{:.0f}')} | {r.fills_deciding_tests or '—'} | "
                    f"{_num(r.cpu_hours_fills, '{:.3g}')} | {_hours(r.wall_hours_fills)} |")
    return FILLS_CAVEAT.format(fills=fills, power=power) + "\n".join(rows) + "\n\n"


def report_section(pw: pd.DataFrame, claims: pd.DataFrame, cost: pd.DataFrame, cores=MACHINE_CORES, fills=1) -> str:
    """REPORT.md's "Statistics sized for the claims": per claim the verdict now, the set length it needs
    and its time on this machine, the cost model's numbers, and one sentence on what the run cannot
    resolve. fills: the config's sampling.fills (several: the model's limits are said)."""
    if claims is None or claims.empty or cost is None or cost.empty:
        raise ValueError("the power tables are empty: nothing to report")
    claims = claims.assign(note=claims.note.fillna(""), deciding_tests=claims.deciding_tests.fillna(""))
    power = float(claims.power.iloc[0])
    T, F = float(cost.set_length.max()), int(cost.frames.max())
    sets = int(cost.sets.max())
    rows = ["| claim | verdict now | expected with longer sets | deciding tests | k = T_needed / T_now | "
            "k over the truths within one error | set length needed: time units (frames) | CPU h, whole config | "
            "wall time on this machine |",
            "| --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for r in claims.itertuples():
        rows.append(f"| {r.claim} | {r.verdict_now} | {r.expected_verdict} | {r.deciding_tests or '—'} | {_num(r.k)} | "
                    f"{_num(r.k_low)} – {_num(r.k_high)} | "
                    f"{_num(r.set_length_needed)} ({_num(r.frames_needed, '{:.0f}')}) | {_num(r.cpu_hours, '{:.3g}')} | "
                    f"{_hours(r.wall_hours)} |")
    open_ = claims[~claims.resolved_now.astype(bool)]
    if open_.empty:
        sentence = f"Every claim is resolved at the present set length (T = {T:g} time units, {sets} sets)."
    else:
        need = "; ".join(
            f"claim {r.claim} sets of {_num(r.set_length_needed)} time units (k = {_num(r.k)}, "
            f"{_hours(r.wall_hours)} on {cores} cores)" if np.isfinite(r.k) else
            f"claim {r.claim} {'no finite set length' if r.k == math.inf else 'cannot be sized'} ({r.note or r.expected_verdict})"
            for r in open_.itertuples())
        sentence = (f"At this run's set length (T = {T:g} time units, {F} frames, {sets} sets per run) claim"
                    f"{'s' * (len(open_) > 1)} {', '.join(str(c) for c in open_.claim)} "
                    f"{'are' if len(open_) > 1 else 'is'} not resolved; for each of {'their' if len(open_) > 1 else 'its'} deciding tests to resolve with probability "
                    f"{power:g} {'they need' if len(open_) > 1 else 'it needs'} {need}.")
    clocks = ", ".join(f"`{r.walls}` {r.cpu_s_per_time_unit:.3g}" for r in cost.itertuples())
    jobs = sum(int(j) for j in cost.sample_jobs)
    fallback = "; ".join(f"`{r.walls}`: {r.clock.split('for ', 1)[1]}" for r in cost.itertuples() if "for " in r.clock)
    clock_text = ("a job's CPU seconds are its `cpu_time` corrected for Snakemake's last poll (docs/performance.md, "
                  "\"CPU seconds of a job\")" + (f", its wall time where that is 0 or missing ({fallback})"
                                                              if fallback else ""))
    fixed = float((cost.fill_cpu_s + cost.equilibrate_cpu_s).sum())
    return ("## Statistics sized for the claims\n\n"
            f"For every test of the claims, the factor k by which every sample set must be longer (same number of "
            f"sets, errors scaling as 1/sqrt(T)) for the test to resolve with probability {power:g} "
            "(config `claims.power`) at the same criteria and levels, if the truth is the estimate; the range "
            "beside it takes every test's truth anywhere within one error of its estimate (∞: an edge of the "
            "criterion lies within that band, so which verdict longer sets will give is itself uncertain); a claim's "
            "k is where each of its deciding tests resolves "
            "with that probability (a claim expected to hold needs all its tests, one expected to fail one \"no\"; "
            "the claim as a whole, needing several tests, resolves with less; docs/statistics.md, \"Power "
            "analysis\"). Cost measured from this run's "
            f"benchmark files ({jobs} sample jobs; {clock_text}): {clocks} CPU s per time unit of a sample set; fill "
            f"and equilibrate {fixed:.0f} CPU s. CPU hours are the whole config's "
            f"main DAG (fill, equilibrate, sampling and coarse graining) at that set length; wall hours = CPU / {cores} "
            f"({cores} cores, one job per core).\n\n"
            + "\n".join(rows) + f"\n\n{sentence}\n\n" + (fills_markdown(claims, fills, power) if fills > 1 else "")
            + "Tables: `tables/power.csv` (per test), `tables/power_claims.csv` (per claim), `tables/power_cost.csv` "
            "(cost per system).\n")

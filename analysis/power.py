"""Statistics sized for the claims: how long the sample sets must be for each test of analysis/claims.py
to resolve, and what that costs in CPU time (docs/statistics.md, "Power analysis").

Why: a claim is "not resolved at these error bars" when a test's n-sigma interval straddles its
criterion. Whether longer sets would decide it, and at what cost, follows from the same numbers the
claims were tested on (tables/claims_tests.csv): the difference d and its combined error s.

Model. A run's error bar is the standard error over its sets; every set mean is an average over a set of
length T much longer than the flow's correlation time, so its variance falls as 1/T and, with the same
number of sets (independent), every error becomes s / sqrt(k) when every set is k times longer
(k = T_needed / T_now). The point estimates are taken to stay where they are (their expectation). A test
is "expected to resolve" at k when it resolves with probability `power` (config claims.power), z =
Phi^-1(power) (z = 0 at power 0.5: the point estimate just on the criterion's edge). n = claims.n_sigma;
the criteria are analysis/claims.py's, unchanged:

  '>', '<'      resolved (yes or no) iff |d| > n s_k:   k = ((n + z) s / |d|)^2
  'not >'       resolved at every set length (it is "no" if d > n s_k, else "yes"): k = 0, the test puts no
                lower bound on the set length (k = 1 would claim the present length is needed). d > 0 is a
                drop (claim 2: Q at the lower h_o above Q at the next). Its expected outcome is its present
                one: a drop that is not significant is noise to this test. A "no" (a significant drop)
                stays "no" from k = ((n + z) s / d)^2 on (column k_expected); for a "yes" with d > 0 the
                note gives the k at which it would turn "no" were the drop real.
  '='           (tolerance t, absolute) yes iff |d| + n s_k <= t, two-sided: for |d| < t, k solves
                Phi((t - |d| - n s_k) / s_k) - Phi((-t - |d| + n s_k) / s_k) = power (brentq);
                for |d| > t, "no" needs |d| > n s_k and |d| > t, both with power:
                k = max(((n + z) s / |d|)^2, (max(z, 0) s / (|d| - t))^2).
  'profiles ='  D (relative RMS difference) and E (relative noise) of analysis/claims.py:profile_comparison.
                Noise biases D up, E[D^2] = D_true^2 + E^2: D_true = sqrt(max(D^2 - E^2, 0)); at k,
                E_k = E / sqrt(k), D_k = sqrt(D_true^2 + E_k^2).
                D_true < t: "yes" needs D_k + (n + z) E_k <= t; with u = E_k and c = n + z the root of
                sqrt(D_true^2 + u^2) + c u = t is u = (t^2 - D_true^2) / (c t + sqrt(t^2 + (c^2 - 1) D_true^2)),
                k = (E / u)^2.
                D_true > t: "no" needs p < p_threshold (and D > t, which then holds): chi2_k is noncentral
                chi^2(dof, lambda_k) with lambda_k = dof D_true^2 / E_k^2 (mean dof (1 + D_true^2 / E_k^2));
                lambda* solves P(chi2_k > chi2.isf(p_threshold, dof)) = power (scipy.stats.ncx2), and
                k = lambda* E^2 / (dof D_true^2).
                Only D, E, dof, p_threshold, n_sigma and the tolerance enter (not the test's chi2 or p).
                Claim 5's symmetry rows (reference_quantity 'v_y(-x)') are a paired sign-flip test
                (analysis/stats.py:sign_flip_test; chi2 = S, a sum of t^2), whose p is at least
                2 / 2^sets: where that is >= p_threshold, "no" has k = inf (more sets, not longer ones);
                else k comes from a seeded Monte Carlo of that test (sign_flip_no_factor).
  'profiles !=' the same k; yes and no swapped.

k is taken at the point estimate; where that lies within its error of a boundary (||d| - t| < s for '=';
|D_true - t| < E for profiles) the note says the expected verdict is uncertain. k = inf exactly on one. k = NaN where there is nothing to scale (no error bar, no data, a role no system plays).
Tests already resolved get their k too (k < 1: how much shorter their sets could be).

A claim's k is where each of its deciding tests resolves with probability `power`, not the claim as a
whole (which, needing several tests, resolves with less).

Cost. CPU seconds per simulated time unit of a sample set, per system, from the benchmark files of the
sample jobs (cpu_time corrected for Snakemake's last poll, analysis/costs.py:job_cpu; the wall time s
where cpu_time is 0 or missing, said in the tables' `clock`),
divided by the set length frames x frame_interval x dt. The whole config's main DAG at factor k costs
  fill + equilibrate (measured, independent of k) + k x runs x sets x (T x cost + coarse graining per set)
(coarse graining reads k times as many frames). Not priced: snapshot, tables, figures, report (small,
fixed) and the optional LAMMPS and accuracy-cost studies.
"""
from __future__ import annotations

import math
import re

import numpy as np
import pandas as pd

from .claims import NO, UNRESOLVED, VERDICT, YES, all_of, negate
from .costs import job_cpu, read_benchmark

# The columns of claims_tests.csv the power analysis reads (docs/tables.md)
NEEDED = ["claim", "test", "label", "quantity", "relation", "walls", "h_o_label", "reference_quantity",
          "reference_walls", "reference_h_o_label", "difference", "combined_error", "tolerance", "D", "E",
          "dof", "p_threshold", "n_sigma", "outcome"]

POWER_COLUMNS = ["claim", "test", "label", "relation", "outcome", "expected", "k", "k_expected", "power",
                 "set_time_now", "set_time_needed", "frames_now", "frames_needed", "runs", "cpu_hours",
                 "method", "note"]
CLAIM_COLUMNS = ["claim", "verdict_now", "resolved_now", "expected_verdict", "k", "k_all_tests", "deciding_tests",
                 "power", "set_time_now", "set_time_needed", "frames_now", "frames_needed", "cpu_hours",
                 "wall_hours", "note"]
COST_COLUMNS = ["walls", "runs", "sets", "set_time", "frames", "sample_jobs", "sample_cpu_s", "clock",
                "cpu_s_per_time_unit", "coarse_grain_cpu_s_per_set", "fill_cpu_s", "equilibrate_cpu_s"]
BENCH_COLUMNS = ["s", "cpu_time"]    # Snakemake's benchmark columns the cost reads (docs/tables.md)
SAMPLE_PATH = re.compile(r"walls=(?P<walls>[^/]+)/h_o=(?P<h_o>[^/]+)/set=(?P<set>\d+)\.tsv$")
FILL_PATH = re.compile(r"walls=(?P<walls>[^/]+)\.tsv$")
RUN_PATH = re.compile(r"walls=(?P<walls>[^/]+)/h_o=(?P<h_o>[^/]+)(?:/set=\d+)?\.tsv$")


# -- the statistics ------------------------------------------------------------------------------
def z_of(power: float) -> float:
    """Phi^-1(power): the extra standard errors a difference must clear to resolve with that probability."""
    power = float(power)
    if not 0 < power < 1:
        raise ValueError(f"claims.power must lie strictly between 0 and 1, not {power:g}")
    from scipy import stats

    return float(stats.norm.ppf(power))


def _ok(*x) -> bool:
    return all(v is not None and np.isfinite(v) for v in x)


def factor_greater(d, s, n, z, sign=1):
    """'>' (sign +1, yes if d > n s) or '<' (sign -1, yes if -d > n s): (k, expected, method, note)."""
    if not (_ok(d, s) and s > 0):
        return math.nan, "", "", "no error bar: longer sets cannot be sized"
    if d == 0:
        return math.inf, "", "((n+z) s / |d|)^2", "difference exactly 0: no set length resolves it"
    return ((n + z) * s / abs(d)) ** 2, YES if sign * d > 0 else NO, "((n+z) s / |d|)^2", ""


def factor_not_greater(d, s, n, z, outcome=YES):
    """'not >': decided at every set length ("no" if d > n s_k, else "yes"), so k = 0. d > 0 is a drop
    (claim 2: Q at the lower h_o above Q at the next one). Its expected outcome is its present one (a
    drop that is not significant is read as noise, as the test itself reads it); k_expected is 0 for a
    "yes", and for a "no" the factor from which it stays "no" with the power.
    (k, k_expected, expected, method, note)."""
    k_no = ((n + z) * s / d) ** 2 if _ok(d, s) and s > 0 and d > 0 else math.nan
    if outcome == NO and np.isfinite(k_no):
        return 0.0, k_no, NO, "always resolved", f"no now: stays no from k = {k_no:.3g}"
    if np.isfinite(k_no):
        return 0.0, 0.0, YES, "always resolved", f"yes at every set length; were the drop real, no from k = {k_no:.3g}"
    return 0.0, 0.0, YES, "always resolved", "no drop: yes at every set length"


BOUNDARY_NOTE = "within its error of the boundary: k at the point estimate, the expected verdict uncertain"


def equal_yes_probability(k, d, s, t, n) -> float:
    """P('=' says yes) at factor k: yes iff |d_k| + n s_k <= t with d_k ~ N(d, s_k), s_k = s / sqrt(k), i.e.
    Phi((t - |d| - n s_k) / s_k) - Phi((-t - |d| + n s_k) / s_k) (both sides of the tolerance)."""
    from scipy import stats

    sk, a = s / math.sqrt(k), abs(d)
    if t - n * sk <= 0:
        return 0.0
    return float(stats.norm.cdf((t - a - n * sk) / sk) - stats.norm.cdf((-t - a + n * sk) / sk))


def equal_yes_factor(d, s, t, n, z) -> float:
    """The k at which '=' says yes with probability Phi(z) (|d| < t): the root of equal_yes_probability
    = power (brentq), bracketed from below by the one-sided ((n + z) s / (t - |d|))^2."""
    from scipy import optimize, stats

    power = float(stats.norm.cdf(z))
    f = lambda k: equal_yes_probability(k, d, s, t, n) - power
    lo = max(((n + z) * s / (t - abs(d))) ** 2, (n * s / t) ** 2) if n + z > 0 else (n * s / t) ** 2
    lo = max(lo, 1e-300)
    while f(lo) > 0:
        lo /= 2.0
    hi = 2.0 * lo
    while f(hi) < 0:
        hi *= 2.0
    return float(optimize.brentq(f, lo, hi, xtol=1e-14 * hi, rtol=1e-13))


def factor_equal(d, s, t, n, z):
    """'=' within the absolute tolerance t: (k, expected, method, note). Where |d| lies within s of t the
    side of the tolerance the true difference is on is not known: k is still the point estimate's, with
    BOUNDARY_NOTE; exactly on it (|d| = t), k = inf."""
    if not (_ok(d, s, t) and s > 0 and t > 0):
        return math.nan, "", "", "no error bar or no tolerance: longer sets cannot be sized"
    a = abs(d)
    if a == t:
        return math.inf, "", "", "exactly on the boundary"
    note = BOUNDARY_NOTE if abs(a - t) < s else ""
    if a < t:
        return equal_yes_factor(d, s, t, n, z), YES, \
            "Phi((t-|d|-n s_k)/s_k) - Phi((-t-|d|+n s_k)/s_k) = power", note
    k = max(((n + z) * s / a) ** 2, (max(z, 0.0) * s / (a - t)) ** 2)
    return k, NO, "max(((n+z) s / |d|)^2, (z s / (|d| - t))^2)", note


def true_difference(D, E) -> float:
    """The noise-free relative RMS difference: E[D^2] = D_true^2 + E^2."""
    return math.sqrt(max(D * D - E * E, 0.0))


def yes_noise(D_true, t, c) -> float:
    """The noise u = E_k at which D_k + c E_k = t, D_k = sqrt(D_true^2 + E_k^2) (D_true < t, c > 0):
    the root of sqrt(D_true^2 + u^2) + c u = t, in the form without cancellation."""
    return (t * t - D_true * D_true) / (c * t + math.sqrt(t * t + (c * c - 1.0) * D_true * D_true))


def no_noncentrality(dof, p_threshold, power) -> float:
    """lambda at which a noncentral chi^2(dof, lambda) exceeds the p_threshold critical value of the
    central one with probability `power` (0 where the central one already does)."""
    from scipy import optimize, stats

    crit = stats.chi2.isf(p_threshold, dof)
    f = lambda lam: stats.ncx2.sf(crit, dof, lam) - power if lam > 0 else stats.chi2.sf(crit, dof) - power
    if f(0.0) >= 0:
        return 0.0
    hi = 1.0
    while f(hi) < 0:
        hi *= 2.0
    return float(optimize.brentq(f, 0.0, hi, xtol=1e-12, rtol=1e-14))


SYMMETRY_REFERENCE = "v_y(-x)"     # claim 5's paired rows (analysis/claims.py:symmetry_comparison)
SIGN_FLIP_DRAWS = 200               # Monte Carlo draws per k of the sign-flip power (fixed seed)
SIGN_FLIP_MAX_SETS = 12             # beyond, 2^sets patterns per draw are too slow: not modelled
NOT_MODELLED = "the sign-flip test's power is not modelled"


def sign_flip_no_probability(k, D_true, E, t, bins, sets, p_threshold, noise) -> float:
    """P(the paired symmetry test says no) at factor k, over the draws `noise` (draws x sets x bins
    standard normals): per-set differences D_true + E_k sqrt(sets) g (so that their standard error
    over the sets is E_k = E / sqrt(k); relative units, rms(v) = 1); "no" iff the sign-flip p <
    p_threshold and D > t (analysis/claims.py:profile_outcome)."""
    from .stats import sign_flip_test

    amp = E / math.sqrt(k) * math.sqrt(sets)
    hits = 0
    for g in noise:
        d = D_true + amp * g
        if math.sqrt(np.mean(d.mean(axis=0) ** 2)) > t and sign_flip_test(d)["p"] < p_threshold:
            hits += 1
    return hits / len(noise)


def sign_flip_no_factor(D_true, E, t, bins, sets, p_threshold, power, draws=SIGN_FLIP_DRAWS, seed=0,
                        k_range=(1e-6, 1e6)) -> float:
    """The k at which claim 5's sign-flip test says no with probability `power` (D_true > t), by a
    seeded Monte Carlo (the same draws at every k, so the estimate is monotone up to its noise) and a
    bisection over log k. inf where even k_range[1] does not reach the power."""
    noise = np.random.default_rng(seed).standard_normal((int(draws), int(sets), int(bins)))
    prob = lambda k: sign_flip_no_probability(k, D_true, E, t, bins, sets, p_threshold, noise)
    lo = hi = 1.0
    if prob(1.0) >= power:
        while prob(lo) >= power:
            hi, lo = lo, lo / 4.0
            if lo < k_range[0]:
                return hi
    else:
        while prob(hi) < power:
            lo, hi = hi, hi * 4.0
            if hi > k_range[1]:
                return math.inf
    for _ in range(6):      # k to within a factor 4^(1/64), 2 %: finer than the Monte Carlo's noise
        mid = math.sqrt(lo * hi)
        lo, hi = (lo, mid) if prob(mid) >= power else (mid, hi)
    return hi


def factor_profiles(D, E, dof, p_threshold, t, n, z, power, differ=False, sign_flip_sets=None):
    """'profiles =' ('profiles !=': differ) from D, E, dof, p_threshold alone: (k, expected, method, note).
    sign_flip_sets: the sets of claim 5's paired test, whose "no" is the sign-flip test's (its p is
    at least 2 / 2^sets), not the noncentral chi^2. Where |D_true - t| < E, which side of the tolerance
    the true difference is on is not known: k is the point estimate's, with BOUNDARY_NOTE."""
    if not (_ok(D, E, t) and E > 0 and t > 0):
        return math.nan, "", "", "no profile data or no noise estimate: longer sets cannot be sized"
    flip = negate if differ else (lambda o: o)
    Dt = true_difference(D, E)
    if Dt == t:
        return math.inf, "", "", f"D_true = {Dt:.3g}: exactly on the boundary"
    near = f"; {BOUNDARY_NOTE}" if abs(Dt - t) < E else ""
    if Dt < t:
        u = yes_noise(Dt, t, n + z)
        return (E / u) ** 2, flip(YES), "D_k + (n+z) E_k = t", f"D_true = {Dt:.3g}{near}"
    if not (_ok(dof, p_threshold) and dof > 0 and 0 < p_threshold < 1):
        return math.nan, flip(NO), "", f"D_true = {Dt:.3g} > t but no p threshold"
    if sign_flip_sets is not None:
        sets = int(sign_flip_sets)
        if sets < 2 or 2.0 / 2**sets >= p_threshold:
            return math.inf, "", "", (f"D_true = {Dt:.3g}; the sign-flip test of {sets} sets cannot go below "
                                      f"p = 2/2^{sets} >= p_threshold {p_threshold:.3g}: needs more sets, not longer ones")
        if sets > SIGN_FLIP_MAX_SETS:
            return math.inf, "", "", f"D_true = {Dt:.3g}; {NOT_MODELLED} ({sets} sets)"
        k = sign_flip_no_factor(Dt, E, t, int(dof), sets, float(p_threshold), power)
        return k, flip(NO), f"sign-flip test, Monte Carlo ({SIGN_FLIP_DRAWS} draws a k, seed 0)", \
            f"D_true = {Dt:.3g}; {sets} sets, smallest p 2/2^{sets}{near}"
    lam = no_noncentrality(int(dof), float(p_threshold), power)
    return lam * E * E / (dof * Dt * Dt), flip(NO), "P(ncx2(dof, dof D_true^2/E_k^2) > crit) = power", \
        f"D_true = {Dt:.3g}{near}"


def factor_of(row, z, power, sets=None):
    """(k, k_expected, expected, method, note) of one row of claims_tests.csv. sets: the sets per run
    of its system (claim 5's paired symmetry rows, reference_quantity 'v_y(-x)', need them)."""
    rel, n = row["relation"], float(row["n_sigma"])
    d, s, t = (float(row[c]) for c in ("difference", "combined_error", "tolerance"))
    if rel in (">", "<"):
        k, exp, method, note = factor_greater(d, s, n, z, sign=1 if rel == ">" else -1)
        return k, k, exp, method, note
    if rel == "not >":
        return factor_not_greater(d, s, n, z, row["outcome"])
    if rel == "=":
        k, exp, method, note = factor_equal(d, s, t, n, z)
        return k, k, exp, method, note
    if rel in ("profiles =", "profiles !="):
        dof = float(row["dof"]) if pd.notna(row["dof"]) else math.nan
        k, exp, method, note = factor_profiles(float(row["D"]), float(row["E"]), dof, float(row["p_threshold"]),
                                               t, n, z, power, differ=rel == "profiles !=",
                                               sign_flip_sets=sets if row["reference_quantity"] == SYMMETRY_REFERENCE else None)
        return k, k, exp, method, note
    return math.nan, math.nan, "", "", "nothing to test (no data or a role no system plays)"


# -- which runs a test involves ------------------------------------------------------------------
def _runs_of(walls, h_o, quantity, placements):
    if not isinstance(walls, str) or not walls:
        return []
    h_o = h_o if isinstance(h_o, str) else ""
    runs = [f"{walls}/{h}" for h in placements] if h_o == "all" else [f"{walls}/{h_o}"] if h_o else []
    if "ratio" in str(quantity):       # a ratio to the same walls' no-obstacle run
        runs.append(f"{walls}/none")
    return runs


def test_runs(row, placements) -> list[str]:
    """The runs (walls/h_o_label) whose sets enter a test: its value's and its reference's, the
    no-obstacle run of a ratio, every placement of a mean over h_o ('all')."""
    runs = _runs_of(row["walls"], row["h_o_label"], row["quantity"], placements)
    runs += _runs_of(row["reference_walls"], row["reference_h_o_label"], row["reference_quantity"], placements)
    return list(dict.fromkeys(runs))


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
    measured fill and equilibrate CPU seconds. systems: {walls: {set_time, frames, runs, sets}} (the
    config's; set_time = frames x frame_interval x dt). The other frames are benchmark_frame()s."""
    if sample is None or sample.empty:
        raise ValueError("no sample benchmark files: the cost per time unit cannot be measured")
    empty = pd.DataFrame(columns=["walls", "cpu_s", "clock"])
    rows = []
    for w, sc in systems.items():
        T = float(sc["set_time"])
        if not T > 0:
            raise ValueError(f"system {w}: set length {T} is not positive")
        jobs = sample[sample.walls == w]
        if jobs.empty:
            raise ValueError(f"system {w}: no sample benchmark file")
        cg = (coarse_grain if coarse_grain is not None else empty)
        cg = cg[cg.walls == w]
        fl = (fill if fill is not None else empty)
        eq = (equilibrate if equilibrate is not None else empty)
        rows.append({"walls": w, "runs": int(sc["runs"]), "sets": int(sc["sets"]), "set_time": T,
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
    per_k = (cost.runs * cost.sets * (cost.set_time * cost.cpu_s_per_time_unit + cost.coarse_grain_cpu_s_per_set)).sum()
    return float(fixed + k * per_k) / 3600.0


# -- the tables ----------------------------------------------------------------------------------
def check_tests(tests: pd.DataFrame) -> pd.DataFrame:
    if tests is None or tests.empty:
        raise ValueError("claims_tests.csv has no rows: run the claims rule first")
    missing = [c for c in NEEDED if c not in tests.columns]
    if missing:
        raise ValueError(f"claims_tests.csv lacks the columns {missing} (docs/tables.md)")
    return tests


def power_frame(tests: pd.DataFrame, cost: pd.DataFrame, power: float, placements, n_sigma=None) -> pd.DataFrame:
    """One row per test of claims_tests.csv: the factor k at which it is expected to resolve with
    probability `power`, the set length then, the runs it involves and the config's CPU hours at k.
    placements: the h_o labels of the obstacle runs (what 'all' means); n_sigma: the config's, checked
    against the table's."""
    check_tests(tests)
    z = z_of(power)
    if n_sigma is not None and not np.allclose(tests["n_sigma"].astype(float), float(n_sigma)):
        raise ValueError(f"claims_tests.csv was made with n_sigma {sorted(set(tests['n_sigma']))}, the config "
                         f"says {n_sigma:g}: rerun the claims rule")
    if float(tests["n_sigma"].min()) + z <= 0:
        raise ValueError(f"n_sigma + z(power) must be positive (power {power:g})")
    T = dict(zip(cost.walls, cost.set_time))
    F = dict(zip(cost.walls, cost.frames))
    N = dict(zip(cost.walls, cost.sets))
    rows = []
    for _, r in tests.iterrows():
        sets = N.get(r["walls"], int(cost.sets.min())) if r["reference_quantity"] == SYMMETRY_REFERENCE else None
        k, k_exp, expected, method, note = factor_of(r, z, float(power), sets=sets)
        runs = test_runs(r, placements)
        systems = [w for w in dict.fromkeys(x.split("/")[0] for x in runs) if w in T] or list(T)
        t_now, f_now = max(T[w] for w in systems), max(F[w] for w in systems)
        rows.append({"claim": int(r["claim"]), "test": int(r["test"]), "label": r["label"], "relation": r["relation"],
                     "outcome": r["outcome"], "expected": expected, "k": k, "k_expected": k_exp, "power": float(power),
                     "set_time_now": t_now, "set_time_needed": k * t_now if np.isfinite(k) else k,
                     "frames_now": f_now, "frames_needed": math.ceil(k * f_now) if np.isfinite(k) else k,
                     "runs": "; ".join(runs), "cpu_hours": dag_cpu_hours(k, cost), "method": method, "note": note})
    return pd.DataFrame(rows, columns=POWER_COLUMNS)


def _nanmax(values) -> float:
    v = [float(x) for x in values]
    return math.nan if not v or any(math.isnan(x) for x in v) else max(v)


# Wall hours are priced on the project's machine (2 cores, one solver job a core), where the README's
# times are measured; not on the invoking -c, which would make the table depend on how it was run.
MACHINE_CORES = 2


def claim_frame(pw: pd.DataFrame, cost: pd.DataFrame, verdicts=None, cores=MACHINE_CORES) -> pd.DataFrame:
    """One row per claim from power_frame's rows. k_all_tests: the largest k of its tests (every test
    resolved). k: the factor at which each of its deciding tests resolves with probability `power` (not
    the probability that the claim as a whole is decided: a claim that needs several tests resolves with
    less): a claim expected to hold needs every test (the largest k_expected); one expected to fail
    needs one "no" (the smallest k_expected of the tests expected no). A claim with a "no" now is resolved (fails) at the present length. verdicts: {claim:
    verdict} of claims.csv (else from the outcomes); cores: wall hours = CPU hours / cores."""
    rows = []
    for c, g in pw.groupby("claim", sort=True):
        now = all_of(g.outcome)
        verdict = (verdicts or {}).get(int(c), VERDICT[now])
        exp = list(g.expected.fillna(""))
        nothing = g[g.relation.fillna("") == ""]
        if len(nothing):        # a role no system plays (or no data): longer sets do not help
            k, deciding, expected = math.nan, nothing, verdict
        elif NO in exp:
            fail = g[g.expected == NO]
            k = float(fail.k_expected.min())
            deciding = fail[fail.k_expected == k]
            expected = VERDICT[NO]
        elif all(e == YES for e in exp):
            k = _nanmax(g.k_expected)
            deciding = g[g.k_expected == k]
            expected = VERDICT[YES]
        else:
            k = _nanmax(g.k)
            deciding = g[g.expected.fillna("") == ""]
            expected = "not resolvable by longer sets"
        k_all = _nanmax(g.k)
        notes = []
        if now == NO:
            no = g[g.outcome == NO]
            notes.append("fails now: resolved at the present set length by test " + ", ".join(f"#{t}" for t in no.test))
        if len(nothing) or expected.startswith("not resolvable"):
            notes += [f"#{r.test}: {r.note}" for r in deciding.itertuples() if r.note]
        t_now = float(g.set_time_now.max())
        f_now = int(g.frames_now.max())
        cpu = dag_cpu_hours(k, cost)
        rows.append({"claim": int(c), "verdict_now": verdict, "resolved_now": now != UNRESOLVED,
                     "expected_verdict": expected, "k": k, "k_all_tests": k_all,
                     "deciding_tests": ", ".join(f"#{t}" for t in deciding.test),
                     "power": float(g.power.iloc[0]), "set_time_now": t_now,
                     "set_time_needed": k * t_now if np.isfinite(k) else k,
                     "frames_now": f_now, "frames_needed": math.ceil(k * f_now) if np.isfinite(k) else k,
                     "cpu_hours": cpu, "wall_hours": cpu / cores, "note": "; ".join(notes)})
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


def report_section(pw: pd.DataFrame, claims: pd.DataFrame, cost: pd.DataFrame, cores=MACHINE_CORES) -> str:
    """REPORT.md's "Statistics sized for the claims": per claim the verdict now, the set length it needs
    and its time on this machine, the cost model's numbers, and one sentence on what the run cannot
    resolve."""
    if claims is None or claims.empty or cost is None or cost.empty:
        raise ValueError("the power tables are empty: nothing to report")
    claims = claims.assign(note=claims.note.fillna(""), deciding_tests=claims.deciding_tests.fillna(""))
    power = float(claims.power.iloc[0])
    T, F = float(cost.set_time.max()), int(cost.frames.max())
    sets = int(cost.sets.max())
    rows = ["| claim | verdict now | expected with longer sets | deciding tests | k = T_needed / T_now | "
            "set length needed: time units (frames) | CPU h, whole config | wall time on this machine |",
            "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    for r in claims.itertuples():
        rows.append(f"| {r.claim} | {r.verdict_now} | {r.expected_verdict} | {r.deciding_tests or '—'} | {_num(r.k)} | "
                    f"{_num(r.set_time_needed)} ({_num(r.frames_needed, '{:.0f}')}) | {_num(r.cpu_hours, '{:.3g}')} | "
                    f"{_hours(r.wall_hours)} |")
    open_ = claims[~claims.resolved_now.astype(bool)]
    if open_.empty:
        sentence = f"Every claim is resolved at the present set length (T = {T:g} time units, {sets} sets)."
    else:
        need = "; ".join(
            f"claim {r.claim} sets of {_num(r.set_time_needed)} time units (k = {_num(r.k)}, "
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
            "(config `claims.power`) at the same criteria; a claim's k is where each of its deciding tests resolves "
            "with that probability (a claim expected to hold needs all its tests, one expected to fail one \"no\"; "
            "the claim as a whole, needing several tests, resolves with less; docs/statistics.md, \"Power "
            "analysis\"). Cost measured from this run's "
            f"benchmark files ({jobs} sample jobs; {clock_text}): {clocks} CPU s per time unit of a sample set; fill "
            f"and equilibrate {fixed:.0f} CPU s. CPU hours are the whole config's "
            f"main DAG (fill, equilibrate, sampling and coarse graining) at that set length; wall hours = CPU / {cores} "
            f"({cores} cores, one job per core).\n\n"
            + "\n".join(rows) + f"\n\n{sentence}\n\n"
            "Tables: `tables/power.csv` (per test), `tables/power_claims.csv` (per claim), `tables/power_cost.csv` "
            "(cost per system).\n")

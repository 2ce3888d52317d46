"""Are consecutive sample sets independent? (issue 11, item 3; docs/statistics.md)

Every error bar of the project is the standard error of the mean over a run's consecutive sample sets
(analysis/stats.py), which is honest only if the set means are uncorrelated. Two checks, per run and
quantity (Q, v_c, phi_c):

(a) Within a run. The per-frame series of the sets (set=K.series.csv: Q(t) in windows of one frame
    interval, from the outflow-mass differences; the central bin's v_c(t) and phi_c(t), whose frame
    average is the set's value, analysis/coarse.py), concatenated over the run's sets (checked to join:
    each set starts where the one before it ended), give the normalised autocorrelation rho(t) and the
    integrated autocorrelation time

        tau_int = 1/2 + sum_{t=1}^{M} rho(t)          (in frames; times the frame interval: in tau)

    with Sokal's automatic window: M the smallest lag with M >= c tau_int(M), c = SOKAL_C = 5; its
    error sqrt(2 (2M + 1) / N) tau_int (Madras & Sokal 1988). In this convention white noise has
    tau_int = 1/2, an AR(1) process x_t = phi x_{t-1} + e_t has (1 + phi) / (2 (1 - phi)), and the
    mean of N frames has the variance of N / (2 tau_int) independent ones: a set of length set_length holds
    n_eff = set_length / (2 tau_int) independent samples. The lag-1 correlation that this rho(t) implies for
    the means of two adjacent sets of n frames is

        rho_expected = sum_{t=1}^{2n-1} min(t, 2n - t) rho(t) / (n + 2 sum_{t=1}^{n-1} (n - t) rho(t))

    (rho(t) = 0 beyond the window), which for set_length >> tau_int is of order tau_int / set_length (for an
    exponential rho(t): tau_int / (2 set_length)). A correlation rho between consecutive set means makes
    the naive standard error of the run's mean too small by about sqrt((1 + rho) / (1 - rho))
    (`underestimate`).

(b) Between sets. The lag-1 correlation of consecutive set means, pooled over the runs of the config
    (one run has too few sets to say much): each run's set means standardised by the run's mean and
    standard deviation, r = sum z_k z_{k+1} / sum z_k^2 over all runs. For independent sets the
    estimator has mean -1/n and variance (n - 2)^2 / (n^2 (n - 1)) for a run of n sets (Moran 1948):
    the table gives r minus that mean (so that 0 means independent) and, as its error, the standard
    deviation under independence, about 1/sqrt(number of pairs).

Decision (`correlated`): the pooled correlation exceeds N_SIGMA = 2 of its errors, or the run's
rho_expected exceeds RHO_EXPECTED_MAX = 0.1 (rho_expected carries no error estimate, so the threshold is
a fixed size: 0.1 leaves the naive error too small by a factor 1.105, well inside the 24 % error of an
error from 10 sets). Where correlated, the error bars of that run and quantity are widened by inflation =
sqrt((1 + rho) / (1 - rho)), rho the larger of rho_expected and (where it is significant) the pooled
correlation; the alternative, block averages of two sets, is equivalent for correlations confined to
neighbouring sets. Fewer than MIN_INDEPENDENT = 10 independent samples per set (2 tau_int > set_length / 10)
is reported as `short_sets`: a concern for the normality of a set mean, not a correlation between sets,
so no reason to widen. With several fills (analysis/sampling.py) a run is one chain of consecutive sets
per fill: (a) and (b) read each chain alone (the table has a row per chain, `fill`), and a run's factor
is the largest of its chains'. A run whose tau_int is undefined (constant or empty series) or only a lower bound
(Sokal's window not reached) says so in `note`: it is never silently "independent". The claims
(workflow/scripts/claims.py) always apply the factors, through `widen`, per run and quantity.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd

QUANTITIES = ("Q", "v_c", "phi_c")
SOKAL_C = 5.0          # Sokal's window: the smallest M with M >= c tau_int(M)
N_SIGMA = 2.0          # the pooled correlation is significant beyond this many of its errors
MIN_INDEPENDENT = 10   # short_sets: a set holds fewer independent samples (2 tau_int > set_length / 10)
RHO_EXPECTED_MAX = 0.1  # correlated if rho_expected exceeds it: naive errors too small by sqrt(1.1/0.9) = 1.105
RHO_CAP = 0.9          # inflation at most sqrt(1.9 / 0.1) = 4.4: beyond it the sets are far too short to fix
RUN_KEYS = ["walls", "h_o_label"]
CHAIN_KEYS = RUN_KEYS + ["fill"]   # one chain of consecutive sets per run and fill
POOLED = "all"         # walls and h_o_label of the pooled summary rows

COLUMNS = ["scope", "walls", "h_o_label", "h_o", "fill", "quantity", "frames", "frame_interval", "tau_int",
           "tau_int_err", "window", "window_frames", "window_ok", "set_length", "n_eff", "rho_expected",
           "underestimate", "n_sets", "rho_sets", "rho_sets_err", "n_pairs", "short_sets",
           "criterion_sets", "correlated", "inflation", "note"]

NOTE_NO_TAU = "tau_int undefined (constant or empty series): rho_expected unknown, only the pooled correlation decides"
NOTE_WINDOW = "Sokal's window not reached within half the frames: tau_int and rho_expected are lower bounds"
NOTE_NO_RHO = ("rho(t) too noisy for rho_expected (the implied correlation of adjacent set means is beyond +-1): "
               "only the pooled correlation decides")


# ------------------------------------------------------------------------------ one series in time
def autocorrelation(x) -> np.ndarray:
    """Normalised autocorrelation rho(t), t = 0 .. N-1, of a series with the mean removed; NaN
    entries (a frame in which no grain was in the bin) are left out of every product, each lag
    averaged over the pairs it has (Sokal's 1/(N - t) estimator, for gaps too). NaN if constant."""
    x = np.asarray(x, dtype=float)
    n = len(x)
    ok = np.isfinite(x)
    if ok.sum() < 2:
        return np.full(max(n, 1), math.nan)
    y = np.where(ok, x - np.mean(x[ok]), 0.0)
    size = 1 << (2 * n - 1).bit_length()   # zero-padded: a linear, not a circular, correlation
    corr = lambda a: np.fft.irfft(np.abs(np.fft.rfft(a, size)) ** 2, size)[:n]  # noqa: E731
    num, pairs = corr(y), np.rint(corr(ok.astype(float)))
    with np.errstate(invalid="ignore", divide="ignore"):
        c = np.where(pairs > 0, num / pairs, math.nan)
    if not c[0] > 0:
        return np.full(n, math.nan)
    return c / c[0]


@dataclass(frozen=True)
class IntegratedTime:
    tau: float          # tau_int in frames
    err: float          # its statistical error (Madras-Sokal)
    window: int         # Sokal's window M, frames
    window_ok: bool     # False: no M <= N/2 met M >= c tau_int(M), tau is a lower bound
    samples: int        # N, the finite frames
    acf: np.ndarray     # rho(t) up to the window (rho(0) = 1)


def integrated_time(x, c: float = SOKAL_C) -> IntegratedTime:
    """tau_int = 1/2 + sum_{t<=M} rho(t), with Sokal's automatic window (module docstring)."""
    rho = autocorrelation(x)
    samples = int(np.sum(np.isfinite(np.asarray(x, dtype=float))))
    if not np.isfinite(rho[0]):
        return IntegratedTime(math.nan, math.nan, 0, False, samples, rho[:1])
    r = np.nan_to_num(rho[: max(2, len(rho) // 2 + 1)])   # lags up to N/2: enough pairs in each
    tau = 0.5 + np.cumsum(r[1:])                          # tau(M), M = 1, 2, ...
    lags = np.arange(1, len(r))
    met = np.nonzero(lags >= c * tau)[0]
    i, ok = (int(met[0]), True) if len(met) else (len(tau) - 1, False)
    t, m = float(tau[i]), int(lags[i])
    return IntegratedTime(t, abs(t) * math.sqrt(2.0 * (2 * m + 1) / max(samples, 1)), m, ok, samples,
                          rho[: m + 1])


def expected_set_correlation(acf, frames_per_set: int) -> float:
    """Lag-1 correlation of the means of adjacent blocks of n frames implied by rho(t) (acf, rho(0) =
    1, zero beyond its end): cov / var of the block means (module docstring). NaN where that is no
    correlation (|cov / var| > 1: a rho(t) estimated too noisily over the 2n lags, as where Sokal's
    window is not reached in a short chain)."""
    n = int(frames_per_set)
    rho = np.zeros(2 * n)
    a = np.nan_to_num(np.asarray(acf, dtype=float))[: 2 * n]
    rho[: len(a)] = a
    t = np.arange(1, 2 * n)
    cov = np.sum(np.minimum(t, 2 * n - t) * rho[1:])
    var = n + 2.0 * np.sum((n - t[: n - 1]) * rho[1:n])
    r = float(cov / var) if var > 0 else math.nan
    return r if abs(r) <= 1.0 else math.nan


def underestimate_factor(rho) -> float:
    """How much too small the naive standard error of the mean of sets is whose consecutive means
    correlate with rho: sqrt((1 + rho) / (1 - rho)) (a correlation decaying as rho^k over the sets);
    rho capped at RHO_CAP; NaN stays NaN."""
    if not np.isfinite(rho):
        return math.nan
    r = min(float(rho), RHO_CAP)
    return math.sqrt((1.0 + r) / (1.0 - r))


# ------------------------------------------------------------------------- the set means of the runs
def white_noise_lag1(n: int) -> tuple[float, float]:
    """Mean and variance of the lag-1 autocorrelation estimator of n independent normal values with
    the sample mean removed (Moran 1948): -1/n and (n - 2)^2 / (n^2 (n - 1))."""
    if n < 3:
        return math.nan, math.nan
    return -1.0 / n, (n - 2) ** 2 / (n * n * (n - 1.0))


def pooled_lag1(groups) -> dict:
    """Lag-1 correlation of consecutive set means pooled over runs: groups are the runs' set means in
    set order (NaN sets are left out; a run needs 3). Returns rho (the estimate minus its mean under
    independence), err (its standard deviation under independence), n_pairs, n_runs."""
    num = den = null_mean = null_var = 0.0
    pairs = runs = 0
    for g in groups:
        v = np.asarray(g, dtype=float)
        ok = np.isfinite(v)
        n = int(ok.sum())
        if n < 3:
            continue
        dev = v - v[ok].mean()                 # NaN sets stay NaN
        ss = float(dev[ok] @ dev[ok])
        if not ss > 0:
            continue
        z = dev / math.sqrt(ss / (n - 1))      # standardised: sum z^2 = n - 1
        prod = z[:-1] * z[1:]
        both = np.isfinite(prod)
        d = n - 1.0
        mean0, var0 = white_noise_lag1(n)
        num += float(prod[both].sum())
        den += d
        null_mean += d * mean0
        null_var += d * d * var0
        pairs += int(both.sum())
        runs += 1
    if runs == 0:
        return {"rho": math.nan, "err": math.nan, "n_pairs": 0, "n_runs": 0}
    return {"rho": num / den - null_mean / den, "err": math.sqrt(null_var) / den, "n_pairs": pairs,
            "n_runs": runs}


# ---------------------------------------------------------------------------------- the tables
def check_consecutive(sets: pd.DataFrame, run) -> None:
    """The sets of a run must be consecutive stretches of one run (analysis.steadiness.check_join on the
    table's t_start/t_end and outflow_start/outflow_end), else their concatenation means nothing."""
    from .steadiness import check_join

    s = sets.sort_values("set")
    for a, b in zip(s.iloc[:-1].itertuples(), s.iloc[1:].itertuples()):
        check_join(f"run walls={run[0]} h_o={run[1]} set {a.set}", {"time": a.t_end, "outflow": a.outflow_end},
                   f"run walls={run[0]} h_o={run[1]} set {b.set}", {"time": b.t_start, "outflow": b.outflow_start})


def check_series_reproduce_sets(series: pd.DataFrame, sets: pd.DataFrame, run) -> None:
    """The frame average of each set's per-frame series (analysis.coarse.frame_average) must be the
    set's Q, v_c and phi_c: otherwise the series is not what the set's value averages (stale files)."""
    from .coarse import frame_average

    by_set = dict(tuple(series.groupby("set")))
    for row in sets.itertuples():
        f = by_set.get(row.set, series.iloc[:0])
        if len(f) != int(row.frames):
            raise ValueError(f"run walls={run[0]} h_o={run[1]} set {row.set}: {len(f)} frames in the series, "
                             f"{row.frames} in the set: rerun coarse_grain")
        avg = frame_average(f["time"], row.t_start, f["Q"], f["v_c"], f["phi_c"], f["weight_c"])
        for q in QUANTITIES:
            a, b = avg[q], float(getattr(row, q))
            if not (math.isnan(a) and math.isnan(b)) and not abs(a - b) <= 1e-9 * max(1e-12, abs(b)):
                raise ValueError(f"run walls={run[0]} h_o={run[1]} set {row.set}: the frame average of the "
                                 f"series gives {q} = {a!r}, the set {b!r}: rerun coarse_grain")


def run_rows(series: pd.DataFrame, sets: pd.DataFrame, run) -> list[dict]:
    """One row per quantity for one chain (run = (walls, h_o_label, fill)): tau_int over its concatenated
    sets, n_eff, rho_expected, the chain's own lag-1 correlation of set means, short_sets and the note
    (NOTE_NO_TAU, NOTE_WINDOW)."""
    sets = sets.sort_values("set")
    series = series.sort_values(["set", "frame"])
    check_consecutive(sets, run)
    check_series_reproduce_sets(series, sets, run)
    dt = np.diff(series["time"].to_numpy(), prepend=float(sets["t_start"].iloc[0]))
    interval = float(np.median(dt))
    if not np.allclose(dt, interval, rtol=1e-6, atol=0.0):
        raise ValueError(f"run walls={run[0]} h_o={run[1]}: frames are not equally spaced in time "
                         f"(intervals {dt.min()!r} .. {dt.max()!r})")
    t_set = float(np.mean(sets["t_end"] - sets["t_start"]))
    frames_per_set = int(round(float(np.mean(sets["frames"]))))
    rows = []
    for q in QUANTITIES:
        it = integrated_time(series[q].to_numpy())
        tau = it.tau * interval
        means = sets[q].to_numpy(dtype=float)
        own = pooled_lag1([means])
        rho_exp = expected_set_correlation(it.acf, frames_per_set) if np.isfinite(it.tau) else math.nan
        rows.append({
            "scope": "run", "walls": run[0], "h_o_label": run[1],
            "h_o": math.nan if run[1] == "none" else float(run[1]), "fill": int(run[2]) if len(run) > 2 else 0, "quantity": q,
            "frames": it.samples, "frame_interval": interval, "tau_int": tau, "tau_int_err": it.err * interval,
            "window": it.window * interval, "window_frames": it.window, "window_ok": it.window_ok,
            "set_length": t_set, "n_eff": t_set / (2.0 * tau) if tau > 0 else math.nan,
            "rho_expected": rho_exp, "underestimate": underestimate_factor(rho_exp),
            "n_sets": len(sets), "rho_sets": own["rho"], "rho_sets_err": own["err"], "n_pairs": own["n_pairs"],
            "short_sets": bool(2.0 * tau > t_set / MIN_INDEPENDENT) if np.isfinite(tau) else False,
            "note": run_note(it) if np.isfinite(rho_exp) or not np.isfinite(it.tau) else NOTE_NO_RHO,
        })
    return rows


def run_note(it: IntegratedTime) -> str:
    """Why a run's tau_int-based decision is not the whole story ('' where it is): undefined tau_int,
    or a window that was never reached (tau_int, and so rho_expected, a lower bound)."""
    if not np.isfinite(it.tau):
        return NOTE_NO_TAU
    return "" if it.window_ok else NOTE_WINDOW


def pooled_note(notes) -> str:
    """The pooled row's note: how many runs carry each note ('' if none)."""
    notes = [n for n in notes if isinstance(n, str) and n]
    return "; ".join(f"{notes.count(n)} run(s): {n}" for n in dict.fromkeys(notes))


def independence_table(series: pd.DataFrame, sets: pd.DataFrame) -> pd.DataFrame:
    """independence.csv: a row per chain (run and fill) and quantity, then a pooled row per quantity
    (scope 'pooled', walls = h_o_label = 'all', fill empty); columns COLUMNS, docs/tables.md. Tables
    without a `fill` column (one fill) are fill 0."""
    sets, series = with_fill(sets), with_fill(series)
    rows = []
    frames = dict(tuple(series.groupby(CHAIN_KEYS, sort=False)))
    for run, s in sets.groupby(CHAIN_KEYS, sort=False):
        if run not in frames:
            raise ValueError(f"run walls={run[0]} h_o={run[1]} fill {run[2]}: no per-frame series (tables/series.csv)")
        rows += run_rows(frames[run], s, tuple(run))
    runs = pd.DataFrame(rows)
    runs["criterion_sets"] = False
    pooled_rows = []
    for q in QUANTITIES:
        groups = [g.sort_values("set")[q].to_numpy(dtype=float) for _, g in sets.groupby(CHAIN_KEYS, sort=False)]
        p = pooled_lag1(groups)
        significant = bool(p["rho"] > N_SIGMA * p["err"]) if np.isfinite(p["rho"]) else False
        mine = runs.index[runs.quantity == q]
        runs.loc[mine, "criterion_sets"] = significant
        r = runs.loc[mine]
        worst = r.loc[r["tau_int"].idxmax()] if r["tau_int"].notna().any() else r.iloc[0]
        pooled_rows.append({
            "scope": "pooled", "walls": POOLED, "h_o_label": POOLED, "h_o": math.nan, "fill": math.nan, "quantity": q,
            "frames": int(r["frames"].sum()), "frame_interval": float(r["frame_interval"].median()),
            "tau_int": worst["tau_int"], "tau_int_err": worst["tau_int_err"], "window": worst["window"],
            "window_frames": worst["window_frames"], "window_ok": bool(r["window_ok"].all()),
            "set_length": float(r["set_length"].median()), "n_eff": float(r["n_eff"].min()),
            "rho_expected": float(r["rho_expected"].max()), "underestimate": float(r["underestimate"].max()),
            "n_sets": int(r["n_sets"].sum()), "rho_sets": p["rho"], "rho_sets_err": p["err"],
            "n_pairs": p["n_pairs"], "short_sets": bool(r["short_sets"].any()), "criterion_sets": significant,
            "note": pooled_note(list(r["note"])), "pooled_rho": p["rho"],
        })
    pooled = pd.DataFrame(pooled_rows)
    table = pd.concat([runs, pooled], ignore_index=True)
    pooled_rho = dict(zip(pooled.quantity, pooled.pooled_rho))
    table["criterion_sets"] = table["criterion_sets"].astype(bool)
    table["short_sets"] = table["short_sets"].astype(bool)
    # rho_expected NaN (no tau_int) compares False: such a run rests on the pooled correlation (its note says so)
    table["correlated"] = (table["rho_expected"] > RHO_EXPECTED_MAX) | table["criterion_sets"]
    table["inflation"] = [inflation_factor(r.correlated, r.rho_expected, pooled_rho[r.quantity], r.criterion_sets)
                          for r in table.itertuples()]
    # the pooled row: the largest factor any run of that quantity needs
    for q in QUANTITIES:
        at = (table.scope == "pooled") & (table.quantity == q)
        table.loc[at, "inflation"] = table.loc[table.quantity == q, "inflation"].max()
    return table[COLUMNS]


def with_fill(table: pd.DataFrame) -> pd.DataFrame:
    """The table with its `fill` column (fill 0 where it has none: one fill)."""
    return table if "fill" in table else table.assign(fill=0)


def inflation_factor(correlated: bool, rho_expected: float, rho_pooled: float, pooled_significant: bool) -> float:
    """1 where independent; else sqrt((1 + rho) / (1 - rho)), rho the larger of the correlation the
    run's rho(t) implies and the pooled measured one where that is significant (never below 0)."""
    if not correlated:
        return 1.0
    candidates = [0.0] + [r for r in (rho_expected,) if np.isfinite(r)]
    if pooled_significant and np.isfinite(rho_pooled):
        candidates.append(rho_pooled)
    return underestimate_factor(max(candidates))


def inflation(table: pd.DataFrame, run, quantity: str | None = None) -> float:
    """The factor by which the error bars of `run` ((walls, h_o_label)) are widened: that of
    `quantity`, or the largest over Q, v_c and phi_c, and over the run's chains (1.0: the sets are
    independent)."""
    walls, h_o = run
    r = table[(table.scope == "run") & (table.walls == walls) & (table.h_o_label == str(h_o))]
    if quantity is not None:
        r = r[r.quantity == quantity]
    if r.empty:
        raise KeyError(f"no independence row for walls={walls} h_o={h_o}" + (f" {quantity}" if quantity else ""))
    return float(r["inflation"].max())


# ------------------------------------------------------------------------------------ REPORT.md
def verdict(table: pd.DataFrame) -> bool:
    """True if the sets of the config are correlated (any pooled row flagged)."""
    return bool(table.loc[table.scope == "pooled", "correlated"].any())


def markdown_section(table: pd.DataFrame, widened: bool = True, path: str = "tables/independence.csv",
                     over_fills: bool = False) -> str:
    """REPORT.md's "Are consecutive sets independent?": tau_int of each quantity (range over runs)
    against the set length, the pooled correlation, the verdict in one sentence, short sets and notes.
    `widened`: whether the claims' error bars carry the factors (they always do, workflow/scripts/claims.py
    through `widen`; False only for a report made without the claims); `over_fills`: the errors are over
    several fills' means (analysis/claims.py Data.two_level), which need no factor."""
    runs, pooled = table[table.scope == "run"], table[table.scope == "pooled"].set_index("quantity")
    has_note = lambda x: isinstance(x, str) and bool(x)  # noqa: E731  (an empty note reads back as NaN)
    rows = []
    for q in QUANTITIES:
        r, p = runs[runs.quantity == q], pooled.loc[q]
        verdict_cell = "**correlated**" if p.correlated else "independent"
        rows.append([q, f"{r.tau_int.min():.3g} .. {r.tau_int.max():.3g}", f"{p.set_length:.3g}",
                     f"{r.n_eff.min():.3g} .. {r.n_eff.max():.3g}",
                     f"{r.rho_expected.min():+.2f} .. {r.rho_expected.max():+.2f}",
                     f"{p.rho_sets:+.2f} ± {p.rho_sets_err:.2f} ({int(p.n_pairs)} pairs)",
                     verdict_cell + (" (see note)" if has_note(p.note) else ""),
                     f"{r.inflation.min():.2f} .. {r.inflation.max():.2f}"])
    header = ["quantity", "tau_int (range over runs)", "set_length", "set_length / (2 tau_int)", "expected rho of set means",
              "measured rho, pooled", "verdict", "inflation"]
    lines = ["| " + " | ".join(header) + " |", "|" + " --- |" * len(header)]
    lines += ["| " + " | ".join(map(str, row)) + " |" for row in rows]
    flagged = [q for q in QUANTITIES if pooled.loc[q, "correlated"]]
    why = []
    for q in flagged:
        p = pooled.loc[q]
        parts = ([f"rho_expected above {RHO_EXPECTED_MAX:g} in some run"] if p.rho_expected > RHO_EXPECTED_MAX else []) + \
                ([f"pooled correlation above {N_SIGMA:g} errors"] if p.criterion_sets else [])
        why.append(f"{q} ({', '.join(parts)})")
    if flagged:
        hit = runs[runs.quantity.isin(flagged)]
        sentence = (f"Consecutive sets are **correlated** for {'; '.join(why)}: the correlation of consecutive "
                    f"set means this implies is at most {hit.rho_expected.max():+.2f}, so the naive errors of those "
                    f"quantities are too small by up to x{hit.inflation.max():.2f}, "
                    + ("but the claims' and figures' error bars are over the fills' means, which hold this "
                       "correlation within each fill's chain: no factor is applied (column `inflation` gives it)."
                       if over_fills else
                       "and the claims' error bars are widened by the factor of each run and quantity (column "
                       "`inflation`; a ratio to the no-obstacle run: the larger of the two runs'); the figures and "
                       "runs.csv show the plain standard errors."
                       if widened else "and the error bars of this report were **not** widened (column `inflation` "
                       "gives the factor)."))
    else:
        sentence = (f"Consecutive sets are independent: in every run the correlation of consecutive set means "
                    f"implied by tau_int is at most {RHO_EXPECTED_MAX:g} and the pooled measured one is not "
                    "significant, so every factor is 1 and the error bars stand as they are.")
    short = [q for q in QUANTITIES if pooled.loc[q, "short_sets"]]
    if short:
        sentence += (f" Fewer than {MIN_INDEPENDENT} independent samples per set (2 tau_int > set_length / "
                     f"{MIN_INDEPENDENT}, column `short_sets`) in some run for {', '.join(short)}: the set means "
                     "are less close to normal; reported, not a reason to widen.")
    notes = [f"{q}: {pooled.loc[q, 'note']}" for q in QUANTITIES if has_note(pooled.loc[q, "note"])]
    if notes:
        sentence += " Note (column `note`): " + "; ".join(notes) + "."
    return ("## Are consecutive sets independent?\n\n"
            "Integrated autocorrelation time tau_int of the per-frame series over each run's consecutive sets "
            f"(Sokal's window, c = {SOKAL_C:g}), in time units sqrt(d/g), against the set length set_length; the lag-1 correlation of "
            "consecutive set means that it implies, and the one measured, pooled over all runs (standardised set "
            "means; minus its mean -1/n for independent sets; ± its standard deviation for independent sets). "
            f"Correlated: pooled correlation above {N_SIGMA:g} errors, or the implied correlation above "
            f"{RHO_EXPECTED_MAX:g} in the run. Method: docs/statistics.md.\n\n" + "\n".join(lines)
            + f"\n\n{sentence}\n\nTable: `{path}`.\n")


# ------------------------------------------------------------------------ widening the error bars
# which quantities' factors widen an error column (the largest of them); a column not listed: all three
RUN_SEM_QUANTITIES = {
    "Q_sem": ("Q",), "Q_profile_sem": ("Q",), "Q_ratio_sem": ("Q",), "Q_slope_sem": ("Q",),
    "v_c_sem": ("v_c",), "v_c_ratio_sem": ("v_c",),
    "phi_c_sem": ("phi_c",), "phi_c_ratio_sem": ("phi_c",), "phi_mean_sem": ("phi_c",),
}
PROFILE_SEM_QUANTITIES = {
    "v_y_sem": ("v_c",), "phi_sem": ("phi_c",),
    "flux_sem": ("v_c", "phi_c"),   # flux = phi v: the larger of its two factors
}


def column_factor(factors: dict, run, column: str, mapping: dict) -> float:
    """The factor of one error column of a run: the largest factor of the quantities it rests on
    (`mapping`; all of Q, v_c, phi_c for a column not listed, an upper bound); a *_ratio_sem column
    also the no-obstacle run's (same walls), as both runs' errors enter the ratio."""
    qs = mapping.get(column, QUANTITIES)
    own = [factors[(*run, q)] for q in qs]
    if column.endswith("_ratio_sem"):
        own += [factors.get((run[0], "none", q), 1.0) for q in qs]
    return max(own)


def widen(runs: pd.DataFrame, profiles: pd.DataFrame, table: pd.DataFrame):
    """runs.csv and profiles.csv with every standard error multiplied by the inflation factor of its run
    and quantity (RUN_SEM_QUANTITIES, PROFILE_SEM_QUANTITIES: Q's errors by Q's factor, v_c's and the
    velocity profile's by v_c's, phi_c's, phi_mean's and the solid-fraction profile's by phi_c's, the
    flux profile's by the larger of v_c's and phi_c's; the profiles take the central bin's factor, the
    only bin measured; any other *_sem column the run's largest factor). A ratio to the no-obstacle run
    (*_ratio_sem) takes the larger of the two runs' factors for its quantity: an upper bound, as both
    errors enter it. Returns (runs, profiles, factors), factors {(walls, h_o_label, quantity): factor};
    factors of 1 change nothing. A run without its independence rows is a KeyError."""
    runs, profiles = runs.copy(), profiles.copy()
    labels = profiles.h_o.map(lambda h: "none" if pd.isna(h) else f"{h:g}")
    keys = list(dict.fromkeys([(w, str(h)) for w, h in zip(runs.walls, runs.h_o_label)]
                              + list(zip(profiles.walls, labels))))
    factors = {(*k, q): inflation(table, k, q) for k in keys for q in QUANTITIES}
    for c in [c for c in runs.columns if c.endswith("_sem")]:
        runs[c] = runs[c] * [column_factor(factors, (w, str(h)), c, RUN_SEM_QUANTITIES)
                             for w, h in zip(runs.walls, runs.h_o_label)]
    for c in [c for c in profiles.columns if c.endswith("_sem")]:
        profiles[c] = profiles[c] * [column_factor(factors, k, c, PROFILE_SEM_QUANTITIES)
                                     for k in zip(profiles.walls, labels)]
    return runs, profiles, factors

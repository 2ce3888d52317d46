"""Statistics over sample sets.

Every error bar of the project is the standard error of the mean over the sample sets of a run:
sem = std(ddof=1) / sqrt(n). The sets are consecutive stretches of one steady run, each much longer
than the flow's correlation time, so they are treated as independent samples. A ratio of two runs
(e.g. Q/Q_n) carries first-order propagated errors; the runs are independent simulations.

Distributions and fits come from scipy.stats (Debian's python3-scipy). It is imported where it is
used, so that a script that needs only SEM_NOTE or ratio() (report_md.py) does not pay the second
or so that importing scipy.stats takes.
"""
from __future__ import annotations

import math

import numpy as np
import pandas as pd

SEM_NOTE = "error = standard error of the mean over the sample sets, std(ddof=1)/sqrt(n)"


def mean_sem(values) -> tuple[float, float, int]:
    """Mean, standard error of the mean (scipy.stats.sem, ddof=1) and count of the finite values;
    the sem is NaN for fewer than two values."""
    from scipy import stats

    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    n = len(v)
    if n == 0:
        return math.nan, math.nan, 0
    sem = float(stats.sem(v, ddof=1)) if n > 1 else math.nan
    return float(np.mean(v)), sem, n


def combine_sets(df: pd.DataFrame, by: list[str], columns: list[str]) -> pd.DataFrame:
    """Mean and sem of each column over the sets within each group: columns <c>, <c>_sem, n_sets."""
    rows = []
    for key, g in df.groupby(by, sort=False):
        key = key if isinstance(key, tuple) else (key,)
        row = dict(zip(by, key))
        for c in columns:
            row[c], row[f"{c}_sem"], _ = mean_sem(g[c])  # NaN sets (e.g. an empty bin) are left out
        row["n_sets"] = len(g)
        rows.append(row)
    return pd.DataFrame(rows)


def ratio(a, sa, b, sb):
    """a/b with first-order error propagation for independent a and b."""
    a, sa, b, sb = (np.asarray(x, dtype=float) for x in (a, sa, b, sb))
    r = a / b
    return r, np.abs(r) * np.sqrt((sa / a) ** 2 + (sb / b) ** 2)


def chi2_sf(chi2: float, dof: int) -> float:
    """P(X >= chi2) for X ~ chi^2(dof): scipy.stats.chi2.sf. NaN for dof <= 0."""
    if not dof > 0:
        return math.nan
    from scipy import stats

    return float(stats.chi2.sf(chi2, dof))


def two_sided_p(n_sigma: float) -> float:
    """P(|Z| >= n_sigma) for a standard normal Z (2 scipy.stats.norm.sf(n)): the false-alarm level of
    an n-sigma criterion, e.g. 0.0455 for n = 2."""
    from scipy import stats

    return float(2.0 * stats.norm.sf(n_sigma))


def chi2_difference(a, sa, b, sb) -> tuple[float, int, float]:
    """chi^2 of the difference of two profiles with independent errors: (chi2, dof, p)."""
    a, sa, b, sb = (np.asarray(x, dtype=float) for x in (a, sa, b, sb))
    var = sa**2 + sb**2
    ok = np.isfinite(a) & np.isfinite(b) & (var > 0)
    chi2 = float(np.sum((a[ok] - b[ok]) ** 2 / var[ok]))
    dof = int(np.sum(ok))
    return chi2, dof, chi2_sf(chi2, dof)


def trend_slope(values) -> tuple[float, float]:
    """Least-squares slope of the per-set values against the set index, and its standard error
    (scipy.stats.linregress). A steady run has a slope consistent with zero; the report lists it for
    every run. NaN for fewer than three values (no residual degree of freedom left)."""
    y = np.asarray(values, dtype=float)
    n = len(y)
    if n < 3:
        return math.nan, math.nan
    from scipy import stats

    fit = stats.linregress(np.arange(n, dtype=float), y)
    return float(fit.slope), float(fit.stderr)


# -- paired sign-flip test -----------------------------------------------------------------------
SIGN_FLIP_EXACT_MAX = 16     # up to this many sets, all 2^n sign patterns (65536 at 16)
SIGN_FLIP_DRAWS = 20000      # beyond: this many random patterns, fixed seed (reproducible p)


def _sum_t2(signs, d0, count, sumsq):
    """S = sum over bins of t^2 = count mean^2 / var for each row of signs (patterns x sets). Flipping
    signs leaves each bin's sum of squares as it is, so only the sums are recomputed. A bin without
    spread (var 0) has t^2 = inf if its mean is not 0, else 0."""
    mean = (signs @ d0) / count
    var = np.maximum(sumsq - count * mean**2, 0.0) / (count - 1)
    with np.errstate(divide="ignore", invalid="ignore"):
        t2 = np.where(var > 0, count * mean**2 / var, np.where(mean != 0, np.inf, 0.0))
    return t2.sum(axis=-1)


def sign_flip_test(d, exact_max: int = SIGN_FLIP_EXACT_MAX, draws: int = SIGN_FLIP_DRAWS, seed: int = 0) -> dict:
    """Are the per-set differences d (sets x bins; NaN = no value) centred on 0? A paired test whose
    null distribution needs no error model: the statistic is S = sum over bins of t_x^2, t_x = mean_k
    d_k(x) / (sd_k d_k(x) / sqrt(n_x)), and its distribution comes from flipping the sign of whole sets
    (under the null, e.g. mirror symmetry, each set's difference vector is symmetric about 0 in
    distribution; flipping a whole set keeps the correlation between its bins, which an unpaired
    chi^2 with per-bin errors ignores). Exact over all 2^n patterns for n <= exact_max, with
    p = the fraction of patterns with S >= S_obs; beyond, `draws` random patterns (fixed seed) and
    p = (1 + those with S >= S_obs) / (1 + draws). S is even in the signs (flipping all sets gives the
    same S), so an exact p is at least 2 / 2^n: 0.0625 for 5 sets, 0.00195 for 10.

    Bins with fewer than two finite values are left out. Returns S, p, bins (those in S), sets, flips
    (patterns used), exact (bool) and p_min (the smallest p the test can give); S and p are NaN when no
    bin is left."""
    d = np.asarray(d, dtype=float)
    if d.ndim == 1:
        d = d[:, None]
    if d.ndim != 2:
        raise ValueError(f"sign_flip_test: d must be sets x bins, got shape {d.shape}")
    ok = np.isfinite(d)
    count = ok.sum(axis=0)
    keep = count >= 2
    d, ok, count = d[:, keep], ok[:, keep], count[keep]
    n = d.shape[0]
    out = {"S": math.nan, "p": math.nan, "bins": int(keep.sum()), "sets": n, "flips": 0, "exact": True,
           "p_min": math.nan}
    if not out["bins"]:
        return out
    d0 = np.where(ok, d, 0.0)
    sumsq = (d0**2).sum(axis=0)
    s_obs = float(_sum_t2(np.ones(n), d0, count, sumsq))
    exact = n <= exact_max
    if exact:
        signs = 1.0 - 2.0 * ((np.arange(2**n)[:, None] >> np.arange(n)) & 1)
    else:
        signs = np.random.default_rng(seed).choice([-1.0, 1.0], size=(draws, n))
    s = _sum_t2(signs, d0, count, sumsq)
    # a pattern ties with the observed one up to rounding (the sums are added in another order)
    hits = int(np.sum(s >= s_obs * (1 - 1e-12))) if math.isfinite(s_obs) else int(np.sum(s == s_obs))
    p = hits / len(signs) if exact else (1 + hits) / (1 + draws)
    out.update(S=s_obs, p=float(p), flips=len(signs), exact=exact,
               p_min=2.0 / 2**n if exact else 1.0 / (1 + draws))
    return out

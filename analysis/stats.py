"""Statistics over sample sets.

Every error bar of the project is the standard error of a run's mean over its independent units. With
one fill those are the sample sets: sem = std(ddof=1) / sqrt(n), the sets being consecutive stretches
of one steady run, each much longer than the flow's correlation time. With several fills
(analysis/sampling.py) the sets of one fill share its packing, and the unit is the fill: the run's
value is the mean of its fills' means and sem = std(fill means, ddof=1) / sqrt(F), which holds the
fill-to-fill spread and the set-to-set scatter together (E[s^2 of fill means] = sigma_b^2 + sigma_w^2 / m:
the two-level estimate, docs/statistics.md, "Two levels: fills and sets"). A ratio of two runs (e.g.
Q/Q_n) carries first-order propagated errors as if the runs were independent.

Distributions and fits come from scipy.stats (Debian's python3-scipy). It is imported where it is
used, so that a script that needs only SEM_NOTE or ratio() (report_md.py) does not pay the second
or so that importing scipy.stats takes.
"""
from __future__ import annotations

import math

import numpy as np
import pandas as pd

SEM_NOTE = ("error = standard error of the mean over the independent units: the sample sets with one fill, "
            "std(ddof=1)/sqrt(n); the fills' means with several fills, std(ddof=1)/sqrt(F)")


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


def mean_sem_fills(values, fills) -> tuple[float, float, int]:
    """Mean, standard error and count of fills of a run whose sets came from `fills` (one label per
    value): the mean of the fills' means and std(ddof=1) of those means / sqrt(F), NaN values left
    out (a fill with none left is no fill). With one fill: mean_sem of the sets (count = 1)."""
    v = np.asarray(values, dtype=float)
    f = np.asarray(fills)
    ok = np.isfinite(v)
    labels = list(dict.fromkeys(f[ok].tolist()))
    if len(labels) < 2:
        m, sem, _ = mean_sem(v)
        return m, sem, len(labels)
    means = np.array([v[ok & (f == u)].mean() for u in labels])
    return float(means.mean()), float(means.std(ddof=1) / math.sqrt(len(means))), len(means)


def combine_sets(df: pd.DataFrame, by: list[str], columns: list[str]) -> pd.DataFrame:
    """Mean and sem of each column over the independent units within each group (the sets, or the
    fills where the table has a `fill` column with several: mean_sem_fills): columns <c>, <c>_sem,
    n_sets and n_fills."""
    rows = []
    for key, g in df.groupby(by, sort=False):
        key = key if isinstance(key, tuple) else (key,)
        row = dict(zip(by, key))
        fills = g["fill"].to_numpy() if "fill" in g else np.zeros(len(g), dtype=int)
        for c in columns:   # NaN sets (e.g. an empty bin) are left out
            row[c], row[f"{c}_sem"], _ = mean_sem_fills(g[c], fills)
        row["n_sets"] = len(g)
        row["n_fills"] = len(set(fills.tolist()))
        rows.append(row)
    return pd.DataFrame(rows)


def fill_share(values, fills) -> dict:
    """The two levels of one run's sets (one-way random effects, method of moments): with F fills of
    n_i sets each, MSB and MSW the between- and within-fill mean squares, n0 = (N - sum n_i^2 / N) / (F - 1)
    (m for equal fills): sigma_w^2 = MSW, sigma_b^2 = max(0, (MSB - MSW) / n0), the fill-to-fill share
    sigma_b^2 / (sigma_b^2 + sigma_w^2), and p = P(F(F - 1, N - F) >= MSB / MSW), the test of no
    fill-to-fill spread. NaN values are left out; everything NaN for fewer than two fills or no
    within-fill degree of freedom."""
    from scipy import stats

    v = np.asarray(values, dtype=float)
    f = np.asarray(fills)
    ok = np.isfinite(v)
    v, f = v[ok], f[ok]
    labels = list(dict.fromkeys(f.tolist()))
    out = {"fills": len(labels), "sets": len(v), "MSB": math.nan, "MSW": math.nan, "sigma_b": math.nan,
           "sigma_w": math.nan, "share": math.nan, "p": math.nan}
    n_i = np.array([np.sum(f == u) for u in labels])
    F, N = len(labels), len(v)
    if F < 2 or N - F < 1:
        return out
    means = np.array([v[f == u].mean() for u in labels])
    grand = v.mean()
    msb = float(np.sum(n_i * (means - grand) ** 2) / (F - 1))
    msw = float(sum(np.sum((v[f == u] - mu) ** 2) for u, mu in zip(labels, means)) / (N - F))
    n0 = (N - np.sum(n_i**2) / N) / (F - 1)
    sb2 = max(0.0, (msb - msw) / n0)
    total = sb2 + msw
    out.update(MSB=msb, MSW=msw, sigma_b=math.sqrt(sb2), sigma_w=math.sqrt(msw),
               share=sb2 / total if total > 0 else math.nan,
               p=float(stats.f.sf(msb / msw, F - 1, N - F)) if msw > 0 else math.nan)
    return out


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


def trend_slope(values, chains=None) -> tuple[float, float]:
    """Least-squares slope of the per-set values against the set index, and its standard error
    (scipy.stats.linregress). A steady run has a slope consistent with zero; the report lists it for
    every run. NaN for fewer than three values (no residual degree of freedom left).

    chains: the fill of each value (in set order) where the run has several chains of consecutive
    sets: one slope against the index within its chain, each chain with its own intercept (the
    pooled within-chain regression; a fill's offset is no drift). NaN without a residual degree of
    freedom (N - chains - 1 < 1)."""
    y = np.asarray(values, dtype=float)
    n = len(y)
    labels = list(dict.fromkeys(np.asarray(chains).tolist())) if chains is not None else [0]
    if len(labels) < 2:
        if n < 3:
            return math.nan, math.nan
        from scipy import stats

        fit = stats.linregress(np.arange(n, dtype=float), y)
        return float(fit.slope), float(fit.stderr)
    c = np.asarray(chains)
    xs, ys = [], []
    for u in labels:
        yi = y[c == u]
        xi = np.arange(len(yi), dtype=float)
        xs.append(xi - xi.mean())
        ys.append(yi - yi.mean())
    x, yc = np.concatenate(xs), np.concatenate(ys)
    sxx = float(x @ x)
    dof = n - len(labels) - 1
    if dof < 1 or not sxx > 0:
        return math.nan, math.nan
    slope = float(x @ yc) / sxx
    resid = yc - slope * x
    return slope, math.sqrt(float(resid @ resid) / dof / sxx)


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


def sign_flip_test(d, exact_max: int = SIGN_FLIP_EXACT_MAX, draws: int = SIGN_FLIP_DRAWS, seed: int = 0,
                   groups=None) -> dict:
    """Are the per-set differences d (sets x bins; NaN = no value) centred on 0? A paired test whose
    null distribution needs no error model: the statistic is S = sum over bins of t_x^2, t_x = mean_k
    d_k(x) / (sd_k d_k(x) / sqrt(n_x)), and its distribution comes from flipping the sign of whole sets
    (under the null, e.g. mirror symmetry, each set's difference vector is symmetric about 0 in
    distribution; flipping a whole set keeps the correlation between its bins, which an unpaired
    chi^2 with per-bin errors ignores). Exact over all 2^n patterns for n <= exact_max, with
    p = the fraction of patterns with S >= S_obs; beyond, `draws` random patterns (fixed seed) and
    p = (1 + those with S >= S_obs) / (1 + draws). S is even in the signs (flipping all sets gives the
    same S), so an exact p is at least 2 / 2^n: 0.0625 for 5 sets, 0.00195 for 10.

    groups: a label per set (its fill): the signs are flipped group by group, the sets of a group
    together (sets of one fill share its packing: only the fill's difference vector is symmetric in
    distribution under the null); exact over 2^groups patterns, p_min = 2 / 2^groups.

    Bins with fewer than two finite values are left out. Returns S, p, bins (those in S), sets, flips
    (patterns used), exact (bool), units (the flipped units: sets or groups) and p_min (the smallest p
    the test can give); S and p are NaN when no bin is left."""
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
           "units": n if groups is None else len(set(np.asarray(groups).tolist())), "p_min": math.nan}
    if not out["bins"]:
        return out
    d0 = np.where(ok, d, 0.0)
    sumsq = (d0**2).sum(axis=0)
    s_obs = float(_sum_t2(np.ones(n), d0, count, sumsq))
    if groups is None:
        unit_of = np.arange(n)
    else:
        labels = np.asarray(groups)
        if len(labels) != n:
            raise ValueError(f"sign_flip_test: {len(labels)} group labels for {n} sets")
        unit_of = np.unique(labels, return_inverse=True)[1]
    u = int(unit_of.max()) + 1
    out["units"] = u
    exact = u <= exact_max
    if exact:
        unit_signs = 1.0 - 2.0 * ((np.arange(2**u)[:, None] >> np.arange(u)) & 1)
    else:
        unit_signs = np.random.default_rng(seed).choice([-1.0, 1.0], size=(draws, u))
    signs = unit_signs[:, unit_of]
    s = _sum_t2(signs, d0, count, sumsq)
    # a pattern ties with the observed one up to rounding (the sums are added in another order)
    hits = int(np.sum(s >= s_obs * (1 - 1e-12))) if math.isfinite(s_obs) else int(np.sum(s == s_obs))
    p = hits / len(signs) if exact else (1 + hits) / (1 + draws)
    out.update(S=s_obs, p=float(p), flips=len(signs), exact=exact,
               p_min=2.0 / 2**u if exact else 1.0 / (1 + draws))
    return out

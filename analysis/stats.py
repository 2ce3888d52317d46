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

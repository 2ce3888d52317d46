"""Estimates, intervals and verdicts for the claims (docs/statistics.md, "How a claim is decided").

Every tested quantity theta is a function of the set means of one or more runs (Q of a run, Q/Q_n of two,
a profile distance of two, a mean over placements of many). The independent units are the sample sets of
each run; the runs are independent simulations. So one estimator serves every test:

- the value: the plug-in f(set means), bias-corrected by the jackknife (for a mean it changes nothing;
  for a squared distance such as (a - b)^2 it is exactly (a - b)^2 - s_a^2/n_a - s_b^2/n_b, the unbiased
  estimate that noise does not inflate);
- its variance: the multi-sample delete-one-set jackknife, run by run (deleting set i of a run from every
  quantity of that run at once, so quantities of one run keep their covariance, and a shared denominator
  such as Q_n enters every ratio through the same deleted sets);
- its degrees of freedom: Welch-Satterthwaite over the runs' jackknife contributions (exactly Welch's for a
  difference of two means, n - 1 for one run).

With several fills (analysis/sampling.py) the sets of one fill share its packing, and so do the runs of one
system, which all carve their obstacle into the same fills: the independent unit is then a system's fill.
The grouped jackknife (`groups`) deletes one fill at a time, all its sets in every run of its system at
once, so runs of one fill keep their covariance (a fill that raises Q and Q_n alike cancels in Q/Q_n);
each system is a stratum, its variance (G - 1)/G sum (theta_(g) - mean)^2 over its G fills, the degrees of
freedom Satterthwaite's over the systems with G - 1 each. For a run's mean this is the two-level estimate
s^2(fill means) / G (docs/statistics.md, "Two levels: fills and sets").

A criterion is a region of theta ("holds" means theta inside it). The rule is the same both ways: holds
when the whole interval lies inside the region, fails when it lies wholly outside, not resolved otherwise.
With one-sided p-values against each edge (Student's t), holds at level a is max over edges of p_holds < a,
fails is min over edges of p_fails < a: the (1 - 2a) two-sided t interval inside or outside. The family of
all the claims' tests is controlled by Holm's step-down over each test's decisive p = min(p_holds, p_fails),
so the chance of any wrong verdict is at most the family's alpha.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Mapping

import numpy as np

YES, NO, UNRESOLVED = "yes", "no", "unresolved"


@dataclass(frozen=True)
class Estimate:
    """theta: bias-corrected value, its standard error, Satterthwaite degrees of freedom, the plug-in
    value f(means) and the number of runs it reads."""

    value: float
    se: float
    dof: float
    plain: float
    runs: int = 0

    @property
    def ok(self) -> bool:
        return math.isfinite(self.value) and math.isfinite(self.se) and self.se > 0 and self.dof > 0


NO_ESTIMATE = Estimate(math.nan, math.nan, math.nan, math.nan, 0)


def _loo_means(v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The mean over sets (axis 0, NaN = no value) and the n delete-one means, (n, ...): (sum - v_i) /
    (count - 1 where v_i has a value); NaN where no set is left."""
    ok = np.isfinite(v)
    x = np.where(ok, v, 0.0)
    total, count = x.sum(axis=0), ok.sum(axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = np.where(count > 0, total / np.maximum(count, 1), np.nan)
        loo_count = count[None] - ok
        loo = np.where(loo_count > 0, (total[None] - x) / np.maximum(loo_count, 1), np.nan)
    return mean, loo


def jackknife(f: Callable[[dict], float], samples: Mapping, inflation: Mapping | None = None,
              bias_correct: bool = True, groups: Mapping | None = None) -> Estimate:
    """theta = f(means) over the runs' sets. samples: {run: {quantity: array (sets x ...)}}, all quantities
    of a run with the same sets in the same order (NaN = no value in that set: a set lacking a scalar
    quantity (1-D) is left out of the run, a profile bin's NaN is the caller's to mask); f takes {run:
    {quantity: mean}}. inflation: {run: factor f} multiplying that run's standard-error contribution and
    its noise (the bias correction) by f^2 in variance (consecutive sets found correlated,
    analysis/independence.py; 1 elsewhere). Runs with fewer than two sets give no estimate.

    groups: {run: labels, one (stratum, unit) per set} for the grouped jackknife over units shared
    across runs (a system's fills: see the module's text); inflation is then not used (a unit's mean
    holds its sets' correlation). A stratum with fewer than two units gives no estimate."""
    samples = {r: {q: np.asarray(v, dtype=float) for q, v in qs.items()} for r, qs in samples.items()}
    if not samples:
        return NO_ESTIMATE
    sets = {}
    for r, qs in samples.items():
        counts = {len(v) for v in qs.values()}
        if len(counts) != 1:
            raise ValueError(f"jackknife: run {r} has quantities with different numbers of sets {sorted(counts)}")
        # a set without a scalar value (v_c of a set whose central bin stayed empty) is no set of this
        # estimate: it is left out of every quantity of the run, and n counts the sets left
        scalars = [v for v in qs.values() if v.ndim == 1]
        keep = np.all([np.isfinite(v) for v in scalars], axis=0) if scalars else np.ones(counts.pop(), dtype=bool)
        if not keep.all():
            samples[r] = {q: v[keep] for q, v in qs.items()}
        if groups is not None:
            labels = list(groups[r])
            if len(labels) != len(keep):
                raise ValueError(f"jackknife: run {r} has {len(keep)} sets and {len(labels)} group labels")
            groups = {**groups, r: [u for u, k in zip(labels, keep) if k]}
        sets[r] = int(keep.sum())
    if groups is not None:
        return _grouped(f, samples, groups, bias_correct)
    if min(sets.values()) < 2:
        return NO_ESTIMATE
    split = {r: {q: _loo_means(v) for q, v in qs.items()} for r, qs in samples.items()}
    means = {r: {q: mv[0] for q, mv in qs.items()} for r, qs in split.items()}
    plain = float(f(means))
    if not math.isfinite(plain):
        return Estimate(math.nan, math.nan, math.nan, plain, len(samples))
    var, dof_den, bias = 0.0, 0.0, 0.0
    for r, qs in split.items():
        n = sets[r]
        loo = np.empty(n)
        for i in range(n):
            loo[i] = f({**means, r: {q: mv[1][i] for q, mv in qs.items()}})
        if not np.all(np.isfinite(loo)):
            return Estimate(math.nan, math.nan, math.nan, plain, len(samples))
        # correlated consecutive sets: the mean's variance is f^2 times the jackknife's, and so is the
        # noise a squared quantity gains (the bias), which the correction must remove in full
        f2 = float((inflation or {}).get(r, 1.0)) ** 2
        v_r = f2 * (n - 1) / n * float(np.sum((loo - loo.mean()) ** 2))
        var += v_r
        # correlated sets hold fewer independent values: n / f^2 of them for the degrees of freedom
        dof_den += v_r**2 / max(n / f2 - 1, 1.0)
        bias += f2 * (n - 1) * (loo.mean() - plain)
    value = plain - bias if bias_correct else plain
    se = math.sqrt(var)
    dof = var**2 / dof_den if dof_den > 0 else math.nan
    return Estimate(float(value), se, float(dof), plain, len(samples))


def _grouped(f, samples, groups, bias_correct) -> Estimate:
    """The grouped jackknife of jackknife(groups=...): samples already without the sets that lack a
    scalar, groups {run: [(stratum, unit), ...]} aligned with them."""
    units = {}
    for r in samples:
        for u in groups[r]:
            units.setdefault(u[0], set()).add(u)
    if not units or min(len(v) for v in units.values()) < 2:
        return NO_ESTIMATE

    def means_without(unit):
        """{run: {quantity: mean}} over the sets not in `unit` (every set where unit is None)."""
        out = {}
        for r, qs in samples.items():
            keep = np.array([u != unit for u in groups[r]], dtype=bool)
            if not keep.any():
                return None
            out[r] = {}
            for q, v in qs.items():
                sub = v[keep]
                ok = np.isfinite(sub)
                with np.errstate(invalid="ignore", divide="ignore"):
                    out[r][q] = np.where(ok.sum(axis=0) > 0, np.where(ok, sub, 0.0).sum(axis=0)
                                         / np.maximum(ok.sum(axis=0), 1), np.nan)
        return out

    plain = float(f(means_without(None)))
    runs = len(samples)
    if not math.isfinite(plain):
        return Estimate(math.nan, math.nan, math.nan, plain, runs)
    var, dof_den, bias = 0.0, 0.0, 0.0
    for stratum, us in units.items():
        loo = []
        for u in sorted(us, key=str):
            m = means_without(u)
            loo.append(f(m) if m is not None else math.nan)
        loo = np.asarray(loo, dtype=float)
        if not np.all(np.isfinite(loo)):
            return Estimate(math.nan, math.nan, math.nan, plain, runs)
        g = len(loo)
        v_s = (g - 1) / g * float(np.sum((loo - loo.mean()) ** 2))
        var += v_s
        dof_den += v_s**2 / (g - 1)
        bias += (g - 1) * (loo.mean() - plain)
    value = plain - bias if bias_correct else plain
    dof = var**2 / dof_den if dof_den > 0 else math.nan
    return Estimate(float(value), math.sqrt(var), float(dof), plain, runs)


# -- criteria and verdicts -----------------------------------------------------------------------
@dataclass(frozen=True)
class Region:
    """Where theta must lie for the criterion to hold: lower < theta < upper (either edge may be
    infinite)."""

    lower: float = -math.inf
    upper: float = math.inf

    @property
    def edges(self) -> list[tuple[float, int]]:
        """(edge, side): side +1 where the region lies above the edge, -1 where below."""
        out = []
        if math.isfinite(self.lower):
            out.append((self.lower, +1))
        if math.isfinite(self.upper):
            out.append((self.upper, -1))
        return out


def p_values(est: Estimate, region: Region) -> tuple[float, float]:
    """(p_holds, p_fails): one-sided Student-t p-values that theta is inside the region (the largest over
    its edges: every edge must be cleared) and outside it (the smallest over its edges: one edge suffices).
    NaN without an estimate."""
    if not est.ok or not region.edges:
        return math.nan, math.nan
    from scipy import stats

    p_in, p_out = [], []
    for edge, side in region.edges:
        t = side * (est.value - edge) / est.se     # > 0 where the estimate is on the region's side
        p_in.append(float(stats.t.sf(t, est.dof)))
        p_out.append(float(stats.t.cdf(t, est.dof)))
    return max(p_in), min(p_out)


def decide(p_holds: float, p_fails: float, level: float) -> str:
    """The symmetric rule at one-sided level `level`: yes if p_holds < level, no if p_fails < level."""
    if math.isfinite(p_holds) and p_holds < level:
        return YES
    if math.isfinite(p_fails) and p_fails < level:
        return NO
    return UNRESOLVED


def interval(est: Estimate, level: float) -> tuple[float, float]:
    """The two-sided (1 - 2 level) Student-t interval: value -/+ t_{1-level, dof} se."""
    if not est.ok or not 0 < level < 0.5:
        return math.nan, math.nan
    from scipy import stats

    h = float(stats.t.isf(level, est.dof)) * est.se
    return est.value - h, est.value + h


def holm_order(p: list[float]) -> list[int]:
    """The indices of p in Holm's order: ascending, NaN (no data) last."""
    return sorted(range(len(p)), key=lambda i: (not math.isfinite(p[i]), p[i] if math.isfinite(p[i]) else 0.0))


def holm_levels(p: list[float], alpha: float) -> tuple[list[float], list[bool]]:
    """Holm's step-down over a family of tests with decisive p-values p (NaN: no data, last): the level
    each test is decided at and whether it may resolve. Rank j (0-based, ascending p) gets alpha / (m - j);
    the first rank whose p misses its level stops the procedure, and it and every later rank are decided
    at that stopping level (at which none of them resolves)."""
    m = len(p)
    order = holm_order(p)
    levels, passes = [math.nan] * m, [False] * m
    stop = m
    for j, i in enumerate(order):
        if not (math.isfinite(p[i]) and p[i] < alpha / (m - j)):
            stop = j
            break
    for j, i in enumerate(order):
        levels[i] = alpha / (m - min(j, stop))
        passes[i] = j < stop
    return levels, passes


# -- exact tests of "any difference" for profiles ------------------------------------------------
def permutation_test(a, b, draws: int = 4999, seed: int = 0) -> dict:
    """Do two independent runs' per-set profiles (a: sets_a x bins, b: sets_b x bins; NaN = no value)
    have the same mean profile? The statistic S = sum over bins of Welch's t^2; its null distribution from
    relabelling whole sets between the two runs (which keeps the correlation between the bins of a set):
    exact over every split where there are at most `draws` of them, else `draws` random splits (fixed
    seed), p = (1 + splits with S >= S_obs) / (1 + draws). Returns S, p, bins, splits, exact."""
    from itertools import combinations

    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    both = np.vstack([a, b])
    ok = np.isfinite(both)
    keep = (np.isfinite(a).sum(axis=0) >= 2) & (np.isfinite(b).sum(axis=0) >= 2)
    both, ok = both[:, keep], ok[:, keep]
    na, n = len(a), len(a) + len(b)
    out = {"S": math.nan, "p": math.nan, "bins": int(keep.sum()), "splits": 0, "exact": True}
    if not out["bins"]:
        return out
    x0 = np.where(ok, both, 0.0)

    def stat(masks):   # masks: splits x n, True = first group
        res = []
        for g in (masks, ~masks):
            w = g[:, :, None] & ok[None]
            c = w.sum(axis=1)
            s1 = np.einsum("kn,nb->kb", g.astype(float), x0)
            s2 = np.einsum("kn,nb->kb", g.astype(float), x0**2)
            with np.errstate(invalid="ignore", divide="ignore"):
                m = s1 / c
                v = (s2 - c * m**2) / (c - 1)
            res.append((m, v / c))
        (m1, e1), (m2, e2) = res
        with np.errstate(invalid="ignore", divide="ignore"):
            t2 = (m1 - m2) ** 2 / (e1 + e2)
        return np.nansum(np.where(np.isfinite(t2), t2, np.nan), axis=1)

    first = np.zeros((1, n), dtype=bool)
    first[0, :na] = True
    s_obs = float(stat(first)[0])
    total = math.comb(n, na)
    if total <= draws:
        masks = np.zeros((total, n), dtype=bool)
        for k, idx in enumerate(combinations(range(n), na)):
            masks[k, list(idx)] = True
        s = stat(masks)
        p = float(np.mean(s >= s_obs * (1 - 1e-12)))
        out.update(S=s_obs, p=p, splits=total, exact=True)
    else:
        rng = np.random.default_rng(seed)
        masks = np.argsort(rng.random((draws, n)), axis=1) < na
        s = stat(masks)
        p = float((1 + np.sum(s >= s_obs * (1 - 1e-12))) / (1 + draws))
        out.update(S=s_obs, p=p, splits=draws, exact=False)
    return out

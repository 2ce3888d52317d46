"""The symmetry finding (issue 11, docs/statistics.md "The symmetry finding"): the set-up's two former
asymmetries in numbers, a known-answer Monte Carlo of the old and the new symmetry test, and the
report's section.

The silo is mirror-symmetric about x = 0 by design, so claim 5's "exit velocity profiles are
symmetric" must hold up to noise unless something named breaks the symmetry. Two things did, in the
set-up (fixed in the solver): the obstacle's bumps were laid from angle 0, which with an odd count (the
paper's obstacle: 101 per ring) puts the mirror image of every bump onto a gap, and the fill lattice's
rows started at the left wall. The sizes are computed, not typed in: the bumps' from the bumps the solver
laid (a sample set's particles/obstacle; the old layout is the same ring turned a quarter turn back), the
lattice's from its two row rules restated below (the solver's own layouts are tested in
tests/cpp/test_physics.cpp).

The old symmetry test compared v_y(x) with v_y(-x) of the same run as if they were independent
profiles, with per-bin standard errors from a few sets taken as exact, in a chi^2. Both are wrong:
v(x) and v(-x) come from the same sets (a set-wide fluctuation moves both), and a standard error from
5 sets is itself uncertain by about 35 %. The Monte Carlo measures what that does to the false-alarm
rate on exactly symmetric synthetic profiles; the new test (analysis.stats.sign_flip_test of the
per-set differences) is exact by construction.
"""
from __future__ import annotations

import math

import numpy as np
import pandas as pd

from .stats import sign_flip_test, two_sided_p


# -- the set-up's asymmetries --------------------------------------------------------------------
def bump_ring(position) -> np.ndarray:
    """The bumps of one layer (the lowest z; every layer is the same outline), x and y, count x 2, from
    the bumps the solver laid (position [M, 3]: a sample set's particles/obstacle)."""
    p = np.asarray(position, dtype=float).reshape(-1, 3)
    if len(p) == 0:
        raise ValueError("no obstacle bumps")
    return p[np.isclose(p[:, 2], p[:, 2].min(), rtol=0, atol=1e-9), :2]


def circle_bumps(position) -> dict:
    """A circle's bumps in the set-up's terms: per ring (one layer), the ring's radius and centre, the
    mirror offset (about x = 0) of the ring as laid now (from the lowest point round) and as laid before
    commit c136505 (from angle 0: the same ring turned a quarter turn back about its centre)."""
    xy = bump_ring(position)
    centre = xy.mean(axis=0)   # equally spaced on a circle: the mean is the centre
    rel = xy - centre
    before = centre + np.column_stack([-rel[:, 1], rel[:, 0]])   # angle a -> a + pi/2: the lowest bump to angle 0
    return {"bumps": len(xy), "ring": float(np.hypot(rel[:, 0], rel[:, 1]).mean()), "centre": centre,
            "bump_offset_new": mirror_offset(xy), "bump_offset_old": mirror_offset(before)}


def mirror_offsets(points) -> np.ndarray:
    """For each point (x, y; or x alone) the distance from its mirror image (-x, y) to the nearest
    point: all 0 for a layout that is mirror-symmetric about x = 0."""
    p = np.asarray(points, dtype=float)
    if p.ndim == 1:
        p = np.column_stack([p, np.zeros_like(p)])
    m = p * np.array([-1.0, 1.0])
    return np.sqrt(((m[:, None, :] - p[None, :, :]) ** 2).sum(axis=-1)).min(axis=1)


def mirror_offset(points) -> float:
    """The largest of mirror_offsets: 0 for a mirror-symmetric layout."""
    return float(mirror_offsets(points).max())


def lattice_row(width: float, spacing: float, odd: bool, centred: bool = True) -> np.ndarray:
    """The x of one fill-lattice row (stages.cpp lattice_sites, no obstacle): sites s apart, odd rows
    shifted by s/2, at least s/2 from the side walls; centred on x = 0 (now: x = j s + shift) or from
    the left wall (before commit c136505: x = -W/2 + s/2 + shift, + s, ...)."""
    hw, s, shift = 0.5 * width, spacing, 0.5 * spacing * odd
    if centred:
        half = math.floor((hw - 0.5 * s - shift) / s + 1e-9)
        x = np.arange(-half - (shift > 0), half + 1) * s + shift
        return x[np.abs(x) <= hw - 0.5 * s]
    x = -hw + 0.5 * s + shift + s * np.arange(int((width - s - shift) / s + 1e-9) + 1)
    return x[x <= hw - 0.5 * s]


def setup_asymmetries(width=50.0, diameter_max=1.1, bumps=None, shape="circle", rotation=0.0) -> dict:
    """The old set-up's asymmetries for a silo of this width and largest grain, in d: the fill lattice's
    spacing (1.02 d_max, as stages.cpp), the mirror offset of its sites (the largest, at the walls, and
    the median, inside), the mean x of its even and odd rows (old and new) and the empty width the old
    rows left at each wall beyond the s/2 every row keeps (rows [even, odd]); and, for a circle's bumps
    as the solver laid them (position [M, 3]), circle_bumps' numbers (the old layout was an unrotated
    circle's only: other shapes, a rotated circle, or no bumps, give none)."""
    s = 1.02 * diameter_max
    rows = {c: [lattice_row(width, s, odd, c) for odd in (False, True)] for c in (False, True)}
    hw = 0.5 * width
    ring = circle_bumps(bumps) if bumps is not None and len(bumps) and shape == "circle" and rotation == 0 else {}
    return {
        **ring,
        "spacing": s,
        "lattice_offset_old": max(mirror_offset(r) for r in rows[False]),
        "lattice_offset_old_median": float(np.median(np.concatenate([mirror_offsets(r) for r in rows[False]]))),
        "lattice_offset_new": max(mirror_offset(r) for r in rows[True]),
        "row_mean_old": [float(r.mean()) for r in rows[False]],
        "row_mean_new": [float(r.mean()) for r in rows[True]],
        "right_gap_old": [float(hw - 0.5 * s - r.max()) for r in rows[False]],
        "left_gap_old": [float(r.min() + hw - 0.5 * s) for r in rows[False]],
    }


def fixes_line(**scene) -> str:
    """One line on the set-up fixes, with their sizes for this silo (setup_asymmetries' arguments: the
    bumps' from the bumps given, said to be skipped for a shape other than the circle or no bumps)."""
    a = setup_asymmetries(**scene)
    shape = scene.get("shape", "circle")
    if "bumps" in a:
        bumps = (f"the obstacle's {a['bumps']} bumps per ring are laid from its lowest point (laid from angle 0, "
                 f"every bump's mirror image fell {a['bump_offset_old']:.3f} d from the nearest bump"
                 + (", half way between two" if a['bumps'] % 2 else "") + f"; now {a['bump_offset_new']:.3f} d, "
                 "from the bumps of this run's sample set)")
    elif scene.get("bumps") is not None and len(scene["bumps"]) and shape != "circle":
        bumps = (f"the obstacle's bumps: no number here, the old layout (from angle 0) was the circle's and this "
                 f"obstacle is a {shape}")
    elif scene.get("bumps") is not None and len(scene["bumps"]):
        bumps = (f"the obstacle's bumps: no number here, the old layout (from angle 0) was the unrotated circle's "
                 f"and this one is turned by {scene.get('rotation', 0.0):g} degrees")
    else:
        bumps = "the obstacle's bumps: no number here, no sample set with an obstacle was given"
    return (f"Set-up made mirror-symmetric (commit c136505): {bumps}; and the fill "
            f"lattice's rows are centred on x = 0 (started at the left wall, a site's mirror image fell "
            f"{a['lattice_offset_old_median']:.3f} d from the nearest site, {a['lattice_offset_old']:.3f} d "
            f"at the walls, and the rows' mean x was {a['row_mean_old'][0]:+.3f} d and "
            f"{a['row_mean_old'][1]:+.3f} d, lattice spacing {a['spacing']:.3f} d).")


# -- Monte Carlo of the old and the new test -----------------------------------------------------
def bin_positions(bins: int) -> np.ndarray:
    """bins (odd) positions on [-1, 1], one at 0, exact mirror images of each other."""
    if bins < 3 or bins % 2 == 0:
        raise ValueError(f"bins must be odd and at least 3 (one bin at x = 0), got {bins}")
    h = bins // 2
    return np.arange(-h, h + 1) / h


def synthetic_sets(rng, trials: int, sets: int, x, rho: float = 0.0, noise: float = 0.05,
                   tilt: float = 0.0) -> np.ndarray:
    """Synthetic per-set exit profiles, trials x sets x bins: a smooth symmetric shape -(1 - 0.8 x^2)
    (amplitude 1), plus a tilt * x (0: exactly symmetric), plus noise of standard deviation `noise` per
    bin and set, of which a share rho is a fluctuation common to all bins of the set (a set-wide
    rise or fall of the flow) and 1 - rho independent per bin. rho is the correlation of two bins of
    one set, e.g. of v(x) and v(-x)."""
    if not 0 <= rho < 1:
        raise ValueError(f"rho must be in [0, 1), got {rho}")
    x = np.asarray(x, dtype=float)
    shape = -(1 - 0.8 * x**2) + tilt * x
    common = rng.standard_normal((trials, sets, 1)) * noise * math.sqrt(rho)
    own = rng.standard_normal((trials, sets, len(x))) * noise * math.sqrt(1 - rho)
    return shape + common + own


def unpaired_p(v_sets, x, true_sem: float | None = None) -> np.ndarray:
    """The old test's p for each trial (v_sets: trials x sets x bins): the chi^2 of v(x) - v(-x) over
    the bins x > 0 with the per-bin sems of the mean profiles added in quadrature, as if v(x) and v(-x)
    were independent, against chi^2(bins) (claims.profile_comparison; tested to agree). true_sem: use
    this sem instead of the estimated ones (the oracle: with independent bins the test is then exact)."""
    from scipy import stats

    v, x = np.asarray(v_sets, dtype=float), np.asarray(x, dtype=float)
    pos = np.flatnonzero(x > 0)
    mirror = np.array([int(np.argmin(np.abs(x + x[i]))) for i in pos])
    mean = v.mean(axis=1)
    sem = v.std(axis=1, ddof=1) / math.sqrt(v.shape[1]) if true_sem is None else np.full_like(mean, true_sem)
    chi2 = ((mean[:, pos] - mean[:, mirror]) ** 2 / (sem[:, pos] ** 2 + sem[:, mirror] ** 2)).sum(axis=1)
    return stats.chi2.sf(chi2, len(pos))


def paired_p(v_sets, x) -> np.ndarray:
    """The new test's p for each trial: the sign-flip test of d_k(x) = v_k(x) - v_k(-x), x > 0."""
    v, x = np.asarray(v_sets, dtype=float), np.asarray(x, dtype=float)
    pos = np.flatnonzero(x > 0)
    mirror = np.array([int(np.argmin(np.abs(x + x[i]))) for i in pos])
    return np.array([sign_flip_test(t[:, pos] - t[:, mirror])["p"] for t in v])


def default_threshold(n_sigma: float = 2.0, m: int = 12) -> float:
    """alpha / m: the two-sided n-sigma level over the m symmetry tests of claim 5 (the default config:
    2 systems x 6 runs), 0.0038 at n = 2."""
    return two_sided_p(n_sigma) / m


def false_alarm_rates(sets: int, bins: int = 11, rho: float = 0.0, trials: int = 20000, seed: int = 0,
                      threshold: float | None = None, paired: bool = True, tilt: float = 0.0,
                      noise: float = 0.05) -> dict:
    """How often each test says "asymmetric" (p < threshold) on synthetic_sets: with tilt = 0 (exactly
    symmetric) its false-alarm rate, to compare with threshold; with a tilt, its power. Returns sets,
    bins, rho, trials, threshold, old (the unpaired chi^2's rate), old_se (its binomial standard error),
    and, if paired, new and new_se (the sign-flip test's). Fixed seed: the same numbers every call."""
    threshold = default_threshold() if threshold is None else threshold
    x = bin_positions(bins)
    v = synthetic_sets(np.random.default_rng(seed), trials, sets, x, rho=rho, noise=noise, tilt=tilt)
    out = {"sets": sets, "bins": bins, "rho": rho, "trials": trials, "threshold": threshold}

    def rate(p):
        r = float(np.mean(p < threshold))
        return r, math.sqrt(max(r * (1 - r), 1.0 / trials) / trials)

    out["old"], out["old_se"] = rate(unpaired_p(v, x))
    if paired:
        out["new"], out["new_se"] = rate(paired_p(v, x))
    return out


def mirror_correlation(profiles_sets: pd.DataFrame, col: str = "v_y") -> tuple[float, int]:
    """The measured correlation over the sets of a bin x > 0 and its mirror bin -x in the same run
    (rho of synthetic_sets), the mean of Pearson's r over every run and bin pair with at least three
    sets where both have a value; and the number of pairs. (nan, 0) when there is none."""
    rs = []
    for _, g in profiles_sets.groupby(["walls", "h_o_label"], sort=False):
        t = g.pivot(index="set", columns="x_over_R", values=col).sort_index(axis=1)
        x = t.columns.to_numpy(dtype=float)
        for i in np.flatnonzero(x > 1e-9 * np.max(np.abs(x))):
            j = int(np.argmin(np.abs(x + x[i])))
            if abs(x[i] + x[j]) > 1e-9 * np.max(np.abs(x)):
                continue
            a, b = t.iloc[:, i].to_numpy(), t.iloc[:, j].to_numpy()
            ok = np.isfinite(a) & np.isfinite(b)
            if ok.sum() >= 3 and np.std(a[ok]) > 0 and np.std(b[ok]) > 0:
                rs.append(float(np.corrcoef(a[ok], b[ok])[0, 1]))
    return (float(np.mean(rs)), len(rs)) if rs else (math.nan, 0)


# -- the report's section ------------------------------------------------------------------------
def run_asymmetries(profiles_sets: pd.DataFrame) -> pd.DataFrame:
    """Per run (walls, h_o_label) from the per-set profiles: the asymmetry D of v_y(x) against v_y(-x)
    over the mirror pairs where every set has both, as the noise inflates it (plain: the old estimate)
    and bias-corrected (the jackknife's, analysis/claims.py), the exact sign-flip p of the per-set
    differences, and the old unpaired test's p (unpaired_p: for comparison). With several fills (the
    `fill` column) the jackknife and the sign flips are over the fills, as the claims' (analysis/claims.py)."""
    from .claims import asymmetry2, complete_mirror_pairs, distance_pair

    rows = []
    for (w, h), g in profiles_sets.groupby(["walls", "h_o_label"], sort=False):
        t = g.pivot(index="set", columns="x_over_R", values="v_y").sort_index(axis=1)
        x, v = t.columns.to_numpy(dtype=float), t.to_numpy(dtype=float)
        i, j = complete_mirror_pairs(x, v)
        if not len(i) or len(v) < 2:
            continue
        fills = (g.groupby("set")["fill"].first().reindex(t.index).to_numpy() if "fill" in g else np.zeros(len(v)))
        by_fill = len(set(fills.tolist())) > 1
        groups = {0: [(0, int(f)) for f in fills]} if by_fill else None
        e, _ = distance_pair(asymmetry2([(0, i, j)]), {0: {"v_y": v}}, groups=groups)
        keep = sorted(set(i) | set(j) | set(np.flatnonzero(np.abs(x) <= 1e-9 * np.max(np.abs(x)))))
        rows.append({"walls": w, "h_o_label": h, "pairs": len(i), "sets": len(v),
                     "D_plain": math.sqrt(max(e.plain, 0.0)), "D": math.sqrt(max(e.value, 0.0)),
                     "p_sign_flip": sign_flip_test(v[:, i] - v[:, j], groups=fills if by_fill else None)["p"],
                     "fills": len(set(fills.tolist())),
                     "p_old": float(unpaired_p(v[None][:, :, keep], x[keep])[0])})
    return pd.DataFrame(rows)


def _num(v, fmt):
    return format(v, fmt) if isinstance(v, (int, float, np.floating, np.integer)) and np.isfinite(v) else "–"


def symmetry_section(claims_tests: pd.DataFrame, profiles_sets: pd.DataFrame, sets: int, rho: float | None = None,
                     scene: dict | None = None, tolerance: float = 0.05, trials: int = 20000) -> str:
    """Markdown for REPORT.md's "The symmetry finding": claim 5's pooled symmetry test (the long table's
    row of criterion 5a), each run's asymmetry (run_asymmetries: bias-corrected D, the exact sign-flip p,
    the old unpaired test's p), the old test's false-alarm rate from the Monte Carlo at this run's design,
    and the set-up fixes (fixes_line of scene)."""
    fixes = fixes_line(**scene) if scene else ""
    head = "## The symmetry finding\n\n" + (fixes + "\n\n" if fixes else "")
    row = claims_tests[claims_tests["criterion_key"] == "5a"]
    if row.empty or sets < 2:
        return head + ("With one set per run there is no symmetry test (no error from a single set).\n" if sets < 2
                       else "No symmetry test in the claims' table.\n")
    r = row.iloc[0]
    pooled = {tuple(x.strip().split("/", 1)) for x in str(r["runs"]).split(";") if "/" in x}   # the runs 5a pools
    keys = list(zip(profiles_sets["walls"], profiles_sets["h_o_label"].astype(str)))
    runs = run_asymmetries(profiles_sets[[k in pooled for k in keys]])
    threshold = default_threshold()
    pairs = int(runs["pairs"].max()) if len(runs) else 5
    mc = false_alarm_rates(sets, bins=2 * pairs + 1, rho=0.0, trials=trials, threshold=threshold, paired=False)
    rates = f"{mc['old']:.4f} ± {mc['old_se']:.4f} with independent bins ({mc['old'] / threshold:.1f} times nominal)"
    if rho is not None and np.isfinite(rho) and rho > 0:
        mr = false_alarm_rates(sets, bins=2 * pairs + 1, rho=min(rho, 0.95), trials=trials, threshold=threshold,
                               paired=False)
        rates += f", {mr['old']:.4f} ({mr['old'] / threshold:.1f} times) at this run's mirror correlation {rho:.2f}"
    table = ["| walls | h_o | D as noise inflates it | D bias-corrected | exact sign-flip p | old unpaired p |",
             "| --- | --- | --- | --- | --- | --- |"]
    table += [f"| {q.walls} | {q.h_o_label} | {q.D_plain:.3f} | {q.D:.3f} | {_num(q.p_sign_flip, '.2g')} | "
              f"{_num(q.p_old, '.2g')} |" for q in runs.itertuples()]
    smallest = runs.loc[runs["p_sign_flip"].idxmin()] if len(runs) else None
    many = int(runs["fills"].max()) if len(runs) else 1
    flipped = (f"whole fills' signs flipped, {many} fills: p is at least 2 / 2^{many}" if many > 1
               else "whole sets' signs flipped")
    return (head
            + "The paper expects the exit velocity profiles to be symmetric about the outlet centre. The claim is "
            "tested as that expectation about all the profiles at once: the mean over every run of D^2, the "
            "squared rms of v_y(x) - v_y(-x) relative to the profile's, bias-corrected (noise alone adds the "
            "errors' squares to it), against the tolerance: "
            f"**D = {_num(r['D'], '.3f')} [{_num(r['D_low'], '.3f')}, {_num(r['D_high'], '.3f')}]** "
            f"at its Holm level {r['level']:.2g} against D < {tolerance:g}: **{r['outcome']}**. "
            "Beside it, each run's exact sign-flip test of \"no asymmetry at all\" (the per-set differences "
            f"d_k(x) = v_k(x) - v_k(-x), {flipped}; docs/statistics.md, \"The symmetry finding\")"
            + (f": the smallest p is {smallest.p_sign_flip:.2g} ({smallest.walls}, h_o = {smallest.h_o_label}), "
               f"from {len(runs)} runs" if smallest is not None else "")
            + ". The old test took v(x) and v(-x) as independent profiles with exact errors (an unpaired chi^2); "
            f"on exactly symmetric synthetic profiles of this design ({sets} sets, {pairs} bin pairs, {trials} "
            f"trials) it says p < {threshold:.4f} at a rate of {rates} (analysis/symmetry.py, false_alarm_rates).\n\n"
            + "\n".join(table) + "\n")

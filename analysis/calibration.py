"""Every kind of test the claims use, run on synthetic data whose truth is known (docs/statistics.md,
"Calibration"; tables/calibration.csv).

For each kind: the rate of a wrong verdict where the truth sits on the criterion's edge (nominal: the
level; the worst case, since a truth further inside or outside is decided wrongly less often), where it
is "equal" (the truth the criterion calls equal, e.g. identical profiles), and the power where the truth
lies a tolerance away. The data are built like the pipeline's: `sets` independent sets per run, normal
set-to-set scatter of a few per cent, profiles on `bins` bins with a share `rho` of each set's noise
common to all its bins (a set-wide rise or fall of the flow), unequal scatter in the two runs compared.
Each row is one (kind, truth, level); the tests are those of analysis/claims.py, through the same
functions (analysis/inference.py, analysis/stats.py), so what is calibrated is what decides.

With several fills (sampling.fills) the data have two levels as well: each system's fills carry a packing
effect of their own (a fill-to-fill share FILL_SHARE of one set's variance), part of it (FILL_SHARED) common
to every run of the system on that fill, the rest the run's own; the grouped jackknife over the fills
(analysis/inference.py) is calibrated on them, and beside it, for contrast only (no nominal level: these
rows do not decide anything), the sets taken as the units, which ignores the fills.
"""
from __future__ import annotations

import math

import numpy as np
import pandas as pd

from .claims import Test, asymmetry2, distance2, distance_pair, mean_deficit, mirror_pairs
from .inference import Region, decide, jackknife, p_values, permutation_test, YES, NO
from .stats import sign_flip_test

COLUMNS = ["kind", "claims", "truth", "what", "level", "sets", "bins", "trials", "rate", "nominal", "ratio",
           "mc_error", "within_bound", "note"]
BOUND = 1.5          # a wrong-verdict rate at most this many times its nominal level (issue 16)
FILL_SHARE = 0.3     # two levels: sigma_b^2 / (sigma_b^2 + sigma_w^2) of one set
FILL_SHARED = 0.5    # of the fill effect's variance, the share common to all runs of a system on that fill
CONTRAST = "sets as units, for contrast"   # `what` of the rows that ignore the fills (not decisive)
PLACEMENTS = [5.0, 10.0, 15.0, 20.0, 25.0]


def _verdicts(estimates, region, level):
    """The verdict of each estimate at one level: a plain Estimate, or a distance's (D^2, sqrt) pair
    decided as analysis/claims.py decides it (Test.decision)."""
    out = []
    for e in estimates:
        if isinstance(e, tuple):
            e, region_e = Test("", "", "", region=region, estimate=e[0], root=e[1], distance=True).decision()
        else:
            region_e = region
        out.append(decide(*p_values(e, region_e), level))
    return np.array(out)


def _row(kind, claims, truth, what, level, sets, bins, trials, hits, nominal, note=""):
    rate = hits / trials
    mc = math.sqrt(max(rate * (1 - rate), 1e-12) / trials)
    is_error = what in ("false holds", "false fails", "false alarm")
    ratio = rate / nominal if nominal and is_error else math.nan
    return {"kind": kind, "claims": claims, "truth": truth, "what": what, "level": level, "sets": sets,
            "bins": bins, "trials": trials, "rate": rate, "nominal": nominal if is_error else math.nan,
            "ratio": ratio, "mc_error": mc, "within_bound": (ratio <= BOUND) if is_error else True, "note": note}


# -- synthetic runs ------------------------------------------------------------------------------
def scalar_runs(rng, means, sds, sets):
    """{run: {'q': sets values}} for independent runs with these true means and per-set sds."""
    return {r: {"q": rng.normal(m, s, sets)} for r, (m, s) in enumerate(zip(means, sds))}


def profile_sets(rng, truth, noise, sets, rho):
    """sets x bins: truth(x) + noise, a share rho of its variance common to the set's bins; noise is
    relative to the profile's rms."""
    scale = math.sqrt(np.mean(truth**2)) * noise
    common = rng.standard_normal((sets, 1)) * math.sqrt(rho)
    own = rng.standard_normal((sets, len(truth))) * math.sqrt(1 - rho)
    return truth + scale * (common + own)


def shape(bins):
    x = np.linspace(-1, 1, bins)
    return x, -(1 - 0.8 * x**2)


def perturbed(base, x, distance):
    """base times (1 + c g(x)) with g antisymmetric-free and c chosen so that D(base', base) = distance."""
    g = np.cos(np.pi * x)            # a shape change (even in x: the wall claims' profiles are symmetric)
    dev = base * g
    return base + distance * math.sqrt(np.mean(base**2) / np.mean(dev**2)) * dev


# -- the kinds -----------------------------------------------------------------------------------
def two_level_runs(rng, means, sd, sets, fills, share=FILL_SHARE, shared=FILL_SHARED):
    """{run: {'q': sets values}} and {run: [(0, fill) per set]}: runs of one system with true means
    `means`, sets split evenly over `fills` fills (analysis/sampling.py's numbering), one set's variance
    sd^2 of which `share` is the fill's, a share `shared` of that common to every run on the fill."""
    m = sets // fills
    fill_of = np.repeat(np.arange(fills), m)
    common = rng.standard_normal(fills) * math.sqrt(share * shared)
    samples, groups = {}, {}
    for r, mu in enumerate(means):
        own = rng.standard_normal(fills) * math.sqrt(share * (1 - shared))
        noise = rng.standard_normal(len(fill_of)) * math.sqrt(1 - share)
        samples[r] = {"q": mu + sd * ((common + own)[fill_of] + noise)}
        groups[r] = [(0, int(f)) for f in fill_of]
    return samples, groups


def _two_level_rows(rng, sets, fills, trials, levels, tolerance):
    """The fills' kinds: a difference and a ratio of two runs of one system on the same fills."""
    rows = []
    note = f"{fills} fills of {sets // fills} sets; fill share {FILL_SHARE:g}, {FILL_SHARED:g} of it common to the runs"
    diff = lambda m: float(m[0]["q"] - m[1]["q"])  # noqa: E731
    rat = lambda m: float(m[0]["q"] / m[1]["q"] - 1)  # noqa: E731
    for kind, claims, f, region, cases in (
            ("difference of two runs on the same fills", "1, 2a, 5b, 6b", diff, Region(0.0),
             ((0.0, "false holds", YES), (0.0, "false fails", NO), (tolerance * 100, "power", YES))),
            ("ratio of two runs on the same fills, one-sided", "2b, 3a, 7a", rat, Region(-tolerance),
             ((-tolerance, "false holds", YES), (-tolerance, "false fails", NO), (0.0, "power", YES)))):
        for truth, what, want in cases:
            means = (100.0 + truth, 100.0) if f is diff else (10.0 * (1 + truth), 10.0)
            sd = 2.0 if f is diff else 0.3
            grouped, plain = [], []
            for _ in range(trials):
                samples, groups = two_level_runs(rng, means, sd, sets, fills)
                grouped.append(jackknife(f, samples, groups=groups))
                if what != "power":
                    plain.append(jackknife(f, samples))
            for a in levels:
                truth_text = f"{'a - b' if f is diff else 'a/b - 1'} = {truth:g}"
                rows.append(_row(kind, claims, truth_text, what, a, sets, 1, trials,
                                 int(np.sum(_verdicts(grouped, region, a) == want)), a, note))
                if plain:
                    rows.append(_row(kind, claims, truth_text, f"{what}, {CONTRAST}", a, sets, 1, trials,
                                     int(np.sum(_verdicts(plain, region, a) == want)), a, note))
    # the sign-flip test of one run whose fills each froze an asymmetry of their own (symmetric in distribution)
    x, base = shape(11)
    pairs = mirror_pairs(x)
    i_idx, j_idx = np.array(pairs).T
    fill_of = np.repeat(np.arange(fills), sets // fills)
    by_fill, by_set = [], []
    for _ in range(trials):
        frozen = rng.standard_normal((fills, len(x))) * 0.08 * math.sqrt(FILL_SHARE)
        v = base + frozen[fill_of] + rng.standard_normal((sets, len(x))) * 0.08 * math.sqrt(1 - FILL_SHARE)
        d = v[:, i_idx] - v[:, j_idx]
        by_fill.append(sign_flip_test(d, groups=fill_of)["p"])
        by_set.append(sign_flip_test(d)["p"])
    for a in levels:
        rows.append(_row("sign-flip test of one run, fills flipped", "5a (p_difference)",
                         "symmetric in distribution, each fill's asymmetry frozen", "false alarm", a, sets, len(pairs),
                         trials, int(np.sum(np.array(by_fill) < a)), a, f"{note}; p >= 2 / 2^{fills}"))
        rows.append(_row("sign-flip test of one run, fills flipped", "5a (p_difference)",
                         "symmetric in distribution, each fill's asymmetry frozen", f"false alarm, {CONTRAST}", a, sets,
                         len(pairs), trials, int(np.sum(np.array(by_set) < a)), a, note))
    return rows


def calibrate(sets=10, bins=11, trials=2000, levels=(0.05, 0.01), tolerance=0.05, rho=0.3, seed=0,
              fills=1) -> pd.DataFrame:
    """The calibration table (COLUMNS). Deterministic for a seed. fills > 1: also the two-level kinds
    (_two_level_rows)."""
    rng = np.random.default_rng(seed)
    rows = []

    # 1. difference of two runs' means (claims 1, 2a, 5b, 6b): theta = a - b > 0, unequal scatter
    region = Region(0.0)
    f = lambda m: float(m[0]["q"] - m[1]["q"])  # noqa: E731
    sds = (1.0, 2.0)
    for truth, what, want in ((0.0, "false holds", YES), (0.0, "false fails", NO),
                              (tolerance * 100, "power", YES)):
        est = [jackknife(f, scalar_runs(rng, (100.0 + truth, 100.0), sds, sets)) for _ in range(trials)]
        for a in levels:
            hits = int(np.sum(_verdicts(est, region, a) == want))
            rows.append(_row("difference of two runs", "1, 2a, 5b, 6b", f"a - b = {truth:g} (sd 1 and 2 per set)",
                             what, a, sets, 1, trials, hits, a))

    # 2. ratio of two runs, 3 % per set: an equivalence |a/b - 1| < tolerance (claims 2c, 3b) and a
    # one-sided bound a/b - 1 > -tolerance (2b; 3a and 7a are the same kind with other edges)
    f = lambda m: float(m[0]["q"] / m[1]["q"] - 1)  # noqa: E731
    for kind, claims, region, cases in (
            ("ratio of two runs, equivalence", "2c, 3b", Region(-tolerance, tolerance),
             ((0.0, "false fails", NO, "equal truth"), (tolerance, "false holds", YES, "truth on the edge"),
              (tolerance, "false fails", NO, "truth on the edge"), (0.0, "power", YES, "equal truth"))),
            ("ratio of two runs, one-sided", "2b, 3a, 7a", Region(-tolerance),
             ((-tolerance, "false holds", YES, "truth on the edge"), (-tolerance, "false fails", NO, "truth on the edge"),
              (0.0, "power", YES, "equal truth")))):
        for truth, what, want, note in cases:
            est = [jackknife(f, scalar_runs(rng, (10.0 * (1 + truth), 10.0), (0.3, 0.3), sets)) for _ in range(trials)]
            for a in levels:
                hits = int(np.sum(_verdicts(est, region, a) == want))
                rows.append(_row(kind, claims, f"a/b - 1 = {truth:g}", what, a, sets, 1, trials, hits, a, note))

    # 3. difference of mean deficits over placements, shared no-obstacle runs (claims 4b, 7b)
    r_true = np.array([0.80, 0.88, 0.93, 0.97, 1.0])
    runs_of = lambda w: [(w, "none")] + [(w, f"{h:g}") for h in PLACEMENTS]  # noqa: E731
    fs, fr = mean_deficit("s", "q", PLACEMENTS), mean_deficit("r", "q", PLACEMENTS)
    fsq, frq = mean_deficit("s", "q", PLACEMENTS, True), mean_deficit("r", "q", PLACEMENTS, True)
    for kind, claims, func, truth_text in (("difference of mean deficits (shared Q_n)", "4b, 7b",
                                            lambda m: fs(m) - fr(m), "the same ratios in both systems"),
                                           ("difference of mean squares (bias-corrected)", "7c, 7d",
                                            lambda m: fsq(m) - frq(m), "the same ratios in both systems")):
        est = []
        for _ in range(trials):
            s = {}
            for w, sd in (("s", 0.2), ("r", 0.4)):
                s[(w, "none")] = {"q": rng.normal(10.0, sd, sets)}
                for h, r in zip(PLACEMENTS, r_true):
                    s[(w, f"{h:g}")] = {"q": rng.normal(10.0 * r, sd, sets)}
            est.append(jackknife(func, s))
        for a in levels:
            v = _verdicts(est, Region(0.0), a)
            rows.append(_row(kind, claims, truth_text, "false holds", a, sets, 1, trials, int(np.sum(v == YES)), a))
            rows.append(_row(kind, claims, truth_text, "false fails", a, sets, 1, trials, int(np.sum(v == NO)), a))

    # 4. profile distance of two runs (claims 5c, 5d, 6a): D^2 against tolerance^2, and the permutation test
    x, base = shape(bins)
    region = Region(upper=tolerance**2)
    f = distance2(0, 1, "v", np.ones(bins, dtype=bool))
    for noise in (0.06, 0.12):
        for truth, checks in ((0.0, (("false fails", NO), ("power", YES))),
                              (tolerance, (("false holds", YES), ("false fails", NO))),
                              (2 * tolerance, (("power", NO),))):
            a_true = perturbed(base, x, truth)
            est = []
            for k in range(trials):
                a = profile_sets(rng, a_true, noise, sets, rho)
                b = profile_sets(rng, base, 1.5 * noise, sets, rho)
                est.append(distance_pair(f, {0: {"v": a}, 1: {"v": b}}))
            E = noise * math.sqrt((1 + 1.5**2) / sets)
            for a_ in levels:
                v = _verdicts(est, region, a_)
                for what, want in checks:
                    rows.append(_row("profile distance D of two runs", "5c, 5d, 6a",
                                     f"D = {truth:g} (noise E = {E:.3f}, rho = {rho:g})", what, a_, sets, bins,
                                     trials, int(np.sum(v == want)), a_))

    # the permutation test is invariant to the noise's scale: one truth, the second run 1.5 times noisier
    perm = np.array([permutation_test(profile_sets(rng, base, 0.06, sets, rho),
                                      profile_sets(rng, base, 0.09, sets, rho), draws=499, seed=k)["p"]
                     for k in range(trials // 2)])
    for a_ in levels:
        rows.append(_row("permutation test of two runs' profiles", "5c, 5d, 6a (p_difference)",
                         f"equal profiles (rho = {rho:g}, scatter 1 : 1.5)", "false alarm", a_, sets, bins, len(perm),
                         int(np.sum(perm < a_)), a_, "499 random splits"))

    # 5. pooled asymmetry over 12 runs (claim 5a), and the sign-flip test of one run
    pairs = mirror_pairs(x)
    i_idx, j_idx = np.array(pairs).T
    asym = asymmetry2([(r, i_idx, j_idx) for r in range(12)], q="v")

    tilt_shape = x * base          # an odd change: v(x) - v(-x) = 2 c x base(x)
    norm = math.sqrt(np.mean((2 * tilt_shape[i_idx]) ** 2) / np.mean(base[np.r_[i_idx, j_idx]] ** 2))
    for truth, checks in ((0.0, (("false fails", NO), ("power", YES))), (tolerance, (("false holds", YES),
                                                                                    ("false fails", NO)))):
        truth_profile = base + (truth / norm) * tilt_shape
        est, flips = [], []
        for k in range(trials // 4):
            runs = {r: {"v": profile_sets(rng, truth_profile, 0.08, sets, rho)} for r in range(12)}
            est.append(distance_pair(asym, runs))
        if truth == 0.0:   # the exact test is cheap: more trials, a smaller Monte Carlo error
            for k in range(2 * trials):
                v0 = profile_sets(rng, truth_profile, 0.08, sets, rho)
                flips.append(sign_flip_test(v0[:, i_idx] - v0[:, j_idx])["p"])
        for a_ in levels:
            v = _verdicts(est, Region(upper=tolerance**2), a_)
            for what, want in checks:
                rows.append(_row("pooled asymmetry D over 12 runs", "5a", f"D = {truth:g} (noise 0.08 per set)", what,
                                 a_, sets, len(pairs), len(est), int(np.sum(v == want)), a_))
            if flips:
                rows.append(_row("sign-flip test of one run", "5a (p_difference)", "symmetric profiles",
                                 "false alarm", a_, sets, len(pairs), len(flips),
                                 int(np.sum(np.array(flips) < a_)), a_, "exact over 2^sets sign patterns"))
    if fills > 1:
        rows += _two_level_rows(rng, sets, fills, trials, levels, tolerance)
    return pd.DataFrame(rows, columns=COLUMNS)


def markdown_section(table: pd.DataFrame, path: str = "tables/calibration.csv") -> str:
    """REPORT.md's section: every kind of test on synthetic truths."""
    err = table[(table["what"] != "power") & table["nominal"].notna()]
    worst = err.loc[err["ratio"].idxmax()] if err["ratio"].notna().any() else None
    lines = ["## Are the tests calibrated?", "",
             "Every kind of test the claims use, run on synthetic data with a known truth built like this run's "
             f"(`analysis/calibration.py`, [{path}]({path}); docs/statistics.md, \"Calibration\"). A wrong verdict "
             "where the truth sits on the criterion's edge should come at the test's level (nominal), no more; "
             f"the bound is {BOUND:g} times nominal.", ""]
    if worst is not None:
        lines += [f"Worst ratio to nominal: {worst['ratio']:.2f} ({worst['kind']}, {worst['what']}, level "
                  f"{worst['level']:g}); every kind within the bound: **{bool(err['within_bound'].all())}**.", ""]
    lines += ["| kind | claims | truth | what | level | rate | nominal |", "| --- | --- | --- | --- | --- | --- | --- |"]
    for r in table.itertuples():
        nominal = "" if not np.isfinite(r.nominal) else f"{r.nominal:g}"
        lines.append(f"| {r.kind} | {r.claims} | {r.truth} | {r.what} | {r.level:g} | {r.rate:.4f} ± {r.mc_error:.4f} "
                     f"| {nominal} |")
    return "\n".join(lines) + "\n"

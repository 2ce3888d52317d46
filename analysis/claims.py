"""The seven claims of the paper (reproduction-notes.md), each decided on the per-set tables.

Every elementary test estimates one quantity theta from the set means of the runs it reads
(analysis/inference.py: a jackknife over the sets of each run, or with several fills over each system's
fills, bias-corrected, Welch-Satterthwaite degrees of freedom) and compares it with a criterion, a region of theta fixed from the paper's sentence
before the run (CRITERIA below; docs/statistics.md, "Criteria from the paper's sentences"). One rule both
ways: a test says
  yes         its whole interval lies inside the criterion's region,
  no          its whole interval lies outside it,
  unresolved  otherwise,
with Student-t intervals at the level Holm's step-down gives it in the family of all the claims' tests
(claims.alpha: the chance of any wrong verdict in the whole report). A claim holds if all its tests say
yes, fails if any says no, and is not resolved otherwise.

What the tests estimate (runs of walls W at placement h; none = no obstacle):
  difference   a - b of two runs' set means (Q, v_c, aperture-mean phi)
  ratio        Q/Q_n, v_c/v_cn of a run and its no-obstacle run (sharing that run's sets wherever it
               enters more than one ratio: the jackknife deletes the same sets)
  distance     D^2 = mean over bins of (a(x) - b(x))^2 / mean over bins of b(x)^2, bias-corrected (noise
               adds s_a^2/n_a + s_b^2/n_b to every bin's square; the jackknife removes it exactly), with
               its interval; the verdict on D^2 against tolerance^2. The profile tests also give the
               exact permutation test of "no difference at all" (p_difference), for information
  asymmetry    D^2 of each run's v_y(x) against v_y(-x) (the same sets: paired), pooled over the runs,
               with each run's exact sign-flip p (analysis/stats.py:sign_flip_test) for information
  mean square  mean over placements of (1 - ratio)^2, bias-corrected: how far a ratio moves from 1
               (the old mean |1 - ratio| grew with the noise and has no unbiased estimate)

Roles: which systems play the paper's smooth and rough walls is `claims.roles`; evaluate() takes them as
roles={"smooth": name, "rough": name}. A claim whose role no system plays is not resolved, with one test
saying so.

Tables (docs/tables.md): one row per test (long_frame, tables/claims_tests.csv), one row per claim
(summary_frame, tables/claims.csv), the Markdown table of REPORT.md (to_frame).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from .config_check import ROLES
from .inference import (NO, NO_ESTIMATE as NONE, UNRESOLVED, YES, Estimate, Region, decide, holm_levels,
                        holm_order, interval, jackknife, p_values, permutation_test)
from .stats import sign_flip_test

VERDICT = {YES: "holds", NO: "fails", UNRESOLVED: "not resolved at these error bars"}
UNPLAYED = "not resolved: no system plays the {roles}"
CLAIM_ROLES = {1: ROLES, 2: ROLES, 3: ("smooth",), 4: ROLES, 5: ROLES, 6: ROLES, 7: ROLES}
PAPER_HIGHEST_H_O = 25.0   # the paper's highest placement (h_o = 5..25 d): claim 3's "highest obstacle location"


def unplayed_verdict(roles) -> str:
    roles = list(roles)
    return UNPLAYED.format(roles=f"{' and '.join(roles)} role{'s' * (len(roles) > 1)}")


def is_verdict(text) -> bool:
    """One of the verdicts a claim can have (VERDICT's, or an unplayed role's)."""
    return text in VERDICT.values() or str(text).startswith(UNPLAYED.split("{")[0])


STATEMENTS = {
    1: "The flow rate is lower with rough front/rear walls than with smooth ones.",
    2: "Q grows with h_o and, for rough walls, levels off at the no-obstacle value Q_n.",
    3: "For smooth walls, Q does not reach Q_n over the placements; it stays about 10 % below at the "
       "highest placement.",
    4: "At the lowest h_o the reduction Q/Q_n is smaller for rough walls, and Q/Q_n approaches 1 faster "
       "with h_o for rough walls.",
    5: "Exit velocity profiles are symmetric; grains leave faster with smooth walls; for rough walls the "
       "profiles coincide with the no-obstacle profile above a threshold h_o, for smooth walls they do not.",
    6: "Exit solid-fraction profiles do not change with h_o for h_o > 10 d (both systems), and the solid "
       "fraction is higher with smooth walls at every h_o.",
    7: "v_c/v_cn follows the trend of Q/Q_n (larger reduction for smooth walls); phi_c/phi_cn changes less "
       "for smooth walls than for rough ones; the velocity is the quantity most affected by the obstacle.",
}

# Each kind of test: the paper's sentence (verbatim, checked against the paper by
# tests/python/test_paper_figures.py), the criterion, and why it is a fair reading. Fixed before the run;
# docs/statistics.md and REPORT.md print this table.
CRITERIA = {
    "1": ("As expected, the flow rate is lower due to increased dissipation.",
          "Q_smooth - Q_rough > 0 at every h_o and without obstacle",
          "a plain ordering of the two systems, stated without a size"),
    "2a": ("the flow rate grows as the obstacle moves vertically away from the exit",
           "Q(highest h_o) - Q(lowest h_o) > 0, each system",
           "growth over the range studied"),
    "2b": ("the flow rate grows as the obstacle moves vertically away from the exit and attains a nearly "
           "constant value",
           "Q(next h_o) / Q(h_o) - 1 > -tolerance for each pair of successive placements, each system",
           "grows or stays level: no drop beyond the tolerance; a plateau is allowed, so a significant rise "
           "is not required at every step"),
    "2c": ("attains a nearly constant value, which corresponds to the flow rate without obstacle",
           "|Q/Q_n - 1| < tolerance at the highest placement, rough walls",
           "the plateau it attains is Q_n: at least at the top of the range"),
    "3a": ("the flow rate does not reach the reference value for the corresponding no-obstacle case for "
           "the vertical placements considered here",
           "1 - Q/Q_n > 0 at the highest placement, smooth walls",
           "if Q stays below Q_n at the highest placement it stays below at the lower ones (claim 2)"),
    "3b": ("The flow rate decreases by nearly 10% for the highest obstacle location for the smooth-wall "
           "system.",
           "smooth_deficit - smooth_deficit_tolerance < 1 - Q/Q_n < smooth_deficit + smooth_deficit_tolerance "
           "at the highest placement",
           "'nearly 10 %': the deficit within half of 10 % of it (0.05 to 0.15)"),
    "4a": ("For the closest placement of the obstacle ($h_o = 5d$), it is interesting to note that the "
           "reduction in the flow rate by placing an obstacle is less for rough walls.",
           "Q/Q_n(rough) - Q/Q_n(smooth) > 0 at the lowest placement",
           "an ordering of the two reductions, no size"),
    "4b": ("the rate at which the flow rate attains its no-obstacle value is higher for the rough-wall "
           "system as h_o varies",
           "mean over placements of (1 - Q/Q_n), smooth minus rough, > 0",
           "reaching 1 faster over the same placements leaves a smaller mean shortfall"),
    "5a": ("It is expected that the profiles are symmetric about the outlet center",
           "pooled over every run: mean of D^2(v_y(x), v_y(-x)) < tolerance^2",
           "an expectation about all the profiles at once, tested as one statement about them collectively; "
           "each run's exact sign-flip p is reported beside it"),
    "5b": ("grains descend faster in the smooth-wall case",
           "-v_c smooth - (-v_c rough) > 0 at every h_o and without obstacle",
           "an ordering at every placement, no size"),
    "5c": ("For the rough case, the profiles overlap with their no-obstacle counterpart as the obstacle "
           "rises above a threshold height.",
           "D(v_y profile at the highest h_o, no-obstacle profile) < tolerance, rough walls",
           "above some threshold the profiles overlap: at least the highest placement does"),
    "5d": ("However, such a behaviour is not displayed by the smooth-wall system.",
           "D(v_y profile at the highest h_o, no-obstacle profile) > tolerance, smooth walls",
           "the smooth profiles do not overlap even at the highest placement"),
    "6a": ("the density of grains passing through the aperture does not change for higher obstacle "
           "placements ($h_o > 10d$) for both the smooth and rough walls",
           "D(phi profile at h_o, no-obstacle profile) < tolerance for every h_o > unchanged_above, each system",
           "'does not change': equal to the no-obstacle profile within the tolerance, placement by placement"),
    "6b": ("the solid fraction is higher for the smooth-wall case than the rough-wall scenario for all "
           "obstacle locations",
           "aperture-mean phi smooth - rough > 0 at every h_o and without obstacle",
           "an ordering at every placement; the aperture mean is the profile's summary"),
    "7a": ("The velocity exhibits a trend quite similar to the mass flow rate",
           "v_c/v_cn(highest h_o) - v_c/v_cn(lowest h_o) > 0, each system",
           "Q/Q_n rises with h_o (claim 2): a similar trend rises too"),
    "7b": ("the reduction in velocity is higher for the smooth-wall system",
           "mean over placements of (1 - v_c/v_cn), smooth minus rough, > 0",
           "a larger reduction over the same placements"),
    "7c": ("On the other side, the change in density is less than the rough-wall case.",
           "mean over placements of (1 - phi_c/phi_cn)^2, rough minus smooth, > 0",
           "'change' of either sign: its mean square, bias-corrected"),
    "7d": ("Looking collectively, we note that the velocity is affected the most with the presence of an "
           "obstacle.",
           "pooled over both systems and every placement: mean (1 - v_c/v_cn)^2 - mean (1 - phi_c/phi_cn)^2 > 0",
           "'collectively': one statement over both systems, not one per system"),
}

# Units of the tests' quantities (reduced units: length d, mass rho d^3, time sqrt(d/g); docs/tables.md)
UNITS = {"Q": "rho d^3 sqrt(g/d)", "v_c": "sqrt(g d)", "-v_c": "sqrt(g d)"}


@dataclass
class Settings:
    alpha: float = 0.05                 # family-wise error of all the claims' verdicts (Holm)
    tolerance: float = 0.05             # relative tolerance of equality tests
    smooth_deficit: float = 0.10        # claim 3: "nearly 10 %"
    smooth_deficit_tolerance: float = 0.05
    unchanged_above: float = 10.0       # claim 6: profiles unchanged for h_o > this

    @classmethod
    def from_config(cls, claims: dict) -> "Settings":
        """The settings from the config's `claims:` section; its other keys (roles, power, n_sigma,
        calibration_trials) belong to other rules."""
        from dataclasses import fields

        return cls(**{f.name: claims[f.name] for f in fields(cls) if f.name in claims})

    def __post_init__(self):
        if not 0 < self.alpha < 0.5:
            raise ValueError(f"claims.alpha = {self.alpha!r}: expected a family-wise error level in (0, 0.5)")


@dataclass
class Test:
    """One elementary test: what it estimates (quantity, of the runs `runs`), the criterion's region,
    the estimate and, once the family is decided (decide_family), its level, interval and outcome."""

    criterion: str                      # the CRITERIA key
    label: str
    quantity: str
    walls: str = ""
    h_o: str = ""                       # '5', 'none', 'all' (over the placements)
    reference_walls: str = ""
    reference_h_o: str = ""
    region: Region = field(default_factory=Region)
    estimate: Estimate = NONE
    runs: tuple = ()                    # the runs read, (walls, h_o_label)
    distance: bool = False              # a squared distance D^2: decided on the scale of D (below)
    root: Estimate | None = None        # distances: sqrt of the plug-in D^2, its jackknife error (no correction)
    p_difference: float = math.nan      # the exact test of no difference at all (profiles), information
    difference_test: str = ""
    note: str = ""
    outcome: str = UNRESOLVED
    decided_in: int | None = None       # a sequential design's earlier round that decided it (None: this family)
    level: float = math.nan
    holm_rank: int = 0
    p_holds: float = math.nan
    p_fails: float = math.nan
    low: float = math.nan
    high: float = math.nan

    @property
    def bias(self) -> float:
        """Distances: what noise adds to the plug-in D^2 (the jackknife's bias estimate)."""
        return self.estimate.plain - self.estimate.value

    def decision(self) -> tuple[Estimate, Region]:
        """What the verdict reads. A distance is decided on the scale of the plug-in D, sqrt(D^2 + noise),
        whose scatter hardly depends on its size (on the D^2 scale the error shrinks with the estimate and
        the t interval undercovers next to the criterion's edge: docs/statistics.md, "Calibration"); the
        edge e of D^2 becomes sqrt(e + noise) there, the noise being the jackknife's bias estimate."""
        if not self.distance:
            return self.estimate, self.region
        if self.root is None or not self.estimate.ok:
            return NONE, self.region
        edge = lambda v: math.sqrt(max(v + self.bias, 0.0)) if math.isfinite(v) else v  # noqa: E731
        return self.root, Region(edge(self.region.lower), edge(self.region.upper))

    @property
    def p_decisive(self) -> float:
        return min(self.p_holds, self.p_fails) if math.isfinite(self.p_holds) else math.nan

    def text(self) -> str:
        e = self.estimate
        if not e.ok:
            return f"{self.label}: no estimate"
        # the label states the criterion; the numbers: the estimate and its interval at the test's level
        if self.distance:
            d, lo, hi = (math.sqrt(max(v, 0.0)) if math.isfinite(v) else v for v in (e.value, self.low, self.high))
            return f"{self.label}: D = {d:.3g} [{lo:.3g}, {hi:.3g}]"
        return f"{self.label}: {e.value:.4g} [{self.low:.4g}, {self.high:.4g}]"


@dataclass
class Claim:
    number: int
    tests: list = field(default_factory=list)
    note: str = ""
    roles: dict = field(default_factory=dict)
    unplayed: list = field(default_factory=list)

    @property
    def outcome(self) -> str:
        return all_of(t.outcome for t in self.tests)

    @property
    def verdict(self) -> str:
        return unplayed_verdict(self.unplayed) if self.unplayed else VERDICT[self.outcome]

    @property
    def roles_text(self) -> str:
        return "; ".join(f"{r}: {self.roles.get(r) or 'none'}" for r in CLAIM_ROLES[self.number])

    def numbers(self) -> str:
        parts = [f"{t.text()} [{t.outcome}]" for t in self.tests]
        if self.note:
            parts.append(self.note)
        return "; ".join(parts)

    def reason(self, most: int = 3) -> str:
        n = len(self.tests)
        if self.unplayed:
            return "; ".join(f"{t.label} (config {t.note})" for t in self.tests)
        if self.outcome == YES:
            text = f"all {n} tests yes"
        else:
            key = NO if self.outcome == NO else UNRESOLVED
            bad = [(i, t) for i, t in enumerate(self.tests, 1) if t.outcome == key]
            named = "; ".join(f"#{i} {t.label}" for i, t in bad[:most])
            more = f"; +{len(bad) - most} more" if len(bad) > most else ""
            text = f"{len(bad)} of {n} tests {key}: {named}{more}"
        return f"{text} ({self.note})" if self.note else text


def all_of(outcomes) -> str:
    outcomes = list(outcomes)
    if NO in outcomes:
        return NO
    return YES if outcomes and all(o == YES for o in outcomes) else UNRESOLVED


# -- the per-set data ----------------------------------------------------------------------------
SCALARS = ("Q", "v_c", "phi_c", "phi_mean")
PROFILES = ("v_y", "phi")
# which independence factor (analysis/independence.py) widens a quantity's errors
FACTOR_OF = {"Q": "Q", "v_c": "v_c", "v_y": "v_c", "phi_c": "phi_c", "phi_mean": "phi_c", "phi": "phi_c"}


class Data:
    """The runs' per-set values: sets.csv (one row per run and set) and profiles_sets.csv (one row per run,
    set and bin), with the independence table's inflation factors (None: 1 everywhere). Where every
    system's sets come from several fills (the `fill` column), the estimates are over the fills
    (two_level: analysis/inference.py's grouped jackknife) and the factors are not used."""

    def __init__(self, sets: pd.DataFrame, profiles_sets: pd.DataFrame, independence: pd.DataFrame | None = None):
        self.sets = sets.assign(h_o_label=sets["h_o_label"].astype(str))
        self.profiles_sets = profiles_sets.assign(h_o_label=profiles_sets["h_o_label"].astype(str))
        self.two_level = "fill" in sets and bool((sets.groupby("walls")["fill"].nunique() > 1).all())
        self.independence = None if self.two_level else independence
        labels = set(self.sets["h_o_label"])
        self.h = sorted(float(v) for v in labels if v != "none")
        self._cache = {}

    def has(self, walls) -> bool:
        return bool((self.sets.walls == walls).any())

    def run(self, walls, h) -> dict:
        """{quantity: array (sets,) or (sets x bins)} of one run, sets in order; the bin positions under
        'x'. Profiles and scalars must cover the same sets."""
        key = (walls, _hlab(h))
        if key in self._cache:
            return self._cache[key]
        s = self.sets[(self.sets.walls == walls) & (self.sets.h_o_label == key[1])].sort_values("set")
        if s.empty:
            raise ValueError(f"sets: no sets of walls={walls} h_o={key[1]}")
        if s["set"].duplicated().any():
            raise ValueError(f"sets: walls={walls} h_o={key[1]} has a set twice")
        out = {q: s[q].to_numpy(dtype=float) for q in SCALARS}
        out["fill"] = s["fill"].to_numpy() if "fill" in s else np.zeros(len(s), dtype=int)
        p = self.profiles_sets[(self.profiles_sets.walls == walls) & (self.profiles_sets.h_o_label == key[1])]
        if p.empty:
            raise ValueError(f"profiles_sets: no per-set profiles of walls={walls} h_o={key[1]}")
        if p.duplicated(["set", "x_over_R"]).any():
            raise ValueError(f"profiles_sets: walls={walls} h_o={key[1]} has a (set, x_over_R) twice")
        for q in PROFILES:
            table = p.pivot(index="set", columns="x_over_R", values=q).sort_index(axis=1)
            if list(table.index) != list(s["set"]):
                raise ValueError(f"profiles_sets: walls={walls} h_o={key[1]} covers sets {list(table.index)}, "
                                 f"sets.csv {list(s['set'])}")
            out[q] = table.to_numpy(dtype=float)
            out["x"] = table.columns.to_numpy(dtype=float)
        self._cache[key] = out
        return out

    def samples(self, runs, quantities) -> dict:
        return {r: {q: self.run(*r)[q] for q in quantities} for r in runs}

    def groups(self, runs) -> dict | None:
        """{run: [(walls, fill) per set]}: the units of the grouped jackknife (None: one fill, the sets)."""
        if not self.two_level:
            return None
        return {r: [(r[0], int(f)) for f in self.run(*r)["fill"]] for r in runs}

    def fills(self, run) -> np.ndarray:
        """The fill of each set of a run, in set order."""
        return self.run(*run)["fill"]

    def inflation(self, runs, quantities) -> dict:
        """{run: factor}: the largest factor of the quantities over each run (1 without a table)."""
        if self.independence is None:
            return {}
        from .independence import inflation

        return {r: max(inflation(self.independence, (r[0], r[1]), FACTOR_OF[q]) for q in quantities) for r in runs}


def _hlab(h):
    return "none" if h is None else (h if isinstance(h, str) else f"{h:g}")


def estimate(data: Data, runs, quantities, f, bias_correct=True) -> Estimate:
    runs = [(w, _hlab(h)) for w, h in runs]
    return jackknife(f, data.samples(runs, quantities), data.inflation(runs, quantities), bias_correct,
                     groups=data.groups(runs))


def distance_pair(f, samples, inflation=None, groups=None) -> tuple[Estimate, Estimate]:
    """A squared distance f over samples (analysis.inference.jackknife's): its bias-corrected estimate,
    and the plug-in's square root with its error (what the verdict reads, Test.decision)."""
    def root(m):
        v = f(m)
        return math.sqrt(v) if v >= 0 else math.nan
    return (jackknife(f, samples, inflation, groups=groups),
            jackknife(root, samples, inflation, bias_correct=False, groups=groups))


def distance_estimates(data: Data, runs, quantities, f) -> tuple[Estimate, Estimate]:
    runs = [(w, _hlab(h)) for w, h in runs]
    return distance_pair(f, data.samples(runs, quantities), data.inflation(runs, quantities), data.groups(runs))


# -- the statistics' building blocks -------------------------------------------------------------
def common_bins(data: Data, runs, q) -> np.ndarray:
    """Bins where every set of every run has a value (a bin empty in some set is left out of a distance,
    so that every jackknife replicate reads the same bins)."""
    ok = None
    for w, h in runs:
        v = data.run(w, h)[q]
        good = np.all(np.isfinite(v), axis=0)
        ok = good if ok is None else ok & good
    return ok


def distance2(a, b, q, bins):
    """D^2 of run a's mean profile against run b's: mean over bins of (a - b)^2 / mean of b^2."""
    def f(m):
        x, y = m[a][q][bins], m[b][q][bins]
        return float(np.mean((x - y) ** 2) / np.mean(y**2))
    return f


def asymmetry2(parts, q="v_y"):
    """The pooled squared asymmetry: the mean over parts (run, i, j) of mean((v[i] - v[j])^2) / mean of v^2
    over both halves, v the run's mean profile of q, i and j the bins at x > 0 and their mirror bins."""
    def f(m):
        out = []
        for r, i, j in parts:
            v = m[r][q]
            out.append(np.mean((v[i] - v[j]) ** 2) / np.mean(np.concatenate([v[i], v[j]]) ** 2))
        return float(np.mean(out))
    return f


def complete_mirror_pairs(x, v):
    """mirror_pairs of x where every set of v (sets x bins) has both bins: index arrays (i, j), empty
    where there is none."""
    pairs = [(i, j) for i, j in mirror_pairs(x) if np.all(np.isfinite(v[:, i])) and np.all(np.isfinite(v[:, j]))]
    return tuple(np.array(pairs, dtype=int).reshape(-1, 2).T)


def mirror_pairs(x):
    """Index pairs (i, j) with x_j = -x_i, x_i > 0."""
    width = np.max(np.abs(x)) if len(x) else 0.0
    pairs = []
    for i in np.flatnonzero(x > 1e-9 * width):
        j = int(np.argmin(np.abs(x + x[i])))
        if abs(x[i] + x[j]) <= 1e-9 * width:
            pairs.append((int(i), j))
    return pairs


# -- the claims ----------------------------------------------------------------------------------
def evaluate(sets: pd.DataFrame, profiles_sets: pd.DataFrame, settings: Settings, roles=None,
             independence: pd.DataFrame | None = None, decided: dict | None = None) -> list[Claim]:
    """The seven claims from the per-set tables, every test decided in one Holm family; roles: {role:
    system} (default: the systems named smooth and rough); independence: the independence table (error
    bars widened where consecutive sets are correlated); decided: {(claim, test number): (outcome, round)}
    of a sequential design's earlier rounds (analysis/extension.py): those tests keep their outcome and
    are not in this family."""
    data = Data(sets, profiles_sets, independence)
    if not data.h:
        raise ValueError("claims need at least one obstacle placement")
    given = roles or {}
    roles = {r: (w if data.has(w) else None) for r, w in ((r, given.get(r, r)) for r in ROLES)}
    claims = []
    for number, claim in enumerate(CLAIMS, 1):
        unplayed = [r for r in CLAIM_ROLES[number] if roles[r] is None]
        c = Claim(number, roles={r: roles[r] for r in CLAIM_ROLES[number]}, unplayed=unplayed)
        if unplayed:
            c.tests = [Test("", f"no system plays the {r} role", "", note=f"claims.roles.{r}") for r in unplayed]
        else:
            claim(c, data, settings, roles["smooth"], roles["rough"])
        claims.append(c)
    family = []
    for c in claims:
        for i, t in enumerate(c.tests, 1):
            if decided and (c.number, i) in decided:
                t.outcome, t.decided_in = decided[(c.number, i)]
            else:
                family.append(t)
    decide_family(family, settings.alpha)
    return claims


def decide_family(tests: list[Test], alpha: float) -> None:
    """Every test's p-values, Holm level, interval and outcome, the family being all of them."""
    for t in tests:
        t.p_holds, t.p_fails = p_values(*t.decision())
    p = [t.p_decisive for t in tests]
    levels, passes = holm_levels(p, alpha)
    for rank, i in enumerate(holm_order(p), 1):
        t = tests[i]
        t.level, t.holm_rank = levels[i], rank
        t.low, t.high = interval(t.decision()[0], t.level)
        if t.distance:   # back to the D^2 scale: the plug-in's square less the noise
            t.low, t.high = (v * abs(v) - t.bias if math.isfinite(v) else v for v in (t.low, t.high))
        t.outcome = decide(t.p_holds, t.p_fails, t.level) if passes[i] else UNRESOLVED


def difference_test(c, data, key, q, a, b, label, sign=1.0):
    """sign (mean q of run a - mean q of run b) > 0."""
    f = lambda m: sign * float(m[a][q] - m[b][q])  # noqa: E731
    c.tests.append(Test(key, label, ("-" if sign < 0 else "") + q, walls=a[0], h_o=a[1], reference_walls=b[0],
                        reference_h_o=b[1], region=Region(0.0), estimate=estimate(data, [a, b], [q], f),
                        runs=(a, b)))


def _claim1(c, data, s, S, R):
    for h in [None] + data.h:
        L = _hlab(h)
        difference_test(c, data, "1", "Q", (S, L), (R, L), f"Q: {S} h_o={L} - {R} h_o={L} > 0")


def _claim2(c, data, s, S, R):
    lo, hi = _hlab(data.h[0]), _hlab(data.h[-1])
    for w in (S, R):
        difference_test(c, data, "2a", "Q", (w, hi), (w, lo), f"Q: {w} h_o={hi} - {w} h_o={lo} > 0")
        for h1, h2 in zip(data.h, data.h[1:]):
            a, b = (w, _hlab(h2)), (w, _hlab(h1))
            f = lambda m, a=a, b=b: float(m[a]["Q"] / m[b]["Q"] - 1)  # noqa: E731
            c.tests.append(Test("2b", f"Q: {w} h_o={a[1]} / h_o={b[1]} - 1 > -{s.tolerance:g}", "Q ratio - 1",
                                walls=w, h_o=a[1], reference_walls=w, reference_h_o=b[1],
                                region=Region(-s.tolerance), estimate=estimate(data, [a, b], ["Q"], f), runs=(a, b)))
    a, b = (R, hi), (R, "none")
    c.tests.append(Test("2c", f"Q: {R} h_o={hi} / Q_n - 1 within ±{s.tolerance:g}", "Q/Q_n - 1", walls=R, h_o=hi,
                        reference_walls=R, reference_h_o="none", region=Region(-s.tolerance, s.tolerance),
                        estimate=estimate(data, [a, b], ["Q"], lambda m: float(m[a]["Q"] / m[b]["Q"] - 1)),
                        runs=(a, b)))


def deficit_estimate(data, w, h) -> Estimate:
    """1 - Q/Q_n of walls w at placement h, Q_n its no-obstacle run's."""
    a, b = (w, _hlab(h)), (w, "none")
    return estimate(data, [a, b], ["Q"], lambda m: float(1 - m[a]["Q"] / m[b]["Q"]))


def deficit_tests(data, s, S, h) -> list[Test]:
    """Claim 3's two tests at placement h: the smooth role's deficit 1 - Q/Q_n is positive (3a) and near
    smooth_deficit (3b)."""
    hi = _hlab(h)
    e, runs = deficit_estimate(data, S, h), ((S, hi), (S, "none"))
    lo_, hi_ = s.smooth_deficit - s.smooth_deficit_tolerance, s.smooth_deficit + s.smooth_deficit_tolerance
    return [Test("3a", f"1 - Q/Q_n: {S} h_o={hi} > 0", "1 - Q/Q_n", walls=S, h_o=hi, reference_walls=S,
                 reference_h_o="none", region=Region(0.0), estimate=e, runs=runs),
            Test("3b", f"1 - Q/Q_n: {S} h_o={hi} within {lo_:g}..{hi_:g}", "1 - Q/Q_n", walls=S, h_o=hi,
                 reference_walls=S, reference_h_o="none", region=Region(lo_, hi_), estimate=e, runs=runs)]


def claim3_placement(h) -> float:
    """Where claim 3 ("the highest obstacle location") is tested among the placements h: the paper's highest,
    else the highest below it (the lowest where all lie above)."""
    below = [x for x in h if x <= PAPER_HIGHEST_H_O]
    return max(below) if below else min(h)


def _claim3(c, data, s, S, R):
    at = claim3_placement(data.h)
    c.tests += deficit_tests(data, s, S, at)
    if at != PAPER_HIGHEST_H_O:
        c.note = f"tested at h_o = {at:g} d (the paper's highest placement: {PAPER_HIGHEST_H_O:g} d)"


def mean_deficit(w, q, placements, square=False):
    """Mean over the placements of 1 - q/q_n (or its square) of walls w."""
    def f(m):
        r = np.array([m[(w, _hlab(h))][q] / m[(w, "none")][q] for h in placements])
        return float(np.mean((1 - r) ** 2 if square else 1 - r))
    return f


def _all_runs(w, placements):
    return [(w, "none")] + [(w, _hlab(h)) for h in placements]


def _claim4(c, data, s, S, R):
    lo = _hlab(data.h[0])
    runs = [(R, lo), (R, "none"), (S, lo), (S, "none")]
    f = lambda m: float(m[(R, lo)]["Q"] / m[(R, "none")]["Q"] - m[(S, lo)]["Q"] / m[(S, "none")]["Q"])  # noqa: E731
    c.tests.append(Test("4a", f"Q/Q_n: {R} - {S} at h_o={lo} > 0", "Q/Q_n", walls=R, h_o=lo, reference_walls=S,
                        reference_h_o=lo, region=Region(0.0), estimate=estimate(data, runs, ["Q"], f),
                        runs=tuple(runs)))
    runs = _all_runs(S, data.h) + _all_runs(R, data.h)
    fs, fr = mean_deficit(S, "Q", data.h), mean_deficit(R, "Q", data.h)
    c.tests.append(Test("4b", f"mean 1 - Q/Q_n over h_o: {S} - {R} > 0", "mean 1 - Q/Q_n", walls=S, h_o="all",
                        reference_walls=R, reference_h_o="all", region=Region(0.0),
                        estimate=estimate(data, runs, ["Q"], lambda m: fs(m) - fr(m)), runs=tuple(runs)))


def _claim5(c, data, s, S, R):
    labels = [None] + data.h
    hi = _hlab(data.h[-1])
    # 5a: symmetry, pooled over every run (the bins x > 0 with a mirror bin, where every set has both)
    runs, parts, flips = [], [], []
    for w in (S, R):
        for h in labels:
            r = (w, _hlab(h))
            run = data.run(*r)
            v = run["v_y"]
            i, j = complete_mirror_pairs(run["x"], v)
            if not len(i):
                continue
            runs.append(r)
            parts.append((r, i, j))
            # with several fills, whole fills are flipped (a fill's frozen asymmetry is shared by its sets)
            flips.append((r, sign_flip_test(v[:, i] - v[:, j], groups=data.fills(r) if data.two_level else None)))

    p_min = min((f["p"] for _, f in flips if math.isfinite(f["p"])), default=math.nan)
    worst = min(flips, key=lambda rf: rf[1]["p"] if math.isfinite(rf[1]["p"]) else 2.0)[0] if flips else ("", "")
    e, root = distance_estimates(data, runs, ["v_y"], asymmetry2(parts)) if runs else (NONE, None)
    c.tests.append(Test("5a", f"v_y(x) vs v_y(-x), pooled over {len(runs)} runs: D < {s.tolerance:g}",
                        "D^2 v_y(x), v_y(-x)", walls="all", h_o="all", region=Region(upper=s.tolerance**2),
                        estimate=e, root=root, runs=tuple(runs), distance=True, p_difference=p_min,
                        difference_test=f"smallest of {len(flips)} runs' exact sign-flip p ({worst[0]} h_o={worst[1]})",
                        note="; ".join(f"{r[0]} h_o={r[1]}: sign-flip p={f['p']:.3g}" for r, f in flips)))
    for h in labels:
        L = _hlab(h)
        difference_test(c, data, "5b", "v_c", (S, L), (R, L), f"-v_c: {S} h_o={L} - {R} h_o={L} > 0", sign=-1.0)
    for w, key, region in ((R, "5c", Region(upper=s.tolerance**2)), (S, "5d", Region(lower=s.tolerance**2))):
        profile_test(c, data, key, "v_y", (w, hi), (w, "none"), region,
                     f"v_y profile: {w} h_o={hi} vs no obstacle: D {'<' if key == '5c' else '>'} {s.tolerance:g}")


def profile_test(c, data, key, q, a, b, region, label):
    bins = common_bins(data, [a, b], q)
    left = int(np.size(bins) - np.sum(bins))
    e, root = distance_estimates(data, [a, b], [q], distance2(a, b, q, bins)) if bins.any() else (NONE, None)
    perm = permutation_test(data.run(*a)[q][:, bins], data.run(*b)[q][:, bins]) if bins.any() else {"p": math.nan}
    c.tests.append(Test(key, label, f"D^2 {q} profile", walls=a[0], h_o=a[1], reference_walls=b[0],
                        reference_h_o=b[1], region=region, estimate=e, root=root, runs=(a, b), distance=True,
                        p_difference=perm["p"], difference_test="permutation of sets between the two runs",
                        note=f"{left} bin(s) left out (empty in some set)" if left else ""))


def _claim6(c, data, s, S, R):
    above = [h for h in data.h if h > s.unchanged_above]
    for w in (S, R):
        for h in above:
            L = _hlab(h)
            profile_test(c, data, "6a", "phi", (w, L), (w, "none"), Region(upper=s.tolerance**2),
                         f"phi profile: {w} h_o={L} vs no obstacle: D < {s.tolerance:g}")
    if not above:
        c.tests.append(Test("6a", f"no placement above {s.unchanged_above:g} d in this config", "phi profile"))
    for h in [None] + data.h:
        L = _hlab(h)
        difference_test(c, data, "6b", "phi_mean", (S, L), (R, L), f"phi_mean: {S} h_o={L} - {R} h_o={L} > 0")


def _claim7(c, data, s, S, R):
    lo, hi = _hlab(data.h[0]), _hlab(data.h[-1])
    for w in (S, R):
        runs = [(w, hi), (w, lo), (w, "none")]
        f = lambda m, w=w: float((m[(w, hi)]["v_c"] - m[(w, lo)]["v_c"]) / m[(w, "none")]["v_c"])  # noqa: E731
        c.tests.append(Test("7a", f"v_c/v_cn: {w} h_o={hi} - h_o={lo} > 0", "v_c/v_cn", walls=w, h_o=hi,
                            reference_walls=w, reference_h_o=lo, region=Region(0.0),
                            estimate=estimate(data, runs, ["v_c"], f), runs=tuple(runs)))
    both = _all_runs(S, data.h) + _all_runs(R, data.h)
    fs, fr = mean_deficit(S, "v_c", data.h), mean_deficit(R, "v_c", data.h)
    c.tests.append(Test("7b", f"mean 1 - v_c/v_cn over h_o: {S} - {R} > 0", "mean 1 - v_c/v_cn", walls=S,
                        h_o="all", reference_walls=R, reference_h_o="all", region=Region(0.0),
                        estimate=estimate(data, both, ["v_c"], lambda m: fs(m) - fr(m)), runs=tuple(both)))
    ps, pr = mean_deficit(S, "phi_c", data.h, True), mean_deficit(R, "phi_c", data.h, True)
    c.tests.append(Test("7c", f"mean (1 - phi_c/phi_cn)^2 over h_o: {R} - {S} > 0", "mean (1 - phi_c/phi_cn)^2",
                        walls=R, h_o="all", reference_walls=S, reference_h_o="all", region=Region(0.0),
                        estimate=estimate(data, both, ["phi_c"], lambda m: pr(m) - ps(m)), runs=tuple(both)))
    vs, vr = mean_deficit(S, "v_c", data.h, True), mean_deficit(R, "v_c", data.h, True)
    c.tests.append(Test("7d", "mean (1 - v_c/v_cn)^2 - mean (1 - phi_c/phi_cn)^2, both systems > 0",
                        "mean (1 - v_c/v_cn)^2 - mean (1 - phi_c/phi_cn)^2", walls="all", h_o="all",
                        region=Region(0.0), runs=tuple(both),
                        estimate=estimate(data, both, ["v_c", "phi_c"],
                                          lambda m: 0.5 * (vs(m) + vr(m)) - 0.5 * (ps(m) + pr(m)))))


CLAIMS = (_claim1, _claim2, _claim3, _claim4, _claim5, _claim6, _claim7)


# -- tables --------------------------------------------------------------------------------------
def _criterion(c: Claim, settings: Settings) -> str:
    keys = list(dict.fromkeys(t.criterion for t in c.tests if t.criterion))
    text = "; ".join(CRITERIA[k][1] for k in keys)
    return (text.replace("smooth_deficit_tolerance", f"{settings.smooth_deficit_tolerance:g}")
            .replace("smooth_deficit", f"{settings.smooth_deficit:g}").replace("unchanged_above", f"{settings.unchanged_above:g} d")
            + f" (tolerance = {settings.tolerance:g}; family-wise alpha = {settings.alpha:g}, Holm)")


def to_frame(claims: list[Claim], settings: Settings) -> pd.DataFrame:
    """One row per claim with the numbers as text: the report's Markdown table (claims.md)."""
    return pd.DataFrame([{"claim": c.number, "statement": STATEMENTS[c.number],
                          "criterion": _criterion(c, settings), "numbers": c.numbers(), "verdict": c.verdict}
                         for c in claims])


def roles_line(roles: dict, systems: dict) -> str:
    """The sentence before the claims' table: which system played each role (claims.roles), what a
    role no system plays leaves unresolved, and the systems not in the claims."""
    def played_by(role):
        name = roles.get(role)
        if name is None:
            needing = [str(n) for n, r in CLAIM_ROLES.items() if role in r]
            return (f"the {role} role: no system of the config (`claims.roles.{role}`), so claims "
                    f"{', '.join(needing)} are not resolved")
        s = systems.get(name) or {}
        label = f", {s['label']}" if s.get("label") else ""
        return (f"the {role} role: system `{name}` ({s.get('count', '?')} grains{label}, front/rear friction "
                f"{s.get('front', float('nan')):g} / {s.get('rear', float('nan')):g})")

    others = [n for n in systems if n not in roles.values()]
    return ("Roles of the systems in the claims (config `claims.roles`): "
            + "; ".join(played_by(r) for r in ROLES) + "."
            + (f" Not in the claims: {', '.join(f'`{n}`' for n in others)}." if others else ""))


def markdown(claims: list[Claim], settings: Settings, roles: dict, systems: dict) -> str:
    """claims.md, the claims' table of REPORT.md: the roles' sentence, then one row a claim (statement,
    criterion, each test's estimate and interval, the verdict)."""
    lines = [roles_line(roles, systems), "",
             "| # | claim | criterion | numbers (each test: its estimate [interval at its Holm level]) | verdict |",
             "| --- | --- | --- | --- | --- |"]
    lines += [f"| {r.claim} | {_cell(r.statement)} | {_cell(r.criterion)} | {_cell(r.numbers)} | **{r.verdict}** |"
              for r in to_frame(claims, settings).itertuples()]
    return "\n".join(lines) + "\n"


SUMMARY_COLUMNS = ["claim", "statement", "criterion", "roles", "verdict", "tests", "tests_yes", "tests_no",
                   "tests_unresolved", "reason"]


def summary_frame(claims: list[Claim], settings: Settings) -> pd.DataFrame:
    """One row per claim: verdict, how many tests said what, and a short reason (tables/claims.csv)."""
    rows = []
    for c in claims:
        outcomes = [t.outcome for t in c.tests]
        rows.append({"claim": c.number, "statement": STATEMENTS[c.number], "criterion": _criterion(c, settings),
                     "roles": c.roles_text, "verdict": c.verdict, "tests": len(outcomes),
                     "tests_yes": outcomes.count(YES), "tests_no": outcomes.count(NO),
                     "tests_unresolved": outcomes.count(UNRESOLVED), "reason": c.reason()})
    return pd.DataFrame(rows, columns=SUMMARY_COLUMNS)


TEST_COLUMNS = ["claim", "test", "criterion_key", "label", "quantity", "unit", "walls", "h_o_label",
                "reference_walls", "reference_h_o_label", "runs", "estimate", "plug_in", "error", "dof",
                "region_lower", "region_upper", "level", "interval_low", "interval_high", "squared_distance", "D",
                "D_low", "D_high", "decision_estimate", "decision_error", "decision_lower",
                "decision_upper", "noise", "p_holds", "p_fails", "holm_rank", "family_size", "alpha",
                "p_difference", "difference_test", "outcome", "note"]


def _unit(quantity: str) -> str:
    return UNITS.get(quantity, "1" if quantity else "")


def _root(v) -> float:
    return math.sqrt(max(v, 0.0)) if math.isfinite(v) else math.nan


def long_frame(claims: list[Claim], settings: Settings) -> pd.DataFrame:
    """One row per elementary test with its numbers as numbers (tables/claims_tests.csv, docs/tables.md)."""
    m = sum(1 for c in claims for t in c.tests if t.decided_in is None)   # the tests of this family
    rows = []
    for c in claims:
        for i, t in enumerate(c.tests, 1):
            e = t.estimate
            de, dr = t.decision()
            rows.append({
                "claim": c.number, "test": i, "criterion_key": t.criterion, "label": t.label,
                "quantity": t.quantity, "unit": _unit(t.quantity), "walls": t.walls, "h_o_label": t.h_o,
                "reference_walls": t.reference_walls, "reference_h_o_label": t.reference_h_o,
                "runs": "; ".join(f"{w}/{h}" for w, h in t.runs), "estimate": e.value, "plug_in": e.plain,
                "error": e.se, "dof": e.dof, "region_lower": t.region.lower, "region_upper": t.region.upper,
                "level": t.level, "interval_low": t.low, "interval_high": t.high,
                "squared_distance": t.distance,
                "D": _root(e.value) if t.distance else math.nan,
                "D_low": _root(t.low) if t.distance else math.nan,
                "D_high": _root(t.high) if t.distance else math.nan,
                "decision_estimate": de.value, "decision_error": de.se, "decision_lower": dr.lower,
                "decision_upper": dr.upper, "noise": t.bias if t.distance else math.nan,
                "p_holds": t.p_holds, "p_fails": t.p_fails, "holm_rank": t.holm_rank, "family_size": m,
                "alpha": settings.alpha, "p_difference": t.p_difference, "difference_test": t.difference_test,
                "outcome": t.outcome, "note": t.note,
            })
    return pd.DataFrame(rows, columns=TEST_COLUMNS)


# -- REPORT.md -----------------------------------------------------------------------------------
def criteria_markdown(settings: Settings) -> str:
    """The criteria table: per kind of test the paper's sentence, the criterion (with this config's
    numbers) and why it is a fair reading."""
    def fill(text):
        return (text.replace("smooth_deficit_tolerance", f"{settings.smooth_deficit_tolerance:g}")
                .replace("smooth_deficit", f"{settings.smooth_deficit:g}")
                .replace("unchanged_above", f"{settings.unchanged_above:g} d")
                .replace("tolerance^2", f"{settings.tolerance:g}^2").replace("tolerance", f"{settings.tolerance:g}"))
    rows = ["| test | the paper's sentence | criterion | why this reading |", "| --- | --- | --- | --- |"]
    rows += [f"| {k} | \"{_cell(q)}\" | {_cell(fill(c))} | {_cell(w)} |" for k, (q, c, w) in CRITERIA.items()]
    return "\n".join(rows) + "\n"


def _cell(text) -> str:
    """Text for a Markdown table's cell: a '|' escaped."""
    return str(text).replace("|", "\\|").replace("\n", " ")


def comparison_markdown(previous: pd.DataFrame, summary: pd.DataFrame, source: str, run: str) -> str:
    """The previous rule's verdicts on this run (`previous`: run, claim, verdict, reason) beside this rule's
    (summary_frame); a line saying there are none where the record has no row of this run."""
    previous = previous[previous["run"] == run]
    if previous.empty:
        return (f"No verdicts of the previous rule are recorded for run `{run}` (workflow/report/previous_rule.csv "
                "holds the default run's).\n")
    prev = {int(r.claim): r for r in previous.itertuples()}
    rows = ["| claim | previous rule | this rule | this rule's reason |", "| --- | --- | --- | --- |"]
    for r in summary.itertuples():
        p = prev.get(int(r.claim))
        rows.append(f"| {r.claim} | {p.verdict if p is not None else '—'}"
                    + (f" ({_cell(p.reason)})" if p is not None and p.verdict != 'holds' else "")
                    + f" | **{r.verdict}** | {_cell(r.reason)} |")
    return (f"The criteria changed with this rule (issue 16): the verdicts by the previous one, {source}, beside "
            "this rule's.\n\n" + "\n".join(rows) + "\n")

"""The seven claims of the paper (reproduction-notes.md), each tested on the tidy tables.

Every elementary test has three outcomes:
  yes         the data say so beyond the error bars
  no          the data say the opposite beyond the error bars
  unresolved  the error bars are too large to tell
and a claim's verdict combines its tests: "fails" if any test is no, "holds" if all are yes, else
"not resolved at these error bars".

Criteria (n = claims.n_sigma, s = combined standard error sqrt(s_a^2 + s_b^2) of independent runs):
  a > b         yes if a - b > n s; no if b - a > n s.
  a = b (tol)   an equivalence test: yes if |a - b| + n s <= tol (the whole n-sigma interval lies within
                the tolerance, so weak data cannot "confirm" an equality); no if |a - b| > n s and
                |a - b| > tol; else unresolved. tol is relative to |b| (claims.tolerance).
  profiles equal: the same on the relative RMS difference D = rms(a - b) / rms(b) with noise
                E = rms(s) / rms(b): yes if D + n E <= tol; no if the chi^2 of the difference has
                p < alpha / m (alpha = two-sided n-sigma level, m = number of profile pairs in the claim,
                a Bonferroni correction) and D > tol; else unresolved.
  symmetric profile (claim 5, v_y(x) = v_y(-x)): the same rule on the paired differences of each set,
                d_k(x) = v_k(x) - v_k(-x) for the bins x > 0 (tables/profiles_sets.csv): D = rms(mean d) /
                rms(v), E = rms(sem of d) / rms(v), and p from the exact sign-flip test of the sets
                (stats.paired_difference, docs/statistics.md "The symmetry finding"). v(x) and v(-x) of
                one run come from the same sets, so they are not independent profiles, and per-bin errors
                from a few sets are not exact: the unpaired chi^2 misjudges both.

Roles: the claims compare the paper's smooth and rough front/rear walls. Which systems of the config play
those roles is `claims.roles` (analysis.config_check.resolve_roles); evaluate() takes them as
roles={"smooth": name, "rough": name}. A claim whose role no system plays (None, or a system without
runs) is not resolved, with one test saying so; systems that play no role do not enter the claims.

Two tables come out (docs/tables.md): one row per elementary test with its numbers as numbers
(long_frame, tables/claims_tests.csv), and one row per claim with its verdict and a short reason
(summary_frame, tables/claims.csv). to_frame keeps the numbers as text, for the report's Markdown table.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from .config_check import ROLES
from .stats import chi2_difference, paired_difference, two_sided_p
from .tables import h_o_column

YES, NO, UNRESOLVED = "yes", "no", "unresolved"
VERDICT = {YES: "holds", NO: "fails", UNRESOLVED: "not resolved at these error bars"}
# The verdict of a claim whose role no system plays (roles: "rough role", "smooth and rough roles")
UNPLAYED = "not resolved: no system plays the {roles}"
# The roles each claim compares (claim 3 is about smooth walls alone)
CLAIM_ROLES = {1: ROLES, 2: ROLES, 3: ("smooth",), 4: ROLES, 5: ROLES, 6: ROLES, 7: ROLES}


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

# Units of the tests' quantities (reduced units: length d, mass rho d^3, time sqrt(d/g); docs/tables.md)
UNITS = {"Q": "rho d^3 sqrt(g/d)", "v_c": "sqrt(g d)"}


@dataclass
class Settings:
    n_sigma: float = 2.0
    tolerance: float = 0.05             # relative tolerance of equality tests
    smooth_deficit: float = 0.10        # claim 3: "about 10 % below"
    smooth_deficit_tolerance: float = 0.05
    unchanged_above: float = 10.0       # claim 6: profiles unchanged for h_o > this

    @property
    def alpha(self) -> float:
        return two_sided_p(self.n_sigma)


@dataclass
class Test:
    """One elementary test. outcome and text are what the Markdown table shows; the other fields are
    the same numbers for the long table (long_frame). `value` is the tested quantity of (walls, h_o);
    `reference` what it is compared with: the same or another quantity (reference_quantity) of
    (reference_walls, reference_h_o), or a constant of the criterion when reference_quantity is ''."""

    outcome: str
    text: str
    quantity: str = ""
    relation: str = ""                  # '>', '<', '=', 'not >', 'profiles =', 'profiles !=', ''
    walls: str = ""
    h_o: str = ""                       # a label: '5', 'none'; 'all' = over every placement
    value: float = math.nan
    error: float = math.nan
    reference_quantity: str = ""
    reference_walls: str = ""
    reference_h_o: str = ""
    reference: float = math.nan
    reference_error: float = math.nan
    tolerance: float = math.nan         # absolute for '=', relative (on D) for profile tests
    profile: dict = field(default_factory=dict)  # D, E, chi2, dof, p, p_threshold
    group: str = ""                     # tests shown as one summary entry in the Markdown numbers
    note: str = ""                      # what the numbers do not say (e.g. the threshold h_o of claim 5)

    @property
    def label(self) -> str:
        """A short name without numbers: 'Q: smooth h_o=5 > rough h_o=5'."""
        case = _case(self.walls, self.h_o)
        if self.reference_quantity:
            ref = _case(self.reference_walls, self.reference_h_o)
            if self.reference_quantity != self.quantity:   # another quantity of the same run(s)
                ref = self.reference_quantity if ref == case else f"{self.reference_quantity} {ref}"
        elif math.isfinite(self.reference):
            ref = f"{self.reference:g}"
        else:
            return self.text
        return f"{self.quantity}: {case} {self.relation} {ref}"


def _case(walls, h_o) -> str:
    return " ".join(x for x in (walls, f"h_o={h_o}" if h_o else "") if x)


@dataclass
class Claim:
    number: int
    tests: list = field(default_factory=list)
    note: str = ""
    roles: dict = field(default_factory=dict)     # role -> the system that played it (None: none did)
    unplayed: list = field(default_factory=list)  # the roles it needs that no system played

    @property
    def outcome(self) -> str:
        return all_of(t.outcome for t in self.tests)

    @property
    def verdict(self) -> str:
        return unplayed_verdict(self.unplayed) if self.unplayed else VERDICT[self.outcome]

    @property
    def roles_text(self) -> str:
        """'smooth: smooth; rough: rough': the systems that played this claim's roles ('none')."""
        return "; ".join(f"{r}: {self.roles.get(r) or 'none'}" for r in CLAIM_ROLES[self.number])

    def numbers(self) -> str:
        parts, groups = [], set()
        for t in self.tests:
            if not t.group:
                parts.append(f"{t.text} [{t.outcome}]")
                continue
            if t.group in groups:
                continue
            groups.add(t.group)
            g = [u for u in self.tests if u.group == t.group]
            yes = sum(u.outcome == YES for u in g)
            parts.append(f"{t.group} in {yes}/{len(g)} runs [{all_of(u.outcome for u in g)}]")
            parts += [f"{u.text} [{u.outcome}]" for u in g if u.outcome != YES]
        if self.note:
            parts.append(self.note)
        return "; ".join(parts)

    def reason(self, most: int = 3) -> str:
        """Why the verdict: the tests that decide it, by number and name (their numbers are in the long
        table)."""
        n = len(self.tests)
        if self.unplayed:
            return "; ".join(f"{t.text} (config {t.note})" for t in self.tests)
        if self.outcome == YES:
            text = f"all {n} tests yes"
        else:
            key = NO if self.outcome == NO else UNRESOLVED
            bad = [(i, t) for i, t in enumerate(self.tests, 1) if t.outcome == key]
            named = "; ".join(f"#{i} {t.label}" for i, t in bad[:most])
            more = f"; +{len(bad) - most} more" if len(bad) > most else ""
            text = f"{len(bad)} of {n} tests {key}: {named}{more}"
        return f"{text} ({self.note})" if self.note else text


# -- elementary tests ----------------------------------------------------------------------------
def all_of(outcomes) -> str:
    outcomes = list(outcomes)
    if NO in outcomes:
        return NO
    return YES if outcomes and all(o == YES for o in outcomes) else UNRESOLVED


def negate(outcome: str) -> str:
    return {YES: NO, NO: YES}.get(outcome, UNRESOLVED)


def greater(a, sa, b, sb, n) -> str:
    d, s = a - b, math.hypot(_finite(sa), _finite(sb))
    if not (math.isfinite(d) and s > 0):
        return UNRESOLVED
    return YES if d > n * s else NO if -d > n * s else UNRESOLVED


def equal(a, sa, b, sb, n, tol) -> str:
    d, s, t = abs(a - b), math.hypot(_finite(sa), _finite(sb)), tol * abs(b)
    if not (math.isfinite(d) and s > 0):
        return UNRESOLVED
    if d + n * s <= t:
        return YES
    return NO if d > n * s and d > t else UNRESOLVED


def profile_comparison(a, sa, b, sb, settings: Settings, m: int = 1) -> tuple[str, dict]:
    """The profile-equality test and its numbers: D, E, chi2, dof, p and the p threshold alpha / m."""
    a, sa, b, sb = (np.asarray(x, dtype=float) for x in (a, sa, b, sb))
    ok = np.isfinite(a) & np.isfinite(b) & np.isfinite(sa) & np.isfinite(sb)
    a, sa, b, sb = a[ok], sa[ok], b[ok], sb[ok]
    scale = math.sqrt(np.mean(b**2)) if len(b) else 0.0
    if scale == 0:
        return UNRESOLVED, {}
    D = math.sqrt(np.mean((a - b) ** 2)) / scale
    E = math.sqrt(np.mean(sa**2 + sb**2)) / scale
    chi2, dof, p = chi2_difference(a, sa, b, sb)
    return profile_outcome(D, E, p, settings, m), {"D": D, "E": E, "chi2": chi2, "dof": dof, "p": p,
                                                    "p_threshold": settings.alpha / m}


def profile_outcome(D, E, p, settings: Settings, m: int = 1) -> str:
    """The profile criterion: yes if D + n E <= tol; no if p < alpha / m and D > tol; else unresolved."""
    if D + settings.n_sigma * E <= settings.tolerance:
        return YES
    if p < settings.alpha / m and D > settings.tolerance:
        return NO
    return UNRESOLVED


def symmetry_comparison(x, v_sets, settings: Settings, m: int = 1) -> tuple[str, dict]:
    """The paired symmetry test of one run: v_sets (sets x bins at positions x, NaN = no value) against
    its mirror image, over the bins x > 0 that have a bin at -x. The numbers: D, E, chi2 (= S, the sign
    flip statistic), dof (= the bins in S), p (sign-flip), p_threshold, sets, flips, exact, p_min."""
    x, v_sets = np.asarray(x, dtype=float), np.asarray(v_sets, dtype=float)
    width = np.max(np.abs(x)) if len(x) else 0.0
    pos = list(np.flatnonzero(x > 1e-9 * width))
    mirror = [int(np.argmin(np.abs(x + x[i]))) for i in pos]
    pairs = [(i, j) for i, j in zip(pos, mirror) if abs(x[i] + x[j]) <= 1e-9 * width]
    if not pairs:
        return UNRESOLVED, {}
    num = paired_difference(v_sets[:, [i for i, _ in pairs]], v_sets[:, [j for _, j in pairs]])
    if not num:
        return UNRESOLVED, {}
    num = {"D": num["D"], "E": num["E"], "chi2": num["S"], "dof": num["bins"], "p": num["p"],
           "p_threshold": settings.alpha / m, **{k: num[k] for k in ("sets", "flips", "exact", "p_min")}}
    return profile_outcome(num["D"], num["E"], num["p"], settings, m), num


def _symmetry_text(num: dict) -> str:
    if not num:
        return "no data"
    return (f"D={num['D']:.3f} E={num['E']:.3f} S={num['chi2']:.1f} over {num['dof']} bins "
            f"p={num['p']:.2g} (sign flips of {num['sets']} sets)")


def _symmetry_note(num: dict) -> str:
    """How p was found, and whether it could ever pass the threshold."""
    if not num:
        return ""
    how = (f"exact over 2^{num['sets']} = {num['flips']} sign flips" if num["exact"]
           else f"{num['flips']} random sign flips (fixed seed)")
    note = (f"S = sum of paired t^2 over {num['dof']} bins (chi2 column), p from the sign-flip test of "
            f"{num['sets']} sets, {how}; smallest attainable p = {num['p_min']:.2g}")
    if num["p_min"] >= num["p_threshold"]:
        note += f" >= p_threshold {num['p_threshold']:.2g}: with {num['sets']} sets this test can never say no"
    return note


def profiles_equal(a, sa, b, sb, settings: Settings, m: int = 1) -> tuple[str, str]:
    outcome, num = profile_comparison(a, sa, b, sb, settings, m)
    return outcome, _profile_text(num)


def _profile_text(num: dict) -> str:
    if not num:
        return "no data"
    return f"D={num['D']:.3f} E={num['E']:.3f} chi2/dof={num['chi2']:.1f}/{num['dof']} p={num['p']:.2g}"


def _finite(x) -> float:
    return float(x) if np.isfinite(x) else 0.0


def pm(v, s, digits=3) -> str:
    return f"{v:.{digits}g}±{s:.2g}"


def compare(relation, quantity, case, a, sa, ref_case, b, sb, n, text, reference_quantity=None) -> Test:
    """A test of a against b with combined error: relation '>' (a > b), '<' (a < b) or 'not >' (no
    significant a > b: no if a > b beyond n s, else yes). case = (walls, h_o label)."""
    if relation == ">":
        outcome = greater(a, sa, b, sb, n)
    elif relation == "<":
        outcome = greater(b, sb, a, sa, n)
    elif relation == "not >":
        outcome = NO if greater(a, sa, b, sb, n) == YES else YES
    else:
        raise ValueError(f"unknown relation {relation!r}")
    return Test(outcome, text, quantity=quantity, relation=relation, walls=case[0], h_o=case[1],
                value=float(a), error=float(sa), reference_quantity=reference_quantity or quantity,
                reference_walls=ref_case[0], reference_h_o=ref_case[1], reference=float(b),
                reference_error=float(sb))


def profile_test(quantity, case, ref_case, outcome, num, text, settings, differ=False, group="") -> Test:
    return Test(negate(outcome) if differ else outcome, text, quantity=quantity,
                relation="profiles !=" if differ else "profiles =", walls=case[0], h_o=case[1],
                reference_quantity=quantity, reference_walls=ref_case[0], reference_h_o=ref_case[1],
                tolerance=settings.tolerance, profile=num, group=group)


# -- table access --------------------------------------------------------------------------------
class Tables:
    """runs.csv (one row per walls and h_o) and profiles.csv (one row per walls, h_o and bin)."""

    def __init__(self, runs: pd.DataFrame, profiles: pd.DataFrame, profiles_sets: pd.DataFrame | None = None):
        self.runs = runs
        self.profiles = profiles
        if profiles_sets is not None and "h_o" not in profiles_sets:
            profiles_sets = profiles_sets.assign(h_o=h_o_column(profiles_sets["h_o_label"]))
        self.profiles_sets = profiles_sets   # profiles_sets.csv: one row per walls, h_o, set and bin
        self.h = sorted(float(v) for v in runs["h_o"].dropna().unique())

    def run(self, walls, h):
        return self.runs[(self.runs.walls == walls) & _h_mask(self.runs, h)].iloc[0]

    def value(self, walls, h, col):
        r = self.run(walls, h)
        return float(r[col]), float(r[f"{col}_sem"])

    def profile(self, walls, h, col):
        p = self.profiles[(self.profiles.walls == walls) & _h_mask(self.profiles, h)].sort_values("x_over_R")
        return p["x_over_R"].to_numpy(), p[col].to_numpy(), p[f"{col}_sem"].to_numpy()

    def set_profiles(self, walls, h, col):
        """Bin positions x_over_R (sorted) and the per-set profiles of col, sets x bins (NaN where a set
        has no value), from profiles_sets.csv; None without that table."""
        if self.profiles_sets is None:
            return None
        p = self.profiles_sets[(self.profiles_sets.walls == walls) & _h_mask(self.profiles_sets, h)]
        if p.empty:
            raise ValueError(f"profiles_sets: no per-set profiles of walls={walls} h_o={_hlab(h)}")
        if p.duplicated(["set", "x_over_R"]).any():
            raise ValueError(f"profiles_sets: walls={walls} h_o={_hlab(h)} has a (set, x_over_R) twice")
        table = p.pivot(index="set", columns="x_over_R", values=col).sort_index(axis=1)
        return table.columns.to_numpy(dtype=float), table.to_numpy(dtype=float)

    def mean_deficit(self, walls, col, absolute=False):
        """Mean over the placements of 1 - ratio (or |1 - ratio|), with its propagated error."""
        vals = [self.value(walls, h, col) for h in self.h]
        d = [abs(1 - v) if absolute else 1 - v for v, _ in vals]
        return float(np.mean(d)), math.sqrt(sum(_finite(s) ** 2 for _, s in vals)) / len(vals)


def _h_mask(df, h):
    return df["h_o"].isna() if h is None else np.isclose(df["h_o"], h)


def _hlab(h):
    return "none" if h is None else f"{h:g}"


# -- the claims ----------------------------------------------------------------------------------
def evaluate(runs: pd.DataFrame, profiles: pd.DataFrame, settings: Settings, roles=None,
             profiles_sets: pd.DataFrame | None = None) -> list[Claim]:
    """The seven claims; roles: {role: system} (default: the systems named smooth and rough);
    profiles_sets: the per-set profiles (tables/profiles_sets.csv) for claim 5's paired symmetry test
    (without them, the unpaired chi^2 of the mean profiles, said so in each test's note)."""
    t = Tables(runs, profiles, profiles_sets)
    if not t.h:
        raise ValueError("claims need at least one obstacle placement")
    have = set(runs["walls"])
    given = roles or {}
    roles = {r: (w if w in have else None) for r, w in ((r, given.get(r, r)) for r in ROLES)}
    claims = []
    for number, claim in enumerate(CLAIMS, 1):
        unplayed = [r for r in CLAIM_ROLES[number] if roles[r] is None]
        c = Claim(number, roles={r: roles[r] for r in CLAIM_ROLES[number]}, unplayed=unplayed)
        if unplayed:
            c.tests = [Test(UNRESOLVED, f"no system plays the {r} role", note=f"claims.roles.{r}") for r in unplayed]
        else:
            claim(c, t, settings, roles["smooth"], roles["rough"])
        claims.append(c)
    return claims


def _claim1(c, t, settings, S, R):
    n, labels, L = settings.n_sigma, [None] + t.h, _hlab
    for h in labels:
        (qs, ss), (qr, sr) = t.value(S, h, "Q"), t.value(R, h, "Q")
        c.tests.append(compare(">", "Q", (S, L(h)), qs, ss, (R, L(h)), qr, sr, n,
                               f"h_o={L(h)}: Q_{S}={pm(qs, ss)} > Q_{R}={pm(qr, sr)}"))


def _claim2(c, t, settings, S, R):
    n, L = settings.n_sigma, _hlab
    lo, hi = t.h[0], t.h[-1]
    for w in (S, R):
        (a, sa), (b, sb) = t.value(w, hi, "Q"), t.value(w, lo, "Q")
        c.tests.append(compare(">", "Q", (w, L(hi)), a, sa, (w, L(lo)), b, sb, n,
                               f"{w}: Q(h_o={hi:g})={pm(a, sa)} > Q(h_o={lo:g})={pm(b, sb)}"))
        pairs = list(zip(t.h, t.h[1:]))
        drops = [(h1, h2) for h1, h2 in pairs if greater(*t.value(w, h1, "Q"), *t.value(w, h2, "Q"), n) == YES]
        text = f"{w}: no significant drop of Q between successive h_o" + (f" (drops at {drops})" if drops else "")
        if pairs:   # the numbers of the pair with the largest drop in units of its combined error
            h1, h2 = max(pairs, key=lambda p: _z(*t.value(w, p[0], "Q"), *t.value(w, p[1], "Q")))
            test = compare("not >", "Q", (w, L(h1)), *t.value(w, h1, "Q"), (w, L(h2)), *t.value(w, h2, "Q"), n, text)
        else:
            test = Test(YES, text, quantity="Q", relation="not >", walls=w)
        test.note = "drops at h_o " + ", ".join(f"{x:g} -> {y:g}" for x, y in drops) if drops else ""
        c.tests.append(test)
    (a, sa), (b, sb) = t.value(R, hi, "Q"), t.value(R, None, "Q")
    c.tests.append(Test(equal(a, sa, b, sb, n, settings.tolerance),
                        f"{R}: Q(h_o={hi:g})={pm(a, sa)} = Q_n={pm(b, sb)} within {settings.tolerance:.0%}",
                        quantity="Q", relation="=", walls=R, h_o=L(hi), value=a, error=sa,
                        reference_quantity="Q", reference_walls=R, reference_h_o="none", reference=b,
                        reference_error=sb, tolerance=settings.tolerance * abs(b)))


def _claim3(c, t, settings, S, R):
    n, L, hi = settings.n_sigma, _hlab, t.h[-1]
    r, s = t.value(S, hi, "Q_ratio")
    c.tests.append(Test(greater(1.0, 0.0, r, s, n), f"{S}: Q/Q_n(h_o={hi:g})={pm(r, s)} < 1",
                        quantity="Q_ratio", relation="<", walls=S, h_o=L(hi), value=r, error=s,
                        reference=1.0, reference_error=0.0))
    target = settings.smooth_deficit
    dev = abs((1 - r) - target)
    out = (YES if dev + n * _finite(s) <= settings.smooth_deficit_tolerance else
           NO if dev > n * _finite(s) and dev > settings.smooth_deficit_tolerance else UNRESOLVED)
    c.tests.append(Test(out, f"deficit 1-Q/Q_n={1 - r:.3f} is {target:.2f}±{settings.smooth_deficit_tolerance:.2f}",
                        quantity="1 - Q_ratio", relation="=", walls=S, h_o=L(hi), value=1 - r, error=s,
                        reference=target, reference_error=0.0, tolerance=settings.smooth_deficit_tolerance))
    if hi < 25:
        c.note = f"highest placement here is {hi:g} d (paper: 25 d)"


def _claim4(c, t, settings, S, R):
    n, L, lo = settings.n_sigma, _hlab, t.h[0]
    (rr, sr), (rs, ss) = t.value(R, lo, "Q_ratio"), t.value(S, lo, "Q_ratio")
    c.tests.append(compare(">", "Q_ratio", (R, L(lo)), rr, sr, (S, L(lo)), rs, ss, n,
                           f"h_o={lo:g}: Q/Q_n {R}={pm(rr, sr)} > {S}={pm(rs, ss)}"))
    (ds, sds), (dr, sdr) = t.mean_deficit(S, "Q_ratio"), t.mean_deficit(R, "Q_ratio")
    c.tests.append(compare(">", "mean 1 - Q_ratio", (S, "all"), ds, sds, (R, "all"), dr, sdr, n,
                           f"mean deficit 1-Q/Q_n over h_o: {S}={pm(ds, sds)} > {R}={pm(dr, sdr)}"))


def _claim5(c, t, settings, S, R):
    n, labels, L, hi = settings.n_sigma, [None] + t.h, _hlab, t.h[-1]
    for w in (S, R):
        for h in labels:
            per_set = t.set_profiles(w, h, "v_y")
            if per_set is not None:   # the paired test (docs/statistics.md, "The symmetry finding")
                out, num = symmetry_comparison(*per_set, settings, m=2 * len(labels))
                text, note = _symmetry_text(num), _symmetry_note(num)
                num = {k: num[k] for k in ("D", "E", "chi2", "dof", "p", "p_threshold")} if num else num
            else:                     # no per-set profiles: the unpaired chi^2 of the mean profiles
                x, v, s = t.profile(w, h, "v_y")
                pos = x > 1e-9
                mirror = np.array([np.argmin(np.abs(x + xi)) for xi in x[pos]])
                out, num = profile_comparison(v[pos], s[pos], v[mirror], s[mirror], settings, m=2 * len(labels))
                text = _profile_text(num)
                note = "unpaired chi^2 of the mean profiles (no per-set profiles given): v_y(x) and v_y(-x) are not independent"
            test = profile_test("v_y(x>0)", (w, L(h)), (w, L(h)), out, num,
                                f"{w} h_o={L(h)} v_y(x) vs v_y(-x): {text}", settings,
                                group="symmetric v_y profiles")
            test.reference_quantity = "v_y(-x)"
            test.note = note
            c.tests.append(test)
    for h in labels:
        (vs, ss), (vr, sr) = t.value(S, h, "v_c"), t.value(R, h, "v_c")
        # grains leave downward (v_c < 0): faster with smooth walls is v_c smooth < v_c rough
        c.tests.append(compare("<", "v_c", (S, L(h)), vs, ss, (R, L(h)), vr, sr, n,
                               f"h_o={L(h)}: -v_c {S}={pm(-vs, ss)} > {R}={pm(-vr, sr)}"))
    for w, want in ((R, YES), (S, NO)):
        _, vn, sn = t.profile(w, None, "v_y")
        eq = {h: profile_comparison(*t.profile(w, h, "v_y")[1:], vn, sn, settings, m=2 * len(t.h)) for h in t.h}
        out_hi, num_hi = eq[hi]
        above = [h for h in t.h if all(eq[g][0] == YES for g in t.h if g >= h)]
        thr = f", coincide for h_o >= {above[0]:g}" if above else ""
        verb = "coincides with" if want == YES else "differs from"
        test = profile_test("v_y profile", (w, L(hi)), (w, "none"), out_hi, num_hi,
                            f"{w}: v_y profile at h_o={hi:g} {verb} no-obstacle ({_profile_text(num_hi)}){thr}",
                            settings, differ=want == NO)
        test.note = thr.lstrip(", ")
        c.tests.append(test)


def _claim6(c, t, settings, S, R):
    n, labels, L = settings.n_sigma, [None] + t.h, _hlab
    above = [h for h in t.h if h > settings.unchanged_above]
    for w in (S, R):
        _, pn, sn = t.profile(w, None, "phi")
        for h in above:
            out, num = profile_comparison(*t.profile(w, h, "phi")[1:], pn, sn, settings, m=2 * len(above))
            c.tests.append(profile_test("phi profile", (w, L(h)), (w, "none"), out, num,
                                        f"{w} h_o={h:g}: phi profile = no-obstacle ({_profile_text(num)})", settings))
    if not above:
        c.tests.append(Test(UNRESOLVED, f"no placement above {settings.unchanged_above:g} d in this config",
                            quantity="phi profile"))
    for h in labels:
        (ps, ss), (pr, sr) = t.value(S, h, "phi_mean"), t.value(R, h, "phi_mean")
        c.tests.append(compare(">", "phi_mean", (S, L(h)), ps, ss, (R, L(h)), pr, sr, n,
                               f"h_o={L(h)}: aperture-mean phi {S}={pm(ps, ss)} > {R}={pm(pr, sr)}"))


def _claim7(c, t, settings, S, R):
    n, lo, hi = settings.n_sigma, t.h[0], t.h[-1]
    L = _hlab
    for w in (S, R):
        (a, sa), (b, sb) = t.value(w, hi, "v_c_ratio"), t.value(w, lo, "v_c_ratio")
        qa, qb = t.value(w, hi, "Q_ratio")[0], t.value(w, lo, "Q_ratio")[0]
        c.tests.append(compare(">" if qa > qb else "<", "v_c_ratio", (w, L(hi)), a, sa, (w, L(lo)), b, sb, n,
                               f"{w}: v_c/v_cn moves like Q/Q_n from h_o={lo:g} to {hi:g}: {pm(b, sb)} -> {pm(a, sa)}"))
    (ds, sds), (dr, sdr) = t.mean_deficit(S, "v_c_ratio"), t.mean_deficit(R, "v_c_ratio")
    c.tests.append(compare(">", "mean 1 - v_c_ratio", (S, "all"), ds, sds, (R, "all"), dr, sdr, n,
                           f"mean deficit 1-v_c/v_cn: {S}={pm(ds, sds)} > {R}={pm(dr, sdr)}"))
    (ps, sps), (pr, spr) = (t.mean_deficit(w, "phi_c_ratio", absolute=True) for w in (S, R))
    c.tests.append(compare(">", "mean |1 - phi_c_ratio|", (R, "all"), pr, spr, (S, "all"), ps, sps, n,
                           f"mean |1-phi_c/phi_cn|: {R}={pm(pr, spr)} > {S}={pm(ps, sps)}"))
    for w in (S, R):
        (dv, sv), (dp, sp) = t.mean_deficit(w, "v_c_ratio", absolute=True), t.mean_deficit(w, "phi_c_ratio", absolute=True)
        c.tests.append(compare(">", "mean |1 - v_c_ratio|", (w, "all"), dv, sv, (w, "all"), dp, sp, n,
                               f"{w}: mean |1-v_c/v_cn|={pm(dv, sv)} > |1-phi_c/phi_cn|={pm(dp, sp)}",
                               reference_quantity="mean |1 - phi_c_ratio|"))


CLAIMS = (_claim1, _claim2, _claim3, _claim4, _claim5, _claim6, _claim7)


def _z(a, sa, b, sb) -> float:
    """(a - b) / combined error, -inf where it is undefined (for picking the largest drop)."""
    s = math.hypot(_finite(sa), _finite(sb))
    z = (a - b) / s if s > 0 else math.nan
    return z if math.isfinite(z) else -math.inf


CRITERIA = {
    1: "Q_smooth > Q_rough beyond n sigma at every h_o and without obstacle",
    2: "Q(highest h_o) > Q(lowest h_o) for both systems, no significant drop between successive h_o, "
       "rough Q(highest h_o) = Q_n within the tolerance",
    3: "smooth Q/Q_n at the highest h_o below 1 beyond n sigma, and its deficit 1 - Q/Q_n within "
       "{smooth_deficit:g} ± {smooth_deficit_tolerance:g}",
    4: "Q/Q_n(rough) > Q/Q_n(smooth) at the lowest h_o; mean deficit 1 - Q/Q_n over the placements larger "
       "for smooth",
    5: "v_y(x) = v_y(-x) in every run; -v_c smooth > rough at every h_o; rough profile at the highest h_o "
       "equals the no-obstacle one, smooth one differs",
    6: "phi profiles at every h_o above {unchanged_above:g} d equal the no-obstacle one (both systems); "
       "aperture-mean phi smooth > rough at every h_o",
    7: "v_c/v_cn moves like Q/Q_n between the lowest and highest h_o; mean deficit of v_c/v_cn larger for "
       "smooth; mean |1 - phi_c/phi_cn| larger for rough; velocity deficit > solid-fraction change for "
       "both systems",
}

# The rule of each relation, in the columns of the long table (n = claims.n_sigma)
RULES = {
    ">": "yes if difference > {n:g} combined_error; no if -difference > {n:g} combined_error",
    "<": "yes if -difference > {n:g} combined_error; no if difference > {n:g} combined_error",
    "not >": "no if difference > {n:g} combined_error; else yes",
    "=": "yes if |difference| + {n:g} combined_error <= tolerance; no if |difference| > {n:g} combined_error "
         "and > tolerance",
    "profiles =": "yes if D + {n:g} E <= tolerance; no if p < p_threshold and D > tolerance",
    "profiles !=": "yes if p < p_threshold and D > tolerance; no if D + {n:g} E <= tolerance",
    "": "no data",
}


def _criterion(c: Claim, settings: Settings) -> str:
    return (CRITERIA[c.number].format(**vars(settings))
            + f" (n = {settings.n_sigma:g}, tolerance = {settings.tolerance:g})")


def to_frame(claims: list[Claim], settings: Settings) -> pd.DataFrame:
    """One row per claim with the numbers as text: the report's Markdown table (claims.md)."""
    return pd.DataFrame([
        {
            "claim": c.number,
            "statement": STATEMENTS[c.number],
            "criterion": _criterion(c, settings),
            "numbers": c.numbers(),
            "verdict": c.verdict,
        }
        for c in claims
    ])


SUMMARY_COLUMNS = ["claim", "statement", "criterion", "roles", "verdict", "tests", "tests_yes", "tests_no",
                   "tests_unresolved", "reason"]


def summary_frame(claims: list[Claim], settings: Settings) -> pd.DataFrame:
    """One row per claim: verdict, how many tests said what, and a short reason (tables/claims.csv)."""
    rows = []
    for c in claims:
        outcomes = [t.outcome for t in c.tests]
        rows.append({"claim": c.number, "statement": STATEMENTS[c.number], "criterion": _criterion(c, settings),
                     "roles": c.roles_text, "verdict": c.verdict, "tests": len(outcomes), "tests_yes": outcomes.count(YES),
                     "tests_no": outcomes.count(NO), "tests_unresolved": outcomes.count(UNRESOLVED),
                     "reason": c.reason()})
    return pd.DataFrame(rows, columns=SUMMARY_COLUMNS)


TEST_COLUMNS = ["claim", "test", "label", "quantity", "unit", "relation", "walls", "h_o_label", "value", "error",
                "reference_quantity", "reference_walls", "reference_h_o_label", "reference", "reference_error",
                "difference", "combined_error", "z", "tolerance", "D", "E", "chi2", "dof", "p", "p_threshold",
                "n_sigma", "criterion", "outcome", "note"]


def _unit(quantity: str) -> str:
    if quantity in UNITS:
        return UNITS[quantity]
    return "" if "profile" in quantity or quantity.startswith("v_y(") or not quantity else "1"


def long_frame(claims: list[Claim], settings: Settings) -> pd.DataFrame:
    """One row per elementary test with its numbers as numbers (tables/claims_tests.csv; the columns
    are described in docs/tables.md)."""
    n = settings.n_sigma
    rows = []
    for c in claims:
        for i, t in enumerate(c.tests, 1):
            compared = t.relation in (">", "<", "not >", "=")
            diff = t.value - t.reference if compared else math.nan
            comb = math.hypot(_finite(t.error), _finite(t.reference_error)) if compared else math.nan
            rows.append({
                "claim": c.number, "test": i, "label": t.label, "quantity": t.quantity, "unit": _unit(t.quantity),
                "relation": t.relation, "walls": t.walls, "h_o_label": t.h_o, "value": t.value, "error": t.error,
                "reference_quantity": t.reference_quantity, "reference_walls": t.reference_walls,
                "reference_h_o_label": t.reference_h_o, "reference": t.reference,
                "reference_error": t.reference_error,
                "difference": diff, "combined_error": comb,
                "z": diff / comb if compared and comb > 0 else math.nan,
                "tolerance": t.tolerance,
                **{k: t.profile.get(k, math.nan) for k in ("D", "E", "chi2", "dof", "p", "p_threshold")},
                "n_sigma": n, "criterion": RULES[t.relation].format(n=n), "outcome": t.outcome,
                "note": t.note,
            })
    df = pd.DataFrame(rows, columns=TEST_COLUMNS)
    df["dof"] = df["dof"].astype("Int64")   # an integer where there is one, empty elsewhere
    return df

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
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from .stats import chi2_difference

YES, NO, UNRESOLVED = "yes", "no", "unresolved"
VERDICT = {YES: "holds", NO: "fails", UNRESOLVED: "not resolved at these error bars"}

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


@dataclass
class Settings:
    n_sigma: float = 2.0
    tolerance: float = 0.05             # relative tolerance of equality tests
    smooth_deficit: float = 0.10        # claim 3: "about 10 % below"
    smooth_deficit_tolerance: float = 0.05
    unchanged_above: float = 10.0       # claim 6: profiles unchanged for h_o > this

    @property
    def alpha(self) -> float:
        return math.erfc(self.n_sigma / math.sqrt(2.0))


@dataclass
class Test:
    outcome: str
    text: str


@dataclass
class Claim:
    number: int
    tests: list = field(default_factory=list)
    note: str = ""

    @property
    def outcome(self) -> str:
        return all_of(t.outcome for t in self.tests)

    @property
    def verdict(self) -> str:
        return VERDICT[self.outcome]

    def numbers(self) -> str:
        parts = [f"{t.text} [{t.outcome}]" for t in self.tests]
        if self.note:
            parts.append(self.note)
        return "; ".join(parts)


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


def profiles_equal(a, sa, b, sb, settings: Settings, m: int = 1) -> tuple[str, str]:
    a, sa, b, sb = (np.asarray(x, dtype=float) for x in (a, sa, b, sb))
    ok = np.isfinite(a) & np.isfinite(b) & np.isfinite(sa) & np.isfinite(sb)
    a, sa, b, sb = a[ok], sa[ok], b[ok], sb[ok]
    scale = math.sqrt(np.mean(b**2)) if len(b) else 0.0
    if scale == 0:
        return UNRESOLVED, "no data"
    D = math.sqrt(np.mean((a - b) ** 2)) / scale
    E = math.sqrt(np.mean(sa**2 + sb**2)) / scale
    chi2, dof, p = chi2_difference(a, sa, b, sb)
    n = settings.n_sigma
    if D + n * E <= settings.tolerance:
        outcome = YES
    elif p < settings.alpha / m and D > settings.tolerance:
        outcome = NO
    else:
        outcome = UNRESOLVED
    return outcome, f"D={D:.3f} E={E:.3f} chi2/dof={chi2:.1f}/{dof} p={p:.2g}"


def _finite(x) -> float:
    return float(x) if np.isfinite(x) else 0.0


def pm(v, s, digits=3) -> str:
    return f"{v:.{digits}g}±{s:.2g}"


# -- table access --------------------------------------------------------------------------------
class Tables:
    """runs.csv (one row per walls and h_o) and profiles.csv (one row per walls, h_o and bin)."""

    def __init__(self, runs: pd.DataFrame, profiles: pd.DataFrame):
        self.runs = runs
        self.profiles = profiles
        self.h = sorted(float(v) for v in runs["h_o"].dropna().unique())

    def run(self, walls, h):
        return self.runs[(self.runs.walls == walls) & _h_mask(self.runs, h)].iloc[0]

    def value(self, walls, h, col):
        r = self.run(walls, h)
        return float(r[col]), float(r[f"{col}_sem"])

    def profile(self, walls, h, col):
        p = self.profiles[(self.profiles.walls == walls) & _h_mask(self.profiles, h)].sort_values("x_over_R")
        return p["x_over_R"].to_numpy(), p[col].to_numpy(), p[f"{col}_sem"].to_numpy()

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
def evaluate(runs: pd.DataFrame, profiles: pd.DataFrame, settings: Settings) -> list[Claim]:
    t = Tables(runs, profiles)
    if not t.h:
        raise ValueError("claims need at least one obstacle placement")
    n, labels = settings.n_sigma, [None] + t.h
    lo, hi = t.h[0], t.h[-1]
    claims = []

    c = Claim(1)
    for h in labels:
        (qs, ss), (qr, sr) = t.value("smooth", h, "Q"), t.value("rough", h, "Q")
        c.tests.append(Test(greater(qs, ss, qr, sr, n), f"h_o={_hlab(h)}: Q_smooth={pm(qs, ss)} > Q_rough={pm(qr, sr)}"))
    claims.append(c)

    c = Claim(2)
    for w in ("smooth", "rough"):
        (a, sa), (b, sb) = t.value(w, hi, "Q"), t.value(w, lo, "Q")
        c.tests.append(Test(greater(a, sa, b, sb, n), f"{w}: Q(h_o={hi:g})={pm(a, sa)} > Q(h_o={lo:g})={pm(b, sb)}"))
        drops = [(h1, h2) for h1, h2 in zip(t.h, t.h[1:])
                 if greater(*t.value(w, h1, "Q"), *t.value(w, h2, "Q"), n) == YES]
        c.tests.append(Test(NO if drops else YES,
                            f"{w}: no significant drop of Q between successive h_o"
                            + (f" (drops at {drops})" if drops else "")))
    (a, sa), (b, sb) = t.value("rough", hi, "Q"), t.value("rough", None, "Q")
    c.tests.append(Test(equal(a, sa, b, sb, n, settings.tolerance),
                        f"rough: Q(h_o={hi:g})={pm(a, sa)} = Q_n={pm(b, sb)} within {settings.tolerance:.0%}"))
    claims.append(c)

    c = Claim(3)
    r, s = t.value("smooth", hi, "Q_ratio")
    c.tests.append(Test(greater(1.0, 0.0, r, s, n), f"smooth: Q/Q_n(h_o={hi:g})={pm(r, s)} < 1"))
    target = settings.smooth_deficit
    dev = abs((1 - r) - target)
    out = (YES if dev + n * _finite(s) <= settings.smooth_deficit_tolerance else
           NO if dev > n * _finite(s) and dev > settings.smooth_deficit_tolerance else UNRESOLVED)
    c.tests.append(Test(out, f"deficit 1-Q/Q_n={1 - r:.3f} is {target:.2f}±{settings.smooth_deficit_tolerance:.2f}"))
    if hi < 25:
        c.note = f"highest placement here is {hi:g} d (paper: 25 d)"
    claims.append(c)

    c = Claim(4)
    (rr, sr), (rs, ss) = t.value("rough", lo, "Q_ratio"), t.value("smooth", lo, "Q_ratio")
    c.tests.append(Test(greater(rr, sr, rs, ss, n), f"h_o={lo:g}: Q/Q_n rough={pm(rr, sr)} > smooth={pm(rs, ss)}"))
    (ds, sds), (dr, sdr) = t.mean_deficit("smooth", "Q_ratio"), t.mean_deficit("rough", "Q_ratio")
    c.tests.append(Test(greater(ds, sds, dr, sdr, n),
                        f"mean deficit 1-Q/Q_n over h_o: smooth={pm(ds, sds)} > rough={pm(dr, sdr)}"))
    claims.append(c)

    c = Claim(5)
    sym = []
    for w in ("smooth", "rough"):
        for h in labels:
            x, v, s = t.profile(w, h, "v_y")
            pos = x > 1e-9
            mirror = np.array([np.argmin(np.abs(x + xi)) for xi in x[pos]])
            out, txt = profiles_equal(v[pos], s[pos], v[mirror], s[mirror], settings, m=2 * len(labels))
            sym.append(out)
            if out != YES:
                c.tests.append(Test(out, f"{w} h_o={_hlab(h)} v_y(x) vs v_y(-x): {txt}"))
    c.tests.insert(0, Test(all_of(sym), f"symmetric v_y profiles in {sym.count(YES)}/{len(sym)} runs"))
    for h in labels:
        (vs, ss), (vr, sr) = t.value("smooth", h, "v_c"), t.value("rough", h, "v_c")
        c.tests.append(Test(greater(-vs, ss, -vr, sr, n), f"h_o={_hlab(h)}: -v_c smooth={pm(-vs, ss)} > rough={pm(-vr, sr)}"))
    for w, want in (("rough", YES), ("smooth", NO)):
        _, vn, sn = t.profile(w, None, "v_y")
        eq = {}
        for h in t.h:
            out, txt = profiles_equal(*t.profile(w, h, "v_y")[1:], vn, sn, settings, m=2 * len(t.h))
            eq[h] = (out, txt)
        out_hi, txt_hi = eq[hi]
        above = [h for h in t.h if all(eq[g][0] == YES for g in t.h if g >= h)]
        thr = f", coincide for h_o >= {above[0]:g}" if above else ""
        verb = "coincides with" if want == YES else "differs from"
        c.tests.append(Test(out_hi if want == YES else negate(out_hi),
                            f"{w}: v_y profile at h_o={hi:g} {verb} no-obstacle ({txt_hi}){thr}"))
    claims.append(c)

    c = Claim(6)
    above = [h for h in t.h if h > settings.unchanged_above]
    for w in ("smooth", "rough"):
        _, pn, sn = t.profile(w, None, "phi")
        for h in above:
            out, txt = profiles_equal(*t.profile(w, h, "phi")[1:], pn, sn, settings, m=2 * len(above))
            c.tests.append(Test(out, f"{w} h_o={h:g}: phi profile = no-obstacle ({txt})"))
    if not above:
        c.tests.append(Test(UNRESOLVED, f"no placement above {settings.unchanged_above:g} d in this config"))
    for h in labels:
        (ps, ss), (pr, sr) = t.value("smooth", h, "phi_mean"), t.value("rough", h, "phi_mean")
        c.tests.append(Test(greater(ps, ss, pr, sr, n),
                            f"h_o={_hlab(h)}: aperture-mean phi smooth={pm(ps, ss)} > rough={pm(pr, sr)}"))
    claims.append(c)

    c = Claim(7)
    for w in ("smooth", "rough"):
        (a, sa), (b, sb) = t.value(w, hi, "v_c_ratio"), t.value(w, lo, "v_c_ratio")
        qa, qb = t.value(w, hi, "Q_ratio")[0], t.value(w, lo, "Q_ratio")[0]
        c.tests.append(Test(greater(a, sa, b, sb, n) if qa > qb else greater(b, sb, a, sa, n),
                            f"{w}: v_c/v_cn moves like Q/Q_n from h_o={lo:g} to {hi:g}: {pm(b, sb)} -> {pm(a, sa)}"))
    (ds, sds), (dr, sdr) = t.mean_deficit("smooth", "v_c_ratio"), t.mean_deficit("rough", "v_c_ratio")
    c.tests.append(Test(greater(ds, sds, dr, sdr, n),
                        f"mean deficit 1-v_c/v_cn: smooth={pm(ds, sds)} > rough={pm(dr, sdr)}"))
    (ps, sps), (pr, spr) = (t.mean_deficit(w, "phi_c_ratio", absolute=True) for w in ("smooth", "rough"))
    c.tests.append(Test(greater(pr, spr, ps, sps, n),
                        f"mean |1-phi_c/phi_cn|: rough={pm(pr, spr)} > smooth={pm(ps, sps)}"))
    for w in ("smooth", "rough"):
        (dv, sv), (dp, sp) = t.mean_deficit(w, "v_c_ratio", absolute=True), t.mean_deficit(w, "phi_c_ratio", absolute=True)
        c.tests.append(Test(greater(dv, sv, dp, sp, n), f"{w}: mean |1-v_c/v_cn|={pm(dv, sv)} > |1-phi_c/phi_cn|={pm(dp, sp)}"))
    claims.append(c)
    return claims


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


def to_frame(claims: list[Claim], settings: Settings) -> pd.DataFrame:
    return pd.DataFrame([
        {
            "claim": c.number,
            "statement": STATEMENTS[c.number],
            "criterion": CRITERIA[c.number].format(**vars(settings))
            + f" (n = {settings.n_sigma:g}, tolerance = {settings.tolerance:g})",
            "numbers": c.numbers(),
            "verdict": c.verdict,
        }
        for c in claims
    ])

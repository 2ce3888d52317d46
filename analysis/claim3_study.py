"""Claim 3 at every placement (config `report.claim3_study`; config/claim3.yaml; issue 17, item 3).

The default run finds the smooth-wall deficit 1 - Q/Q_n at the paper's highest placement at 17 %, against
the paper's "nearly 10 %" (claim 3). This study reads the claims' per-set tables and decides, in a family
of its own (Holm at claims.alpha over these tests alone, so that its verdicts do not pay for the claims
it does not test):
  3a, 3b   claim 3's two tests at the paper's highest placement (25 d; the config's highest without it)
  3c       at each placement above it: Q back at Q_n, |Q/Q_n - 1| < tolerance (yes) or apart (no)
  3d       Q recovers higher up: the deficit at the config's highest placement below the one at 25 d
with the claims' estimates (analysis/claims.py: a jackknife over each system's fills) and their one rule
both ways, and tabulates the deficit at every placement. Where the LAMMPS route ran the smooth role at
no obstacle and at 25 d (config `validation:`), each engine's deficit from its own sets (one
equilibrated state per run: that error is over those sets alone, not over fills).
"""
from __future__ import annotations

import math
import os

import numpy as np
import pandas as pd

from .claims import (VERDICT, claim3_placement, Data, Region, Settings, Test, _hlab, all_of, decide_family,
                     deficit_estimate, deficit_tests, estimate)
from .report import pm
from .tables import read

DEFICIT_COLUMNS = ["walls", "h_o", "fills", "sets", "Q", "Q_err", "Q_n", "Q_n_err", "deficit", "deficit_err",
                   "dof"]
TEST_COLUMNS = ["test", "criterion_key", "label", "estimate", "error", "dof", "region_lower", "region_upper",
                "level", "interval_low", "interval_high", "p_holds", "p_fails", "holm_rank", "family_size",
                "alpha", "outcome"]
ENGINE_COLUMNS = ["engine", "Q_n", "Q_n_err", "Q", "Q_err", "deficit", "deficit_err", "sets"]


def study_tests(data: Data, s: Settings, smooth: str) -> list[Test]:
    """The study's tests (module docstring), decided as one Holm family."""
    at = claim3_placement(data.h)
    tests = deficit_tests(data, s, smooth, at)
    n = (smooth, "none")
    above = [h for h in data.h if h > at]
    for h in above:
        a = (smooth, _hlab(h))
        tests.append(Test("3c", f"Q: {smooth} h_o={a[1]} / Q_n - 1 within ±{s.tolerance:g}", "Q/Q_n - 1",
                          walls=smooth, h_o=a[1], reference_walls=smooth, reference_h_o="none",
                          region=Region(-s.tolerance, s.tolerance), runs=(a, n),
                          estimate=estimate(data, [a, n], ["Q"], lambda m, a=a: float(m[a]["Q"] / m[n]["Q"] - 1))))
    if above:
        top, ref = (smooth, _hlab(above[-1])), (smooth, _hlab(at))
        tests.append(Test("3d", f"deficit {smooth} h_o={top[1]} - deficit h_o={ref[1]} < 0", "(Q_ref - Q)/Q_n",
                          walls=smooth, h_o=top[1], reference_walls=smooth, reference_h_o=ref[1],
                          region=Region(upper=0.0), runs=(top, ref, n),
                          estimate=estimate(data, [top, ref, n], ["Q"],
                                            lambda m: float((m[ref]["Q"] - m[top]["Q"]) / m[n]["Q"]))))
    decide_family(tests, s.alpha)
    return tests


def deficit_frame(data: Data, smooth: str) -> pd.DataFrame:
    """One row per placement of the smooth role: Q, Q_n and 1 - Q/Q_n with their errors (the claims'
    estimates: over the fills where there are several)."""
    n = (smooth, "none")
    mean = lambda r: estimate(data, [r], ["Q"], lambda m: float(m[r]["Q"]))  # noqa: E731
    qn = mean(n)
    rows = []
    for h in data.h:
        r = (smooth, _hlab(h))
        q, d = mean(r), deficit_estimate(data, smooth, h)
        rows.append({"walls": smooth, "h_o": h, "fills": len(np.unique(data.fills(r))), "sets": len(data.fills(r)),
                     "Q": q.value, "Q_err": q.se, "Q_n": qn.value, "Q_n_err": qn.se, "deficit": d.value,
                     "deficit_err": d.se, "dof": d.dof})
    return pd.DataFrame(rows, columns=DEFICIT_COLUMNS)


def tests_frame(tests: list[Test], s: Settings) -> pd.DataFrame:
    rows = [{"test": i, "criterion_key": t.criterion, "label": t.label, "estimate": t.estimate.value,
             "error": t.estimate.se, "dof": t.estimate.dof, "region_lower": t.region.lower,
             "region_upper": t.region.upper, "level": t.level, "interval_low": t.low, "interval_high": t.high,
             "p_holds": t.p_holds, "p_fails": t.p_fails, "holm_rank": t.holm_rank, "family_size": len(tests),
             "alpha": s.alpha, "outcome": t.outcome} for i, t in enumerate(tests, 1)]
    return pd.DataFrame(rows, columns=TEST_COLUMNS)


def engine_frame(validation: pd.DataFrame | None, smooth: str, at: float) -> pd.DataFrame:
    """Each engine's deficit at placement `at` from the LAMMPS route's table (analysis/lammps/compare.py):
    first-order error from the two runs' independent set means. Empty where the route did not run both."""
    if validation is None or "quantity" not in validation:
        return pd.DataFrame(columns=ENGINE_COLUMNS)
    q = validation[validation["quantity"] == "Q"].set_index("variant")
    keys = f"walls={smooth}/h_o=none", f"walls={smooth}/h_o={_hlab(at)}"
    if not all(k in q.index for k in keys):
        return pd.DataFrame(columns=ENGINE_COLUMNS)
    n, a = q.loc[keys[0]], q.loc[keys[1]]
    rows = []
    for engine, col in (("ours", "ours"), ("LAMMPS", "lammps")):
        qn, en, qa, ea = (float(v) for v in (n[col], n[f"{col}_err"], a[col], a[f"{col}_err"]))
        err = math.hypot(ea / qn, qa * en / qn**2)
        rows.append({"engine": engine, "Q_n": qn, "Q_n_err": en, "Q": qa, "Q_err": ea, "deficit": 1 - qa / qn,
                     "deficit_err": err, "sets": int(a[f"sets_{col}"])})
    return pd.DataFrame(rows, columns=ENGINE_COLUMNS)


def _pct(v, e):
    return f"{100 * v:.1f} ± {100 * e:.1f} %"


def verdict_sentence(tests: pd.DataFrame) -> str:
    """Claim 3's verdict at its placement (tests 3a and 3b) and what the placements above say."""
    c3 = tests[tests["criterion_key"].isin(["3a", "3b"])]
    verdict = VERDICT[all_of(c3["outcome"])]
    b = c3[c3["criterion_key"] == "3b"].iloc[0]
    text = (f"**Claim 3 {verdict}** in this study's family: {b['label']}: {100 * b['estimate']:.1f} % "
            f"[{100 * b['interval_low']:.1f}, {100 * b['interval_high']:.1f}] % at its Holm level "
            f"{b['level']:.3g} ({b['outcome']}).")
    back = tests[tests["criterion_key"] == "3c"]
    if len(back):
        text += " Q back at Q_n higher up: " + "; ".join(
            f"{r.label.split(':')[1].split('/')[0].strip()}: {r.outcome}" for r in back.itertuples()) + "."
    rec = tests[tests["criterion_key"] == "3d"]
    if len(rec):
        r = rec.iloc[0]
        text += f" {r['label']}: {r['outcome']}."
    return text


def markdown(deficits: pd.DataFrame, tests: pd.DataFrame, engines: pd.DataFrame, paths: dict) -> str:
    """REPORT.md's section "Claim 3 at every placement"."""
    rows = ["| h_o (d) | fills | sets | Q | Q_n | 1 - Q/Q_n |", "| --- | --- | --- | --- | --- | --- |"]
    rows += [f"| {r.h_o:g} | {r.fills} | {r.sets} | {pm(r.Q, r.Q_err)} | {pm(r.Q_n, r.Q_n_err)} | "
             f"{_pct(r.deficit, r.deficit_err)} |" for r in deficits.itertuples()]
    trows = ["| # | test | estimate | interval at its level | level | verdict |", "| --- | --- | --- | --- | --- | --- |"]
    trows += [f"| {r.test} | {r.label} | {r.estimate:.4g} ± {r.error:.2g} ({r.dof:.0f} dof) | "
              f"[{r.interval_low:.4g}, {r.interval_high:.4g}] | {r.level:.3g} | **{r.outcome}** |"
              for r in tests.itertuples()]
    out = ["## Claim 3 at every placement", "",
           "The smooth role's flow-rate deficit 1 - Q/Q_n at each placement (module analysis/claim3_study.py); "
           "± is the claims' error, over the independent fills. Claim 3's two tests at the paper's highest "
           "placement, whether Q comes back to Q_n above it, and whether the deficit shrinks there are decided as "
           f"one Holm family of {len(tests)} tests at alpha = {tests['alpha'].iloc[0]:g}, apart from the claims "
           "above.", "", verdict_sentence(tests), "", "\n".join(rows), "", "\n".join(trows), ""]
    if len(engines):
        erows = ["| engine | Q_n | Q | 1 - Q/Q_n | sets |", "| --- | --- | --- | --- | --- |"]
        erows += [f"| {r.engine} | {pm(r.Q_n, r.Q_n_err)} | {pm(r.Q, r.Q_err)} | "
                  f"{_pct(r.deficit, r.deficit_err)} | {r.sets} |" for r in engines.itertuples()]
        d = engines.set_index("engine")
        z = abs(d.loc["LAMMPS", "deficit"] - d.loc["ours", "deficit"]) / math.hypot(d.loc["LAMMPS", "deficit_err"],
                                                                                  d.loc["ours", "deficit_err"])
        out += ["The same scenes through the LAMMPS route (config `validation:`, section \"Cross-validation "
                "against LAMMPS\"): both engines from one equilibrated state per run, ± over that run's sets "
                f"only. The engines' deficits differ by z = {z:.2f} combined errors.", "", "\n".join(erows), ""]
    out += ["Tables: " + ", ".join(f"`{p}`" for p in paths.values()) + ".", ""]
    return "\n".join(out)


def run(sets: pd.DataFrame, profiles_sets: pd.DataFrame, settings: Settings, smooth: str,
        validation: pd.DataFrame | None = None):
    """(deficits, tests, engines) frames of the study."""
    data = Data(sets, profiles_sets)
    if smooth is None or not data.has(smooth):
        raise ValueError("report.claim3_study: no system plays the smooth role (claims.roles.smooth)")
    if not data.h:
        raise ValueError("report.claim3_study: the config has no obstacle placement (h_o)")
    tests = study_tests(data, settings, smooth)
    return deficit_frame(data, smooth), tests_frame(tests, settings), engine_frame(validation, smooth, claim3_placement(data.h))


def write(out: dict, inputs: dict, claims_cfg: dict, smooth: str) -> None:
    """Rule claim3_study: out = {deficits, tests, engines, md} paths; inputs = {sets, profiles_sets[, validation]}."""
    validation = read(inputs["validation"]) if inputs.get("validation") else None
    frames = run(read(inputs["sets"]), read(inputs["profiles_sets"]), Settings.from_config(claims_cfg), smooth,
                 validation)
    for key, frame in zip(("deficits", "tests", "engines"), frames):
        frame.to_csv(out[key], index=False)
    base = os.path.dirname(os.path.dirname(out["md"]))
    paths = {k: os.path.relpath(out[k], base) for k in ("deficits", "tests", "engines")}
    with open(out["md"], "w") as fh:
        fh.write(markdown(*frames, paths))

"""Is a changed solver the same physics? Two binaries' sample sets from one steady state, compared by
the claims' own statistics (issue 19, item 3: a change that alters the order of the sums or the
arithmetic is kept only if Q, v_c and phi_c are equal within error).

    /usr/bin/python3 -m analysis.physics_equal --old A/set_*.h5 --new B/set_*.h5 [--out TABLE.csv]
                                               [--config config/config.yaml]

Per set, with the pipeline's coarse graining (analysis/coarse.py, the config's coarse_graining): Q, v_c,
phi_c. For each quantity theta = mean(new) / mean(old) - 1, by the claims' estimator (the jackknife over
the two runs' sets, analysis/inference.py), and the claims' criterion for "equal": |theta| < the
config's claims.tolerance. The symmetric rule: equal when the whole interval lies inside, different
when it lies wholly outside, not resolved otherwise; the three quantities are one Holm family at
claims.alpha. Where a quantity is not resolved, the claims' power analysis says how many sets of each
binary would resolve it (at claims.power). Sets of one chain are taken as independent, as the claims take them (the default's
independence table finds them so).

Exit status: 0 every quantity equal; 1 one differs; 3 none differs but some are not resolved (more or
longer sets); 2 bad input.
"""
from __future__ import annotations

import argparse
import math
import os
import sys
from pathlib import Path

import numpy as np
import pandas as pd

from .claims import Test, decide_family
from .inference import NO, YES, Region, jackknife
from .power import check_power, clearance, factor_plain

QUANTITIES = ("Q", "v_c", "phi_c")
VERDICTS = {YES: "equal", NO: "different"}
REPO = Path(__file__).resolve().parents[1]


def set_values(paths, coarse_graining: dict) -> dict:
    """{quantity: array over the sets} for the sample sets at `paths`, coarse-grained as the pipeline does."""
    from .coarse import Kernel, coarse_grain_set

    cg = coarse_graining
    kernel = Kernel(cg["kernel"], float(cg["width"]), float(cg.get("gaussian_cutoff", 3.0)))
    rows = []
    for p in paths:
        _, scalars, _ = coarse_grain_set(p, kernel, float(cg["spacing"]), float(cg["x_range"]))
        rows.append([scalars[q] for q in QUANTITIES])
    a = np.asarray(rows, dtype=float).reshape(len(rows), len(QUANTITIES))
    return {q: a[:, i] for i, q in enumerate(QUANTITIES)}


def compare(old: dict, new: dict, tolerance: float, alpha: float, power: float = 0.8) -> pd.DataFrame:
    """One row per quantity: the means, theta = new/old - 1, its standard error and degrees of freedom,
    the interval at its Holm level, the p-values and the verdict (module text); and, by the claims'
    power analysis (analysis/power.py: factor_plain), the sets of each binary that would resolve it with
    probability `power` at the estimate (sets_needed) and were the physics the same, theta = 0
    (sets_needed_if_same): k times the sets now, at least those (more sets of one length shrink the
    error as longer ones do)."""
    if not 0 < tolerance < 1 or not 0 < alpha < 1:
        raise ValueError(f"tolerance {tolerance} and alpha {alpha} must lie in (0, 1)")
    region = Region(-tolerance, tolerance)
    tests = [Test("physics_equal", f"{q}: |new/old - 1| < {tolerance:g}", q, region=region,
                  estimate=jackknife(lambda m, q=q: m["new"][q] / m["old"][q] - 1.0, {"old": {q: old[q]}, "new": {q: new[q]}}))
             for q in QUANTITIES]
    decide_family(tests, alpha)   # the claims' rule: p-values, Holm levels, intervals, outcomes
    rows = []
    for q, t in zip(QUANTITIES, tests):
        est, n_old, n_new = t.estimate, int(np.isfinite(old[q]).sum()), int(np.isfinite(new[q]).sum())
        sets = min(n_old, n_new)
        row = {"quantity": q, "old": float(np.nanmean(old[q])), "new": float(np.nanmean(new[q])),
               "sets_old": n_old, "sets_new": n_new,
               "rel_diff": est.value, "se": est.se, "dof": est.dof, "tolerance": tolerance,
               "p_equal": t.p_holds, "p_different": t.p_fails, "level": t.level, "holm_rank": t.holm_rank,
               "low": t.low, "high": t.high, "verdict": VERDICTS.get(t.outcome, "not resolved")}
        c = clearance(t.level, est.dof, power) if est.ok else math.nan
        for column, truth in (("sets_needed", est.value), ("sets_needed_if_same", 0.0)):
            k = factor_plain(truth, est.se, -tolerance, tolerance, c)[0] if est.ok else math.nan
            row[column] = max(sets, math.ceil(k * sets)) if math.isfinite(k) else math.inf
        rows.append(row)
    return pd.DataFrame(rows)


def exit_status(table: pd.DataFrame) -> int:
    if (table["verdict"] == "different").any():
        return 1
    return 0 if (table["verdict"] == "equal").all() else 3


def markdown(table: pd.DataFrame) -> str:
    lines = ["| quantity | old | new | new/old - 1 | interval at its Holm level | verdict | sets needed: at the estimate, if the same |",
             "| --- | --- | --- | --- | --- | --- | --- |"]
    for r in table.itertuples():
        lines.append(f"| {r.quantity} | {r.old:.5g} | {r.new:.5g} | {100 * r.rel_diff:+.2f} % | "
                     f"[{100 * r.low:+.2f}, {100 * r.high:+.2f}] % (level {r.level:.4f}) | {r.verdict} | {r.sets_needed:g}, {r.sets_needed_if_same:g} |")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python3 -m analysis.physics_equal", description=__doc__.splitlines()[0])
    ap.add_argument("--old", nargs="+", required=True, help="the old binary's sample sets (H5MD)")
    ap.add_argument("--new", nargs="+", required=True, help="the new binary's sample sets")
    ap.add_argument("--config", default=str(REPO / "config" / "config.yaml"),
                    help="coarse_graining, claims.tolerance and claims.alpha from here (default: config/config.yaml)")
    ap.add_argument("--out", help="the table as CSV")
    a = ap.parse_args(argv)
    from .config_check import ConfigError, load_config_file

    try:
        cfg = load_config_file(a.config)
        cg, claims = cfg["coarse_graining"], cfg["claims"]
        tolerance, alpha, power = float(claims["tolerance"]), float(claims["alpha"]), check_power(claims.get("power", 0.8))
    except (ConfigError, KeyError, TypeError, ValueError) as e:
        print(f"physics_equal: {a.config}: {e}: expected coarse_graining and claims.tolerance, claims.alpha, claims.power",
              file=sys.stderr)
        return 2
    for p in a.old + a.new:
        if not Path(p).is_file():
            print(f"physics_equal: {p}: no such sample set", file=sys.stderr)
            return 2
    if min(len(a.old), len(a.new)) < 2:
        print("physics_equal: at least 2 sets of each binary are needed for an error bar", file=sys.stderr)
        return 2
    table = compare(set_values(a.old, cg), set_values(a.new, cg), tolerance, alpha, power)
    if a.out:
        tmp = f"{a.out}.tmp{os.getpid()}"
        table.to_csv(tmp, index=False)
        os.replace(tmp, a.out)
    print(f"{len(a.old)} sets old, {len(a.new)} sets new; equal means |new/old - 1| < {tolerance:g}, "
          f"the three a Holm family at alpha = {alpha:g}; sets needed: of each binary, to resolve with "
          f"probability {power:g}")
    print(markdown(table))
    return exit_status(table)


if __name__ == "__main__":
    raise SystemExit(main())

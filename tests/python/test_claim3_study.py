"""Claim 3 at every placement (analysis/claim3_study.py): on per-set tables with a known deficit at each
placement, the study's tests say what the truth says, its errors are the claims' two-level ones, and each
engine's deficit from the LAMMPS route's table is first-order exact."""
import math

import numpy as np
import pandas as pd
import pytest

from analysis.claim3_study import engine_frame, markdown, run
from analysis.claims import Data, Settings, claim3_placement

Q_N = 10.0
TRUE_DEFICIT = {25: 0.17, 30: 0.10, 35: 0.02, 40: 0.0}   # the default run's 17 % at 25 d, then Q recovering


def tables(fills=8, sets_per_fill=1, noise=0.01, fill_spread=0.02, seed=0, walls="smooth"):
    """sets.csv and profiles_sets.csv rows of the smooth runs: Q = Q_n (1 - deficit) + a fill effect common
    to a fill's runs + set noise."""
    rng = np.random.default_rng(seed)
    effect = rng.normal(0, fill_spread, fills)
    rows, prof = [], []
    for h, d in [("none", 0.0)] + [(f"{h:g}", v) for h, v in TRUE_DEFICIT.items()]:
        for k in range(fills * sets_per_fill):
            f = k // sets_per_fill
            q = Q_N * (1 - d) * (1 + effect[f]) + rng.normal(0, noise)
            rows.append({"walls": walls, "h_o_label": h, "set": k, "fill": f, "Q": q, "v_c": 1.0, "phi_c": 0.6,
                         "phi_mean": 0.6})
            prof += [{"walls": walls, "h_o_label": h, "set": k, "x_over_R": x, "v_y": -1.0, "phi": 0.6}
                     for x in (-0.5, 0.0, 0.5)]
    return pd.DataFrame(rows), pd.DataFrame(prof)


def test_the_study_decides_what_the_truth_says():
    sets, prof = tables()
    deficits, tests, engines = run(sets, prof, Settings(), "smooth")
    assert list(deficits["h_o"]) == [25, 30, 35, 40]
    assert deficits["deficit"].to_numpy() == pytest.approx(list(TRUE_DEFICIT.values()), abs=4 * deficits["deficit_err"].max())
    assert (deficits["fills"] == 8).all() and deficits["dof"].to_numpy() == pytest.approx(7.0)
    got = dict(zip(tests["label"], tests["outcome"]))
    # 17 %: positive (3a yes), outside 5..15 % (3b no); 10 % at 30 d is not Q_n, 2 % and 0 are; it recovers
    assert [got[k] for k in got] == ["yes", "no", "no", "yes", "yes", "yes"]
    assert tests["family_size"].iloc[0] == 6 and tests["level"].min() == pytest.approx(0.05 / 6)
    assert engines.empty
    text = markdown(deficits, tests, engines, {"deficits": "tables/claim3.csv"})
    assert "**Claim 3 fails**" in text and "30 d" not in text.split("\n")[0]


def test_the_deficit_error_is_the_spread_of_the_fills():
    """One set a fill and no set noise: the deficit's error is the fills' standard error of 1 - Q/Q_n,
    a ratio on each fill (the fill effect, common to both runs, cancels)."""
    sets, prof = tables(noise=0.0, fill_spread=0.05)
    deficits, _, _ = run(sets, prof, Settings(), "smooth")
    assert deficits["deficit_err"].to_numpy() == pytest.approx(0.0, abs=1e-12)
    sets, prof = tables(noise=0.05, fill_spread=0.0, seed=3)
    data = Data(sets, prof)
    deficits, _, _ = run(sets, prof, Settings(), "smooth")
    q = {h: data.run("smooth", h)["Q"] for h in ("none", "25")}
    # first order, the two runs paired by fill: var(1 - a/b) = var over fills of (a_f - (a/b) b_f) / (8 b^2)
    a, b = q["25"].mean(), q["none"].mean()
    first_order = np.std(q["25"] - a / b * q["none"], ddof=1) / math.sqrt(8) / b
    assert deficits.loc[0, "deficit_err"] == pytest.approx(first_order, rel=0.05)


def test_the_placement_is_the_papers_highest():
    sets, prof = tables()
    assert claim3_placement(Data(sets, prof).h) == 25
    low = sets[sets.h_o_label.isin(["none", "30", "40"])]
    assert claim3_placement(Data(low, prof[prof.h_o_label.isin(["none", "30", "40"])]).h) == 30


def test_each_engines_deficit_from_the_lammps_table():
    table = pd.DataFrame([
        {"variant": "walls=smooth/h_o=none", "quantity": "Q", "ours": 10.0, "ours_err": 0.1, "lammps": 10.2,
         "lammps_err": 0.2, "sets_ours": 3, "sets_lammps": 3},
        {"variant": "walls=smooth/h_o=25", "quantity": "Q", "ours": 8.3, "ours_err": 0.1, "lammps": 8.6,
         "lammps_err": 0.1, "sets_ours": 3, "sets_lammps": 3}])
    e = engine_frame(table, "smooth", 25).set_index("engine")
    assert e.loc["ours", "deficit"] == pytest.approx(0.17)
    assert e.loc["LAMMPS", "deficit"] == pytest.approx(1 - 8.6 / 10.2)
    assert e.loc["ours", "deficit_err"] == pytest.approx(math.hypot(0.1 / 10, 8.3 * 0.1 / 100))
    assert engine_frame(table[table.variant.str.contains("none")], "smooth", 25).empty
    assert engine_frame(pd.DataFrame({"status": ["skipped"], "reason": ["no lmp"]}), "smooth", 25).empty


def test_without_the_smooth_role_the_study_is_refused():
    sets, prof = tables(walls="rough")
    with pytest.raises(ValueError, match="claims.roles.smooth"):
        run(sets, prof, Settings(), "smooth")

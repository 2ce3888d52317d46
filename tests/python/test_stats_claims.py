"""Set statistics and the claims logic on synthetic per-set tables with a known verdict."""
import math

import numpy as np
import pandas as pd
import pytest

from analysis.claims import NO, UNRESOLVED, YES, Settings, equal, evaluate, greater, to_frame
from analysis.stats import chi2_sf, mean_sem, ratio, trend_slope
from analysis.tables import combine_profiles, combine_runs

H = [5.0, 10.0, 15.0, 20.0, 25.0]
X = np.linspace(-1, 1, 11)


def test_mean_sem_is_std_ddof1_over_sqrt_n():
    v = [1.0, 2.0, 3.0, 4.0]
    m, s, n = mean_sem(v)
    assert (m, n) == (2.5, 4)
    assert s == pytest.approx(np.std(v, ddof=1) / 2)


def test_ratio_propagates_relative_errors():
    r, s = ratio(10.0, 1.0, 5.0, 0.5)
    assert float(r) == 2.0 and float(s) == pytest.approx(2 * math.sqrt(0.01 + 0.01))


def test_chi2_sf_matches_known_quantiles():
    assert chi2_sf(11.07, 5) == pytest.approx(0.05, abs=2e-3)
    assert chi2_sf(18.31, 10) == pytest.approx(0.05, abs=2e-3)


def test_trend_slope_of_a_line():
    slope, err = trend_slope(3.0 + 0.5 * np.arange(10))
    assert slope == pytest.approx(0.5) and err == pytest.approx(0.0, abs=1e-12)


def test_elementary_tests():
    assert greater(10, 1, 5, 1, 2) == YES
    assert greater(5, 1, 10, 1, 2) == NO
    assert greater(10, 3, 9, 3, 2) == UNRESOLVED
    assert equal(100.5, 0.5, 100, 0.5, 2, 0.05) == YES
    assert equal(150, 1, 100, 1, 2, 0.05) == NO
    assert equal(100, 20, 100, 20, 2, 0.05) == UNRESOLVED   # weak data do not confirm an equality


def paper_like_sets(noise=0.002, sets=10, swap=False, seed=0):
    """Per-set tables of a silo that behaves as the paper says (or with the wall types swapped)."""
    rng = np.random.default_rng(seed)
    truth = {
        "smooth": {"Q": 100.0, "v": 3.3, "phi": 0.80,
                   "rQ": [0.75, 0.79, 0.83, 0.87, 0.90], "rphi": [0.99, 1.0, 1.0, 1.0, 1.0]},
        "rough": {"Q": 80.0, "v": 2.5, "phi": 0.70,
                  "rQ": [0.85, 0.95, 1.0, 1.0, 1.0], "rphi": [0.95, 0.98, 1.0, 1.0, 1.0]},
    }
    if swap:
        truth = {"smooth": truth["rough"], "rough": truth["smooth"]}
    scal, prof = [], []
    for walls, t in truth.items():
        for label, rq, rp in [("none", 1.0, 1.0)] + [(f"{h:g}", a, b) for h, a, b in zip(H, t["rQ"], t["rphi"])]:
            for k in range(sets):
                jitter = lambda v: v * (1 + noise * rng.standard_normal())  # noqa: E731
                v_prof = -t["v"] * rq * (1 - 0.8 * X**2)
                phi_prof = t["phi"] * rp * (1 - 0.1 * X**2)
                prof += [{"walls": walls, "h_o_label": label, "set": k, "x_over_R": x,
                          "v_y": jitter(v), "phi": jitter(p), "flux": 0.0} for x, v, p in zip(X, v_prof, phi_prof)]
                scal.append({"walls": walls, "h_o_label": label, "set": k, "Q": jitter(t["Q"] * rq),
                             "Q_profile": jitter(t["Q"] * rq), "v_c": jitter(-t["v"] * rq),
                             "phi_c": jitter(t["phi"] * rp), "phi_mean": jitter(t["phi"] * rp * 0.93)})
    return pd.DataFrame(scal), pd.DataFrame(prof)


def verdicts(**kw):
    sets, prof = paper_like_sets(**kw)
    claims = evaluate(combine_runs(sets), combine_profiles(prof), Settings())
    return {c.number: c.verdict for c in claims}, claims


def test_a_paper_like_silo_confirms_every_claim():
    v, claims = verdicts()
    assert all(x == "holds" for x in v.values()), {c.number: c.numbers() for c in claims if c.verdict != "holds"}


def test_swapped_walls_fail_the_wall_claims():
    v, _ = verdicts(swap=True)
    assert v[1] == "fails" and v[4] == "fails" and v[6] == "fails"


def test_noisy_data_leave_claims_unresolved():
    v, _ = verdicts(noise=0.5)
    assert v[1] == "not resolved at these error bars"


def test_claims_table_has_every_claim_and_a_verdict():
    sets, prof = paper_like_sets()
    df = to_frame(evaluate(combine_runs(sets), combine_profiles(prof), Settings()), Settings())
    assert list(df.claim) == list(range(1, 8))
    assert set(df.columns) >= {"statement", "criterion", "numbers", "verdict"}


def test_runs_table_ratios_and_errors():
    sets, _ = paper_like_sets()
    runs = combine_runs(sets)
    ref = runs[(runs.walls == "smooth") & (runs.h_o_label == "none")].iloc[0]
    assert ref.Q_ratio == pytest.approx(1.0) and ref.n_sets == 10
    r = runs[(runs.walls == "smooth") & (runs.h_o_label == "25")].iloc[0]
    assert r.Q_ratio == pytest.approx(0.90, rel=0.01) and r.Q_sem > 0 and r.Q_ratio_sem > 0

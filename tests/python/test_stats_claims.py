"""Set statistics and the claims logic on synthetic per-set tables with a known verdict."""
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from analysis.claims import (NO, UNRESOLVED, YES, Settings, all_of, evaluate, long_frame,
                             summary_frame, to_frame)
from analysis.stats import chi2_difference, chi2_sf, mean_sem, ratio, trend_slope, two_sided_p
from analysis.tables import combine_runs, read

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


# Upper-tail critical values of chi^2 from the standard tables (e.g. Abramowitz & Stegun, Table 26.8;
# NIST/SEMATECH e-Handbook 1.3.6.7.4), 3 decimals: P(X >= x) = p.
CHI2_TABLE = [  # (dof, p, x)
    (1, 0.10, 2.706), (1, 0.05, 3.841), (1, 0.01, 6.635), (1, 0.001, 10.828),
    (2, 0.05, 5.991), (2, 0.01, 9.210),
    (3, 0.05, 7.815), (4, 0.05, 9.488), (5, 0.05, 11.070), (5, 0.01, 15.086),
    (10, 0.10, 15.987), (10, 0.05, 18.307), (10, 0.01, 23.209),
    (20, 0.05, 31.410), (30, 0.05, 43.773), (30, 0.001, 59.703),
]


@pytest.mark.parametrize("dof,p,x", CHI2_TABLE)
def test_chi2_sf_matches_tabulated_critical_values(dof, p, x):
    # the tables round x to 3 decimals: allow what that rounding moves p by (density * 5e-4)
    assert chi2_sf(x, dof) == pytest.approx(p, rel=2e-3)


def test_chi2_sf_closed_forms_and_edges():
    for x in (0.1, 1.0, 4.0, 30.0):
        assert chi2_sf(x, 2) == pytest.approx(math.exp(-x / 2), rel=1e-12)          # dof 2: exponential
        assert chi2_sf(x, 1) == pytest.approx(math.erfc(math.sqrt(x / 2)), rel=1e-12)  # dof 1: |Z|^2
    assert chi2_sf(0.0, 7) == 1.0
    assert math.isnan(chi2_sf(3.0, 0)) and math.isnan(chi2_sf(3.0, -1))
    assert chi2_sf(1e4, 5) < 1e-300     # far tail: no cube-root approximation any more


def test_chi2_difference_counts_bins_with_an_error():
    chi2, dof, p = chi2_difference([1.0, 2.0, np.nan, 4.0], [0.1, 0.1, 0.1, 0.0], [1.1, 2.0, 3.0, 5.0],
                                   [0.0, 0.1, 0.1, 0.0])
    assert dof == 2 and chi2 == pytest.approx(1.0) and p == pytest.approx(math.exp(-0.5))


def test_two_sided_normal_level():
    assert two_sided_p(1.959964) == pytest.approx(0.05, rel=1e-5)
    assert two_sided_p(2.0) == pytest.approx(0.0455003, rel=1e-5)
    assert two_sided_p(3.0) == pytest.approx(0.0026998, rel=1e-4)


def test_mean_sem_edges():
    m, s, n = mean_sem([5.0])
    assert (m, n) == (5.0, 1) and math.isnan(s)
    m, s, n = mean_sem([1.0, np.nan, 3.0])
    assert (m, n) == (2.0, 2) and s == pytest.approx(1.0)
    assert mean_sem([])[2] == 0


def test_trend_slope_of_a_line():
    slope, err = trend_slope(3.0 + 0.5 * np.arange(10))
    assert slope == pytest.approx(0.5) and err == pytest.approx(0.0, abs=1e-12)


def test_trend_slope_error_is_the_least_squares_standard_error():
    y = np.array([1.0, 3.0, 2.0, 5.0, 4.0, 6.0])
    x = np.arange(len(y)) - (len(y) - 1) / 2
    b = np.sum(x * (y - y.mean())) / np.sum(x * x)
    resid = y - y.mean() - b * x
    slope, err = trend_slope(y)
    assert slope == pytest.approx(b) and err == pytest.approx(math.sqrt(np.sum(resid**2) / 4 / np.sum(x * x)))
    assert all(math.isnan(v) for v in trend_slope([1.0, 2.0]))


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
    claims = evaluate(sets, prof, Settings())
    return {c.number: c.verdict for c in claims}, claims


def test_a_paper_like_silo_confirms_every_claim():
    v, claims = verdicts()
    assert all(x == "holds" for x in v.values()), {c.number: c.numbers() for c in claims if c.verdict != "holds"}


def test_swapped_walls_fail_the_wall_claims():
    v, _ = verdicts(swap=True)
    assert v[1] == "fails" and v[4] == "fails" and v[6] == "fails"


def test_noisy_data_leave_claims_unresolved():
    v, _ = verdicts(noise=0.5)
    assert set(v.values()) == {"not resolved at these error bars"}


def test_claims_table_has_every_claim_and_a_verdict():
    sets, prof = paper_like_sets()
    df = to_frame(evaluate(sets, prof, Settings()), Settings())
    assert list(df.claim) == list(range(1, 8))
    assert set(df.columns) >= {"statement", "criterion", "numbers", "verdict"}


def test_runs_table_ratios_and_errors():
    sets, _ = paper_like_sets()
    runs = combine_runs(sets)
    ref = runs[(runs.walls == "smooth") & (runs.h_o_label == "none")].iloc[0]
    assert ref.Q_ratio == pytest.approx(1.0) and ref.n_sets == 10
    r = runs[(runs.walls == "smooth") & (runs.h_o_label == "25")].iloc[0]
    assert r.Q_ratio == pytest.approx(0.90, rel=0.01) and r.Q_sem > 0 and r.Q_ratio_sem > 0


def test_runs_table_has_no_repeated_prose_column():
    sets, _ = paper_like_sets()
    runs = combine_runs(sets)
    assert "error" not in runs.columns
    assert set(runs.select_dtypes(exclude=[np.number]).columns) == {"walls", "h_o_label"}


def claims_of(**kw):
    sets, prof = paper_like_sets(**kw)
    return evaluate(sets, prof, Settings())


@pytest.mark.parametrize("kw", [{}, {"swap": True}, {"noise": 0.5}])
def test_long_claims_table_one_row_per_test(kw):
    claims, settings = claims_of(**kw), Settings()
    tests, summary = long_frame(claims, settings), summary_frame(claims, settings)
    assert len(tests) == sum(len(c.tests) for c in claims)
    assert list(tests.groupby("claim").size()) == list(summary["tests"])
    for c, g in tests.groupby("claim"):
        assert list(g["test"]) == list(range(1, len(g) + 1))
    assert set(tests["outcome"]) <= {YES, NO, UNRESOLVED}
    numeric = ["estimate", "plug_in", "error", "dof", "region_lower", "region_upper", "level", "interval_low",
               "interval_high", "p_holds", "p_fails", "alpha"]
    assert all(pd.api.types.is_float_dtype(tests[c]) for c in numeric)
    assert pd.api.types.is_integer_dtype(tests["holm_rank"]) and pd.api.types.is_integer_dtype(tests["test"])
    assert sorted(tests["holm_rank"]) == list(range(1, len(tests) + 1))
    verdict = {"yes": "holds", "no": "fails", "unresolved": "not resolved at these error bars"}
    for r in summary.itertuples():
        rows = tests[tests.claim == r.claim]
        assert verdict[all_of(rows["outcome"])] == r.verdict
        counts = tuple((rows["outcome"] == o).sum() for o in (YES, NO, UNRESOLVED))
        assert (r.tests_yes, r.tests_no, r.tests_unresolved) == counts
    assert list(summary["verdict"]) == list(to_frame(claims, settings)["verdict"])


@pytest.mark.parametrize("kw", [{}, {"swap": True}, {"noise": 0.03}, {"noise": 0.5}])
def test_every_row_follows_the_symmetric_rule(kw):
    """yes: the decision interval inside the region; no: wholly outside; else unresolved; the level is
    Holm's for the row's rank, and a row resolves only if every row ranked before it does."""
    from scipy import stats

    t = long_frame(claims_of(**kw), Settings()).sort_values("holm_rank")
    m, alpha = len(t), float(t["alpha"].iloc[0])
    resolved_so_far = True
    for r in t.itertuples():
        half = stats.t.isf(r.level, r.dof) * r.decision_error
        lo, hi = r.decision_estimate - half, r.decision_estimate + half
        inside = lo > r.decision_lower and hi < r.decision_upper
        outside = hi < r.decision_lower or lo > r.decision_upper
        passes = min(r.p_holds, r.p_fails) < alpha / (m - r.holm_rank + 1)
        resolved_so_far = resolved_so_far and passes
        expect = (YES if inside else NO if outside else UNRESOLVED) if resolved_so_far else UNRESOLVED
        assert r.outcome == expect, r.label
        if not r.squared_distance:
            assert (r.interval_low, r.interval_high) == pytest.approx((lo, hi), rel=1e-9, abs=1e-12)


def test_paper_like_summary_reason_and_swapped_reason():
    s = summary_frame(claims_of(), Settings())
    assert all(r.startswith("all ") and r.endswith(" tests yes") for r in s["reason"])
    s = summary_frame(claims_of(swap=True), Settings())
    r1 = s.loc[s.claim == 1, "reason"].iloc[0]
    assert r1.startswith("6 of 6 tests no: #1 Q: smooth h_o=none - rough h_o=none > 0")


def test_claims_tables_round_trip_through_csv(tmp_path):
    claims = claims_of()
    long_frame(claims, Settings()).to_csv(tmp_path / "t.csv", index=False)
    back = read(tmp_path / "t.csv")
    assert back["h_o_label"].map(type).eq(str).all() and "none" in set(back["h_o_label"])
    assert back["reference_h_o_label"].dropna().map(type).eq(str).all()
    assert pd.api.types.is_float_dtype(back["estimate"]) and pd.api.types.is_integer_dtype(back["claim"])


def test_every_test_names_a_criterion():
    """Every test of a claim reads one CRITERIA entry, with its sentence, criterion and reason (the
    sentences against the paper's text: tests/python/test_paper_figures.py), and every entry is used."""
    from analysis.claims import CRITERIA

    for key, (quote, criterion, why) in CRITERIA.items():
        assert quote and criterion and why, key
    keys = {t.criterion for c in claims_of() for t in c.tests}
    assert keys == set(CRITERIA)


def test_the_deficit_is_bias_free_and_shares_its_denominator():
    """Claim 3's deficit 1 - Q/Q_n against the two runs' sets: the jackknife error of a ratio of
    independent runs equals the delta method's to first order, and Q_n's sets enter once."""
    rng = np.random.default_rng(3)
    n = 10
    sets, prof = paper_like_sets()
    q25 = rng.normal(90.0, 2.0, n)
    qn = rng.normal(100.0, 3.0, n)
    sets.loc[(sets.walls == "smooth") & (sets.h_o_label == "25"), "Q"] = q25
    sets.loc[(sets.walls == "smooth") & (sets.h_o_label == "none"), "Q"] = qn
    t = long_frame(evaluate(sets, prof, Settings()), Settings())
    row = t[t.criterion_key == "3a"].iloc[0]
    r = q25.mean() / qn.mean()
    delta = r * math.sqrt((q25.std(ddof=1) / q25.mean()) ** 2 / n + (qn.std(ddof=1) / qn.mean()) ** 2 / n)
    assert row["plug_in"] == pytest.approx(1 - r, rel=1e-12)
    assert row["error"] == pytest.approx(delta, rel=0.05)


def test_a_profile_distance_is_not_inflated_by_noise():
    """Equal true profiles, much noise: the plug-in D grows with the noise, the bias-corrected D^2
    scatters about 0 (its mean over many draws is within its error of 0)."""
    from analysis.claims import distance_pair, distance2

    rng = np.random.default_rng(4)
    bins = np.ones(11, dtype=bool)
    f = distance2("a", "b", "v", bins)
    base = -(1 - 0.8 * X**2)
    plain, fixed = [], []
    for _ in range(400):
        a = base + 0.1 * rng.standard_normal((10, 11))
        b = base + 0.1 * rng.standard_normal((10, 11))
        e, _ = distance_pair(f, {"a": {"v": a}, "b": {"v": b}})
        plain.append(e.plain)
        fixed.append(e.value)
    assert np.mean(plain) > 10 * np.std(fixed) / math.sqrt(len(fixed))
    assert abs(np.mean(fixed)) < 3 * np.std(fixed) / math.sqrt(len(fixed))


def test_docs_carry_the_code_criteria_table():
    from analysis.claims import criteria_markdown

    docs = (Path(__file__).resolve().parents[2] / "docs" / "statistics.md").read_text()
    assert criteria_markdown(Settings()) in docs


@pytest.mark.parametrize("key,value,message", [("alpha", 0.5, "0.5 is greater than or equal to the maximum of 0.5"),
                                               ("alpha", 0.0, "0.0 is less than or equal to the minimum of 0"),
                                               ("alpha", "a lot", "'a lot' is not of type 'number'"),
                                               ("calibration_trials", 10, "10 is less than the minimum of 100"),
                                               ("calibration_trials", 400.5, "400.5 is not of type 'integer'")])
def test_the_new_claims_keys_are_refused_when_nonsense(key, value, message):
    """claims.alpha must be a family-wise level in (0, 0.5), claims.calibration_trials an integer of at
    least 100: the schema names the key and what was wrong, and Settings refuses a bad alpha itself."""
    import jsonschema
    import yaml

    repo = Path(__file__).resolve().parents[2]
    schema = yaml.safe_load((repo / "workflow" / "schemas" / "config.schema.yaml").read_text())
    cfg = yaml.safe_load((repo / "config" / "config.yaml").read_text())
    cfg["claims"][key] = value
    with pytest.raises(jsonschema.ValidationError) as e:
        jsonschema.Draft7Validator(schema).validate(cfg)
    assert message in str(e.value) and f"'{key}'" in str(e.value)
    if key == "alpha" and isinstance(value, float):
        with pytest.raises(ValueError, match=r"claims.alpha = .*expected a family-wise error level in \(0, 0.5\)"):
            Settings(alpha=value)


def test_settings_from_config_take_their_own_keys():
    s = Settings.from_config({"alpha": 0.01, "tolerance": 0.1, "n_sigma": 2.0, "power": 0.8, "calibration_trials": 400,
                              "smooth_deficit": 0.1, "smooth_deficit_tolerance": 0.05, "unchanged_above": 10})
    assert (s.alpha, s.tolerance, s.unchanged_above) == (0.01, 0.1, 10)

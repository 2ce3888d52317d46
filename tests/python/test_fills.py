"""Two levels: a run's sets from several fills (analysis/sampling.py, docs/statistics.md "Two levels: fills
and sets"). The numbering, the two-level error against its analytic value, the grouped jackknife against
the one-way random-effects formulas, the variance components on data with a known truth, the chain-wise
drift and the fill-wise sign flips."""
import math

import numpy as np
import pandas as pd
import pytest

from analysis.inference import jackknife
from analysis.sampling import fill_of_set, fill_seed, sets_per_fill, starts_chain
from analysis.stats import fill_share, mean_sem_fills, sign_flip_test, trend_slope
from analysis.tables import combine_runs, fill_table


def test_sets_are_numbered_fill_by_fill():
    assert [fill_of_set(k, 10, 2) for k in range(10)] == [0] * 5 + [1] * 5
    assert [k for k in range(10) if starts_chain(k, 10, 2)] == [0, 5]
    assert [k for k in range(10) if starts_chain(k, 10, 1)] == [0]
    assert [fill_of_set(k, 6, 3) for k in range(6)] == [0, 0, 1, 1, 2, 2]
    assert fill_seed(1, 0) == 1 and fill_seed(1, 3) == 4
    with pytest.raises(ValueError, match=r"sampling.sets = 10 is not a whole number of sets per fill for "
                                         r"sampling.fills = 3"):
        sets_per_fill(10, 3)
    with pytest.raises(ValueError, match=r"set 10: expected 0 <= set < 10"):
        fill_of_set(10, 10, 2)


def test_two_level_error_is_the_spread_of_the_fill_means():
    v = np.array([1.0, 2.0, 3.0, 10.0, 11.0, 12.0])
    f = np.array([0, 0, 0, 1, 1, 1])
    mean, sem, n = mean_sem_fills(v, f)
    # fill means 2 and 11: mean 6.5, sd 9 / sqrt(2), sem sd / sqrt(2) = 4.5
    assert (mean, sem, n) == (pytest.approx(6.5), pytest.approx(4.5), 2)
    # one fill: the sets' sem
    m1, s1, n1 = mean_sem_fills(v[:3], f[:3])
    assert (m1, s1, n1) == (pytest.approx(2.0), pytest.approx(1.0 / math.sqrt(3)), 1)
    # a NaN set is left out of its fill's mean
    m2, s2, _ = mean_sem_fills(np.array([1.0, np.nan, 3.0, 10.0, 11.0, 12.0]), f)
    assert m2 == pytest.approx(6.5)


def test_grouped_jackknife_of_a_mean_is_the_two_level_estimate():
    rng = np.random.default_rng(3)
    for fills in (2, 3, 5):
        v = rng.normal(size=fills * 4)
        f = np.repeat(np.arange(fills), 4)
        est = jackknife(lambda m: float(m["a"]["q"]), {"a": {"q": v}}, groups={"a": [(0, int(x)) for x in f]})
        means = np.array([v[f == u].mean() for u in range(fills)])
        assert est.value == pytest.approx(v.mean(), rel=1e-12)
        assert est.se == pytest.approx(means.std(ddof=1) / math.sqrt(fills), rel=1e-12)
        assert est.dof == pytest.approx(fills - 1, rel=1e-12)


def test_grouped_jackknife_keeps_the_covariance_of_runs_on_one_fill():
    """Q/Q_n of two runs whose fills move both alike: the fill effect cancels in the ratio, so the grouped
    error is what the ratio's own fill-to-fill spread says (the fills' ratios), far below propagation."""
    f = np.repeat([0, 1, 2], 3)
    fill_effect = np.array([0.0, 3.0, -3.0])[f]
    noise = np.random.default_rng(5).normal(0, 0.01, (2, 9))
    a = 10.0 + fill_effect + noise[0]
    b = 20.0 + 2 * fill_effect + noise[1]
    groups = {r: [("smooth", int(x)) for x in f] for r in ("a", "b")}
    est = jackknife(lambda m: float(m["a"]["q"] / m["b"]["q"]), {"a": {"q": a}, "b": {"q": b}}, groups=groups)
    assert est.value == pytest.approx(0.5, abs=1e-3) and 0 < est.se < 1e-3 and est.dof == pytest.approx(2)
    # the same data, the fills ignored in the covariance (independent errors of a and b): 100 times larger
    _, sa, _ = mean_sem_fills(a, f)
    _, sb, _ = mean_sem_fills(b, f)
    assert 0.5 * math.hypot(sa / a.mean(), sb / b.mean()) > 100 * est.se
    # two systems: their strata add, Satterthwaite over both (equal contributions: 2 x (G - 1))
    rng = np.random.default_rng(0)
    samples, groups = {}, {}
    for w in ("smooth", "rough"):
        samples[w] = {"q": rng.normal(size=9)}
        groups[w] = [(w, int(x)) for x in f]
    est = jackknife(lambda m: float(m["smooth"]["q"] - m["rough"]["q"]), samples, groups=groups)
    parts = [np.array([samples[w]["q"][f == u].mean() for u in range(3)]).var(ddof=1) / 3 for w in ("smooth", "rough")]
    assert est.se == pytest.approx(math.sqrt(sum(parts)), rel=1e-12)
    assert est.dof == pytest.approx(sum(parts) ** 2 / sum(p**2 / 2 for p in parts), rel=1e-12)
    # one fill in a stratum: no estimate
    one = jackknife(lambda m: float(m["a"]["q"]), {"a": {"q": a[:3]}}, groups={"a": [("smooth", 0)] * 3})
    assert not one.ok


def test_variance_components_recover_a_known_truth():
    """Many runs of F = 4 fills x m = 5 sets with sigma_b = 1 and sigma_w = 2: the method of moments is
    unbiased for sigma_b^2 (before the truncation at 0, rare here) and sigma_w^2, the share near 0.2, and the
    F test's false-alarm rate with no fill effect is its level."""
    rng = np.random.default_rng(7)
    f = np.repeat(np.arange(4), 5)
    msw, share, p0 = [], [], []
    for _ in range(4000):
        v = rng.normal(0, 1.0, 4)[f] + rng.normal(0, 2.0, 20)
        s = fill_share(v, f)
        msw.append(s["MSW"])
        share.append(s["share"])
        p0.append(fill_share(rng.normal(0, 2.0, 20), f)["p"])
    assert np.mean(msw) == pytest.approx(4.0, rel=0.02)
    assert np.median(share) == pytest.approx(0.2, abs=0.06)
    assert np.mean(np.array(p0) < 0.05) == pytest.approx(0.05, abs=0.012)
    assert math.isnan(fill_share([1.0, 2.0], [0, 0])["share"])   # one fill: nothing to split


def test_drift_is_within_each_chain():
    """Two chains, each flat, the second offset by 10: no drift (the plain slope over 0..9 would see ~2 per set)."""
    q = np.array([1.0, 1.1, 0.9, 1.0, 1.0, 11.0, 11.1, 10.9, 11.0, 11.0])
    chains = np.repeat([0, 1], 5)
    slope, err = trend_slope(q, chains)
    assert abs(slope) < 0.05 and err > 0
    assert trend_slope(q)[0] > 1.0
    ramp = np.r_[np.arange(5.0), 3 + np.arange(5.0)]
    assert trend_slope(ramp, chains)[0] == pytest.approx(1.0) and trend_slope(ramp, chains)[1] == pytest.approx(0.0)


def test_sign_flips_over_fills():
    rng = np.random.default_rng(1)
    d = rng.normal(size=(10, 3))
    fills = np.repeat([0, 1], 5)
    by_fill = sign_flip_test(d, groups=fills)
    assert by_fill["units"] == 2 and by_fill["flips"] == 4 and by_fill["p_min"] == pytest.approx(0.5)
    assert by_fill["p"] >= 0.5
    by_set = sign_flip_test(d)
    assert by_set["units"] == 10 and by_set["flips"] == 1024 and by_set["S"] == by_fill["S"]


def test_tables_carry_the_fills():
    rows = []
    rng = np.random.default_rng(2)
    for h in ("none", "5"):
        for k in range(6):
            f = k // 3
            rows.append({"walls": "smooth", "h_o_label": h, "h_o": np.nan if h == "none" else 5.0, "set": k,
                         "fill": f, "Q": 100.0 + 5 * f + rng.normal(), "Q_profile": 100.0, "v_c": -2.0 - 0.1 * f,
                         "phi_c": 0.6, "phi_mean": 0.6})
    sets = pd.DataFrame(rows)
    runs = combine_runs(sets)
    none = runs[runs.h_o_label == "none"].iloc[0]
    g = sets[sets.h_o_label == "none"]
    means = g.groupby("fill")["Q"].mean()
    assert none["n_fills"] == 2 and none["n_sets"] == 6
    assert none["Q_sem"] == pytest.approx(means.std(ddof=1) / math.sqrt(2))
    fills = fill_table(sets)
    assert len(fills) == 2 * 4 and set(fills.quantity) == {"Q", "v_c", "phi_c", "phi_mean"}
    q = fills[(fills.h_o_label == "none") & (fills.quantity == "Q")].iloc[0]
    assert q["share"] > 0.5 and q["fills"] == 2 and q["sets"] == 6
    assert fill_table(sets.drop(columns="fill")).empty


def test_a_config_whose_sets_do_not_split_over_its_fills_is_refused():
    from pathlib import Path

    import yaml
    from snakemake.utils import validate

    from analysis.config_check import ConfigError, check_config

    repo = Path(__file__).resolve().parents[2]
    cfg = yaml.safe_load((repo / "config" / "ci.yaml").read_text())
    cfg["sampling"] = {"sets": 10, "fills": 3}
    validate(cfg, str(repo / "workflow/schemas/config.schema.yaml"), set_default=True)
    with pytest.raises(ConfigError, match=r"^config sampling.fills: sampling.sets = 10 is not a whole number of sets "
                                          r"per fill for sampling.fills = 3: expected fills dividing sets$"):
        check_config(cfg)
    cfg["sampling"]["fills"] = 5
    check_config(cfg)   # 2 sets per fill: accepted

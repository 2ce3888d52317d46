"""The estimator and the decision rule of the claims (analysis/inference.py) against closed forms:
the jackknife of a difference is Welch's, of a square the unbiased estimate, the rule is the same both
ways, Holm's step-down as in its definition, and the exact tests exact."""
import math

import numpy as np
import pytest
from scipy import stats

from analysis.inference import (NO, UNRESOLVED, YES, Estimate, Region, decide, holm_levels, interval, jackknife,
                                p_values, permutation_test)


def two_runs(seed=0, na=10, nb=12):
    rng = np.random.default_rng(seed)
    return rng.normal(1.0, 1.0, na), rng.normal(0.0, 2.0, nb)


def test_jackknife_of_a_difference_is_welch():
    a, b = two_runs()
    e = jackknife(lambda m: m["a"]["q"] - m["b"]["q"], {"a": {"q": a}, "b": {"q": b}})
    va, vb = a.var(ddof=1) / len(a), b.var(ddof=1) / len(b)
    assert e.value == pytest.approx(a.mean() - b.mean(), rel=1e-12) and e.value == pytest.approx(e.plain)
    assert e.se == pytest.approx(math.sqrt(va + vb), rel=1e-12)
    assert e.dof == pytest.approx((va + vb) ** 2 / (va**2 / (len(a) - 1) + vb**2 / (len(b) - 1)), rel=1e-12)
    one = jackknife(lambda m: m["a"]["q"], {"a": {"q": a}})
    assert one.dof == pytest.approx(len(a) - 1) and one.se == pytest.approx(a.std(ddof=1) / math.sqrt(len(a)))


def test_jackknife_removes_the_noise_of_a_square_exactly():
    a, b = two_runs(1)
    e = jackknife(lambda m: (m["a"]["q"] - m["b"]["q"]) ** 2, {"a": {"q": a}, "b": {"q": b}})
    unbiased = (a.mean() - b.mean()) ** 2 - a.var(ddof=1) / len(a) - b.var(ddof=1) / len(b)
    assert e.value == pytest.approx(unbiased, rel=1e-10)
    assert e.plain == pytest.approx((a.mean() - b.mean()) ** 2, rel=1e-12)


def test_quantities_of_one_run_keep_their_covariance():
    """Q and a quantity equal to Q of the same run: their difference is exactly 0, with no error (the
    same sets are deleted from both)."""
    a, _ = two_runs(2)
    e = jackknife(lambda m: m["r"]["x"] - m["r"]["y"], {"r": {"x": a, "y": a.copy()}})
    assert e.value == 0 and e.se == 0 and not e.ok


def test_inflation_widens_that_run_alone():
    a, b = two_runs(3)
    f = lambda m: m["a"]["q"] - m["b"]["q"]  # noqa: E731
    plain = jackknife(f, {"a": {"q": a}, "b": {"q": b}})
    wide = jackknife(f, {"a": {"q": a}, "b": {"q": b}}, inflation={"a": 2.0})
    assert wide.se**2 == pytest.approx(4 * a.var(ddof=1) / len(a) + b.var(ddof=1) / len(b), rel=1e-12)
    assert wide.value == pytest.approx(plain.value, rel=1e-12)   # a linear quantity has no noise bias


def test_refusals_and_missing_data():
    a, _ = two_runs()
    with pytest.raises(ValueError, match="different numbers of sets"):
        jackknife(lambda m: 0.0, {"r": {"x": a, "y": a[:5]}})
    assert not jackknife(lambda m: m["r"]["x"], {"r": {"x": a[:1]}}).ok
    assert not jackknife(lambda m: math.nan, {"r": {"x": a}}).ok


def test_the_rule_is_the_same_both_ways():
    """A difference d with error s: yes iff the interval lies above the edge, no iff below, and the
    mirror image of a yes is a no at the same level."""
    for d, want in ((1.0, YES), (-1.0, NO), (0.3, UNRESOLVED), (-0.3, UNRESOLVED)):
        e = Estimate(d, 0.2, 20.0, d)
        lo, hi = interval(e, 0.01)
        assert decide(*p_values(e, Region(0.0)), 0.01) == want
        assert (want == YES) == (lo > 0) and (want == NO) == (hi < 0)
    # two edges: inside both, outside one
    assert decide(*p_values(Estimate(0.0, 0.01, 30, 0), Region(-0.05, 0.05)), 0.01) == YES
    assert decide(*p_values(Estimate(0.2, 0.01, 30, 0), Region(-0.05, 0.05)), 0.01) == NO
    assert decide(*p_values(Estimate(0.05, 0.01, 30, 0), Region(-0.05, 0.05)), 0.01) == UNRESOLVED
    # Student's t, not the normal: 2.2 errors at 4 dof do not clear a 2.5 % one-sided level
    assert stats.t.isf(0.025, 4) > 2.2 and decide(*p_values(Estimate(2.2, 1.0, 4, 0), Region(0.0)), 0.025) == UNRESOLVED


def test_holm_step_down():
    levels, passes = holm_levels([0.001, 0.5, 0.01, math.nan], 0.05)
    assert levels == pytest.approx([0.05 / 4, 0.05 / 2, 0.05 / 3, 0.05 / 2])
    assert passes == [True, False, True, False]
    # a p below its own rank's level after the stop does not resolve: 0.04 < 0.05 / 1, but 0.03 > 0.05 / 2
    levels, passes = holm_levels([0.001, 0.03, 0.04], 0.05)
    assert passes == [True, False, False] and levels[2] == levels[1] == 0.05 / 2


def test_holm_controls_the_family_wise_error():
    """Ten tests on the edge of their criteria (every verdict would be wrong): any wrong verdict in at
    most alpha of the families."""
    rng = np.random.default_rng(5)
    alpha, wrong = 0.05, 0
    for _ in range(2000):
        p = [float(stats.t.sf(rng.standard_t(9), 9)) for _ in range(10)]
        wrong += any(holm_levels(p, alpha)[1])
    assert wrong / 2000 <= alpha + 3 * math.sqrt(alpha / 2000)


def test_permutation_test_is_exact_when_it_enumerates():
    rng = np.random.default_rng(6)
    a, b = rng.normal(0, 1, (4, 3)), rng.normal(0, 1, (4, 3))
    r = permutation_test(a, b, draws=100)
    assert r["exact"] and r["splits"] == math.comb(8, 4) and r["bins"] == 3
    assert r["p"] >= 2 / 70 - 1e-12           # a split and its mirror give the same S
    shifted = permutation_test(a + 5, b, draws=100)
    assert shifted["p"] == pytest.approx(2 / 70)
    r = permutation_test(rng.normal(0, 1, (10, 11)), rng.normal(0, 1, (10, 11)), draws=999, seed=1)
    assert not r["exact"] and r["splits"] == 999 and 0 < r["p"] <= 1


def test_a_set_without_a_scalar_value_is_left_out():
    """v_c of a set whose central bin stayed empty (NaN): the estimate is that of the sets left, with
    their count (error s / sqrt(m), dof m - 1)."""
    a, _ = two_runs(7)
    a[[2, 5]] = np.nan
    left = a[np.isfinite(a)]
    e = jackknife(lambda m: m["r"]["q"], {"r": {"q": a}})
    assert e.value == pytest.approx(left.mean()) and e.dof == pytest.approx(len(left) - 1)
    assert e.se == pytest.approx(left.std(ddof=1) / math.sqrt(len(left)), rel=1e-12)


def test_inflation_scales_the_noise_correction_too():
    """A squared difference with correlated sets: the noise removed is f^2 times the plain one."""
    a, b = two_runs(8)
    f = lambda m: (m["a"]["q"] - m["b"]["q"]) ** 2  # noqa: E731
    e = jackknife(f, {"a": {"q": a}, "b": {"q": b}}, inflation={"a": 2.0})
    noise = 4 * a.var(ddof=1) / len(a) + b.var(ddof=1) / len(b)
    assert e.value == pytest.approx((a.mean() - b.mean()) ** 2 - noise, rel=1e-10)


def test_inflation_lowers_the_degrees_of_freedom():
    """Correlated sets (factor f) count as n / f^2 independent ones in the degrees of freedom."""
    a, _ = two_runs(9)
    e = jackknife(lambda m: m["r"]["q"], {"r": {"q": a}}, inflation={"r": 1.5})
    assert e.dof == pytest.approx(len(a) / 1.5**2 - 1, rel=1e-12)
    assert jackknife(lambda m: m["r"]["q"], {"r": {"q": a}}, inflation={"r": 10.0}).dof == pytest.approx(1.0)

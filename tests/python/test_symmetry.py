"""Claim 5's symmetry test: the exact paired sign-flip test (analysis/stats.py) against hand-computed
answers, the known-answer Monte Carlo that measures the old unpaired chi^2's false-alarm rate
(analysis/symmetry.py), the test in the claims, and the set-up's former asymmetries in numbers."""
import itertools
import math
import os
import subprocess

import h5py
import numpy as np
import pandas as pd
import pytest
import yaml
from test_stats_claims import paper_like_sets

from analysis.claims import NO, UNRESOLVED, YES, Settings, evaluate, long_frame
from analysis.stats import chi2_difference, sign_flip_test
from analysis.symmetry import (bin_positions, circle_bumps, default_threshold, false_alarm_rates, fixes_line,
                               lattice_row, mirror_correlation, mirror_offset, run_asymmetries, setup_asymmetries,
                               symmetry_section, synthetic_sets, unpaired_p)

THRESHOLD = default_threshold()   # alpha / m = 0.0455 / 12
HERE = os.path.dirname(os.path.abspath(__file__))
SILO = os.environ.get("SILO_BINARY", os.path.join(HERE, "..", "..", "build", "bin", "silo"))


@pytest.fixture(scope="module")
def solver_bumps(tmp_path_factory):
    """lay(d_o): the bumps the solver lays for a circle of diameter d_o (bumps of 0.3), position [M, 3]:
    the obstacle/position of `silo fill` on a tiny silo (60 grains, about 1 s), as its sample sets carry
    them in particles/obstacle; the asymmetries are measured on these, never on a layout of our own."""
    if not os.access(SILO, os.X_OK):
        pytest.fail(f"no solver binary at {SILO}: build it (cmake --build build) or set SILO_BINARY")
    d, laid = tmp_path_factory.mktemp("bumps"), {}

    def lay(d_o):
        if d_o not in laid:
            with open(os.path.join(HERE, "data", "small-smooth-ho5.yaml")) as fh:
                sc = yaml.safe_load(fh)
            sc["grains"]["count"] = 60
            sc["silo"]["width"] = 30
            sc["obstacle"].update(diameter=d_o, h_o=1, bump_diameter=0.3)
            sc["fill"].update(kinetic_energy_per_grain=1e-3, max_time=20)
            scene, state = d / f"{d_o}.yaml", d / f"{d_o}.h5"
            scene.write_text(yaml.safe_dump(sc, sort_keys=False))
            r = subprocess.run([SILO, "fill", "--scene", str(scene), "--out", str(state), "--threads", "1"],
                               capture_output=True, text=True, timeout=120)
            assert r.returncode == 0, r.stderr[-2000:]
            with h5py.File(state, "r") as f:
                laid[d_o] = np.asarray(f["obstacle/position"][...])
        return laid[d_o]
    return lay


# -- the exact enumeration, by hand --------------------------------------------------------------
def test_three_sets_one_bin_by_hand():
    # d = (1, 2, 4): the 8 sign patterns have sums +-7, +-1, +-3, +-5 and sum of squares 21, so
    # t^2 = n mean^2 / var = 2 s^2 / (63 - s^2): 7, 2/62, 1/3, 50/38. Observed +++ (s = 7) is the
    # largest with its mirror ---: p = 2/8.
    r = sign_flip_test([1.0, 2.0, 4.0])
    assert r["S"] == pytest.approx(7.0) and r["p"] == 0.25
    assert (r["flips"], r["exact"], r["bins"], r["sets"], r["p_min"]) == (8, True, 1, 3, 0.25)
    # observed (1, -2, 4): s = 3, t^2 = 1/3; at least as large: s = +-7, +-5, +-3, so p = 6/8
    r = sign_flip_test([1.0, -2.0, 4.0])
    assert r["S"] == pytest.approx(1 / 3) and r["p"] == 0.75
    # observed (-1, 2, 4): s = 5, t^2 = 50/38; at least as large: +-7, +-5: p = 4/8
    r = sign_flip_test([-1.0, 2.0, 4.0])
    assert r["S"] == pytest.approx(50 / 38) and r["p"] == 0.5


def test_three_sets_two_bins_by_hand():
    # bin 1 as above (t^2 by the sum s1 of the pattern applied to (1, 2, 4)); bin 2 d = (1, 1, 1): sum
    # of squares 3, t^2 = 2 s2^2 / (9 - s2^2), s2 = +-3 (all signs equal, var 0, t^2 = inf) or +-1 (1/4).
    # Observed +++ gives S = inf, as does ---: p = 2/8.
    r = sign_flip_test([[1.0, 1.0], [2.0, 1.0], [4.0, 1.0]])
    assert math.isinf(r["S"]) and r["p"] == 0.25 and r["bins"] == 2
    # observed (1, -2, 4) in bin 1 and (1, 1, -1) in bin 2: patterns (signs relative to observed) and
    # their S: S(obs) = 1/3 + 1/4; every pattern has bin 2's s2 = +-1 (t^2 = 1/4) except the flips of
    # the third set alone and of the first two (s2 = +-3, inf); bin 1's t^2 >= 1/3 for 6 of 8
    d = np.array([[1.0, 1.0], [-2.0, 1.0], [4.0, -1.0]])
    expect = []
    for signs in itertools.product([1.0, -1.0], repeat=3):
        e = np.array(signs)[:, None] * d
        s1, s2 = e[:, 0].sum(), e[:, 1].sum()
        t1 = 2 * s1**2 / (63 - s1**2)
        t2 = math.inf if abs(abs(s2) - 3) < 1e-12 else 2 * s2**2 / (9 - s2**2)
        expect.append(t1 + t2)
    s_obs = expect[0]
    r = sign_flip_test(d)
    assert r["S"] == pytest.approx(1 / 3 + 1 / 4)
    assert r["p"] == pytest.approx(np.mean(np.array(expect) >= s_obs - 1e-12))


def brute_force_p(d):
    """The same test, one pattern at a time with numpy's own mean and std."""
    def stat(e):
        return float(np.sum(e.mean(0) ** 2 / (e.std(0, ddof=1) ** 2 / len(e))))
    s_obs = stat(d)
    s = [stat(np.array(signs)[:, None] * d) for signs in itertools.product([1.0, -1.0], repeat=len(d))]
    return s_obs, np.mean(np.array(s) >= s_obs * (1 - 1e-12))


@pytest.mark.parametrize("n", [4, 7])
def test_enumeration_agrees_with_a_pattern_by_pattern_count(n):
    d = np.random.default_rng(n).normal(0.3, 1.0, (n, 3))
    s_obs, p = brute_force_p(d)
    r = sign_flip_test(d)
    assert r["S"] == pytest.approx(s_obs) and r["p"] == pytest.approx(p) and r["flips"] == 2**n
    assert r["p_min"] == 2 / 2**n


def test_random_sign_flips_beyond_the_exact_limit():
    d = np.random.default_rng(3).normal(0.2, 1.0, (12, 4))
    exact = sign_flip_test(d)
    draws = sign_flip_test(d, exact_max=8, draws=20000, seed=1)
    assert exact["exact"] and not draws["exact"] and draws["flips"] == 20000
    assert draws["S"] == exact["S"]
    assert draws["p"] == pytest.approx(exact["p"], abs=4 * math.sqrt(exact["p"] * (1 - exact["p"]) / 20000) + 1e-4)
    assert sign_flip_test(d, exact_max=8, seed=1)["p"] == draws["p"]    # fixed seed: reproducible
    assert draws["p_min"] == pytest.approx(1 / 20001)


def test_missing_values_and_degenerate_input():
    d = np.array([[1.0, np.nan], [2.0, 0.5], [4.0, np.nan]])   # bin 2 has one value: left out
    r = sign_flip_test(d)
    assert r["bins"] == 1 and r["S"] == pytest.approx(7.0) and r["p"] == 0.25
    r = sign_flip_test(np.zeros((5, 3)))        # nothing to see: S = 0, every pattern ties
    assert r["S"] == 0 and r["p"] == 1.0
    r = sign_flip_test(np.full((3, 2), np.nan))
    assert r["bins"] == 0 and math.isnan(r["S"]) and math.isnan(r["p"])
    with pytest.raises(ValueError, match="sets x bins"):
        sign_flip_test(np.zeros((2, 2, 2)))


# -- the Monte Carlo: old test against new ---------------------------------------------------------
def test_synthetic_sets_have_the_asked_mirror_correlation():
    x = bin_positions(11)
    assert np.array_equal(x, -x[::-1]) and x[5] == 0
    v = synthetic_sets(np.random.default_rng(0), 1, 20000, x, rho=0.4, noise=0.05)[0]
    assert np.corrcoef(v[:, 10], v[:, 0])[0, 1] == pytest.approx(0.4, abs=0.03)
    assert v.std(0).mean() == pytest.approx(0.05, rel=0.02)
    with pytest.raises(ValueError, match="odd"):
        bin_positions(10)


def test_the_monte_carlo_runs_the_old_test_of_the_claims():
    x = bin_positions(11)
    v = synthetic_sets(np.random.default_rng(1), 5, 5, x, rho=0.3)
    pos = x > 0
    mirror = [int(np.argmin(np.abs(x + xi))) for xi in x[pos]]
    for trial, p in zip(v, unpaired_p(v, x)):
        m, s = trial.mean(0), trial.std(0, ddof=1) / math.sqrt(5)
        _, _, p_old = chi2_difference(m[pos], s[pos], m[mirror], s[mirror])   # the old claims' chi^2
        assert p_old == pytest.approx(p, rel=1e-10)


def test_the_old_test_is_exact_only_with_the_true_errors():
    # oracle: independent bins and the true sem: chi^2(5) exactly, so the rate at 0.05 is 0.05
    x = bin_positions(11)
    v = synthetic_sets(np.random.default_rng(2), 20000, 5, x, rho=0.0, noise=0.05)
    rate = np.mean(unpaired_p(v, x, true_sem=0.05 / math.sqrt(5)) < 0.05)
    assert rate == pytest.approx(0.05, abs=4 * math.sqrt(0.05 * 0.95 / 20000))


def test_old_unpaired_test_false_alarms_far_above_nominal_with_independent_bins():
    # measured (not assumed): with independent bins the sems from 5 or 10 sets make chi^2 heavy-tailed
    for sets, factor in ((5, 5.0), (10, 2.0)):
        r = false_alarm_rates(sets, rho=0.0, trials=20000, paired=False)
        assert r["old"] > factor * THRESHOLD, r


def test_old_unpaired_test_false_alarms_fall_with_the_mirror_correlation():
    # a set-wide fluctuation moves v(x) and v(-x) together: their difference is less noisy than the
    # quadrature sum of the sems says, which pulls the rate down; strong enough, below nominal
    rates = [false_alarm_rates(10, rho=rho, trials=20000, paired=False)["old"] for rho in (0.0, 0.3, 0.6)]
    assert rates[0] > rates[1] > rates[2]
    assert rates[2] < THRESHOLD


def test_new_test_false_alarms_at_or_below_nominal():
    r = false_alarm_rates(10, rho=0.3, trials=6000)
    assert r["new"] <= THRESHOLD + 3 * math.sqrt(THRESHOLD / 6000), r   # 2/1024 = 0.00195 expected
    assert false_alarm_rates(5, rho=0.0, trials=2000)["new"] == 0.0     # 5 sets: p >= 0.0625 always


def test_new_test_is_exact_at_its_attainable_levels():
    # 5 sets: p is a multiple of 2/32; under symmetry P(p <= k 2/32) = k 2/32 (no ties in S)
    x = bin_positions(11)
    v = synthetic_sets(np.random.default_rng(4), 6000, 5, x, rho=0.5)
    pos = np.flatnonzero(x > 0)
    mirror = [int(np.argmin(np.abs(x + x[i]))) for i in pos]
    p = np.array([sign_flip_test(t[:, pos] - t[:, mirror])["p"] for t in v])
    for level in (0.0625, 0.125, 0.25):
        assert np.mean(p <= level + 1e-12) == pytest.approx(level, abs=4 * math.sqrt(level / 6000))


def test_new_test_detects_a_known_tilt_with_ten_sets():
    r = false_alarm_rates(10, tilt=0.1, trials=1000)
    assert r["new"] > 0.95, r
    x = bin_positions(11)
    v = synthetic_sets(np.random.default_rng(5), 1, 10, x, tilt=0.1)[0]
    pos = np.flatnonzero(x > 0)
    mirror = [int(np.argmin(np.abs(x + x[i]))) for i in pos]
    assert sign_flip_test(v[:, pos] - v[:, mirror])["p"] == pytest.approx(2 / 1024)


def test_five_sets_give_p_at_least_one_sixteenth():
    x = bin_positions(11)
    v = synthetic_sets(np.random.default_rng(6), 1, 5, x, tilt=0.5)[0]
    pos = np.flatnonzero(x > 0)
    mirror = [int(np.argmin(np.abs(x + x[i]))) for i in pos]
    r = sign_flip_test(v[:, pos] - v[:, mirror])
    assert r["p"] == r["p_min"] == 2 / 32


def test_mirror_correlation_of_per_set_profiles():
    x = bin_positions(7)
    v = synthetic_sets(np.random.default_rng(8), 1, 4000, x, rho=0.5)[0]
    rows = [{"walls": "w", "h_o_label": "none", "set": k, "x_over_R": xi, "v_y": v[k, i]}
            for k in range(len(v)) for i, xi in enumerate(x)]
    rho, pairs = mirror_correlation(pd.DataFrame(rows))
    assert pairs == 3 and rho == pytest.approx(0.5, abs=0.05)


# -- in the claims ---------------------------------------------------------------------------------
def tilted(prof, walls, label, tilt):
    """Add tilt * x_over_R * |v| to one run's per-set profiles."""
    prof = prof.copy()
    sel = (prof.walls == walls) & (prof.h_o_label == label)
    prof.loc[sel, "v_y"] = prof.loc[sel, "v_y"] + tilt * prof.loc[sel, "x_over_R"] * prof.loc[sel, "v_y"].abs()
    return prof


def claim5(prof, sets):
    claims = evaluate(sets, prof, Settings())
    tests = long_frame(claims, Settings())
    return claims[4], tests[tests.criterion_key == "5a"].iloc[0], tests


def test_claim5_pools_the_runs_asymmetry():
    sets, prof = paper_like_sets()
    c, row, _ = claim5(prof, sets)
    assert c.verdict == "holds" and row.outcome == YES and row["D"] < 0.01
    assert row.runs.count(";") == 11 and "sign-flip p=" in row.note
    # one strongly tilted run of twelve: the pooled D^2 is a twelfth of its own D^2
    c, row, _ = claim5(tilted(prof, "rough", "10", 1.0), sets)
    runs = run_asymmetries(tilted(prof, "rough", "10", 1.0))
    own = runs[(runs.walls == "rough") & (runs.h_o_label == "10")].iloc[0]
    assert row.estimate == pytest.approx(own.D**2 / 12, rel=0.02)
    assert row.outcome == NO and c.verdict == "fails" and row.p_difference == pytest.approx(2 / 1024)


def test_claim5_asymmetry_is_bias_corrected():
    # symmetric truth, noisy sets: the plain D (as the noise inflates it) is several times the corrected one
    sets, prof = paper_like_sets(noise=0.05)
    runs = run_asymmetries(prof)
    assert (runs.D_plain > runs.D).all() and runs.D_plain.mean() > 3 * runs.D.mean()


def test_per_set_profiles_must_cover_the_runs():
    sets, prof = paper_like_sets()
    with pytest.raises(ValueError, match="no per-set profiles of walls=rough h_o=10"):
        evaluate(sets, prof[~((prof.walls == "rough") & (prof.h_o_label == "10"))], Settings())
    with pytest.raises(ValueError, match="twice"):
        evaluate(sets, pd.concat([prof, prof]), Settings())


def test_report_section_from_the_long_table(solver_bumps):
    sets, prof = paper_like_sets()
    prof_t = tilted(prof, "rough", "10", 0.3)
    _, _, tests = claim5(prof_t, sets)
    md = symmetry_section(tests, prof_t, sets=10, rho=0.3, trials=2000,
                          scene={"width": 50.0, "diameter_max": 1.1, "bumps": solver_bumps(10.0), "shape": "circle"})
    lines = md.splitlines()
    assert lines[0] == "## The symmetry finding"
    assert sum(line.startswith("| rough | 10 |") for line in lines) == 1
    assert "independent bins" in md and "mirror correlation 0.30" in md and "101 bumps" in md
    row = next(line for line in lines if line.startswith("| rough | 10 |")).rstrip(" |").split("|")
    assert float(row[-2]) == pytest.approx(2 / 1024, rel=0.03)   # the exact test's smallest p (2 digits)
    assert float(row[-1]) < 1e-6                                  # the old test flags it too


# -- the set-up's former asymmetries ----------------------------------------------------------------
def test_paper_obstacle_bump_layout(solver_bumps):
    """The paper's obstacle (d_o = 10, bumps of 0.3) as the solver lays it: 101 bumps per ring
    (floor(2 pi 4.85 / 0.3) = floor(101.58)), from the lowest point round: mirror-symmetric now; laid
    from angle 0 (the same ring a quarter turn back), with an odd count, a bump's mirror angle pi - a
    falls half way between two bumps, at the chord of half the spacing angle."""
    b = circle_bumps(solver_bumps(10.0))
    assert b["bumps"] == 101 and b["ring"] == pytest.approx(4.85, rel=1e-12)
    assert b["bump_offset_old"] == pytest.approx(2 * 4.85 * math.sin(math.pi / 202), rel=1e-9)
    assert b["bump_offset_new"] < 1e-12
    assert b["centre"][0] == pytest.approx(0.0, abs=1e-12)


def test_an_even_bump_count_was_symmetric_from_angle_0_too(solver_bumps):
    odd = circle_bumps(solver_bumps(6.0))   # CI obstacle: ring 2.85, floor(59.69) = 59 bumps, odd
    assert odd["bumps"] == 59 and odd["bump_offset_old"] > 0.1 and odd["bump_offset_new"] < 1e-12
    even = circle_bumps(solver_bumps(6.1))  # ring 2.9: floor(60.74) = 60, even
    assert even["bumps"] == 60 and even["bump_offset_old"] < 1e-12 and even["bump_offset_new"] < 1e-12


def test_fixes_line_takes_the_bumps_given(solver_bumps):
    """The report's line: the bumps' numbers from the bumps given, for a circle; none, said why, for
    another shape (its old layout was the circle's) or without bumps."""
    line = fixes_line(bumps=solver_bumps(10.0), shape="circle")
    assert "101 bumps per ring" in line and f"{2 * 4.85 * math.sin(math.pi / 202):.3f} d" in line
    assert "half way between two" in line and "now 0.000 d" in line
    line = fixes_line(bumps=solver_bumps(10.0), shape="triangle_up")
    assert "bumps per ring" not in line and "this obstacle is a triangle_up" in line
    assert "no sample set with an obstacle" in fixes_line()
    assert "lattice's rows are centred" in fixes_line()
    assert "bumps" not in setup_asymmetries(bumps=solver_bumps(10.0), shape="bar")
    # a rotated circle: the old layout was the unrotated one's, so no number either
    assert "bumps" not in setup_asymmetries(bumps=solver_bumps(10.0), shape="circle", rotation=10.0)
    line = fixes_line(bumps=solver_bumps(10.0), shape="circle", rotation=10.0)
    assert "bumps per ring" not in line and "turned by 10 degrees" in line


def test_fill_lattice_rows():
    s = 1.02 * 1.1
    for odd in (False, True):
        new = lattice_row(50.0, s, odd)
        assert mirror_offset(new) < 1e-12 and np.all(np.abs(new) <= 25 - s / 2 + 1e-12)
        assert np.allclose(np.diff(new), s)
        old = lattice_row(50.0, s, odd, centred=False)
        assert old[0] == pytest.approx(-25 + s / 2 + s / 2 * odd) and np.allclose(np.diff(old), s)
    a = setup_asymmetries()
    # even rows of the old lattice: 44 sites from -24.439, the last at 23.807: 0.632 d short of 24.439
    assert a["right_gap_old"][0] == pytest.approx(48.878 - 43 * s)
    assert a["row_mean_old"][0] == pytest.approx(-(48.878 - 43 * s) / 2)
    assert a["lattice_offset_old_median"] == pytest.approx(min((48.878 - 43 * s) % s, s - (48.878 - 43 * s) % s))
    assert a["lattice_offset_new"] < 1e-12

"""analysis.lammps.compare.family_disagrees, the rule of the CI's LAMMPS check of the Hertzian law and the
vibrating base, on synthetic engines with a known truth: with no difference it calls one in at most alpha
of the runs (three quantities, 3 sets an engine, as in config/ci.yaml's validation); a large one it finds;
the per-quantity 2-sigma reading it replaces would call one in about 30 % of the runs with none."""
import numpy as np

from analysis.lammps.compare import family_disagrees


def runs(shift, trials, sets=3, seed=1):
    """Per trial, the three rows of two engines' means over `sets` sets of unit spread, LAMMPS's
    shifted by `shift` (in units of one set's spread) on the first quantity."""
    rng = np.random.default_rng(seed)
    for _ in range(trials):
        rows = []
        for q in range(3):
            a, b = rng.normal(size=sets), rng.normal(size=sets) + (shift if q == 0 else 0.0)
            sa, sb = a.std(ddof=1) / np.sqrt(sets), b.std(ddof=1) / np.sqrt(sets)
            rows.append(dict(diff=b.mean() - a.mean(), ours_err=sa, lammps_err=sb, sets_ours=sets, sets_lammps=sets))
        yield rows


def test_no_difference_is_called_one_at_most_alpha_of_the_time():
    trials = 4000
    called = sum(family_disagrees(rows, 0.05)[0] for rows in runs(0.0, trials))
    # alpha plus 3 binomial standard errors of 4000 trials
    assert called / trials <= 0.05 + 3 * np.sqrt(0.05 * 0.95 / trials), called / trials


def test_a_large_difference_is_found():
    trials = 1000
    found = sum(family_disagrees(rows, 0.05)[0] for rows in runs(6.0, trials))
    assert found / trials >= 0.8, found / trials


def test_the_two_sigma_reading_calls_a_difference_in_about_30_percent_with_none():
    trials = 4000
    wrong = 0
    for rows in runs(0.0, trials):
        wrong += any(abs(r["diff"]) > 2 * np.hypot(r["ours_err"], r["lammps_err"]) for r in rows)
    assert 0.25 < wrong / trials < 0.36, wrong / trials


def test_equal_means_with_no_spread_agree_and_unequal_ones_differ():
    row = dict(diff=0.0, ours_err=0.0, lammps_err=0.0, sets_ours=3, sets_lammps=3)
    assert family_disagrees([row], 0.05) == (False, [1.0])
    assert family_disagrees([{**row, "diff": 1e-9}], 0.05) == (True, [0.0])

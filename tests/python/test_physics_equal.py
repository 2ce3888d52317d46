"""analysis.physics_equal on synthetic sets with a known truth: the rule's error rates before it decides
whether a changed solver is the same physics (issue 19, item 3)."""
import numpy as np
import pytest

from analysis import physics_equal as pe

TOL, ALPHA, SETS, TRIALS = 0.05, 0.05, 10, 600
MEANS = {"Q": 11.3, "v_c": -3.6, "phi_c": 0.55}   # the paper silo's scale; v_c is negative (downward)


def draw(rng, shift, sd=0.03, sets=SETS):
    """Sets of each quantity: mean MEANS * (1 + shift), relative noise sd."""
    return {q: m * (1 + shift) * (1 + sd * rng.standard_normal(sets)) for q, m in MEANS.items()}


def rates(shift, sd=0.03, trials=TRIALS, seed=1):
    rng = np.random.default_rng(seed)
    counts = {"equal": 0, "different": 0, "any_equal": 0}
    for _ in range(trials):
        t = pe.compare(draw(rng, 0.0, sd), draw(rng, shift, sd), TOL, ALPHA)
        counts["equal"] += int((t.verdict == "equal").sum())
        counts["different"] += int((t.verdict == "different").sum())
        counts["any_equal"] += int((t.verdict == "equal").any())
    per_test = trials * len(MEANS)
    return {"equal": counts["equal"] / per_test, "different": counts["different"] / per_test,
            "any_equal": counts["any_equal"] / trials}


def slack(p, n):
    return 3 * np.sqrt(p * (1 - p) / n)


@pytest.mark.parametrize("edge", [+TOL, -TOL])
def test_a_difference_at_the_tolerance_is_called_equal_at_most_at_the_level(edge):
    # the truth on the edge (new/old - 1 = +-tolerance, slightly outside): "equal" would be wrong
    r = rates(edge * 1.0001)
    assert r["any_equal"] <= ALPHA + slack(ALPHA, TRIALS)


def test_a_difference_well_outside_is_called_different_and_never_equal():
    r = rates(3 * TOL)
    assert r["equal"] == 0
    assert r["different"] >= 0.95


def test_the_same_physics_is_called_equal_with_enough_sets():
    # 2 % set-to-set noise, 10 sets: se of new/old - 1 ~ 0.9 %, the 5 % band cleared nearly always;
    # at 3 % noise about 94 % of the quantities (measured), so noisier sets need more of them
    r = rates(0.0, sd=0.02)
    assert r["equal"] >= 0.95
    assert r["different"] == 0


def test_too_few_sets_leave_it_unresolved_rather_than_guess():
    rng = np.random.default_rng(2)
    t = pe.compare(draw(rng, 0.0, sd=0.2, sets=3), draw(rng, 0.0, sd=0.2, sets=3), TOL, ALPHA)
    assert set(t.verdict) == {"not resolved"}
    assert pe.exit_status(t) == 3


def test_exit_status_says_equal_different_or_not_resolved():
    rng = np.random.default_rng(3)
    assert pe.exit_status(pe.compare(draw(rng, 0.0, 0.01), draw(rng, 0.0, 0.01), TOL, ALPHA)) == 0
    assert pe.exit_status(pe.compare(draw(rng, 0.0, 0.01), draw(rng, 0.3, 0.01), TOL, ALPHA)) == 1


def test_bad_input_is_refused_with_status_2(tmp_path, capsys):
    missing = str(tmp_path / "set_00.h5")
    assert pe.main(["--old", missing, missing, "--new", missing, missing]) == 2
    assert "no such sample set" in capsys.readouterr().err
    with pytest.raises(ValueError, match="tolerance"):
        pe.compare(MEANS, MEANS, 0.0, ALPHA)


def test_the_sets_it_asks_for_resolve_with_the_power_it_promises():
    # noisy sets (5 %) do not resolve at 10 sets; the sets it says would, were the physics the same,
    # resolve each quantity with probability claims.power (0.8) at least, checked by simulation
    rng = np.random.default_rng(4)
    asked = [pe.compare(draw(rng, 0.0, 0.05), draw(rng, 0.0, 0.05), TOL, ALPHA, 0.8).sets_needed_if_same.max()
             for _ in range(20)]
    need = int(np.median(asked))
    assert need > SETS
    rng = np.random.default_rng(5)
    trials, equal = 200, 0
    for _ in range(trials):
        t = pe.compare(draw(rng, 0.0, 0.05, need), draw(rng, 0.0, 0.05, need), TOL, ALPHA, 0.8)
        equal += int((t.verdict == "equal").sum())
    assert equal / (trials * len(MEANS)) >= 0.8 - slack(0.8, trials * len(MEANS))
    # and where it already resolves, it asks for no more
    t = pe.compare(draw(rng, 0.0, 0.01), draw(rng, 0.0, 0.01), TOL, ALPHA, 0.8)
    assert (t.sets_needed_if_same == SETS).all()

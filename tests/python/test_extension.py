"""The budgeted extension (analysis/extension.py, docs/statistics.md "A budgeted extension"): the looks'
levels, the sequential rule's error rate on synthetic data with a known truth (at the edge of a criterion:
at most alpha over all rounds, where the same looks at the full alpha err more), tests decided at a round
keeping their verdicts outside later families, the plan's choice against its budget, and the numbering of
the rounds' fills."""
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from analysis.claims import NO, UNRESOLVED, VERDICT, YES, Settings, evaluate, long_frame
from analysis.config_check import ConfigError, check_config
from analysis.extension import (calibrate_looks, decided_tests, look_levels, plan, plans_frame, read_plan,
                                sequential_frame, verdict_frame, write_plan)
from analysis.power import COST_COLUMNS, fills_cpu_hours
from analysis.sampling import extension_fills, fill_of_set, sets_of_fill, starts_chain

REPO = Path(__file__).resolve().parents[2]
TRIALS = 2000
MC = 3 * math.sqrt(0.05 * 0.95 / TRIALS)   # three Monte Carlo errors of a rate near 0.05


def test_the_levels_spend_alpha_once():
    assert look_levels(0.05, 0) == [0.05]
    for rounds in (1, 2, 5):
        lv = look_levels(0.05, rounds)
        assert len(lv) == rounds + 1 and sum(lv) == pytest.approx(0.05) and lv[0] == 0.025
    with pytest.raises(ValueError, match="rounds"):
        look_levels(0.05, -1)


def test_the_sequential_rule_errs_at_most_alpha_over_the_rounds():
    """At the edge of a one-sided criterion a "yes" is wrong: over two rounds of extension the sequential
    levels keep its rate at alpha, the full alpha at each look roughly doubles it; "no" alike (the rule is
    symmetric). One base error... three inside: most runs end "yes", none "no"."""
    edge = calibrate_looks(rounds=2, trials=TRIALS, seed=1)
    assert edge["sequential: yes"] <= 0.05 + MC and edge["sequential: no"] <= 0.05 + MC
    assert edge["alpha at every look: yes"] > 0.05 + 2 * MC
    inside = calibrate_looks(rounds=2, trials=TRIALS, gap=3.0, seed=2)
    assert inside["sequential: yes"] > 0.8 and inside["sequential: no"] == 0.0
    # no rounds: the base design's rule, at its nominal level
    base = calibrate_looks(rounds=0, trials=TRIALS, seed=3)
    assert abs(base["sequential: yes"] - 0.05) <= MC


def tables(fills=4, sets_per_fill=2, deficit=0.3, seed=0):
    """Per-set tables of two systems (none and one placement): smooth Q well above rough, so claim 1's
    tests say yes."""
    rng = np.random.default_rng(seed)
    rows, prof = [], []
    for w, q0 in (("smooth", 10.0), ("rough", 6.0)):
        for h, d in (("none", 0.0), ("5", deficit)):
            for k in range(fills * sets_per_fill):
                rows.append({"walls": w, "h_o_label": h, "set": k, "fill": k // sets_per_fill,
                             "Q": q0 * (1 - d) + rng.normal(0, 0.01), "v_c": 1.0 + rng.normal(0, 0.01),
                             "phi_c": 0.6 + rng.normal(0, 0.001), "phi_mean": 0.6 + rng.normal(0, 0.001)})
                prof += [{"walls": w, "h_o_label": h, "set": k, "x_over_R": x, "v_y": -1 + rng.normal(0, 0.01),
                          "phi": 0.6} for x in (-0.5, 0.0, 0.5)]
    return pd.DataFrame(rows), pd.DataFrame(prof)


def test_tests_decided_before_keep_their_verdicts_outside_the_family():
    sets, prof = tables()
    s = Settings()
    first = evaluate(sets, prof, s)
    long = sequential_frame(long_frame(first, s), first, 0)
    decided = decided_tests(long, 0)
    assert decided and all(r == 0 for _, r in decided.values())
    # the same data looked at again: the decided tests keep outcome and round, the family is the open ones
    again = evaluate(sets, prof, s, decided=decided)
    frame = sequential_frame(long_frame(again, s), again, 1)
    kept = frame[frame.decided_in == 0]
    assert len(kept) == len(decided)
    assert all(decided[(int(r.claim), int(r.test))][0] == r.outcome for r in kept.itertuples())
    assert kept["level"].isna().all()
    assert frame["family_size"].iloc[0] == len(frame) - len(decided)
    # a claim that fails: its open tests are decided with it (they leave the later families)
    for c in again:
        if c.outcome == NO:
            assert frame[frame.claim == c.number]["decided_in"].notna().all()
    v = verdict_frame(again, 1, 0.0125)
    assert v["tests_decided_now"].sum() == (frame.decided_in == 1).sum()
    assert (v["tests_open"] == frame[frame.outcome == UNRESOLVED].groupby("claim").size().reindex(v.claim, fill_value=0)
            .to_numpy()).all()


def cost(fills=2, runs=2, sets=4):
    row = {"runs": runs, "sets": sets, "fills": fills, "set_length": 4.0, "frames": 80, "sample_jobs": runs * sets,
           "sample_cpu_s": 100.0, "clock": "cpu_time", "cpu_s_per_time_unit": 10.0, "coarse_grain_cpu_s_per_set": 1.0,
           "fill_cpu_s": 600.0, "equilibrate_cpu_s": 400.0}
    return pd.DataFrame([{"walls": w, **row} for w in ("smooth", "rough")], columns=COST_COLUMNS)


def open_tests():
    base = {"criterion_key": "x", "region_upper": math.inf, "decision_error": math.nan, "noise": math.nan,
            "squared_distance": False, "level": 0.01, "dof": 1.0, "region_lower": 0.0}
    return pd.DataFrame([
        # claim 1: 4 errors above its edge: a few more fills resolve it
        {**base, "claim": 1, "test": 1, "label": "a", "runs": "smooth/none; rough/none", "estimate": 0.12,
         "error": 0.03, "outcome": UNRESOLVED},
        # claim 2: at its edge: no number of fills is expected to resolve it
        {**base, "claim": 2, "test": 1, "label": "b", "runs": "smooth/5", "estimate": 0.0, "error": 0.03,
         "outcome": UNRESOLVED},
        {**base, "claim": 3, "test": 1, "label": "c", "runs": "rough/5", "estimate": 1.0, "error": 0.01,
         "outcome": YES}])


def test_the_plan_pursues_what_can_resolve_within_the_budget():
    tests = open_tests()
    verdicts = pd.DataFrame({"claim": [1, 2, 3], "verdict": [VERDICT[UNRESOLVED]] * 2 + [VERDICT[YES]]})
    sets = pd.DataFrame([{"walls": w, "h_o_label": h, "set": k, "fill": k // 2} for w in ("smooth", "rough")
                         for h in ("none", "5") for k in range(4)])
    # claim 1's test reads both systems' no-obstacle runs: every run of both systems is extended, so that
    # a system's runs keep the same fills
    whole = ["smooth/5", "smooth/none", "rough/5", "rough/none"]
    price = fills_cpu_hours(4, whole, cost())
    kw = dict(round_=0, rounds=2, per_round=2, base_fills=2, alpha=0.05, power=0.8, spent=0.0)
    p = plan(tests, verdicts, sets, cost(), budget=10 * price, **kw)
    assert p["claims"] == [1] and p["runs"] == whole and p["fills"] == [2, 3]
    assert p["cpu_hours"] == pytest.approx(price) and p["alpha_next"] == 0.0125
    assert math.isfinite(p["fills_needed"][1]) and not math.isfinite(p["fills_needed"][2])
    # claim 1 needs 5 fills from 2: two rounds of 2, both priced against the budget before the first
    assert p["fills_needed"][1] == 5 and p["rounds_needed"] == {1: 2}
    assert p["cpu_hours_to_need"] == pytest.approx(2 * price)
    # a budget that pays for one of the two rounds begins neither (the round would buy no verdict)
    one = plan(tests, verdicts, sets, cost(), budget=1.5 * price, **kw)
    assert one["claims"] == [] and f"({2 * price:.2f} CPU h over 2 rounds)" in one["reason"]
    assert plan(tests, verdicts, sets, cost(), budget=2 * price, **kw)["claims"] == [1]
    # the price against the budget, earlier rounds counted
    short = plan(tests, verdicts, sets, cost(), budget=0.99 * price, **kw)
    assert short["runs"] == [] and short["reason"].startswith("the budget left")
    assert plan(tests, verdicts, sets, cost(), budget=2.5 * price, **{**kw, "spent": 0.6 * price})["claims"] == []
    # at the last plan claim 1 has one round left: its need is out of reach, so it is no candidate
    assert plan(tests, verdicts, sets, cost(), budget=10 * price, **{**kw, "round_": 1})["claims"] == []
    done = tests.assign(outcome=[YES, NO, YES])
    assert plan(done, verdicts, sets, cost(), budget=10 * price, **kw)["reason"] == "every claim is resolved"
    # a claim that fails is resolved, its other tests open or not
    failed = verdicts.assign(verdict=[VERDICT[NO], VERDICT[UNRESOLVED], VERDICT[YES]])
    assert plan(tests, failed, sets, cost(), budget=10 * price, **kw)["claims"] == []
    assert plan(tests, verdicts, sets, cost(), budget=10 * price, **{**kw, "round_": 2})["runs"] == []


def test_a_plan_is_read_back_as_written(tmp_path):
    tests = open_tests()
    sets = pd.DataFrame([{"walls": w, "h_o_label": h, "set": k, "fill": k // 2} for w in ("smooth", "rough")
                         for h in ("none", "5") for k in range(4)])
    p = plan(tests, pd.DataFrame({"claim": [1, 2, 3], "verdict": [VERDICT[UNRESOLVED]] * 3}), sets, cost(), round_=0, rounds=1, per_round=2,
             base_fills=2, alpha=0.05, power=0.8, budget=100.0, spent=0.0)
    write_plan(tmp_path / "plan.yaml", p)
    back = read_plan(tmp_path / "plan.yaml")
    assert back["runs"] == p["runs"] and back["fills"] == p["fills"] and back["fills_needed"][2] == math.inf
    assert back["rounds_needed"] == p["rounds_needed"] and back["cpu_hours_to_need"] == p["cpu_hours_to_need"]
    frame = plans_frame([back], [0.25])
    assert frame["claims"].iloc[0] == "1" and frame["cpu_hours_measured"].iloc[0] == 0.25
    with pytest.raises(ValueError):   # a plan without its round's measured cost, or a cost without its plan
        plans_frame([back], [])
    (tmp_path / "bad.yaml").write_text("round: 0\n")
    with pytest.raises(ValueError, match="lacks"):
        read_plan(tmp_path / "bad.yaml")


def test_the_rounds_fills_are_numbered_on():
    assert extension_fills(2, 2, 1) == [2, 3] and extension_fills(2, 2, 2) == [4, 5]
    with pytest.raises(ValueError, match="round 0"):
        extension_fills(2, 2, 0)
    # 10 sets over 2 fills: fill 3's chain is sets 15..19, beyond the base design's 10
    assert sets_of_fill(3, 10, 2) == [15, 16, 17, 18, 19]
    assert fill_of_set(17, 10, 2, extra_fills=2) == 3 and starts_chain(15, 10, 2, extra_fills=2)
    with pytest.raises(ValueError, match="extension"):
        fill_of_set(20, 10, 2, extra_fills=2)
    with pytest.raises(ValueError, match="sampling.sets"):
        fill_of_set(10, 10, 2)


def test_an_extension_of_one_fill_is_refused():
    cfg = yaml.safe_load((REPO / "config" / "ci.yaml").read_text())
    cfg["sampling"] = {"sets": 10, "fills": 1}
    cfg["claims"]["extend"] = {"rounds": 1, "fills_per_round": 2, "budget_cpu_hours": 1.0}
    with pytest.raises(ConfigError, match="claims.extend.rounds = 1.*sampling.fills >= 2"):
        check_config(cfg)


def test_a_failing_claims_open_tests_leave_the_later_families():
    from analysis.claims import Claim, Test

    c = Claim(1, tests=[Test("x", "a", "q", outcome=NO), Test("x", "b", "q", outcome=UNRESOLVED)])
    o = Claim(2, tests=[Test("x", "c", "q", outcome=UNRESOLVED)])
    long = pd.DataFrame({"claim": [1, 1, 2], "test": [1, 2, 1], "outcome": [NO, UNRESOLVED, UNRESOLVED]})
    frame = sequential_frame(long, [c, o], 3)
    assert list(frame["decided_in"].fillna(-1)) == [3, 3, -1]
    assert decided_tests(frame, 3) == {(1, 1): (NO, 3), (1, 2): (UNRESOLVED, 3)}

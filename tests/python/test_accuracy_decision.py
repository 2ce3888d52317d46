"""The accuracy-cost decision (analysis/accuracy.py) against answers computed by hand: the 1/sqrt(T)
law, the sampling time a target needs, the cheapest of reference / relaxed / combined settings, the
benchmark's last-poll correction, and clear errors for empty or malformed input."""
import math
import runpy
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from test_tables_docs import documented_columns

from analysis.accuracy import (BOTH, DECISION_COLUMNS, KnobValue, Reference, Setting, advice, bias_bound,
                               decide, decision_rows, job_cpu_seconds, last_poll_time, paired_relative_error,
                               reference_and_options, required_time, settings, statistical_error, total_error)

REPO = Path(__file__).resolve().parents[2]


def reference(fill=60.0, equilibrate=40.0, sample=100.0, sigma=0.02, t_ref=10.0, set_length=0.1):
    """sigma_ref = 2 % at T_ref = 10 on both quantities; fixed cost 100 CPU s, 10 CPU s per time unit."""
    return Reference(sigma={"Q": sigma, "v_c": sigma}, t_ref=t_ref, set_length=set_length, fill_s=fill,
                     equilibrate_s=equilibrate, sample_s=sample)


def knob(name, bias, factor=0.5, value="1.0"):
    b = bias if isinstance(bias, dict) else {"Q": bias, "v_c": bias}
    return KnobValue(name, value, b, fill_factor=factor, equilibrate_factor=factor, rate_factor=factor)


def row(d, target, quantity="Q"):
    r = d[(d.target == target) & (d.quantity == quantity)]
    assert len(r) == 1
    return r.iloc[0]


# -- the error model ------------------------------------------------------------------------------

def test_statistical_error_falls_as_one_over_sqrt_T():
    assert statistical_error(0.02, 10.0, 10.0) == pytest.approx(0.02)
    assert statistical_error(0.02, 10.0, 40.0) == pytest.approx(0.01)          # 4x the time, half the error
    t = np.array([2.5, 10.0, 90.0])
    assert np.allclose(statistical_error(0.02, 10.0, t), [0.04, 0.02, 0.02 / 3])
    assert np.allclose(statistical_error(0.02, 10.0, t) * np.sqrt(t), 0.02 * np.sqrt(10.0))


def test_statistical_error_of_independent_sets_follows_the_law():
    """Synthetic sets: the sem of the mean over m sets is sigma_ref sqrt(n / m) (the law, in sets)."""
    rng = np.random.default_rng(7)
    per_set = rng.normal(1.0, 0.1, size=(4000, 40))     # 4000 trials of 40 independent sets
    sem = lambda m: per_set[:, :m].mean(axis=1).std()  # noqa: E731
    assert sem(10) / sem(40) == pytest.approx(statistical_error(1.0, 10.0, 10.0) / statistical_error(1.0, 10.0, 40.0),
                                              rel=0.05)


def test_total_error_and_required_time_by_hand():
    # no bias: T = T_ref (sigma_ref / target)^2
    assert required_time(0.10, 0.0, 0.02, 10.0) == pytest.approx(0.4)
    assert required_time(0.01, 0.0, 0.02, 10.0) == pytest.approx(40.0)
    # bias 5 %, target 10 %: T = 10 * 0.02^2 / (0.1^2 - 0.05^2) = 0.5333...
    t = required_time(0.10, 0.05, 0.02, 10.0)
    assert t == pytest.approx(10 * 0.0004 / 0.0075)
    assert total_error(0.05, 0.02, 10.0, t) == pytest.approx(0.10)
    # a bias at or above the target: no sampling time reaches it
    assert required_time(0.03, 0.05, 0.02, 10.0) == math.inf
    assert required_time(0.05, 0.05, 0.02, 10.0) == math.inf
    assert required_time(0.10, 0.0, 0.02, 10.0, t_min=2.0) == 2.0   # the floor


def test_bias_bound_is_deviation_plus_n_sigma_errors():
    assert bias_bound(-0.02, 0.01, 2.0) == pytest.approx(0.04)     # the claims' n_sigma = 2
    assert bias_bound(-0.02, 0.01, 1.0) == pytest.approx(0.03)
    assert bias_bound(0.0, 0.015, 2.0) == pytest.approx(0.03)      # a deviation within its error still counts
    assert bias_bound(0.04, math.nan, 2.0) == math.inf             # no error bar: unknown, unusable
    with pytest.raises(ValueError, match="n_sigma"):
        bias_bound(0.01, 0.01, 0.0)


def test_paired_error_of_an_analysis_of_the_same_sets():
    ref = np.array([10.0, 12.0, 9.0, 11.0])
    assert paired_relative_error(ref, ref) == 0.0                       # the same numbers: no error at all
    assert paired_relative_error(ref * 1.05, ref) == pytest.approx(0.05 * ref.std(ddof=1) / 2 / ref.mean())
    shifted = ref + np.array([0.1, -0.1, 0.1, -0.1])                    # differences +-0.1: sem 0.1/2
    assert paired_relative_error(shifted, ref) == pytest.approx(0.1 * math.sqrt(4 / 3) / 2 / 10.5)
    assert math.isnan(paired_relative_error([1.0], [1.0]))               # one set: no error bar
    with pytest.raises(ValueError, match="one per set"):
        paired_relative_error([1.0, 2.0], [1.0, 2.0, 3.0])


# -- the decision ---------------------------------------------------------------------------------

def test_relaxed_knob_wins_at_10_percent_and_is_ruled_out_at_3():
    """sigma_ref = 2 % at T_ref = 10; one knob value with bias 5 % at half the cost of every stage."""
    ref, k = reference(), knob("k_n", 0.05, value="100000.0")
    d = decide(ref, [k], [0.10, 0.03, 0.01])
    assert list(d.columns) == DECISION_COLUMNS and len(d) == 9

    r = row(d, 0.10)
    # T = 10 * 0.02^2 / (0.10^2 - 0.05^2) = 0.533, up to whole sets of 0.1: 6 sets, 0.6
    t = 0.6
    assert r.feasible and r.settings == "k_n=100000"
    assert r.sampled_time == pytest.approx(t) and r.sets == 6 and r.set_length == pytest.approx(0.1)
    assert r.cpu_s == pytest.approx(50 + 5 * t)                 # half of 100 fixed + half of 10 per time unit
    assert r.fixed_cpu_s == pytest.approx(50) and r.sampling_cpu_s == pytest.approx(5 * t)
    assert r.reference_cpu_s == pytest.approx(100 + 10 * 0.4)   # the reference settings: T = 0.4, 4 sets
    assert r.bias == pytest.approx(0.05) and r.stat_error == pytest.approx(0.02 * math.sqrt(10 / 0.6))
    assert r.total_error == pytest.approx(math.hypot(0.05, 0.02 * math.sqrt(10 / 0.6))) and r.total_error < 0.10
    assert r.unusable == ""

    r = row(d, 0.03)                                            # 5 % > 3 %: the knob is unusable
    t = 4.5                                                      # 10 (0.02 / 0.03)^2 = 4.44: 45 sets of 0.1
    assert r.feasible and r.settings == "reference" and r.sampled_time == pytest.approx(t) and r.sets == 45
    assert r.cpu_s == pytest.approx(100 + 10 * t) == pytest.approx(r.reference_cpu_s)
    assert r.bias == 0 and r.total_error == pytest.approx(0.02 * math.sqrt(10 / 4.5))
    assert "k_n=100000 (Q bias <= 5 %)" in r.unusable

    r = row(d, 0.01, BOTH)
    assert r.settings == "reference" and r.sampled_time == pytest.approx(40.0) and r.cpu_s == pytest.approx(500)


def test_a_cheaper_rate_loses_where_its_bias_needs_more_sampling():
    """No fixed cost: the relaxed value halves the rate but, with bias 5 % against a 6 % target, needs
    T = 0.004 / (0.0036 - 0.0025) = 3.64 (18.2 CPU s) where the reference needs 1.11 (11.1 CPU s)."""
    ref = reference(fill=0.0, equilibrate=0.0, set_length=0.01)
    r = row(decide(ref, [knob("dt", 0.05)], [0.06]), 0.06)
    assert r.settings == "reference" and r.cpu_s == pytest.approx(10 * 1.12)    # 1.11 up to 112 sets of 0.01


def test_combined_knobs_add_their_biases_and_multiply_their_costs():
    ref = reference()
    a, b = knob("fill", 0.03, value="0.7"), knob("dt", 0.04, value="0.0002")
    assert len(settings([a, b])) == 4
    both = Setting((a, b))
    assert both.bias("Q") == pytest.approx(0.07) and both.fixed_s(ref) == pytest.approx(25)
    assert both.rate(ref) == pytest.approx(2.5)
    d = decide(ref, [a, b], [0.10, 0.06])
    # 10 %: both relaxed, T = 0.004 / (0.01 - 0.0049) = 0.784 -> 8 sets of 0.1, 25 + 2.5 x 0.8 = 27 CPU s
    r = row(d, 0.10)
    assert r.settings == "fill=0.7 + dt=0.0002" and r.cpu_s == pytest.approx(25 + 2.5 * 0.8)
    assert r.bias == pytest.approx(0.07)
    # 6 %: together 7 % (ruled out); fill alone T = 0.004 / 0.0027 = 1.48 -> 1.5, 57.5 CPU s; dt alone 60
    r = row(d, 0.06)
    assert r.settings == "fill=0.7" and r.cpu_s == pytest.approx(50 + 5 * 1.5)


def test_both_quantities_take_the_longer_time_and_the_larger_bias():
    ref = Reference(sigma={"Q": 0.02, "v_c": 0.04}, t_ref=10.0, set_length=0.1, fill_s=60, equilibrate_s=40, sample_s=100)
    k = knob("w", {"Q": 0.01, "v_c": 0.08}, factor=1.0, value="2.0")
    d = decide(ref, [k], [0.10])
    assert row(d, 0.10, "Q").sampled_time == pytest.approx(0.4) and row(d, 0.10, "Q").sets == 4
    assert row(d, 0.10, "v_c").sampled_time == pytest.approx(1.6)
    r = row(d, 0.10, BOTH)
    assert r.settings == "reference" and r.sampled_time == pytest.approx(1.6)   # w adds bias at no saving
    assert r.total_error == pytest.approx(0.10) and r.stat_error == pytest.approx(0.10)


def test_the_floor_of_two_sets():
    ref = reference(set_length=1.0)
    r = row(decide(ref, [], [0.10]), 0.10)
    assert r.sampled_time == pytest.approx(2.0) and r.sets == 2
    assert r.total_error == pytest.approx(0.02 * math.sqrt(10 / 2)) and r.total_error < 0.10


def test_whole_sets_of_the_settings_own_length():
    """A variant with sets of 3x the reference's length (k_n with dt scaled): its T is whole sets of
    its own length and its floor two of them."""
    ref = reference(set_length=1.0)
    long_sets = KnobValue("k_n", "100000.0", {"Q": 0.0, "v_c": 0.0}, 0.5, 0.5, 0.5, set_length_factor=3.0)
    assert Setting((long_sets,)).set_length(ref) == pytest.approx(3.0)
    r = row(decide(ref, [long_sets], [0.10]), 0.10)             # T = 0.4 alone: the floor, 2 sets of 3
    assert r.settings == "k_n=100000" and r.sets == 2 and r.sampled_time == pytest.approx(6.0)
    assert r.set_length == pytest.approx(3.0) and r.cpu_s == pytest.approx(50 + 5 * 6.0)
    r = row(decide(ref, [long_sets], [0.01]), 0.01)             # T = 40: 14 sets of 3 = 42 (0.5 x 420 + 50)
    assert r.settings == "k_n=100000" and r.sets == 14 and r.sampled_time == pytest.approx(42.0)
    assert r.reference_cpu_s == pytest.approx(100 + 10 * 40.0)  # the reference: 40 sets of 1


def test_report_rows_and_advice():
    d = decide(reference(), [knob("k_n", 0.05, value="100000.0")], [0.10, 0.03])
    rows = decision_rows(d)
    assert len(rows) == len(d) and rows[0][:4] == ["10 %", "Q", "k_n=100000", "0.6 (6 x 0.1)"]
    text = advice(d)
    assert text.startswith("Advice: for 10 % on Q and v_c: k_n=100000 sampled for T = 0.6 (6 sets of 0.1, the "
                           "settings' own)") and "for 3 % on Q and v_c: reference" in text


# -- the benchmark's CPU seconds ------------------------------------------------------------------

def test_last_poll_of_snakemake_benchmark():
    assert last_poll_time(0.3) == 0.0 and last_poll_time(0.89) == 0.5 and last_poll_time(14.7) == 14.5
    assert last_poll_time(15.0) == 15.0 and last_poll_time(44.9) == 15.0 and last_poll_time(45.0) == 45.0
    assert last_poll_time(100.0) == 75.0


def test_job_cpu_seconds_extrapolates_the_last_stretch():
    assert job_cpu_seconds(0.89, 0.30) == pytest.approx(0.30 * 0.89 / 0.5)
    assert job_cpu_seconds(100.0, 60.0) == pytest.approx(80.0)           # 60 CPU s by the poll at 75 s
    assert job_cpu_seconds(100.0, 75.0) == pytest.approx(100.0)          # capped at one busy core
    assert job_cpu_seconds(100.0, 140.0, threads=2) == pytest.approx(140.0 * 100.0 / 75.0)   # two threads: below 200
    assert job_cpu_seconds(0.3, 0.0) == pytest.approx(0.3)               # ended before the second poll
    with pytest.raises(ValueError, match="not a duration"):
        job_cpu_seconds(math.nan, 1.0)


# -- from the study's table, and bad input --------------------------------------------------------

def study_table():
    """A synthetic accuracy-cost.csv: the reference (10 sets, T_ref = 10) and two knob values."""
    rows = [
        {"knob": "reference", "value": "", "n_sets": 10, "fill_cpu_s": 60.0, "equilibrate_cpu_s": 40.0,
         "sample_cpu_s": 100.0, "sampled_time": 10.0, "Q": 50.0, "Q_sem": 1.0, "v_c": 2.0, "v_c_sem": 0.04,
         "Q_rel_dev": 0.0, "Q_rel_dev_err": 0.02, "v_c_rel_dev": 0.0, "v_c_rel_dev_err": 0.02},
        {"knob": "k_n", "value": "100000.0", "n_sets": 10, "fill_cpu_s": 30.0, "equilibrate_cpu_s": 20.0,
         "sample_cpu_s": 50.0, "sampled_time": 10.0, "Q": 52.0, "Q_sem": 1.0, "v_c": 2.0, "v_c_sem": 0.04,
         "Q_rel_dev": 0.03, "Q_rel_dev_err": 0.02, "v_c_rel_dev": -0.01, "v_c_rel_dev_err": 0.02},
        {"knob": "frames", "value": "0.5", "n_sets": 10, "fill_cpu_s": 60.0, "equilibrate_cpu_s": 40.0,
         "sample_cpu_s": 50.0, "sampled_time": 5.0, "Q": 50.0, "Q_sem": 1.4, "v_c": 2.0, "v_c_sem": 0.06,
         "Q_rel_dev": 0.0, "Q_rel_dev_err": 0.035, "v_c_rel_dev": 0.0, "v_c_rel_dev_err": 0.04},
    ]
    return pd.DataFrame(rows)


def test_reference_and_options_from_the_table():
    ref, options = reference_and_options(study_table(), n_sigma=2.0)
    assert ref.sigma == pytest.approx({"Q": 0.02, "v_c": 0.02}) and ref.t_ref == 10 and ref.set_length == 1
    assert ref.rate == pytest.approx(10.0)
    k_n, frames = options
    assert k_n.bias == pytest.approx({"Q": 0.03 + 2 * 0.02, "v_c": 0.01 + 2 * 0.02})    # |dev| + 2 err
    assert (k_n.fill_factor, k_n.equilibrate_factor, k_n.rate_factor) == pytest.approx((0.5, 0.5, 0.5))
    assert k_n.set_length_factor == pytest.approx(1.0) and frames.set_length_factor == pytest.approx(0.5)
    assert frames.rate_factor == pytest.approx(1.0) and frames.fill_factor == 1.0   # fewer frames: no saving per T
    assert reference_and_options(study_table(), n_sigma=1.0)[1][0].bias == pytest.approx({"Q": 0.05, "v_c": 0.03})
    d = decide(ref, options, [0.10, 0.03])
    assert row(d, 0.10).settings == "k_n=100000"
    assert row(d, 0.03).settings == "reference"


def test_empty_or_malformed_input_gives_a_clear_error():
    with pytest.raises(ValueError, match="empty"):
        reference_and_options(pd.DataFrame(), n_sigma=2.0)
    with pytest.raises(ValueError, match="missing column.*sampled_time"):
        reference_and_options(study_table().drop(columns="sampled_time"), n_sigma=2.0)
    with pytest.raises(ValueError, match="0 reference rows"):
        reference_and_options(study_table().iloc[1:], n_sigma=2.0)
    one_set = study_table()
    one_set.loc[0, "Q_sem"] = math.nan
    with pytest.raises(ValueError, match="relative sem of Q.*at least two sets"):
        reference_and_options(one_set, n_sigma=2.0)
    unmeasured = study_table()
    unmeasured.loc[1, "sample_cpu_s"] = math.nan
    with pytest.raises(ValueError, match="k_n=100000.0: its CPU seconds, sampling time or sets are not measured"):
        reference_and_options(unmeasured, n_sigma=2.0)
    for col in ("fill_cpu_s", "equilibrate_cpu_s"):             # a reference stage of 0 CPU s: no ratio, no guess
        zero = study_table()
        zero.loc[0, col] = 0.0
        with pytest.raises(ValueError, match=f"the reference's {col} is 0.0: every variant's cost is a ratio"):
            reference_and_options(zero, n_sigma=2.0)
    ref, options = reference_and_options(study_table(), n_sigma=2.0)
    with pytest.raises(ValueError, match="no target"):
        decide(ref, options, [])
    with pytest.raises(ValueError, match="not a relative uncertainty"):
        decide(ref, options, [1.5])
    with pytest.raises(ValueError, match="sampling time must be > 0"):
        statistical_error(0.02, 10.0, 0.0)


# -- the script, and the data dictionary ----------------------------------------------------------

class Files(dict):
    __getattr__ = dict.__getitem__


def test_script_writes_the_table_and_the_figure(tmp_path):
    study_table().to_csv(tmp_path / "accuracy-cost.csv", index=False)
    sm = type("Snakemake", (), {})()
    sm.input = Files(csv=str(tmp_path / "accuracy-cost.csv"))
    sm.output = Files(csv=str(tmp_path / "decision.csv"), png=str(tmp_path / "decision.png"))
    sm.params = Files(targets=[0.10, 0.03, 0.01], reference={"system": "smooth", "h_o": 5}, dpi=60, n_sigma=2.0)
    sm.log = [str(tmp_path / "decision.log")]
    sm.config = {"systems": {"smooth": {"count": 400, "front": 0.0, "rear": 0.0}}}
    runpy.run_path(str(REPO / "workflow" / "scripts" / "accuracy_decision.py"), init_globals={"snakemake": sm})
    d = pd.read_csv(tmp_path / "decision.csv")
    assert list(d.columns) == DECISION_COLUMNS and len(d) == 9
    assert (tmp_path / "decision.png").stat().st_size > 10_000
    assert documented_columns()["decision.csv"] == set(DECISION_COLUMNS)

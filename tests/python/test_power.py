"""The power analysis (analysis/power.py) against hand-computed set-length factors, against the claims'
own criteria (analysis/claims.py) with the errors scaled by 1/sqrt(k), and its cost arithmetic."""
import math

import numpy as np
import pandas as pd
import pytest
from test_stats_claims import paper_like_sets
from test_tables_docs import documented_columns

from analysis import claims as cl
from analysis import power as pw

from analysis.inference import Region, decide, jackknife, p_values


# -- the factor against its formula and against the claims' own decision -----------------------------
def test_plain_factor_known_answers():
    c = pw.clearance(0.025, 1e6, 0.8)
    assert c == pytest.approx(1.959964 + 0.841621, rel=1e-5)
    k, exp = pw.factor_plain(1.0, 0.25, 0.0, math.inf, c)
    assert exp == "yes" and k == pytest.approx((c * 0.25) ** 2)
    k, exp = pw.factor_plain(-0.5, 0.25, 0.0, math.inf, c)          # beyond the edge: expected no
    assert exp == "no" and k == pytest.approx((c * 0.25 / 0.5) ** 2)
    k, exp = pw.factor_plain(0.02, 0.01, -0.05, 0.05, c)            # inside two edges: the nearer decides
    assert exp == "yes" and k == pytest.approx((c * 0.01 / 0.03) ** 2)
    assert pw.factor_plain(0.0, 0.3, 0.0, math.inf, c)[0] == math.inf   # on the edge


@pytest.mark.parametrize("theta,lower,upper", [(0.3, 0.0, math.inf), (-0.2, 0.0, math.inf), (0.01, -0.05, 0.05),
                                               (0.08, -0.05, 0.05)])
def test_plain_factor_resolves_with_the_stated_power(theta, lower, upper):
    """Sets k times longer: estimates drawn about theta with error s / sqrt(k) (9 dof) resolve by the
    claims' own rule (analysis.inference.decide) in about `power` of the draws."""
    rng = np.random.default_rng(1)
    s, dof, level, power = 0.1, 9.0, 0.01, 0.8
    k, expected = pw.factor_plain(theta, s, lower, upper, pw.clearance(level, dof, power))
    from analysis.inference import Estimate

    hits = 0
    for _ in range(4000):
        se = s / math.sqrt(k) * math.sqrt(rng.chisquare(dof) / dof)   # the error is estimated too
        e = Estimate(theta + s / math.sqrt(k) * rng.standard_normal(), se, dof, math.nan)
        hits += decide(*p_values(e, Region(lower, upper)), level) == expected
    assert hits / 4000 == pytest.approx(power, abs=0.04)


def test_distance_factor_resolves_with_the_stated_power():
    """A profile distance: truth D = 0.02 against the tolerance 0.05. k from the present noise; then
    profiles with the noise / sqrt(k) are decided as analysis/claims.py decides them, yes in about
    `power` of the draws."""
    from analysis.calibration import perturbed, profile_sets, shape
    from analysis.claims import Test, distance2, distance_pair

    rng = np.random.default_rng(2)
    x, base = shape(11)
    a_true = perturbed(base, x, 0.02)
    f = distance2(0, 1, "v", np.ones(11, dtype=bool))
    level, power, noise = 0.01, 0.8, 0.12
    draws = [distance_pair(f, {0: {"v": profile_sets(rng, a_true, noise, 10, 0.3)},
                               1: {"v": profile_sets(rng, base, noise, 10, 0.3)}}) for _ in range(300)]
    s_root = float(np.median([r.se for _, r in draws]))
    b = float(np.mean([e.plain - e.value for e, _ in draws]))
    dof = float(np.median([r.dof for _, r in draws]))
    k, expected = pw.factor_distance(0.02**2, s_root, b, -math.inf, 0.05**2, pw.clearance(level, dof, power))
    assert expected == "yes" and 1 < k < 100
    hits = 0
    for _ in range(300):
        pair = distance_pair(f, {0: {"v": profile_sets(rng, a_true, noise / math.sqrt(k), 10, 0.3)},
                                 1: {"v": profile_sets(rng, base, noise / math.sqrt(k), 10, 0.3)}})
        e, region = Test("", "", "", region=Region(upper=0.05**2), estimate=pair[0], root=pair[1],
                         distance=True).decision()
        hits += decide(*p_values(e, region), level) == "yes"
    assert hits / 300 == pytest.approx(power, abs=0.12)


# -- the tables on a whole claims evaluation -----------------------------------------------
def synthetic_tests(noise=0.03):
    sets, prof = paper_like_sets(noise=noise)
    claims = cl.evaluate(sets, prof, cl.Settings())
    return cl.long_frame(claims, cl.Settings()), cl.summary_frame(claims, cl.Settings())


def tiny_cost():
    systems = {w: {"set_length": 2.0, "frames": 40, "runs": 6, "sets": 10} for w in ("smooth", "rough")}
    sample = pd.DataFrame({"walls": ["smooth", "rough"], "cpu_s": [100.0, 120.0], "clock": ["cpu_time"] * 2})
    return pw.cost_frame(sample, systems)


def test_power_frame_on_a_claims_evaluation():
    tests, summary = synthetic_tests()
    cost = tiny_cost()
    table = pw.power_frame(tests, cost, 0.8)
    assert list(table.columns) == pw.POWER_COLUMNS and len(table) == len(tests)
    assert (table[["claim", "test"]].to_numpy() == tests[["claim", "test"]].to_numpy()).all()
    finite = table[np.isfinite(table.k)]
    assert len(finite) == len(table)
    assert (finite.k_low <= finite.k + 1e-12).all() and (finite.k <= finite.k_high + 1e-12).all()
    assert (table.loc[table.outcome == "unresolved", "k"] > 1).all()
    row = table[table.label == "Q: smooth h_o=5 - rough h_o=5 > 0"].iloc[0]
    assert row.runs == "smooth/5; rough/5" and row.set_length_now == 2.0
    # the sets of the runs a test reads alone: k x sets x (set length x CPU s per time unit + coarse graining)
    c = cost.set_index("walls")
    per_run = {w: c.loc[w, "sets"] * (c.loc[w, "set_length"] * c.loc[w, "cpu_s_per_time_unit"]
                                      + c.loc[w, "coarse_grain_cpu_s_per_set"]) for w in c.index}
    assert row.cpu_hours_runs == pytest.approx(row.k * (per_run["smooth"] + per_run["rough"]) / 3600, rel=1e-9)
    cfr = pw.claim_frame(table, cost, verdicts=dict(zip(summary.claim, summary.verdict)))
    assert list(cfr.columns) == pw.CLAIM_COLUMNS and list(cfr.claim) == list(range(1, 8))
    for c in cfr.itertuples():
        g = table[table.claim == c.claim]
        assert c.k_all_tests == pytest.approx(g.k.max())
        if c.expected_verdict == "holds":
            assert c.k == pytest.approx(g.k.max())
        assert c.wall_hours == pytest.approx(c.cpu_hours / 2)
        assert c.k_low <= c.k * (1 + 1e-12) and c.k <= c.k_high * (1 + 1e-12)   # the band holds the estimate's k
    md = pw.report_section(table, cfr, cost)
    assert "k over the truths within one error" in md
    assert md.startswith("## Statistics sized for the claims") and md.count("\n| ") >= 1 + 7


def test_claim_frame_fails_now_and_picks_the_first_no():
    rows = [  # claim 1: one test no now (resolved), one unresolved; claim 2: all expected yes
        dict(claim=1, test=1, outcome="no", expected="no", k=0.3),
        dict(claim=1, test=2, outcome="unresolved", expected="no", k=4.0),
        dict(claim=1, test=3, outcome="unresolved", expected="yes", k=9.0),
        dict(claim=2, test=1, outcome="yes", expected="yes", k=0.1),
        dict(claim=2, test=2, outcome="unresolved", expected="yes", k=2.5),
    ]
    table = pd.DataFrame([{**r, "power": 0.8, "set_length_now": 1.0, "frames_now": 50, "note": ""} for r in rows])
    cfr = pw.claim_frame(table, tiny_cost()).set_index("claim")
    assert cfr.loc[1, "expected_verdict"] == "fails" and cfr.loc[1, "k"] == 0.3 and cfr.loc[1, "k_all_tests"] == 9.0
    assert bool(cfr.loc[1, "resolved_now"]) and "fails now" in cfr.loc[1, "note"] and cfr.loc[1, "deciding_tests"] == "#1"
    assert cfr.loc[2, "expected_verdict"] == "holds" and cfr.loc[2, "k"] == 2.5 and cfr.loc[2, "frames_needed"] == 125
    assert cfr.loc[2, "set_length_needed"] == 2.5


# -- cost ---------------------------------------------------------------------------------------
def write_bench(path, s, cpu_time=None):
    path.parent.mkdir(parents=True, exist_ok=True)
    head = "s\th:m:s\tmax_rss" + ("\tcpu_time" if cpu_time is not None else "")
    row = f"{s}\t0:00:01\t20.0" + (f"\t{cpu_time}" if cpu_time is not None else "")
    path.write_text(head + "\n" + row + "\n")
    return str(path)


def test_cost_arithmetic_on_a_tiny_benchmark_table(tmp_path):
    b = tmp_path / "benchmarks"
    sample = [write_bench(b / f"sample/walls=smooth/h_o={h}/set={k}.tsv", 11.0, c)
              for h, k, c in (("none", 0, 10.0), ("none", 1, 8.0), ("3", 0, 0.0), ("3", 1, None))]
    sample += [write_bench(b / "sample/walls=rough/h_o=none/set=0.tsv", 30.0, 12.0)]
    cg = [write_bench(b / "coarse_grain/walls=smooth/h_o=none/set=0.tsv", 2.0, 1.0),
          write_bench(b / "coarse_grain/walls=rough/h_o=none/set=0.tsv", 2.0, 3.0)]
    fill = [write_bench(b / "fill/walls=smooth/fill=0.tsv", 100.0, 60.0),
            write_bench(b / "fill/walls=rough/fill=0.tsv", 50.0, 0.0)]
    eq = [write_bench(b / "equilibrate/walls=smooth/h_o=none/fill=0.tsv", 40.0, 36.0)]
    frame = pw.benchmark_frame(sample)
    # cpu_time corrected for the last poll (at 11 s for a job of 11 s: none; at 15 s for one of 30 s: 12 x 30 / 15),
    # else the wall s
    assert list(frame.cpu_s) == [10.0, 8.0, 11.0, 11.0, 24.0]
    assert list(frame.cpu_time.fillna(-1)) == [10.0, 8.0, 0.0, -1, 12.0]     # as recorded
    assert list(frame.clock) == ["cpu_time", "cpu_time", "s", "s", "cpu_time"]
    assert list(frame.h_o_label) == ["none", "none", "3", "3", "none"] and list(frame.set) == [0, 1, 0, 1, 0]
    systems = {"smooth": {"set_length": 0.5, "frames": 25, "runs": 2, "sets": 2},
               "rough": {"set_length": 0.5, "frames": 25, "runs": 2, "sets": 2}}
    cost = pw.cost_frame(frame, systems, coarse_grain=pw.benchmark_frame(cg),
                         fill=pw.benchmark_frame(fill, pw.FILL_PATH), equilibrate=pw.benchmark_frame(eq, pw.RUN_PATH))
    s, r = cost.set_index("walls").loc["smooth"], cost.set_index("walls").loc["rough"]
    assert s.cpu_s_per_time_unit == pytest.approx(40.0 / 4 / 0.5) and r.cpu_s_per_time_unit == pytest.approx(48.0)
    assert s.sample_jobs == 4 and s.sample_cpu_s == 40.0
    assert s.clock == "cpu_time; s (wall: cpu_time 0 or missing) for sample 2 of 4 jobs"
    assert r.clock == "cpu_time; s (wall: cpu_time 0 or missing) for fill 1 of 1 jobs"
    # fill 60 CPU s by the poll at 75 s of 100: 80; equilibrate 36 by 15 s of 40: 96, capped at one core, 40
    assert (s.fill_cpu_s, r.fill_cpu_s, s.equilibrate_cpu_s, r.equilibrate_cpu_s) == (80.0, 50.0, 40.0, 0.0)
    assert (s.coarse_grain_cpu_s_per_set, r.coarse_grain_cpu_s_per_set) == (1.0, 2.0)     # 3 in 2 s: capped
    # fixed 80 + 50 + 40 = 170 CPU s; per unit k: 2 x 2 x (0.5 x 20 + 1) + 2 x 2 x (0.5 x 48 + 2) = 44 + 104
    assert pw.dag_cpu_hours(1.0, cost) == pytest.approx((170 + 148) / 3600)
    assert pw.dag_cpu_hours(3.0, cost) == pytest.approx((170 + 3 * 148) / 3600)
    assert pw.dag_cpu_hours(math.inf, cost) == math.inf and math.isnan(pw.dag_cpu_hours(math.nan, cost))


def test_bad_input_gives_a_clear_error(tmp_path):
    tests, _ = synthetic_tests()
    cost = tiny_cost()
    with pytest.raises(ValueError, match=r"lacks the columns \['decision_error'\]"):
        pw.power_frame(tests.drop(columns="decision_error"), cost, 0.8)
    with pytest.raises(ValueError, match="no rows"):
        pw.power_frame(tests.iloc[:0], cost, 0.8)
    with pytest.raises(ValueError, match="claims.power"):
        pw.power_frame(tests, cost, 0.3)
    empty = tmp_path / "sample/walls=smooth/h_o=none/set=0.tsv"
    empty.parent.mkdir(parents=True)
    empty.write_text("s\tcpu_time\n")
    with pytest.raises(ValueError, match="empty benchmark file"):
        pw.benchmark_frame([empty])
    no_s = tmp_path / "sample/walls=smooth/h_o=none/set=1.tsv"
    no_s.write_text("cpu_time\n1.0\n")
    with pytest.raises(ValueError, match="without the column 's'"):
        pw.benchmark_frame([no_s])
    with pytest.raises(ValueError, match="not a benchmark path"):
        pw.benchmark_frame([tmp_path / "elsewhere.tsv"])
    with pytest.raises(ValueError, match="no sample benchmark files"):
        pw.cost_frame(pd.DataFrame(columns=["walls", "cpu_s", "clock"]), {"smooth": {}})
    with pytest.raises(ValueError, match="system rough: no sample benchmark file"):
        pw.cost_frame(pd.DataFrame({"walls": ["smooth"], "cpu_s": [1.0], "clock": ["cpu_time"]}),
                      {"smooth": {"set_length": 1, "frames": 1, "runs": 1, "sets": 1},
                       "rough": {"set_length": 1, "frames": 1, "runs": 1, "sets": 1}})


def test_docs_name_every_column_of_the_power_tables():
    doc = documented_columns()
    assert doc["power.csv"] == set(pw.POWER_COLUMNS)
    assert doc["power_claims.csv"] == set(pw.CLAIM_COLUMNS)
    assert doc["power_cost.csv"] == set(pw.COST_COLUMNS)


def test_fills_needed_is_the_smallest_count_that_clears_the_edge():
    """More fills (analysis/power.py, "More fills"): s' = s sqrt(F/F'), dof' = dof (F'-1)/(F-1); the
    smallest F' with gap >= c(dof') s', by brute force over the integers; inf with the edge at the estimate;
    NaN with one fill."""
    from scipy import stats

    row = {"estimate": 1.0, "error": 0.3, "dof": 1.0, "level": 0.005, "region_lower": 0.0,
           "region_upper": math.inf, "squared_distance": False, "decision_error": math.nan, "noise": math.nan}

    def ok(f):
        c = stats.t.isf(0.005, (f - 1)) + stats.t.ppf(0.8, (f - 1))
        return 1.0 >= c * 0.3 * math.sqrt(2 / f)

    want = next(f for f in range(2, 10000) if ok(f))
    need, low, high = pw.fills_of(row, 0.8, 2)
    assert need == want and low <= need <= high < math.inf
    assert pw.fills_at(0.0, row, 0.8, 2) == math.inf
    assert all(math.isnan(x) for x in pw.fills_of(row, 0.8, 1))
    # the band holds the edge: the upper end is infinite
    assert pw.fills_of({**row, "estimate": 0.2}, 0.8, 2)[2] == math.inf


def test_fills_cost_prices_a_fill_its_equilibrations_and_sets():
    cost = pd.DataFrame([{"walls": "smooth", "runs": 6, "sets": 10, "fills": 2, "set_length": 4.0,
                          "cpu_s_per_time_unit": 10.0, "coarse_grain_cpu_s_per_set": 1.0, "fill_cpu_s": 600.0,
                          "equilibrate_cpu_s": 1200.0}])
    # 3 more fills for two runs: 3 x (300 + 2 x (100 + 5 x 41)) = 2730 s
    assert pw.fills_cpu_hours(5, ["smooth/none", "smooth/5"], cost) == pytest.approx(2730 / 3600)
    assert pw.fills_cpu_hours(2, ["smooth/none"], cost) == 0.0


def test_claim_need_one_no_decides_otherwise_every_test():
    # expected to fail: the fewest fills of the tests expected "no"; else the most of all (one rule for
    # the power table's claims and the extension's plan)
    assert pw.claim_need([3, 8, 5], [cl.YES, cl.NO, cl.NO]) == (5.0, [2])
    assert pw.claim_need([3, 8, 8], [cl.YES, cl.YES, cl.YES]) == (8.0, [1, 2])
    assert pw.claim_need([float("nan"), 4], [cl.YES, cl.YES]) == (4.0, [1])   # NaN skipped, as pandas does
    assert pw.claim_need([], []) == (float("inf"), [])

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
from analysis.tables import combine_profiles, combine_runs

Z80 = 0.8416212335729143        # Phi^-1(0.8)


def test_z_of_power():
    assert pw.z_of(0.5) == 0.0
    assert pw.z_of(0.8) == pytest.approx(Z80, abs=1e-12)
    for bad in (0.0, 1.0, 1.2):
        with pytest.raises(ValueError, match="claims.power"):
            pw.z_of(bad)


# -- '>', '<' ------------------------------------------------------------------------------------
def test_greater_known_answers():
    # d = 1, s = 0.25, n = 2: at power 0.5 the n-sigma edge is reached at s_k = 0.5, k = 0.25
    assert pw.factor_greater(1.0, 0.25, 2.0, 0.0)[:2] == (0.25, "yes")
    # power 0.8: ((2 + 0.8416) 0.25 / 1)^2 = 0.504676
    assert pw.factor_greater(1.0, 0.25, 2.0, Z80)[0] == pytest.approx(0.5046757021932782, rel=1e-12)
    assert pw.factor_greater(-1.0, 0.25, 2.0, 0.0)[:2] == (0.25, "no")          # resolves as no
    assert pw.factor_greater(-1.0, 0.25, 2.0, 0.0, sign=-1)[:2] == (0.25, "yes")  # '<'
    assert pw.factor_greater(0.5, 1.0, 2.0, 0.0)[0] == 16.0                     # unresolved now: 16x longer


def test_greater_boundary_and_no_error():
    k, expected, _, note = pw.factor_greater(0.0, 0.25, 2.0, Z80)
    assert k == math.inf and expected == "" and "exactly 0" in note
    assert math.isnan(pw.factor_greater(1.0, 0.0, 2.0, Z80)[0])
    assert math.isnan(pw.factor_greater(1.0, math.nan, 2.0, Z80)[0])


def test_greater_resolves_with_the_stated_power():
    """Draws of the difference at the k found, through claims.greater: resolved in 80 % of them."""
    rng = np.random.default_rng(1)
    d, s, n = 0.3, 0.25, 2.0
    k = pw.factor_greater(d, s, n, Z80)[0]
    sk = s / math.sqrt(k)
    out = [cl.greater(x, sk, 0.0, 0.0, n) for x in d + sk * rng.standard_normal(20000)]
    assert np.mean([o != cl.UNRESOLVED for o in out]) == pytest.approx(0.8, abs=0.01)


def test_not_greater_is_always_resolved():
    k, k_exp, expected, _, _ = pw.factor_not_greater(-0.1, 0.05, 2.0, Z80)
    assert (k, k_exp, expected) == (0.0, 0.0, "yes")
    # a drop (d > 0) of 1 sigma: yes now, and read as noise; were it real it turns no at k = (2 s / d)^2 = 4
    k, k_exp, expected, _, note = pw.factor_not_greater(0.05, 0.05, 2.0, 0.0, "yes")
    assert (k, k_exp, expected) == (0.0, 0.0, "yes") and "from k = 4" in note and "drop" in note
    assert "no drop" in pw.factor_not_greater(-0.05, 0.05, 2.0, 0.0, "yes")[4]
    # a significant drop (d = 3 s): no now, and no with power 0.8 from k = ((2 + 0.84) / 3)^2 on
    k, k_exp, expected, _, _ = pw.factor_not_greater(0.15, 0.05, 2.0, Z80, "no")
    assert (k, expected) == (0.0, "no") and k_exp == pytest.approx(((2 + Z80) / 3) ** 2)


# -- '=' -------------------------------------------------------------------------------------
def test_equal_known_answers():
    # |d| = 0.01 inside t = 0.05: two-sided, so beyond the one-sided (n s / (t - |d|))^2 = 0.25 at power 0.5,
    # and P(yes) = Phi((t - |d| - n s_k) / s_k) - Phi((-t - |d| + n s_k) / s_k) = 0.5 at the k found
    from scipy import stats

    k, expected = pw.factor_equal(0.01, 0.01, 0.05, 2.0, 0.0)[:2]
    assert k > 0.25 and expected == "yes"
    sk = 0.01 / math.sqrt(k)
    assert stats.norm.cdf((0.04 - 2 * sk) / sk) - stats.norm.cdf((-0.06 + 2 * sk) / sk) == pytest.approx(0.5, abs=1e-10)
    # far from the other side the one-sided answer holds: ((2 + 0.8416) 0.01 / 0.02)^2
    assert pw.factor_equal(-0.03, 0.01, 0.05, 2.0, Z80)[0] == pytest.approx(2.0187028087731127, rel=1e-6)
    # outside: "no" once |d| > n s_k and |d| - t > z s_k: max((2.84 0.01 / 0.08)^2, (0.84 0.01 / 0.03)^2)
    k, expected = pw.factor_equal(0.08, 0.01, 0.05, 2.0, Z80)[:2]
    assert k == pytest.approx(0.12616892554831954, rel=1e-12) and expected == "no"
    # just outside the tolerance (by 1.5 s) the second condition decides: (0.8416 0.01 / 0.015)^2
    assert pw.factor_equal(0.065, 0.01, 0.05, 2.0, Z80)[0] == pytest.approx((Z80 * 0.01 / 0.015) ** 2, rel=1e-12)
    assert pw.factor_equal(0.05, 0.01, 0.05, 2.0, Z80)[0] == math.inf
    # knife-edge: ||d| - t| < s, the side of the tolerance is not known: k at the point estimate, said so
    k, expected, _, note = pw.factor_equal(0.055, 0.01, 0.05, 2.0, Z80)
    assert k == pytest.approx(max((2.8416212335729143 * 0.01 / 0.055) ** 2, (Z80 * 0.01 / 0.005) ** 2), rel=1e-9)
    assert expected == "no" and "within its error of the boundary" in note
    assert math.isnan(pw.factor_equal(0.01, 0.0, 0.05, 2.0, Z80)[0])


@pytest.mark.parametrize("d,want", [(0.03, cl.YES), (0.0, cl.YES), (0.08, cl.NO), (0.065, cl.NO)])
def test_equal_resolves_with_the_stated_power(d, want):
    """a = 1 + d against b = 1 (tolerance 5 % of b) through claims.equal, errors scaled to the k found
    (d = 0: both sides of the tolerance matter, the two-sided yes power)."""
    rng = np.random.default_rng(2)
    s, n, tol = 0.01, 2.0, 0.05
    k = pw.factor_equal(d, s, tol, n, Z80)[0]
    sk = s / math.sqrt(k)
    out = [cl.equal(1 + x, sk, 1.0, 0.0, n, tol) for x in d + sk * rng.standard_normal(20000)]
    assert np.mean([o == want for o in out]) == pytest.approx(0.8, abs=0.012)


# -- profiles -------------------------------------------------------------------------------
def test_true_difference_and_yes_noise():
    assert pw.true_difference(0.05, 0.03) == pytest.approx(0.04)
    assert pw.true_difference(0.02, 0.03) == 0.0            # all noise
    assert pw.yes_noise(0.0, 0.05, 2.0) == pytest.approx(0.05 / 3)   # (1 + c) u = t
    for Dt, c in ((0.02, 2.0), (0.04, 2.84), (0.01, 1.0), (0.03, 0.6)):
        u = pw.yes_noise(Dt, 0.05, c)
        assert math.hypot(Dt, u) + c * u == pytest.approx(0.05, abs=1e-15)


def profiles_with(D, E, m=20):
    """A profile pair whose D and E (claims.profile_comparison) are exactly D and E: b = 1, a - b = +-D,
    errors E / sqrt(2) on each."""
    b = np.ones(m)
    a = b + D * np.where(np.arange(m) % 2, 1.0, -1.0)
    s = np.full(m, E / math.sqrt(2))
    return a, s, b, s


def test_profile_yes_k_solves_the_inequality_exactly():
    n, tol, Dt, E = 2.0, 0.05, 0.02, 0.03
    D = math.hypot(Dt, E)                           # what noise E makes of D_true
    k, expected, _, _ = pw.factor_profiles(D, E, 20, 0.01, tol, n, Z80, 0.8)
    assert expected == "yes"
    Ek = E / math.sqrt(k)
    assert math.hypot(Dt, Ek) + (n + Z80) * Ek == pytest.approx(tol, abs=1e-14)
    # at power 0.5 the expected D_k, E_k lie on the criterion's edge: the claims' own test says yes just
    # beyond k and unresolved just short of it
    k0 = pw.factor_profiles(D, E, 20, 0.01, tol, n, 0.0, 0.5)[0]
    assert k0 == pytest.approx((E / pw.yes_noise(Dt, tol, n)) ** 2)
    settings = cl.Settings(n_sigma=n, tolerance=tol)
    for f, want in ((1 + 1e-6, cl.YES), (1 - 1e-6, cl.UNRESOLVED)):
        Ek = E / math.sqrt(k0 * f)
        out, num = cl.profile_comparison(*profiles_with(math.hypot(Dt, Ek), Ek), settings)
        assert num["D"] == pytest.approx(math.hypot(Dt, Ek)) and num["E"] == pytest.approx(Ek)
        assert out == want, f
    # profiles != swaps the expected outcome, not k
    assert pw.factor_profiles(D, E, 20, 0.01, tol, n, Z80, 0.8, differ=True)[:2] == (k, "no")


def test_profile_yes_simulated():
    """Noisy profiles with D_true = 0.02 and errors scaled to the k found resolve as yes at least with
    the stated power (the criterion's n E margin is wider than D's own scatter: the k is conservative)."""
    rng = np.random.default_rng(3)
    n, tol, Dt, E, m = 2.0, 0.05, 0.02, 0.03, 20
    k = pw.factor_profiles(math.hypot(Dt, E), E, m, 0.01, tol, n, Z80, 0.8)[0]
    Ek = E / math.sqrt(k)
    truth_b = np.ones(m)
    truth_a = truth_b + Dt * np.where(np.arange(m) % 2, 1.0, -1.0)
    s = np.full(m, Ek / math.sqrt(2))
    settings = cl.Settings(n_sigma=n, tolerance=tol)
    yes = [cl.profile_comparison(truth_a + s * rng.standard_normal(m), s, truth_b + s * rng.standard_normal(m),
                                 s, settings)[0] == cl.YES for _ in range(2000)]
    assert np.mean(yes) >= 0.8


def test_profile_no_reaches_the_power_in_chi2():
    from scipy import stats

    n, tol, Dt, E, dof, pth = 2.0, 0.05, 0.10, 0.03, 20, 0.0455 / 4
    k, expected, _, _ = pw.factor_profiles(math.hypot(Dt, E), E, dof, pth, tol, n, Z80, 0.8)
    assert expected == "no" and k > 0
    lam = dof * Dt**2 / (E**2 / k)
    assert stats.ncx2.sf(stats.chi2.isf(pth, dof), dof, lam) == pytest.approx(0.8, abs=1e-9)
    # simulated: exact reference (s_b = 0), a = b + delta + noise of the scaled errors; claims' test says
    # no in 80 % of the draws
    rng = np.random.default_rng(4)
    b = np.ones(dof)
    delta = Dt * np.where(np.arange(dof) % 2, 1.0, -1.0)
    sa, sb = np.full(dof, E / math.sqrt(k)), np.zeros(dof)
    settings = cl.Settings(n_sigma=n, tolerance=tol)
    m = 4   # p_threshold = alpha / 4
    assert settings.alpha / m == pytest.approx(pth, rel=1e-3)
    pth_exact = settings.alpha / m
    k = pw.factor_profiles(math.hypot(Dt, E), E, dof, pth_exact, tol, n, Z80, 0.8)[0]
    sa = np.full(dof, E / math.sqrt(k))
    no = [cl.profile_comparison(b + delta + sa * rng.standard_normal(dof), sa, b, sb, settings, m=m)[0] == cl.NO
          for _ in range(5000)]
    assert np.mean(no) == pytest.approx(0.8, abs=0.02)


def test_profile_boundaries():
    # D_true = 0.5 exactly (D = 5/8, E = 3/8, binary-exact) on a tolerance of 0.5: no set length moves it off
    k, expected, _, note = pw.factor_profiles(0.625, 0.375, 20, 0.01, 0.5, 2.0, Z80, 0.8)
    assert pw.true_difference(0.625, 0.375) == 0.5 and k == math.inf and expected == "" and "boundary" in note
    # knife-edge: |D_true - t| < E (D_true = 0.04, E = 0.03, t = 0.05): k at the point estimate, said so
    k, expected, _, note = pw.factor_profiles(0.05, 0.03, 20, 0.01, 0.05, 2.0, Z80, 0.8)
    assert k == pytest.approx((0.03 / pw.yes_noise(0.04, 0.05, 2.0 + Z80)) ** 2, rel=1e-12)
    assert expected == "yes" and "within its error of the boundary" in note
    k, _, _, note = pw.factor_profiles(0.05, 0.0, 20, 0.01, 0.05, 2.0, Z80, 0.8)
    assert math.isnan(k) and "no noise" in note
    assert math.isnan(pw.factor_profiles(math.nan, math.nan, 0, math.nan, 0.05, 2.0, Z80, 0.8)[0])


def test_symmetry_rows_use_the_sign_flip_test():
    """Claim 5's paired rows: "no" comes from the sign-flip test (its p >= 2 / 2^sets), not the chi^2."""
    n, tol, Dt, E, bins, pth = 2.0, 0.05, 0.15, 0.03, 2, cl.Settings().alpha / 6
    D = math.hypot(Dt, E)
    # 5 sets: p >= 2/32 > p_threshold at every set length: more sets, not longer ones
    k, expected, _, note = pw.factor_profiles(D, E, bins, pth, tol, n, Z80, 0.8, sign_flip_sets=5)
    assert k == math.inf and expected == "" and "needs more sets, not longer ones" in note
    # 10 sets: the Monte Carlo k; an independent simulation of the same test at that k says no ~80 %
    k, expected, method, _ = pw.factor_profiles(D, E, bins, pth, tol, n, Z80, 0.8, sign_flip_sets=10)
    assert expected == "no" and 0 < k < math.inf and "sign-flip" in method
    assert k != pw.factor_profiles(D, E, bins, pth, tol, n, Z80, 0.8)[0]      # not the chi^2 answer
    noise = np.random.default_rng(7).standard_normal((600, 10, bins))
    assert pw.sign_flip_no_probability(k, Dt, E, tol, bins, 10, pth, noise) == pytest.approx(0.8, abs=0.06)
    # through claims.symmetry_comparison on mirrored per-set profiles: v(x) - v(-x) = D_true + noise
    rng = np.random.default_rng(8)
    settings, m = cl.Settings(n_sigma=n, tolerance=tol), 6
    assert settings.alpha / m == pytest.approx(pth)
    x = np.array([-2.0, -1.0, 1.0, 2.0])
    amp = E / math.sqrt(k) * math.sqrt(10)
    no = []
    for _ in range(300):
        d = Dt + amp * rng.standard_normal((10, bins))      # relative to rms(v) = 1
        v = np.column_stack([1 - d[:, 1] / 2, 1 - d[:, 0] / 2, 1 + d[:, 0] / 2, 1 + d[:, 1] / 2])
        no.append(cl.symmetry_comparison(x, v, settings, m=m)[0] == cl.NO)
    assert np.mean(no) == pytest.approx(0.8, abs=0.08)
    # the "yes" branch is the other profile tests'
    assert pw.factor_profiles(0.01, 0.005, bins, pth, tol, n, Z80, 0.8, sign_flip_sets=10)[:2] == \
        pw.factor_profiles(0.01, 0.005, bins, pth, tol, n, Z80, 0.8)[:2]


# -- the tables on a whole claims evaluation -----------------------------------------------
def synthetic_tests(noise=0.03):
    sets, prof = paper_like_sets(noise=noise)
    claims = cl.evaluate(combine_runs(sets), combine_profiles(prof), cl.Settings())
    return cl.long_frame(claims, cl.Settings()), cl.summary_frame(claims, cl.Settings())


def tiny_cost():
    systems = {w: {"set_time": 2.0, "frames": 40, "runs": 6, "sets": 10} for w in ("smooth", "rough")}
    sample = pd.DataFrame({"walls": ["smooth", "rough"], "cpu_s": [100.0, 120.0], "clock": ["cpu_time"] * 2})
    return pw.cost_frame(sample, systems)


def test_power_frame_on_a_claims_evaluation():
    tests, summary = synthetic_tests()
    cost = tiny_cost()
    placements = ["5", "10", "15", "20", "25"]
    table = pw.power_frame(tests, cost, 0.8, placements, n_sigma=2.0)
    assert list(table.columns) == pw.POWER_COLUMNS and len(table) == len(tests)
    assert (table[["claim", "test"]].to_numpy() == tests[["claim", "test"]].to_numpy()).all()
    assert (table.loc[table.relation == "not >", "k"] == 0).all()
    # a resolved '>' test needs k < ((n + z) / n)^2 (it clears n s now), an unresolved one k > 1
    gt = table[table.relation.isin([">", "<"]) & np.isfinite(table.k)]
    assert (gt.loc[gt.outcome != "unresolved", "k"] < ((2 + Z80) / 2) ** 2).all()
    assert (gt.loc[gt.outcome == "unresolved", "k"] > 1).all()
    row = table[table.label == "Q: smooth h_o=5 > rough h_o=5"].iloc[0]
    assert row.runs == "smooth/5; rough/5" and row.set_time_now == 2.0
    mean = table[table.label.str.startswith("mean 1 - Q_ratio")].iloc[0]
    assert mean.runs.split("; ")[:6] == [f"smooth/{h}" for h in placements] + ["smooth/none"]
    # every finite k, applied to the long table's own numbers with the errors / sqrt(k), resolves the
    # test by claims.greater / claims.equal at power 0.5 (z = 0) just beyond k, not just short of it
    half = pw.power_frame(tests, cost, 0.5, placements)
    checked = 0
    for r, t in zip(half.itertuples(), tests.itertuples()):
        if r.relation not in (">", "<", "=") or not np.isfinite(r.k):
            continue
        checked += 1
        # '=' yes is two-sided: at power 0.5 its point estimate is already inside at k (k above the edge)
        edges = ((1 + 1e-6, True),) if (r.relation == "=" and r.expected == "yes") else ((1 + 1e-6, True), (1 - 1e-6, False))
        for f, resolved in edges:
            q = 1 / math.sqrt(r.k * f)
            if r.relation == "=":
                out = cl.equal(t.value, t.error * q, t.reference, np.nan_to_num(t.reference_error) * q, 2.0,
                               t.tolerance / abs(t.reference))
            else:
                a, b = (t.value, t.reference) if r.relation == ">" else (t.reference, t.value)
                sa, sb = (t.error, t.reference_error) if r.relation == ">" else (t.reference_error, t.error)
                out = cl.greater(a, np.nan_to_num(sa) * q, b, np.nan_to_num(sb) * q, 2.0)
            assert (out != cl.UNRESOLVED) == resolved, (r.label, f, out)
    assert checked > 30 and (table.relation == "=").sum() == 2
    cfr = pw.claim_frame(table, cost, verdicts=dict(zip(summary.claim, summary.verdict)))
    assert list(cfr.columns) == pw.CLAIM_COLUMNS and list(cfr.claim) == list(range(1, 8))
    for c in cfr.itertuples():
        g = table[table.claim == c.claim]
        assert c.k_all_tests == pytest.approx(g.k.max())
        if c.expected_verdict == "holds":
            assert c.k == pytest.approx(g.k_expected.max())
        assert c.wall_hours == pytest.approx(c.cpu_hours / 2)
    md = pw.report_section(table, cfr, cost)
    assert md.startswith("## Statistics sized for the claims") and md.count("\n| ") >= 1 + 7


def test_claim_frame_fails_now_and_picks_the_first_no():
    rows = [  # claim 1: one test no now (resolved), one unresolved; claim 2: all expected yes
        dict(claim=1, test=1, relation=">", outcome="no", expected="no", k=0.3, k_expected=0.3),
        dict(claim=1, test=2, relation=">", outcome="unresolved", expected="no", k=4.0, k_expected=4.0),
        dict(claim=1, test=3, relation=">", outcome="unresolved", expected="yes", k=9.0, k_expected=9.0),
        dict(claim=2, test=1, relation="not >", outcome="yes", expected="yes", k=0.0, k_expected=0.0),
        dict(claim=2, test=2, relation="=", outcome="unresolved", expected="yes", k=2.5, k_expected=2.5),
    ]
    table = pd.DataFrame([{**r, "power": 0.8, "set_time_now": 1.0, "frames_now": 50} for r in rows])
    cfr = pw.claim_frame(table, tiny_cost()).set_index("claim")
    assert cfr.loc[1, "expected_verdict"] == "fails" and cfr.loc[1, "k"] == 0.3 and cfr.loc[1, "k_all_tests"] == 9.0
    assert bool(cfr.loc[1, "resolved_now"]) and "fails now" in cfr.loc[1, "note"] and cfr.loc[1, "deciding_tests"] == "#1"
    assert cfr.loc[2, "expected_verdict"] == "holds" and cfr.loc[2, "k"] == 2.5 and cfr.loc[2, "frames_needed"] == 125
    assert cfr.loc[2, "set_time_needed"] == 2.5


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
    fill = [write_bench(b / "fill/walls=smooth.tsv", 100.0, 60.0), write_bench(b / "fill/walls=rough.tsv", 50.0, 0.0)]
    eq = [write_bench(b / "equilibrate/walls=smooth/h_o=none.tsv", 40.0, 36.0)]
    frame = pw.benchmark_frame(sample)
    # cpu_time corrected for the last poll (at 11 s for a job of 11 s: none; at 15 s for one of 30 s: 12 x 30 / 15),
    # else the wall s
    assert list(frame.cpu_s) == [10.0, 8.0, 11.0, 11.0, 24.0]
    assert list(frame.cpu_time.fillna(-1)) == [10.0, 8.0, 0.0, -1, 12.0]     # as recorded
    assert list(frame.clock) == ["cpu_time", "cpu_time", "s", "s", "cpu_time"]
    assert list(frame.h_o_label) == ["none", "none", "3", "3", "none"] and list(frame.set) == [0, 1, 0, 1, 0]
    systems = {"smooth": {"set_time": 0.5, "frames": 25, "runs": 2, "sets": 2},
               "rough": {"set_time": 0.5, "frames": 25, "runs": 2, "sets": 2}}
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
    with pytest.raises(ValueError, match=r"lacks the columns \['combined_error'\]"):
        pw.power_frame(tests.drop(columns="combined_error"), cost, 0.8, ["5"])
    with pytest.raises(ValueError, match="no rows"):
        pw.power_frame(tests.iloc[:0], cost, 0.8, ["5"])
    with pytest.raises(ValueError, match="n_sigma"):
        pw.power_frame(tests, cost, 0.8, ["5"], n_sigma=3.0)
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
                      {"smooth": {"set_time": 1, "frames": 1, "runs": 1, "sets": 1},
                       "rough": {"set_time": 1, "frames": 1, "runs": 1, "sets": 1}})


def test_docs_name_every_column_of_the_power_tables():
    doc = documented_columns()
    assert doc["power.csv"] == set(pw.POWER_COLUMNS)
    assert doc["power_claims.csv"] == set(pw.CLAIM_COLUMNS)
    assert doc["power_cost.csv"] == set(pw.COST_COLUMNS)

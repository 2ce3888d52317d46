"""The independence check of consecutive sample sets (analysis/independence.py) against processes with
known answers: AR(1) series x_t = phi x_{t-1} + e_t, whose integrated autocorrelation time is
(1 + phi) / (2 (1 - phi)) frames, and white noise; and the per-frame series of the coarse graining,
whose frame average must be the set's value (analysis/coarse.py)."""
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from synth import PARAMS, FallingColumns, write_set
from test_tables_docs import documented_columns

from analysis.coarse import Kernel, central_series, coarse_grain_set, frame_average
from analysis.independence import (COLUMNS, MIN_INDEPENDENT, N_SIGMA, NOTE_NO_TAU, NOTE_WINDOW, QUANTITIES,
                                   RHO_EXPECTED_MAX, autocorrelation,
                                   expected_set_correlation, independence_table, inflation, integrated_time,
                                   markdown_section, pooled_lag1, underestimate_factor, verdict, white_noise_lag1)

REPO = Path(__file__).resolve().parents[2]


def ar1(phi, n, rng):
    """A stationary AR(1) series of unit innovations (started from its stationary distribution)."""
    from scipy.signal import lfilter

    e = rng.standard_normal(n)
    e[0] /= math.sqrt(1.0 - phi * phi)
    return lfilter([1.0], [1.0, -phi], e)     # x_0 = e_0', x_t = phi x_{t-1} + e_t


def tau_ar1(phi):
    return (1.0 + phi) / (2.0 * (1.0 - phi))


# ------------------------------------------------------------------------------- tau_int and rho(t)
@pytest.mark.parametrize("phi", [0.0, 0.5, 0.8, 0.95])
def test_tau_int_of_ar1_recovered_within_its_error(phi):
    rng = np.random.default_rng(11)
    it = integrated_time(ar1(phi, 100_000, rng))
    assert it.window_ok and it.window >= 5 * it.tau   # Sokal's window condition
    assert abs(it.tau - tau_ar1(phi)) < 3 * it.err, (it.tau, it.err, tau_ar1(phi))
    assert it.err < 0.1 * tau_ar1(phi)                 # and the test has teeth


def test_tau_int_error_matches_the_scatter_over_seeds():
    """The Madras-Sokal error is the actual scatter of the estimate (within the error of a spread
    from 60 samples, about 10 %)."""
    phi, rng = 0.8, np.random.default_rng(5)
    est = [integrated_time(ar1(phi, 20_000, rng)) for _ in range(60)]
    taus, errs = np.array([e.tau for e in est]), np.array([e.err for e in est])
    assert abs(np.mean(taus) - tau_ar1(phi)) < 3 * np.std(taus) / math.sqrt(len(taus))
    assert 0.6 < np.std(taus, ddof=1) / np.mean(errs) < 1.5


def test_autocorrelation_of_ar1_and_with_gaps():
    rng = np.random.default_rng(2)
    x = ar1(0.7, 50_000, rng)
    rho = autocorrelation(x)
    np.testing.assert_allclose(rho[:6], 0.7 ** np.arange(6), atol=0.02)
    gappy = x.copy()
    gappy[rng.random(len(x)) < 0.3] = np.nan          # frames with no grain in the bin
    np.testing.assert_allclose(autocorrelation(gappy)[:6], 0.7 ** np.arange(6), atol=0.03)
    assert np.isnan(integrated_time(np.ones(100)).tau)  # a constant series has no correlation time


def test_expected_correlation_of_block_means():
    """rho_expected against the block means of a long AR(1) series, and its limits: 0 for white noise,
    about tau_int / (2 n) for blocks much longer than tau_int (an exponential rho(t))."""
    phi, rng = 0.9, np.random.default_rng(3)
    x = ar1(phi, 400_000, rng)
    it = integrated_time(x)
    for n in (5, 20, 200):
        m = x.reshape(-1, n).mean(axis=1)
        measured = np.corrcoef(m[:-1], m[1:])[0, 1]
        assert abs(expected_set_correlation(it.acf, n) - measured) < 4 / math.sqrt(len(m)) + 0.02, n
    exact = phi ** np.arange(2000)
    assert expected_set_correlation(exact, 2000) == pytest.approx(tau_ar1(phi) / (2 * 2000), rel=0.15)
    assert expected_set_correlation(np.array([1.0]), 50) == 0.0
    assert underestimate_factor(0.0) == 1.0 and underestimate_factor(0.6) == pytest.approx(2.0)


# ------------------------------------------------------------------------- set means pooled over runs
def test_pooled_lag1_moments_for_independent_sets():
    """Moran's mean and variance of the lag-1 estimator: the pooled estimate is centred on 0 and its
    error is its actual scatter, for runs of 10 sets."""
    rng = np.random.default_rng(7)
    est = [pooled_lag1(rng.standard_normal((6, 10))) for _ in range(3000)]
    rho, err = np.array([e["rho"] for e in est]), est[0]["err"]
    assert abs(np.mean(rho)) < 3 * err / math.sqrt(len(rho))
    assert np.std(rho) == pytest.approx(err, rel=0.05)
    assert white_noise_lag1(10) == (-0.1, pytest.approx(64 / 900))
    assert est[0]["n_pairs"] == 54 and est[0]["n_runs"] == 6
    assert err == pytest.approx(1 / math.sqrt(54), rel=0.3)     # about 1/sqrt(N_pooled)


# ------------------------------------------------------------------------- the table, from synthetic runs
def synthetic_tables(rng, runs=6, sets=10, frames=100, phi=0.0, interval=0.02):
    """series.csv and sets.csv of runs whose Q, v_c and phi_c are AR(1) series with the same phi, the
    sets consecutive (each starts where the one before ended); the set values are the frame averages."""
    series, rows = [], []
    for r in range(runs):
        walls, h_o = ("smooth", "rough")[r % 2], ("none", "3", "6", "9", "12", "15")[r // 2]
        q, v, p = (ar1(phi, sets * frames, rng) for _ in range(3))
        q, v, p = 3.0 + 0.5 * q, -2.0 + 0.1 * v, 0.5 + 0.05 * p
        w = np.full(sets * frames, 0.4)
        t = 10.0 + interval * np.arange(1, sets * frames + 1)
        m = 1.0 + np.cumsum(q * interval)
        for k in range(sets):
            sl = slice(k * frames, (k + 1) * frames)
            t0, m0 = (10.0, 1.0) if k == 0 else (t[k * frames - 1], m[k * frames - 1])
            series.append(pd.DataFrame({"walls": walls, "h_o_label": h_o, "h_o": np.nan if h_o == "none" else float(h_o),
                                        "set": k, "frame": np.arange(frames), "time": t[sl], "outflow_mass": m[sl],
                                        "Q": q[sl], "v_c": v[sl], "phi_c": p[sl], "weight_c": w[sl]}))
            avg = frame_average(t[sl], t0, q[sl], v[sl], p[sl], w[sl])
            rows.append({"walls": walls, "h_o_label": h_o, "set": k, "frames": frames, "t_start": t0,
                         "t_end": t[sl][-1], "outflow_start": m0, "outflow_end": m[sl][-1], **avg})
    return pd.concat(series, ignore_index=True), pd.DataFrame(rows)


def test_long_sets_are_not_flagged():
    """tau_int = 1.5 frames, sets of 500 frames (167 independent samples each): independent."""
    series, sets = synthetic_tables(np.random.default_rng(21), frames=500, phi=0.5)
    t = independence_table(series, sets)
    assert list(t.columns) == COLUMNS and len(t) == 6 * 3 + 3
    runs = t[t.scope == "run"]
    assert np.all(np.abs(runs.tau_int / 0.02 - tau_ar1(0.5)) < 4 * runs.tau_int_err / 0.02)
    assert not runs.short_sets.any() and (runs.n_eff > MIN_INDEPENDENT).all()
    assert not verdict(t) and (t.inflation == 1.0).all()
    assert inflation(t, ("smooth", "none")) == 1.0
    assert "independent" in markdown_section(t) and "**correlated**" not in markdown_section(t)


def test_sets_shorter_than_tau_are_flagged_with_positive_pooled_correlation():
    """tau_int = 49.5 frames, sets of 20 frames: consecutive set means strongly correlated."""
    series, sets = synthetic_tables(np.random.default_rng(22), frames=20, phi=0.98)
    t = independence_table(series, sets)
    pooled = t[t.scope == "pooled"].set_index("quantity")
    for q in QUANTITIES:
        p = pooled.loc[q]
        assert p.short_sets and p.criterion_sets and p.correlated
        assert p.rho_sets > N_SIGMA * p.rho_sets_err and p.rho_sets > 0.3
        assert p.inflation > 1.5
    runs = t[t.scope == "run"]
    # a run of 200 frames is 4 tau_int long: its own tau_int and rho_expected scatter widely (and are
    # biased low), but every run is flagged and widened by at least the pooled correlation's factor
    assert runs.correlated.all() and runs.short_sets.all() and runs.rho_expected.mean() > 0.3
    # a window never reached says so: tau_int and rho_expected are lower bounds
    assert (runs.note[~runs.window_ok] == NOTE_WINDOW).all() and (runs.note[runs.window_ok] == "").all()
    assert (runs.inflation >= underestimate_factor(pooled.rho_sets.min()) - 1e-12).all()
    assert verdict(t)
    assert inflation(t, ("rough", "3"), "Q") == pytest.approx(runs[(runs.walls == "rough") & (runs.h_o_label == "3")
                                                                  & (runs.quantity == "Q")].inflation.iloc[0])
    assert "**correlated**" in markdown_section(t) and "**not** widened" in markdown_section(t, widened=False)
    assert "widened by the factor of each run and quantity" in markdown_section(t)
    assert "plain standard errors" in markdown_section(t)
    with pytest.raises(KeyError):
        inflation(t, ("rough", "99"))


def test_white_noise_flagged_at_the_expected_false_alarm_rate():
    """White noise (fixed seed): the pooled criterion at 2 errors fires at about P(Z > 2) = 2.3 % over
    many configs of 6 runs x 10 sets (the criterion of independence_table, on the set means); and through
    the whole table (6 runs x 10 sets x 50 frames), the tau criterion never fires and the verdict is
    'correlated' no more often than the pooled criterion allows."""
    rng = np.random.default_rng(2024)
    expected = 0.5 * math.erfc(N_SIGMA / math.sqrt(2))
    n = 5_000
    fired = 0
    for _ in range(n):
        p = pooled_lag1(rng.standard_normal((6, 10)))
        fired += p["rho"] > N_SIGMA * p["err"]
    assert abs(fired / n - expected) < 3 * math.sqrt(expected * (1 - expected) / n) + 0.003, fired / n
    trials, flagged = 20, 0
    for _ in range(trials):
        t = independence_table(*synthetic_tables(rng, frames=50))
        assert not t.short_sets.any()
        flagged += int(t[t.scope == "pooled"].correlated.sum())
    m = trials * len(QUANTITIES)
    assert flagged <= m * expected + 3 * math.sqrt(m * expected) + 1, flagged


def test_sets_that_do_not_join_are_refused():
    series, sets = synthetic_tables(np.random.default_rng(1), runs=2, frames=20)
    bad = sets.copy()
    bad.loc[(bad.walls == "smooth") & (bad.set == 4), "t_start"] += 0.5
    with pytest.raises(ValueError, match="not consecutive stretches"):
        independence_table(series, bad)
    stale = sets.copy()
    stale.loc[stale.set == 2, "v_c"] += 0.01
    with pytest.raises(ValueError, match="frame average of the series"):
        independence_table(series, stale)


# ------------------------------------------------------------------ the per-frame series of a real set
def test_per_frame_series_reproduces_the_set_values(tmp_path):
    """On synthetic H5MD frames (grains falling at known speeds, random positions per frame so that
    the central bin's content changes), the frame average of the per-frame series is the set's Q,
    v_c (mass-weighted) and phi_c, and consecutive sets' series join."""
    rng = np.random.default_rng(4)
    frames, t0 = [], 0.0
    times = 0.05 * np.arange(1, 41)
    for _ in times:
        n = rng.integers(0, 12)
        pos = np.column_stack([rng.uniform(-2.5, 2.5, n), rng.uniform(-1.5, 1.5, n), np.full(n, 0.6)])
        vel = np.column_stack([np.zeros(n), rng.uniform(-3.0, -0.5, n), np.zeros(n)])
        frames.append((pos, vel, rng.uniform(0.9, 1.1, n)))
    outflow = np.cumsum(rng.integers(0, 3, len(times)) * 0.52) + 4.0
    write_set(tmp_path / "s.h5", frames, np.rint(times / PARAMS["dt"]).astype(np.int64), times, outflow,
              start=(0, t0, 4.0))
    profile, scalars, s = coarse_grain_set(tmp_path / "s.h5", Kernel("heaviside", 1.0), 1.0, 0.7, chunk_frames=7)
    c = central_series(profile.series, s)
    assert len(c["time"]) == 40 and np.isnan(c["v_c"]).any()       # some frames have an empty central bin
    avg = frame_average(c["time"], s.start_time, c["Q"], c["v_c"], c["phi_c"], c["weight_c"])
    for q in QUANTITIES:
        assert avg[q] == pytest.approx(scalars[q], rel=1e-12), q
    # the same through the script, and consecutive sets join (the first frame's Q counts from the set's start)
    paths = FallingColumns().write_sets(tmp_path, sets=2, frames=30)
    out = []
    for k, p in enumerate(paths):
        files = [tmp_path / f"{k}.{x}.csv" for x in ("profile", "scalars", "series")]
        subprocess.run([sys.executable, str(REPO / "workflow/scripts/coarse_grain.py"), p, str(files[0]), str(files[1]),
                        "--series", str(files[2]), "--walls", "smooth", "--h-o", "none", "--set", str(k), "--fill", "0",
                        "--kernel", "heaviside", "--width", "1", "--spacing", "1", "--x-range", "1",
                        "--gaussian-cutoff", "3"], check=True, capture_output=True)
        out.append((pd.read_csv(files[1]), pd.read_csv(files[2])))
    for sc, se in out:
        avg = frame_average(se.time, sc.t_start[0], se.Q, se.v_c, se.phi_c, se.weight_c)
        for q in QUANTITIES:
            assert avg[q] == pytest.approx(sc[q][0], rel=1e-12), q
    assert out[1][0].t_start[0] == out[0][1].time.iloc[-1] and out[1][0].outflow_start[0] == out[0][1].outflow_mass.iloc[-1]
    # the documented columns are the script's
    doc = documented_columns()
    for name in ("set=K.series.csv", "series.csv"):
        assert doc[name] == set(out[0][1].columns), name


def test_independence_columns_are_documented():
    series, sets = synthetic_tables(np.random.default_rng(3), runs=2, frames=20)
    assert documented_columns()["independence.csv"] == set(independence_table(series, sets).columns)


def test_short_sets_alone_are_reported_but_not_correlated():
    """tau_int = 4.5 frames (AR(1), phi = 0.8), 20 sets of 50 frames: n_eff = 5.6 < 10 (short_sets), but
    the implied correlation of set means is about tau_int / (2 set_length) = 0.045 < RHO_EXPECTED_MAX: not
    correlated, factor 1; the report says the sets are short and that this is no reason to widen."""
    series, sets = synthetic_tables(np.random.default_rng(31), sets=20, frames=50, phi=0.8)
    t = independence_table(series, sets)
    runs = t[t.scope == "run"]
    assert runs.short_sets.all() and (runs.n_eff < MIN_INDEPENDENT).all()
    assert (runs.rho_expected < RHO_EXPECTED_MAX).all() and not t.criterion_sets.any()
    assert not t.correlated.any() and (t.inflation == 1.0).all() and not verdict(t)
    md = markdown_section(t)
    assert "short_sets" in md and "not a reason to widen" in md and "**correlated**" not in md


def test_undefined_tau_is_noted_not_silently_independent():
    """A run whose phi_c is constant (tau_int NaN): its row and the pooled row carry the note, the
    report shows it; the decision rests on the pooled correlation alone."""
    series, sets = synthetic_tables(np.random.default_rng(32), frames=500, phi=0.5)
    at = lambda f: (f.walls == "rough") & (f.h_o_label == "3")  # noqa: E731
    series.loc[at(series), "phi_c"] = 0.5
    sets.loc[at(sets), "phi_c"] = 0.5
    t = independence_table(series, sets)
    row = t[(t.scope == "run") & at(t) & (t.quantity == "phi_c")].iloc[0]
    assert math.isnan(row.tau_int) and math.isnan(row.rho_expected) and row.note == NOTE_NO_TAU
    assert not row.correlated and row.inflation == 1.0
    pooled = t[(t.scope == "pooled") & (t.quantity == "phi_c")].iloc[0]
    assert pooled.note == f"1 run(s): {NOTE_NO_TAU}"
    assert (t[(t.quantity != "phi_c")].note == "").all()
    md = markdown_section(t)
    assert "independent (see note)" in md and NOTE_NO_TAU in md


def test_widen_multiplies_each_error_by_its_quantitys_factor():
    """Known answer. Run (s, 5): factors Q 1.0, v_c 1.2, phi_c 1.1; the no-obstacle run (s, none): Q 1.5,
    v_c 1.0, phi_c 1.3. Q_sem x1.0 / x1.5 (each run's Q factor), Q_ratio_sem x1.5 for both (the larger of
    the run's and the no-obstacle run's Q factor), v_c_sem x1.2 / x1.0, phi_mean_sem by phi_c's,
    an unlisted *_sem by the run's largest; profiles: v_y_sem by v_c's, phi_sem by phi_c's, flux_sem by
    the larger of v_c's and phi_c's. Means untouched; the inputs not modified."""
    from analysis.independence import widen

    f = {("5", "Q"): 1.0, ("5", "v_c"): 1.2, ("5", "phi_c"): 1.1,
         ("none", "Q"): 1.5, ("none", "v_c"): 1.0, ("none", "phi_c"): 1.3}
    table = pd.DataFrame({"scope": ["run"] * 6 + ["pooled"], "walls": ["s"] * 6 + ["all"],
                          "h_o_label": [h for h, _ in f] + ["all"], "quantity": [q for _, q in f] + ["Q"],
                          "inflation": list(f.values()) + [9.0]})
    runs = pd.DataFrame({"walls": ["s", "s"], "h_o_label": ["5", "none"], "h_o": [5.0, float("nan")],
                         "Q": [3.0, 4.0], "Q_sem": [0.1, 0.2], "Q_ratio": [0.75, 1.0], "Q_ratio_sem": [0.01, 0.02],
                         "v_c_sem": [0.1, 0.1], "v_c_ratio_sem": [0.1, 0.1], "phi_mean_sem": [0.1, 0.1],
                         "other_sem": [0.1, 0.1]})
    profiles = pd.DataFrame({"walls": ["s", "s"], "h_o": [5.0, float("nan")], "v_y": [-2.0, -2.5],
                             "v_y_sem": [0.1, 0.1], "phi_sem": [0.1, 0.1], "flux_sem": [0.1, 0.1]})
    r, p, factors = widen(runs, profiles, table)
    assert factors == {("s", h, q): x for (h, q), x in f.items()}
    assert r.Q_sem.tolist() == pytest.approx([0.1, 0.3]) and r.Q.tolist() == [3.0, 4.0]
    assert r.Q_ratio_sem.tolist() == pytest.approx([0.015, 0.03])
    assert r.v_c_sem.tolist() == pytest.approx([0.12, 0.1]) and r.v_c_ratio_sem.tolist() == pytest.approx([0.12, 0.1])
    assert r.phi_mean_sem.tolist() == pytest.approx([0.11, 0.13]) and r.other_sem.tolist() == pytest.approx([0.12, 0.15])
    assert p.v_y_sem.tolist() == pytest.approx([0.12, 0.1]) and p.phi_sem.tolist() == pytest.approx([0.11, 0.13])
    assert p.flux_sem.tolist() == pytest.approx([0.12, 0.13])
    assert runs.Q_sem.tolist() == [0.1, 0.2] and profiles.v_y_sem.tolist() == [0.1, 0.1]
    with pytest.raises(KeyError):
        widen(runs, profiles, table[table.quantity != "phi_c"])


def test_an_implied_correlation_beyond_one_is_no_correlation():
    """A rho(t) estimated too noisily (here rho(1) = -0.9 over blocks of 2 frames) implies cov / var = -4.5 for
    adjacent block means: no correlation at all, so NaN (the pooled correlation decides), not a domain error."""
    from analysis.independence import expected_set_correlation, underestimate_factor

    assert math.isnan(expected_set_correlation(np.array([1.0, -0.9, 0.0, 0.0]), 2))
    assert math.isnan(underestimate_factor(math.nan))
    # a proper one stays: white noise gives 0, an AR(1) with phi = 0.5 over blocks of 2 a positive value
    assert expected_set_correlation(np.array([1.0, 0.0, 0.0, 0.0]), 2) == 0.0
    assert 0 < expected_set_correlation(0.5 ** np.arange(4), 2) < 1

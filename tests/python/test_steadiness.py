"""Steadiness (analysis/steadiness.py): the outflow record from the opening through the sets, Q in
windows, the transient's length by MSER and the flag of a transient that outlasts the equilibration,
on synthetic records with known transients; broken records refused naming the file; the figure
script on a tiny input."""
import runpy
from pathlib import Path

import h5py
import numpy as np
import pytest
from synth import write_set
from test_tables_docs import documented_columns

from analysis import steadiness as st

REPO = Path(__file__).resolve().parents[2]
DT = 1e-4          # the solver's step: times are steps * DT, as the solver writes them
FINE = 0.01        # the synthetic counter's resolution (every record time is a multiple of it)
EQ_SPACING = 0.05  # the equilibration's record, as the solver's


def counter(rate, duration, noise, rng):
    """Cumulative outflow on a FINE grid from the opening (t = 0): rate(t) plus white noise of
    `noise` per sqrt(time unit) (the window-to-window spread of Q over windows w is noise / sqrt(w))."""
    n = int(round(duration / FINE))
    mid = FINE * (np.arange(n) + 0.5)
    inc = rate(mid) * FINE + noise * np.sqrt(FINE) * rng.standard_normal(n)
    return np.concatenate([[0.0], np.cumsum(inc)])


def ramp(q, length):
    """Q rising linearly from 0 to q over `length` time units after the opening, then q."""
    return lambda t: q * np.minimum(np.asarray(t) / length, 1.0) if length > 0 else np.full_like(t, q)


def layout(t_open=7.0, eq=5.0, sets=10, set_len=1.0, frames=50):
    return {"t_open": t_open, "eq": eq, "sets": sets, "set_len": set_len, "frames": frames}


def pieces(lay, mass, m0=3.0):
    """The equilibration and set pieces of a FINE-grid counter (mass[i] at t_open + i * FINE; m0 the
    counter at the opening, the fill's): (equilibration Piece, [set Pieces])."""
    def piece(name, rel_times):
        idx = np.rint(np.asarray(rel_times) / FINE).astype(int)
        steps = np.rint((lay["t_open"] + idx * FINE) / DT).astype(np.int64)
        return st.Piece(name, steps, steps * DT, m0 + mass[idx])

    eq = piece("equilibrate.h5", EQ_SPACING * np.arange(int(round(lay["eq"] / EQ_SPACING)) + 1))
    frame_dt = lay["set_len"] / lay["frames"]
    sets = [piece(f"set={k}.h5", lay["eq"] + k * lay["set_len"] + frame_dt * np.arange(lay["frames"] + 1))
            for k in range(lay["sets"])]
    return eq, sets


def synthetic(rate, lay=None, noise=0.5, seed=0, n_sigma=2.0):
    lay = lay or layout()
    mass = counter(rate, lay["eq"] + lay["sets"] * lay["set_len"], noise, np.random.default_rng(seed))
    eq, sets = pieces(lay, mass)
    rec = st.join(eq, sets)
    w = st.choose_window(lay["eq"], lay["set_len"], lay["frames"], lay["sets"])
    return st.steadiness("smooth", "3", rec, w, n_sigma)


# -- the window ---------------------------------------------------------------------------------

def test_window_from_the_configs_layout():
    # CI: 3 of equilibration, 10 sets of 50 frames over 1 time unit -> 6 + 20 windows of 0.5
    assert st.choose_window(3.0, 1.0, 50, 10) == pytest.approx(0.5)
    # default: 10 of equilibration, a fill's chain of 5 sets of 60 frames over 3 -> 10 + 15 windows of 1
    # (1.5 would give 16.7 in all, short of 20)
    assert st.choose_window(10.0, 3.0, 60, 5) == pytest.approx(1.0)
    # 10 sets of 80 frames over 4 (the default before the fills) -> 5 + 20 windows of 2
    assert st.choose_window(10.0, 4.0, 80, 10) == pytest.approx(2.0)
    # the paper's: sets of 10 000 frames over 200, at least 30 of equilibration -> windows of 5
    assert st.choose_window(30.0, 200.0, 10000, 10) == pytest.approx(5.0)
    # never finer than the equilibration's record of 0.05
    assert st.choose_window(0.1, 1.0, 100, 2) == pytest.approx(0.05)
    assert st.window_choice(3.0, 1.0, 50, 10) == (pytest.approx(0.5), "")   # the rule held: no note


def test_the_windows_fallbacks_are_named():
    # 0.1 of equilibration cannot hold 5 windows of >= 0.05: the shortest allowed, and the note says so
    w, why = st.window_choice(0.1, 1.0, 100, 2)
    assert w == pytest.approx(0.05) and why.startswith("no window gives 5 in the equilibration and 20 in the run")
    assert "0.05 (2 and 42 windows)" in why
    # a set shorter than the record's spacing: the whole set
    w, why = st.window_choice(3.0, 0.02, 4, 10)
    assert w == pytest.approx(0.02) and "finer than the record's spacing 0.05: the whole set, 0.02" in why


# -- MSER ---------------------------------------------------------------------------------------

def test_mser_known_answers():
    assert st.mser(np.full(20, 4.0))[0] == 0                       # constant: nothing to drop
    assert st.mser(np.r_[np.zeros(3), np.full(17, 5.0)])[0] == 3   # a clean step: exactly the low values
    assert len(st.mser(np.r_[np.zeros(15), np.full(5, 5.0)])[1]) == 11  # d is searched in the first half only
    d, stat = st.mser(np.r_[1.0, 2.0, 3.0, np.full(9, 4.0)])
    assert d == 3 and len(stat) == 7 and stat[3] == 0.0
    with pytest.raises(ValueError, match="at least 4"):
        st.mser([1.0, 2.0])
    # a transient longer than half the series: d stops at the limit, n/2, and says so
    d, stat = st.mser(np.r_[np.arange(14.0), np.full(6, 14.0)])    # a ramp over 14 of 20 values
    assert d == 10 and st.at_search_limit(d, stat)
    d, stat = st.mser(np.r_[np.zeros(3), np.full(17, 5.0)])
    assert d == 3 and not st.at_search_limit(d, stat)


def test_a_transient_past_the_search_limit_reads_at_least():
    # Q rising over 12 of 15 time units (30 windows of 0.5): MSER searches d <= 15 (7.5 time units) only
    lay = layout(eq=5.0)
    r = synthetic(ramp(10.0, 12.0), lay, noise=0.1, seed=1)
    assert r.search_limit == 15 and r.truncation == 15 and r.at_search_limit
    assert r.transient_time == pytest.approx(7.5)
    ok = synthetic(ramp(10.0, 1.0), lay, seed=3)
    assert not ok.at_search_limit
    tab = st.table([r, ok])
    assert list(tab["transient_at_search_limit"]) == [True, False] and list(tab["window_fallback"]) == ["", ""]
    md = st.markdown(tab, "/r/figures/steadiness.png", "/r")
    assert "**at least** that in `smooth` h_o = 3 (7.5)" in md and "search limit" in md
    assert "transient at least 7.5" in md
    assert "at least" not in st.markdown(tab.iloc[[1]], "/r/figures/steadiness.png", "/r")
    fb = tab.copy()
    fb.loc[1, "window_fallback"] = "no window gives 5 in the equilibration and 20 in the run: the shortest, 0.05"
    assert "The window rule (docs/statistics.md) could not hold for `smooth` h_o = 3: no window gives" in \
        st.markdown(fb, "/r/figures/steadiness.png", "/r")


# -- the transient ------------------------------------------------------------------------------

def test_a_ramp_over_3_time_units_gives_a_transient_of_3_within_a_window():
    # MSER is an estimator: over independent noise its truncation scatters, mostly onto the ramp's end;
    # when it errs it drops a steady window or two more (a lower spread by chance), rarely fewer
    found = [synthetic(ramp(10.0, 3.0), seed=seed) for seed in range(40)]
    r = found[0]
    assert r.window == pytest.approx(0.5) and r.equilibration_windows == 10 and len(r.Q) == 30
    t = np.array([r.transient_time for r in found])
    assert abs(np.median(t) - 3.0) <= r.window
    assert np.mean(np.abs(t - 3.0) <= r.window) >= 0.6 and t.min() >= 3.0 - r.window
    assert np.mean([r.ended_before_sets for r in found]) >= 0.85
    for r in found:
        assert r.Q_steady == pytest.approx(10.0, abs=4 * r.Q_window_sd / np.sqrt(20))
        assert r.Q_window_sd == pytest.approx(0.5 / np.sqrt(0.5), rel=0.5)   # noise / sqrt(w)


def test_a_steady_series_gives_no_transient():
    r = synthetic(ramp(10.0, 0.0), noise=0.0)
    assert r.transient_time == 0.0 and r.truncation == 0 and r.ended_before_sets
    assert r.Q_steady == pytest.approx(10.0) and r.Q_window_sd == pytest.approx(0.0, abs=1e-9)
    # with noise: MSER mostly drops nothing, and a chance cut into the sets is rarely flagged
    lay = layout(eq=3.0)     # the CI's 6 + 20 windows
    found = [synthetic(ramp(10.0, 0.0), lay, seed=s) for s in range(300)]
    assert np.median([r.transient_time for r in found]) == 0.0
    assert np.mean([not r.ended_before_sets for r in found]) < 0.09          # about 4 % expected
    assert np.mean([r.set_windows_cut > 0 for r in found]) > np.mean([not r.ended_before_sets for r in found])


def test_a_transient_that_outlasts_the_equilibration_is_flagged():
    lay = layout(eq=1.5)     # windows of 0.2, the ramp lasts 3
    found = [synthetic(ramp(10.0, 3.0), lay, seed=seed) for seed in range(40)]
    assert found[0].window == pytest.approx(0.2)
    assert all(r.transient_time > lay["eq"] for r in found)
    assert np.mean([not r.ended_before_sets for r in found]) >= 0.9
    assert abs(np.median([r.transient_time for r in found]) - 3.0) <= 3 * found[0].window
    r = next(r for r in found if not r.ended_before_sets)
    assert r.set_windows_cut >= 2 and r.cut_shift_sigma < -r.n_sigma
    tab = st.table([r, synthetic(ramp(10.0, 1.0), layout(), seed=3)])
    assert list(tab.columns) == st.COLUMNS
    assert list(tab["transient_ended_before_sets"]) == [False, True]
    md = st.markdown(tab, "/r/figures/steadiness.png", "/r", csv="/r/tables/steadiness.csv")
    assert "](figures/steadiness.png)" in md
    assert "**it outlasted the equilibration in 1 of 2 chains**" in md and "`smooth` h_o = 3" in md
    ok = st.markdown(tab.iloc[[1]], "/r/figures/steadiness.png", "/r")
    assert "it ended before sampling in every run" in ok


def test_a_window_too_long_for_the_equilibration_is_refused():
    lay = layout(eq=0.3)
    mass = counter(ramp(10.0, 0.1), lay["eq"] + 10, 0.1, np.random.default_rng(0))
    rec = st.join(*pieces(lay, mass))
    with pytest.raises(st.SteadinessError, match="too few"):
        st.windowed_rates(rec, 0.5)


# -- the record's pieces must join, in files -------------------------------------------------------

def write_run(folder, lay, mass, m0=3.0, jump=None, gap=None, no_series=False):
    """An equilibrated state and sample sets as the solver writes them (docs/output-format.md);
    jump = (set k, counter offset) or gap = (set k, time offset) break the join at set k."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    eq, sets = pieces(lay, mass, m0)
    state = folder / "equilibrate.h5"
    with h5py.File(state, "w") as f:
        f.attrs.update({"format": "silo-state", "stage": "equilibrate", "step": int(eq.step[-1]),
                        "time": float(eq.time[-1]), "outlet_open": 1})
        f.create_group("counters").attrs.update({"outflow_mass": float(eq.mass[-1]), "outflow_count": 0})
        if not no_series:
            f["equilibration/step"], f["equilibration/time"] = eq.step, eq.time
            f["equilibration/outflow_mass"] = eq.mass
    paths = []
    for k, p in enumerate(sets):
        step, time, mass_k = p.step.copy(), p.time.copy(), p.mass.copy()
        if jump and jump[0] == k:
            mass_k = mass_k + jump[1]
        if gap and gap[0] <= k:
            step, time = step + int(round(gap[1] / DT)), time + gap[1]
        path = folder / f"set={k}.h5"
        empty = (np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0))
        write_set(path, [empty] * (len(step) - 1), step[1:], time[1:], mass_k[1:],
                  start=(int(step[0]), float(time[0]), float(mass_k[0])))
        paths.append(str(path))
    return str(state), paths


@pytest.fixture(scope="module")
def ramp_run(tmp_path_factory):
    lay = layout(eq=3.0, sets=4)
    mass = counter(ramp(10.0, 1.5), lay["eq"] + 4 * lay["set_len"], 0.5, np.random.default_rng(4))
    return lay, mass, tmp_path_factory.mktemp("run")


def test_files_read_back_as_the_arrays(ramp_run):
    lay, mass, folder = ramp_run
    state, sets = write_run(folder / "ok", lay, mass)
    r = st.analyse_run("smooth", "3", state, sets, 2.0)
    rec = st.join(*pieces(lay, mass))
    assert r.window == pytest.approx(st.choose_window(3.0, 1.0, 50, 4))
    assert r.record.t_open == pytest.approx(lay["t_open"]) and r.record.t_sets == pytest.approx(lay["t_open"] + 3)
    np.testing.assert_allclose(r.record.mass, rec.mass)
    ref = st.steadiness("smooth", "3", rec, r.window, 2.0)
    np.testing.assert_allclose(r.Q, ref.Q)
    assert r.transient_time == ref.transient_time and r.sources[0] == state


def test_a_gap_in_time_is_an_error_naming_the_file(ramp_run):
    lay, mass, folder = ramp_run
    state, sets = write_run(folder / "gap", lay, mass, gap=(2, 0.1))
    with pytest.raises(st.SteadinessError, match=r"set=2\.h5: begins at step .*set=1\.h5 ended .*a gap of 0\.1"):
        st.analyse_run("smooth", "3", state, sets, 2.0)


def test_a_counter_jump_is_an_error_naming_the_file(ramp_run):
    lay, mass, folder = ramp_run
    state, sets = write_run(folder / "jump", lay, mass, jump=(0, 1.5))
    with pytest.raises(st.SteadinessError, match=r"set=0\.h5: the outflow counter begins at .*equilibrate\.h5 ended "
                                                 r"at .* jumps by 1\.5"):
        st.analyse_run("smooth", "3", state, sets, 2.0)


def test_a_state_without_the_equilibration_record_is_an_error_naming_it(ramp_run):
    lay, mass, folder = ramp_run
    state, sets = write_run(folder / "old", lay, mass, no_series=True)
    with pytest.raises(st.SteadinessError, match=r"old/equilibrate\.h5: no equilibration/step, time, outflow_mass"):
        st.analyse_run("smooth", "3", state, sets, 2.0)


# -- the table's columns and the figure script ----------------------------------------------------

def test_docs_name_every_column_of_the_table():
    assert documented_columns()["steadiness.csv"] == set(st.COLUMNS)


class Files(dict):
    __getattr__ = dict.__getitem__


def test_the_figure_script_writes_the_figures_and_the_table(tmp_path):
    lay = layout(eq=3.0, sets=3)
    runs = [("smooth", "none"), ("smooth", "3"), ("rough", "none")]
    states, frames = [], []
    for i, (w, h) in enumerate(runs):
        mass = counter(ramp(8.0 + i, 1.0), lay["eq"] + 3 * lay["set_len"], 0.5, np.random.default_rng(i))
        s, f = write_run(tmp_path / f"{w}-{h}", lay, mass)
        states.append(s)
        frames += f
    per_run = [str(tmp_path / "figures" / "steadiness" / f"{w}_h_o={h}_fill=0.png") for w, h in runs]
    sm = type("Snakemake", (), {})()
    sm.input = Files(equilibrated=states, sets=frames)
    sm.output = Files(png=str(tmp_path / "steadiness.png"), pdf=str(tmp_path / "steadiness.pdf"),
                      csv=str(tmp_path / "steadiness.csv"), per_run=per_run)
    sm.params = Files(runs=runs, sets=3, fills=1, n_sigma=2.0, dpi=50, systems={"smooth": {}, "rough": {}})
    runpy.run_path(str(REPO / "workflow" / "scripts" / "steadiness.py"), init_globals={"snakemake": sm})
    for p in [sm.output.png, *per_run]:
        assert Path(p).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", p
    assert Path(sm.output.pdf).stat().st_size > 0
    tab = st.pd.read_csv(sm.output.csv, dtype={"h_o_label": str})
    assert list(tab.columns) == st.COLUMNS and list(zip(tab.walls, tab.h_o_label)) == runs

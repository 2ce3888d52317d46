"""Steadiness, seen: the cumulative outflow of each run from the outlet's opening through the
equilibration and every sample set, the flow rate Q in windows, and how long the start-up transient
lasted against the equilibration the pipeline discards (docs/statistics.md, "Steadiness").

The record is one counter, the net mass that has crossed y = 0 downward since the fill: the
equilibrated state carries it every 0.05 time units from the opening (`equilibration/step`, `time`,
`outflow_mass`), each sample set per frame (`observables/outflow_mass`, with the counter when the set
began as attributes). The pieces must join: set 0 begins where the equilibration ended, set k where
set k-1 ended, with the same step, time and counter; anything else (a gap, a counter jump) is an error
naming the file, because a figure over a broken record would show a transient that is not there.

The transient's end is the truncation point of MSER, the marginal standard error rule (White 1997,
Simulation 69:323; White, Cobb & Spratt 2000): over the windowed flow rates Y_1..Y_n, the number d of
leading windows to drop is the one that minimises

    MSER(d) = sum_{i>d} (Y_i - mean(Y_{d+1..n}))^2 / (n - d)^2,       0 <= d <= n/2,

the squared standard error of the mean of what is kept: dropping a window of the transient lowers it
(less bias in the spread), dropping a steady one raises it (fewer windows). It needs no threshold and
no guess of the steady value, and gives the same answer on the same record. Its resolution is one
window.

A run's transient *outlasted the equilibration* when MSER would also drop windows of the sample sets
and those windows differ from the rest by more than n_sigma (claims.n_sigma) standard errors. The
second condition is there because MSER alone, on a stationary series, cuts past a short
equilibration now and then by chance (about one run in ten at the CI's 6 + 20 windows; one in
twenty-five with the test, tests/python/test_steadiness.py); both numbers are in the table.

Plotting imports matplotlib lazily: the report's Markdown (report_md.py) imports this module without it.
"""
from __future__ import annotations

import math
import os
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

# The window: a whole number of frames that divides the set length (no window straddles a set
# boundary; windows line up with the sets' start), the longest such that the equilibration holds at
# least MIN_EQUIL_WINDOWS windows (the transient can be resolved inside it) and the whole run at least
# MIN_WINDOWS (the steady spread is measured on enough of them).
MIN_EQUIL_WINDOWS = 5
MIN_WINDOWS = 20
MSER_MAX_FRACTION = 0.5    # MSER's truncation point is searched in the first half of the windows (White 1997)

COLUMNS = ["walls", "h_o_label", "h_o", "fill", "t_open", "equilibration_time", "sets", "sampled_time", "window",
           "windows", "equilibration_windows", "transient_time", "transient_windows", "transient_at_search_limit", "set_windows_cut",
           "cut_shift_sigma", "transient_ended_before_sets", "Q_steady", "Q_window_sd", "Q_transient_mean", "window_fallback"]


class SteadinessError(ValueError):
    """A record that cannot be read as one continuous outflow series (its message names the file)."""


# ------------------------------------------------------------------------------------- reading

@dataclass
class Piece:
    """One stretch of the outflow record: the counter at each step, from where the stretch began."""

    source: str
    step: np.ndarray     # int64 [n]
    time: np.ndarray     # [n]
    mass: np.ndarray     # [n] cumulative since the fill


def read_equilibration(path) -> Piece:
    """The equilibrated state's outflow series (from the opening: its first row is the counter when
    the outlet opened), checked against the state's own step, time and counter."""
    import h5py

    path = str(path)
    with h5py.File(path, "r") as f:
        if "equilibration" not in f or not all(k in f["equilibration"] for k in ("step", "time", "outflow_mass")):
            raise SteadinessError(
                f"{path}: no equilibration/step, time, outflow_mass series: the state was written by a solver "
                "older than the outflow record of the equilibration (docs/output-format.md); redo its equilibrate job")
        g = f["equilibration"]
        piece = Piece(path, np.asarray(g["step"], dtype=np.int64), np.asarray(g["time"], dtype=float),
                      np.asarray(g["outflow_mass"], dtype=float))
        end_step, end_time = int(f.attrs["step"]), float(f.attrs["time"])
        end_mass = float(f["counters"].attrs["outflow_mass"])
    if len(piece.time) < 2:
        raise SteadinessError(f"{path}: equilibration/ holds {len(piece.time)} row(s): no time between opening and end")
    if piece.step[-1] != end_step or not _close(piece.time[-1], end_time) or not _close(piece.mass[-1], end_mass):
        raise SteadinessError(
            f"{path}: the equilibration series ends at step {piece.step[-1]}, t = {piece.time[-1]:.9g}, outflow "
            f"{piece.mass[-1]:.9g}, but the state is at step {end_step}, t = {end_time:.9g}, outflow {end_mass:.9g}")
    return piece


def read_set(path) -> Piece:
    """A sample set's outflow counter per frame, led by the counter when the set began."""
    from .h5md import SampleSet

    s = SampleSet(path)
    return Piece(str(path), np.concatenate([[s.start_step], s.steps]).astype(np.int64),
                 np.concatenate([[s.start_time], s.times]),
                 np.concatenate([[s.start_outflow_mass], np.asarray(s.observables["outflow_mass"], dtype=float)]))


def _close(a, b, rel=1e-9, abs_=1e-9):
    return abs(float(a) - float(b)) <= abs_ + rel * max(abs(float(a)), abs(float(b)))


# ------------------------------------------------------------------------------------- joining
def check_join(prev: str, end: dict, name: str, start: dict) -> None:
    """Consecutive pieces of one run (its equilibration, then each sample set) join: `name` begins at the
    time and outflow counter (and, where both give it, the step) at which `prev` ended, within rounding,
    else a SteadinessError naming both, the values and the gap. The one statement of what consecutive
    means, for the raw series here and for the sets' table (analysis/independence.py)."""
    steps = "step" in start and "step" in end
    if (steps and start["step"] != end["step"]) or not _close(start["time"], end["time"]):
        at = (lambda p: f"step {p['step']}, t = {p['time']:.9g}") if steps else (lambda p: f"t = {p['time']:.9g}")
        raise SteadinessError(f"{name}: begins at {at(start)}, but {prev} ended at {at(end)}: the pieces do not join "
                              f"(a gap of {start['time'] - end['time']:.6g} time units; the sets are not "
                              "consecutive stretches of one run)")
    if not _close(start["outflow"], end["outflow"]):
        raise SteadinessError(f"{name}: the outflow counter begins at {start['outflow']:.9g}, but {prev} ended at "
                              f"{end['outflow']:.9g}: the counter jumps by {start['outflow'] - end['outflow']:.6g} at the "
                              "join (the sets are not consecutive stretches of one run)")


@dataclass
class Record:
    """A run's outflow record, joined: the opening, the equilibration's end (= the first set's start),
    each set's start and the end, and the cumulative counter in between."""

    time: np.ndarray
    mass: np.ndarray
    t_open: float
    t_sets: float
    set_starts: list      # start time of each set
    t_end: float

    @property
    def equilibration_time(self) -> float:
        return self.t_sets - self.t_open


def join(equilibration: Piece, sets: list) -> Record:
    """The pieces as one series, checking that each begins where the one before ended: the same step,
    the same time and the same counter. Within a piece, time must increase."""
    if not sets:
        raise SteadinessError(f"{equilibration.source}: no sample sets to join to the equilibration")
    pieces = [equilibration, *sets]
    for p in pieces:
        if len(p.time) < 2 or not np.all(np.diff(p.time) > 0):
            raise SteadinessError(f"{p.source}: the outflow series' time does not increase from row to row")
        if not np.all(np.isfinite(p.mass)):
            raise SteadinessError(f"{p.source}: the outflow series holds a NaN or infinite counter")
    for prev, p in zip(pieces, pieces[1:]):
        check_join(prev.source, {"step": prev.step[-1], "time": prev.time[-1], "outflow": prev.mass[-1]},
                   p.source, {"step": p.step[0], "time": p.time[0], "outflow": p.mass[0]})
    time = np.concatenate([equilibration.time] + [p.time[1:] for p in sets])
    mass = np.concatenate([equilibration.mass] + [p.mass[1:] for p in sets])
    return Record(time, mass, float(equilibration.time[0]), float(equilibration.time[-1]),
                  [float(p.time[0]) for p in sets], float(sets[-1].time[-1]))


# ------------------------------------------------------------------------------------- windows

def choose_window(equilibration_time, set_length, frames_per_set, sets, min_spacing=0.05,
                  min_equil_windows=MIN_EQUIL_WINDOWS, min_windows=MIN_WINDOWS) -> float:
    """The window of window_choice, without the note of a fallback."""
    return window_choice(equilibration_time, set_length, frames_per_set, sets, min_spacing, min_equil_windows,
                         min_windows)[0]


def window_choice(equilibration_time, set_length, frames_per_set, sets, min_spacing=0.05,
                  min_equil_windows=MIN_EQUIL_WINDOWS, min_windows=MIN_WINDOWS) -> tuple:
    """(window, fallback): the window of the flow rates: set_length / m for a divisor m of the frames per set (a whole
    number of frames, so that windows tile each set), the longest with at least min_equil_windows in
    the equilibration and min_windows in the run, and not shorter than `min_spacing` (the
    equilibration's record is every 0.05 time units). Longer windows average the grain-by-grain noise
    of the counter; shorter ones resolve the transient: the rule takes the longest that still resolves
    it, from the config's layout alone (sample.frames, frame_interval, dt, equilibrate.time, sets).
    Where no window meets the constraints the rule falls back (the whole set where every divisor is
    finer than the record; the shortest window where none gives the counts), and `fallback` says which
    and why, so that the table and the log can say the transient is resolved more coarsely than the
    rule asks ("" where the rule held)."""
    if set_length <= 0 or frames_per_set < 1 or sets < 1 or equilibration_time <= 0:
        raise ValueError(f"choose_window: a set of {set_length} time units, {frames_per_set} frames, {sets} sets "
                         f"and {equilibration_time} of equilibration have no windows")
    total = equilibration_time + sets * set_length
    tiny = 1e-9
    candidates = [set_length / m for m in range(1, frames_per_set + 1) if frames_per_set % m == 0]
    allowed = [w for w in candidates if w >= min_spacing * (1 - tiny)]
    if not allowed:
        w = candidates[0]
        return w, (f"every window that tiles a set ({set_length:g} / m) is finer than the record's spacing "
                   f"{min_spacing:g}: the whole set, {w:g}")
    for w in allowed:        # longest first
        if equilibration_time / w >= min_equil_windows - tiny and total / w >= min_windows - tiny:
            return w, ""
    w = allowed[-1]
    return w, (f"no window gives {min_equil_windows} in the equilibration and {min_windows} in the run: the "
               f"shortest, {w:g} ({equilibration_time / w:.3g} and {total / w:.3g} windows)")


def windowed_rates(record: Record, window: float):
    """Window edges and the flow rate in each window, (M(t_{j+1}) - M(t_j)) / window: the edges lie on
    the sets' start t_s + j * window, back into the equilibration as far as whole windows go (a shorter
    piece right after the opening is left out of the windows, not of the cumulative curve). The counter
    between its records is linear interpolation (the edges fall on records where the layout allows).
    Returns (edges, Q, equilibration_windows)."""
    n_eq = int(math.floor(record.equilibration_time / window + 1e-6))
    n_sets = int(math.floor((record.t_end - record.t_sets) / window + 1e-6))
    if n_eq < 1 or n_sets < 2:
        raise SteadinessError(f"a window of {window:g} time units leaves {n_eq} equilibration and {n_sets} "
                              "sampled windows: too few for the transient and the steady spread")
    edges = record.t_sets + window * np.arange(-n_eq, n_sets + 1)
    edges = np.clip(edges, record.t_open, record.t_end)
    m = np.interp(edges, record.time, record.mass)
    return edges, np.diff(m) / np.diff(edges), n_eq


# ------------------------------------------------------------------------------------- the transient

def mser(y, max_fraction=MSER_MAX_FRACTION):
    """MSER truncation (White 1997): the number d of leading values to drop, 0 <= d <= max_fraction * n,
    that minimises the squared standard error of the mean of the rest, sum((y_i - mean)^2) / (n - d)^2
    over i > d; ties go to the smaller d. Returns (d, the statistic for each d); d = len(stat) - 1 is
    the search limit (at_search_limit): the transient may be longer than d there."""
    y = np.asarray(y, dtype=float)
    n = len(y)
    if n < 4 or not np.all(np.isfinite(y)):
        raise ValueError(f"MSER needs at least 4 finite values, got {n}")
    d_max = min(int(math.floor(max_fraction * n)), n - 2)
    stat = np.array([np.sum((y[d:] - y[d:].mean()) ** 2) / (n - d) ** 2 for d in range(d_max + 1)])
    tie = 1e-12 * float(np.mean(y ** 2))    # rounding of a constant series is no reason to drop windows
    best = np.flatnonzero(stat <= stat.min() + tie)
    return int(best[0]), stat


def at_search_limit(d, stat) -> bool:
    """Whether MSER's truncation d is the last point it searched: then d is a lower bound, "at
    least d windows" (the minimum may lie beyond the first half, where the rule does not look)."""
    return len(stat) > 1 and int(d) == len(stat) - 1


def cut_shift(q, n_eq, d):
    """How far the sampled windows that MSER drops (those between the sets' start and the truncation)
    lie from the windows it keeps, in standard errors of the difference (the kept windows' spread as
    sigma); NaN where MSER drops none of the sets."""
    q = np.asarray(q, dtype=float)
    if d <= n_eq:
        return math.nan
    cut, keep = q[n_eq:d], q[d:]
    diff = float(cut.mean() - keep.mean())
    s = float(np.std(keep, ddof=1)) if len(keep) > 1 else 0.0
    if s == 0.0:
        return 0.0 if diff == 0.0 else math.copysign(math.inf, diff)
    return diff / (s * math.sqrt(1.0 / len(cut) + 1.0 / len(keep)))


@dataclass
class Steadiness:
    """One run's record, its windows and its transient."""

    walls: str
    h_o_label: str
    record: Record
    window: float
    edges: np.ndarray
    Q: np.ndarray
    equilibration_windows: int
    truncation: int                  # MSER's d: windows dropped from the first
    n_sigma: float
    sources: list = field(default_factory=list)
    search_limit: int = -1           # the largest d MSER searched (-1: unknown)
    window_fallback: str = ""        # window_choice's note where its rule could not hold
    fill: int = 0                    # the fill whose chain this is (analysis/sampling.py)

    @property
    def at_search_limit(self) -> bool:
        """The truncation reached MSER's search limit: the transient lasted at least transient_time."""
        return self.search_limit > 0 and self.truncation == self.search_limit

    @property
    def transient_end(self) -> float:
        """Absolute time at which the transient ended (the first kept window's start)."""
        return float(self.edges[self.truncation])

    @property
    def transient_time(self) -> float:
        return self.transient_end - self.record.t_open

    @property
    def set_q(self) -> np.ndarray:
        return self.Q[self.equilibration_windows:]

    @property
    def Q_steady(self) -> float:
        return float(np.mean(self.set_q))

    @property
    def Q_window_sd(self) -> float:
        return float(np.std(self.set_q, ddof=1))

    @property
    def set_windows_cut(self) -> int:
        return max(0, self.truncation - self.equilibration_windows)

    @property
    def cut_shift_sigma(self) -> float:
        return cut_shift(self.Q, self.equilibration_windows, self.truncation)

    @property
    def ended_before_sets(self) -> bool:
        """False where MSER drops windows of the sets and they differ from the rest beyond n_sigma."""
        z = self.cut_shift_sigma
        return not (self.set_windows_cut > 0 and abs(z) > self.n_sigma)


def steadiness(walls, h_o_label, record: Record, window: float, n_sigma: float, sources=(),
               window_fallback="", fill=0) -> Steadiness:
    edges, q, n_eq = windowed_rates(record, window)
    d, stat = mser(q)
    return Steadiness(str(walls), str(h_o_label), record, float(window), edges, q, n_eq, d, float(n_sigma),
                      list(sources), len(stat) - 1, str(window_fallback), int(fill))


def analyse_run(walls, h_o_label, equilibrated, set_files, n_sigma, window=None, fill=0) -> Steadiness:
    """Read one chain of a run (its fill's equilibrated state and that fill's sample sets, in order),
    join them, and find its transient. The
    window (None: choose_window from the run's own layout: the same for every run of a config with a
    fixed equilibration time; with `criterion: steady_flow` each run's own equilibration sets it)."""
    eq = read_equilibration(equilibrated)
    sets = [read_set(p) for p in set_files]
    record = join(eq, sets)
    fallback = ""
    if window is None:
        set_length = sets[0].time[-1] - sets[0].time[0]
        window, fallback = window_choice(record.equilibration_time, set_length, len(sets[0].time) - 1, len(sets),
                                         min_spacing=float(np.median(np.diff(eq.time))))
    return steadiness(walls, h_o_label, record, window, n_sigma, [eq.source] + [s.source for s in sets],
                      window_fallback=fallback, fill=fill)


def table(results) -> pd.DataFrame:
    """One row per run and fill (columns: docs/tables.md, `tables/steadiness.csv`)."""
    rows = []
    for r in results:
        rec = r.record
        rows.append({
            "walls": r.walls, "h_o_label": r.h_o_label,
            "h_o": math.nan if r.h_o_label == "none" else float(r.h_o_label), "fill": r.fill,
            "t_open": rec.t_open, "equilibration_time": rec.equilibration_time, "sets": len(rec.set_starts),
            "sampled_time": rec.t_end - rec.t_sets, "window": r.window, "windows": len(r.Q),
            "equilibration_windows": r.equilibration_windows, "transient_time": r.transient_time,
            "transient_windows": r.truncation, "transient_at_search_limit": bool(r.at_search_limit),
            "set_windows_cut": r.set_windows_cut,
            "cut_shift_sigma": r.cut_shift_sigma, "transient_ended_before_sets": bool(r.ended_before_sets),
            "Q_steady": r.Q_steady, "Q_window_sd": r.Q_window_sd,
            "Q_transient_mean": float(np.mean(r.Q[:r.truncation])) if r.truncation else math.nan,
            "window_fallback": r.window_fallback,
        })
    return pd.DataFrame(rows, columns=COLUMNS)


# ------------------------------------------------------------------------------------- the report

def markdown(tab: pd.DataFrame, figure, report_dir, csv=None, n_sigma=2.0) -> str:
    """REPORT.md's section: the figure, how long the transient lasted against the equilibration, and
    every run whose transient outlasted it."""
    rel = os.path.relpath(str(figure), str(report_dir))
    eq = tab["equilibration_time"]
    eq_text = _span(eq)
    ended = tab["transient_ended_before_sets"].astype(bool)
    flagged = tab[~ended]
    loose = tab[ended & (tab["set_windows_cut"] > 0)]
    w = tab["window"]
    w_text = _span(w)
    limit = (tab["transient_at_search_limit"].astype(bool) if "transient_at_search_limit" in tab
             else pd.Series(False, index=tab.index))
    fallback = (tab["window_fallback"].fillna("").astype(str) if "window_fallback" in tab
                else pd.Series("", index=tab.index))
    at_least = lambda r: "at least " if limit.loc[r.Index] else ""  # noqa: E731
    many = "fill" in tab and tab["fill"].nunique() > 1
    lines = [
        "## Steadiness",
        "",
        f"![Steadiness: the outflow of every run from the opening through its sample sets]({rel})",
        "",
        f"Each run's cumulative outflow mass (top of each pair) and the flow rate Q in windows of {w_text} time units "
        "(bottom) from the outlet's opening through the equilibration (shaded, discarded) and every sample set "
        "(ticks at the set boundaries); the dotted line marks where the start-up transient ended (MSER, "
        "docs/statistics.md), the dashed line and band the steady Q (mean over the sets) ± "
        f"{n_sigma:g} times its window-to-window spread (also as [PDF]({rel[:-4]}.pdf)).",
        "",
        f"The start-up transient lasted {_span(tab['transient_time'])} time units after the opening (MSER on "
        f"windows of {w_text}: to within one window"
        + ("" if not limit.any() else
           "; **at least** that in " + ", ".join(f"{_chain(r, many)} ({r.transient_time:.3g})"
                                                 for r in tab[limit].itertuples())
           + ", where MSER's truncation reached its search limit, the first half of the windows: their "
           "transient's end is not resolved")
        + f"), against {eq_text} time units of equilibration discarded before the first set"
        + (": it ended before sampling in every run." if flagged.empty else
           f"; **it outlasted the equilibration in {len(flagged)} of {len(tab)} chains**: "
           + ", ".join(f"{_chain(r, many)} (transient {at_least(r)}{r.transient_time:.3g}, the first "
                       f"{r.set_windows_cut} sampled windows {r.cut_shift_sigma:+.1f} sigma off the rest)"
                       for r in flagged.itertuples())
           + ": their first sets are not in the steady state, and their means carry the transient."),
    ]
    if not loose.empty:
        lines += ["", "MSER also cut into the sets of " + ", ".join(
            f"{_chain(r, many)} ({r.set_windows_cut} window(s), {r.cut_shift_sigma:+.1f} sigma)"
            for r in loose.itertuples())
            + f", but the windows it cut agree with the rest within {n_sigma:g} standard errors: noise, not a "
            "transient (MSER over-cuts a stationary series now and then)."]
    if (fallback != "").any():
        lines += ["", "The window rule (docs/statistics.md) could not hold for " + "; ".join(
            f"{_chain(r, many)}: {fallback.loc[r.Index]}" for r in tab[fallback != ""].itertuples())
            + "."]
    if csv is not None:
        lines += ["", f"Table: `{os.path.relpath(str(csv), str(report_dir))}` (docs/tables.md)."]
    return "\n".join(lines) + "\n"


def _chain(r, many: bool) -> str:
    """A row of the table as the report names it: the run, and its fill where the table has several."""
    return f"`{r.walls}` h_o = {r.h_o_label}" + (f" fill {r.fill}" if many else "")


def _span(values) -> str:
    """'0.5' where every run has the same value, else '0.5 to 1.5' (the range over the runs)."""
    lo, hi = float(np.min(values)), float(np.max(values))
    return f"{lo:.3g}" if np.isclose(lo, hi) else f"{lo:.3g} to {hi:.3g}"


# ------------------------------------------------------------------------------------- the figure

MASS_LABEL = "cumulative\noutflow / $m$"
Q_LABEL = r"$Q\ /\ m\,\tau^{-1}$"


def plot_run(ax_m, ax_q, r: Steadiness, colour="tab:blue", title=None):
    """One run: the cumulative outflow since the opening with the steady line through the sets (top),
    Q in windows with the steady mean and its n_sigma band (bottom); the equilibration shaded, the set
    boundaries as ticks, the transient's end as a dotted line. Time from the opening."""
    from matplotlib.transforms import blended_transform_factory

    rec = r.record
    t0 = rec.t_open
    t = rec.time - t0
    m = rec.mass - rec.mass[0]
    ts, te = rec.t_sets - t0, rec.t_end - t0
    m_s = float(np.interp(rec.t_sets, rec.time, rec.mass) - rec.mass[0])
    q_s, sd = r.Q_steady, r.Q_window_sd
    t_tr = r.transient_time
    bad = not r.ended_before_sets
    mark = "tab:red" if bad else "0.15"
    for ax in (ax_m, ax_q):
        ax.axvspan(0.0, ts, color="0.88", linewidth=0, zorder=0)
        ax.axvline(t_tr, color=mark, linestyle=":", linewidth=1.5, zorder=4)
        ticks = blended_transform_factory(ax.transData, ax.transAxes)
        for s in rec.set_starts[1:] + [rec.t_end]:   # set 0 starts where the shading ends
            ax.plot([s - t0, s - t0], [0.92, 1.0], color="0.25", linewidth=0.8, transform=ticks, zorder=4,
                    clip_on=False)
        ax.set_xlim(0.0, te)
    ax_m.plot(t, m, color=colour, linewidth=1.3, zorder=3)
    line_t = np.array([max(0.0, ts - m_s / q_s) if q_s > 0 else 0.0, te])   # from where it crosses 0
    ax_m.plot(line_t, m_s + q_s * (line_t - ts), color="black", linestyle="--", linewidth=0.8, zorder=2)
    ax_m.set_ylim(min(0.0, float(m.min())), 1.08 * max(float(m.max()), 1e-12))
    share = ts / te if te > 0 else 0.0    # the label where the shading holds it (the legend names it anyway)
    if share >= 0.05:
        wide = share >= 0.22
        ax_m.text(0.5 * ts, 0.86 if wide else 0.5, "equilibration\n(discarded)" if wide else "equilibration",
                  transform=blended_transform_factory(ax_m.transData, ax_m.transAxes), rotation=0 if wide else 90,
                  ha="center", va="top" if wide else "center", fontsize=7, color="0.3", zorder=5,
                  bbox={"facecolor": "0.88", "edgecolor": "none", "pad": 0.5})
    ax_q.axhspan(q_s - r.n_sigma * sd, q_s + r.n_sigma * sd, color=colour, alpha=0.13, linewidth=0, zorder=1)
    ax_q.axhline(q_s, color="black", linestyle="--", linewidth=0.8, zorder=2)
    ax_q.stairs(r.Q, r.edges - t0, baseline=None, color=colour, linewidth=1.1, zorder=3)
    top = max(float(np.max(r.Q)), q_s + r.n_sigma * sd)
    ax_q.set_ylim(min(0.0, float(np.min(r.Q))), 1.18 * top if top > 0 else 1.0)
    ax_q.text(t_tr, 0.05, f" transient {'>= ' if r.at_search_limit else ''}{t_tr:.2g}", transform=blended_transform_factory(ax_q.transData, ax_q.transAxes),
              ha="left", va="bottom", fontsize=7, color=mark, zorder=5)
    if title is not None:
        ax_m.set_title(title + ("\ntransient outlasts equilibration" if bad else ""), fontsize=8.5,
                       color="tab:red" if bad else "black")
    ax_m.tick_params(labelbottom=False)


def _legend_handles(n_sigma):
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    return [Patch(color="0.85", label="equilibration (discarded)"),
            Line2D([], [], color="0.25", marker="|", linestyle="none", markersize=7, label="set boundaries"),
            Line2D([], [], color="0.15", linestyle=":", linewidth=1.5, label="end of the transient (MSER)"),
            Line2D([], [], color="black", linestyle="--", linewidth=0.8, label="steady: mean Q over the sets"),
            Patch(color="0.5", alpha=0.3, label=f"± {n_sigma:g} × window-to-window spread")]


def _order(results, systems):
    from . import plotstyle

    styles = plotstyle.system_styles([r.walls for r in results], systems)
    by = {}
    for r in results:
        by.setdefault((r.walls, r.fill), []).append(r)
    key = lambda r: -1.0 if r.h_o_label == "none" else float(r.h_o_label)  # noqa: E731
    return styles, {(w, f): sorted(by[(w, f)], key=key) for w in styles for f in sorted({f for v, f in by if v == w})}


def _title(r: Steadiness, label: str, fills: int) -> str:
    """The system, the placement and, where a system has several fills, the chain's fill."""
    from . import plotstyle

    return f"{label}, {plotstyle.h_o_text(_h(r))}" + (f", fill {r.fill}" if fills > 1 else "")


def overview_figure(results, systems=None, n_sigma=None, width_each=2.7, height_pair=2.9):
    """Every run's chains: rows = systems and their fills (each a pair of rows, outflow over Q), columns =
    no obstacle and the placements; one legend below."""
    import matplotlib.pyplot as plt

    from . import plotstyle

    plotstyle.apply()
    styles, by = _order(results, systems)
    ncol = max(len(v) for v in by.values())
    nrow = 2 * len(by)
    fig, axes = plt.subplots(nrow, ncol, figsize=(width_each * ncol + 0.6, height_pair * len(by)), squeeze=False,
                             sharex="col", constrained_layout=True,
                             gridspec_kw={"height_ratios": [1.15, 1.0] * len(by)})
    fills = len({r.fill for r in results})
    for i, ((walls, _), runs) in enumerate(by.items()):
        st = styles[walls]
        for j in range(ncol):
            ax_m, ax_q = axes[2 * i, j], axes[2 * i + 1, j]
            if j >= len(runs):
                ax_m.set_visible(False)
                ax_q.set_visible(False)
                continue
            r = runs[j]
            plot_run(ax_m, ax_q, r, colour=st["color"], title=_title(r, st["label"], fills))
            if j == 0:
                ax_m.set_ylabel(MASS_LABEL)
                ax_q.set_ylabel(Q_LABEL)
            if i == len(by) - 1:
                ax_q.set_xlabel(r"time since the opening / $\tau$")
    ns = n_sigma if n_sigma is not None else results[0].n_sigma
    plotstyle.legend_below(fig, _legend_handles(ns), rows=1 if ncol >= 4 else 2)
    return fig


def run_figure(r: Steadiness, systems=None, fills=1):
    """One chain alone (results/<run>/figures/steadiness/<walls>_h_o=<h>_fill=<f>.png)."""
    import matplotlib.pyplot as plt

    from . import plotstyle

    plotstyle.apply()
    st = plotstyle.system_styles([r.walls], systems)[r.walls]
    fig, (ax_m, ax_q) = plt.subplots(2, 1, figsize=(5.0, 4.2), sharex=True, constrained_layout=True,
                                     gridspec_kw={"height_ratios": [1.15, 1.0]})
    plot_run(ax_m, ax_q, r, colour=st["color"],
             title=f"{_title(r, st['label'], fills)}: transient {'at least ' if r.at_search_limit else ''}"
             f"{r.transient_time:.3g}, equilibration "
             f"{r.record.equilibration_time:.3g};\nsteady Q = {r.Q_steady:.4g}, window spread {r.Q_window_sd:.2g} "
             f"(windows of {r.window:g})")
    ax_m.set_ylabel(MASS_LABEL)
    ax_q.set_ylabel(Q_LABEL)
    ax_q.set_xlabel(r"time since the opening / $\tau$")
    plotstyle.legend_below(fig, _legend_handles(r.n_sigma), rows=2)
    return fig


def _h(r):
    return None if r.h_o_label == "none" else float(r.h_o_label)

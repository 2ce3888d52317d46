"""What accuracy costs, as a decision: for a target uncertainty on Q or v_c, the cheapest settings.

The accuracy-cost study (workflow/rules/accuracy.smk, table accuracy-cost/accuracy-cost.csv) measures,
around one reference run, each knob value's deviation from the reference and its CPU seconds. This
module turns those measurements into the answer a user needs: which settings, sampled for how long,
reach a total relative uncertainty of 10 %, 3 % or 1 % at the least CPU time.

The model (docs/performance.md, "What accuracy costs"):

- Statistical error. The reference's relative standard error sigma_ref (sem over its sets / mean) at
  its sampling time T_ref (sets x set length) falls as 1/sqrt(T): sigma(T) = sigma_ref sqrt(T_ref / T),
  the law of independent sets (T = m sets of the same length gives sigma_ref sqrt(n/m)). Every setting
  is given the reference's sigma_ref: the variants' own sems come from as few sets and would only add
  noise to the choice. T is a whole number of the setting's own sets (a run samples whole sets; a
  variant that changes dt or the frames changes the set length: the k_n variant, whose dt is scaled,
  has sets of its own length), rounded up, and never below MIN_SETS (2) of them, the fewest that give
  an error bar.
- Bias. A knob value's bias is bounded by |deviation| + n_sigma x its combined standard error
  (n_sigma = claims.n_sigma, 2: the bound a bias stays under at about 98 % one-sided for a normal
  error, the same n_sigma by which the claims call a difference resolved; + 1 error would be an 84 %
  bound, weaker than the claims' standard), whether or not the deviation is resolved (conservative:
  a bias the runs cannot rule out is counted, and the rule does not jump at the n-sigma threshold). The reference has none by definition: the study measures
  departures from it, not its distance from the exact solution. A value without an error (one set)
  has an unknown bias: it is unusable.
- Combinations. A setting is one value per knob (the reference's value or one of the study's); the
  combinations are not simulated, so their bias bounds are added linearly (a conservative bound: the
  biases may share a sign) and their costs multiply: the fill, the equilibrate and the sampling CPU
  seconds per unit time of the reference, each times every relaxed value's measured ratio to the
  reference (a value that halves the time step doubles every stage; a lower fill shortens the fill
  and cheapens each step).
- Cost. CPU seconds = fill + equilibrate (the fixed part) + rate x T, rate = the sampling's CPU
  seconds per time unit of the setting. A reference fill or equilibrate of 0 CPU seconds is refused:
  no ratio to it can be measured, and guessing 1 would misprice every variant.
- Total error = sqrt(bias^2 + sigma(T)^2). For a target e, a setting is usable where its bias < e;
  then T = T_ref sigma_ref^2 / (e^2 - bias^2), up to whole sets (at least the floor), and the cheapest usable setting
  wins (ties: the fewer relaxed knobs). For both quantities at once, T is the larger of the two and a
  setting must be usable for both.

Snakemake's `benchmark:` files are the CPU seconds (analysis.costs.job_cpu_seconds corrects their last-poll
undercount).
"""
from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

QUANTITIES = ("Q", "v_c")
BOTH = "Q and v_c"
# the knobs whose CPU seconds come from their own simulations; the others re-analyse the reference's
# frames and change no CPU time at a given sampling time
SIMULATED_KNOBS = ("dt", "k_n", "fill")


@dataclass(frozen=True)
class KnobNames:
    """What a knob is called: in a combination of settings (the decision's table and figure), in the
    accuracy-cost figure's legend, and in the report's table."""
    short: str
    legend: str
    text: str


KNOBS = {
    "dt": KnobNames("dt", "time step dt", "time step dt"),
    "k_n": KnobNames("k_n (dt scaled)", "stiffness k_n (dt scaled)",
                     "stiffness k_n (dt scaled to keep the collision resolved)"),
    "fill": KnobNames("fill", "fill height", "fill (fraction of the grains)"),
    "frames": KnobNames("frames per set", "frames per set", "frames per set (fraction used)"),
    "interval": KnobNames("frame interval", "frame interval", "frame interval (every m-th frame)"),
    "w": KnobNames("w", "coarse-graining width w", "coarse-graining width w"),
}


def knob_name(knob: str, form: str = "short") -> str:
    """KNOBS[knob].<form> (short, legend or text); an unknown knob by its own name."""
    return getattr(KNOBS[knob], form) if knob in KNOBS else knob
COST_COLUMNS = ("fill_cpu_s", "equilibrate_cpu_s", "sample_cpu_s", "sampled_time")
DECISION_COLUMNS = ["target", "quantity", "feasible", "settings", "sampled_time", "sets", "set_length", "cpu_s",
                    "fixed_cpu_s", "sampling_cpu_s", "total_error", "bias", "stat_error",
                    "reference_cpu_s", "unusable", "why"]

# the shortest sampling the decision considers, in sets of the setting's own length
MIN_SETS = 2


# -- the CPU seconds of a job: analysis/costs.py (docs/performance.md, "CPU seconds of a job")
from .costs import benchmark_cpu_seconds, job_cpu_seconds, last_poll_time  # noqa: E402,F401


# -- the error model ------------------------------------------------------------------------------

def statistical_error(sigma_ref: float, t_ref: float, t) -> np.ndarray | float:
    """sigma_ref sqrt(t_ref / t): the relative sem after sampling time t (independent sets)."""
    if not (np.isfinite(sigma_ref) and sigma_ref >= 0 and np.isfinite(t_ref) and t_ref > 0):
        raise ValueError(f"statistical error: sigma_ref = {sigma_ref!r} at T_ref = {t_ref!r} is not a "
                         "measured error (a finite sem >= 0 at a sampling time > 0)")
    t = np.asarray(t, dtype=float)
    if (t <= 0).any():
        raise ValueError("statistical error: the sampling time must be > 0")
    out = sigma_ref * np.sqrt(t_ref / t)
    return float(out) if out.ndim == 0 else out


def total_error(bias: float, sigma_ref: float, t_ref: float, t):
    """sqrt(bias^2 + sigma(t)^2): a bias bound and the statistical error, independent."""
    return np.hypot(bias, statistical_error(sigma_ref, t_ref, t))


def required_time(target: float, bias: float, sigma_ref: float, t_ref: float, t_min: float = 0.0) -> float:
    """The sampling time at which the total error reaches `target` (at least t_min); inf where the
    bias alone is at or above it."""
    if not (np.isfinite(target) and target > 0):
        raise ValueError(f"target uncertainty {target!r}: must be a number > 0")
    statistical_error(sigma_ref, t_ref, 1.0)   # checks sigma_ref and t_ref
    if not np.isfinite(bias) or bias >= target:
        return math.inf
    room = target ** 2 - bias ** 2
    return max(t_ref * sigma_ref ** 2 / room, float(t_min))


def bias_bound(deviation: float, error: float, n_sigma: float) -> float:
    """|deviation| + n_sigma x its standard error: the bias a measured deviation cannot rule out at
    the claims' n_sigma (inf where the deviation has no error)."""
    if not (np.isfinite(n_sigma) and n_sigma > 0):
        raise ValueError(f"bias bound: n_sigma = {n_sigma!r} must be a number > 0 (claims.n_sigma)")
    if not (np.isfinite(deviation) and np.isfinite(error) and error >= 0):
        return math.inf
    return abs(float(deviation)) + float(n_sigma) * float(error)


def paired_relative_error(values, reference_values) -> float:
    """The standard error of a deviation measured on the reference's own sets (an analysis knob: other
    frames or another width, the same grains): the sem of the per-set differences over the
    reference's mean. Adding the two sems in quadrature would treat them as independent, which they
    are not (identical per-set values give 0, not sqrt(2) sem)."""
    a, b = np.asarray(values, dtype=float), np.asarray(reference_values, dtype=float)
    if a.shape != b.shape or a.ndim != 1:
        raise ValueError(f"paired error: {a.shape} values against {b.shape} reference values (one per set)")
    ok = np.isfinite(a) & np.isfinite(b)
    if ok.sum() < 2 or not np.isfinite(b[ok].mean()) or b[ok].mean() == 0:
        return math.nan
    d = a[ok] - b[ok]
    return float(d.std(ddof=1) / math.sqrt(len(d)) / abs(b[ok].mean()))


# -- reference, knob values, settings -------------------------------------------------------------

@dataclass(frozen=True)
class Reference:
    """The reference run: its relative sems (by quantity) at sampling time t_ref, its set length,
    and the CPU seconds of its fill, equilibrate and sampling."""
    sigma: dict
    t_ref: float
    set_length: float
    fill_s: float
    equilibrate_s: float
    sample_s: float

    def __post_init__(self):
        for name in ("t_ref", "set_length", "fill_s", "equilibrate_s", "sample_s"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v >= 0) or (name in ("t_ref", "set_length", "sample_s") and v <= 0):
                raise ValueError(f"reference: {name} = {v!r} is not a measured, positive value")
        for q, s in self.sigma.items():
            if not (np.isfinite(s) and s > 0):
                raise ValueError(f"reference: the relative sem of {q} is {s!r}; the decision needs the "
                                 "reference's error from at least two sets")

    @property
    def rate(self) -> float:
        """CPU seconds per time unit of sampling."""
        return self.sample_s / self.t_ref


@dataclass(frozen=True)
class KnobValue:
    """One value of one knob: its bias bound per quantity and its cost relative to the reference."""
    knob: str
    value: str
    bias: dict
    fill_factor: float = 1.0
    equilibrate_factor: float = 1.0
    rate_factor: float = 1.0
    sampled_time: float = math.nan   # of the study's run of this value (the figure marks it)
    set_length_factor: float = 1.0    # its set length over the reference's (dt and frames change it)

    @property
    def name(self) -> str:
        return f"{self.knob}={value_text(self.value)}"


@dataclass(frozen=True)
class Setting:
    """A combination of relaxed knob values (none: the reference's settings)."""
    values: tuple = field(default_factory=tuple)

    @property
    def name(self) -> str:
        return " + ".join(v.name for v in self.values) or "reference"

    def bias(self, quantity) -> float:
        return float(sum(v.bias.get(quantity, math.inf) for v in self.values))

    def fixed_s(self, ref: Reference) -> float:
        fill = ref.fill_s * math.prod(v.fill_factor for v in self.values)
        return fill + ref.equilibrate_s * math.prod(v.equilibrate_factor for v in self.values)

    def rate(self, ref: Reference) -> float:
        return ref.rate * math.prod(v.rate_factor for v in self.values)

    def set_length(self, ref: Reference) -> float:
        """The length of this setting's own sets: the reference's times each relaxed value's ratio."""
        return ref.set_length * math.prod(v.set_length_factor for v in self.values)

    def cpu_s(self, ref: Reference, t):
        """CPU seconds of a run sampled for t (a number or an array)."""
        return self.fixed_s(ref) + self.rate(ref) * t


def value_text(v) -> str:
    try:
        return f"{float(v):g}"
    except (TypeError, ValueError):
        return str(v)


def settings(options) -> list[Setting]:
    """Every combination of one value per knob (the reference's value included), the reference first."""
    by_knob = {}
    for o in options:
        by_knob.setdefault(o.knob, []).append(o)
    out = []
    for combo in itertools.product(*([None] + vals for vals in by_knob.values())):
        out.append(Setting(tuple(v for v in combo if v is not None)))
    return out


# -- the decision ---------------------------------------------------------------------------------

def whole_sets(t: float, set_length: float, min_sets: float = MIN_SETS) -> int:
    """The sets a sampling time t needs: t / set_length rounded up (a run samples whole sets; a
    rounding error of 1e-9 sets is not a set more), at least min_sets."""
    if not (np.isfinite(set_length) and set_length > 0):
        raise ValueError(f"whole sets: a set length of {set_length!r} is not a length > 0")
    return max(int(math.ceil(float(t) / set_length - 1e-9)), int(math.ceil(min_sets)))


def _choice(ref: Reference, setting: Setting, target: float, quantities, min_sets: float):
    """(T, cpu, the quantity that sets T, sets) for one setting, or None where a bias reaches the
    target; T is a whole number of the setting's own sets, at least min_sets."""
    times = {q: required_time(target, setting.bias(q), ref.sigma[q], ref.t_ref) for q in quantities}
    if not all(np.isfinite(t) for t in times.values()):
        return None
    binding = max(times, key=times.get)
    length = setting.set_length(ref)
    n = whole_sets(times[binding], length, min_sets)
    t = n * length
    return t, setting.cpu_s(ref, t), binding, n


def _ruled_out(option: KnobValue, quantities, target: float) -> str:
    """'dt=0.0002 (Q bias <= 8.4 %)': a knob value whose bias bound alone reaches the target."""
    why = [f"{q} bias <= {100 * option.bias.get(q, math.inf):.3g} %" for q in quantities
           if not option.bias.get(q, math.inf) < target]
    return f"{option.name} ({', '.join(why)})"


def decide(ref: Reference, options, targets, quantities=(("Q",), ("v_c",), QUANTITIES), min_sets: float = MIN_SETS):
    """One row per target and quantity (DECISION_COLUMNS): the cheapest setting that reaches the
    target, its sampling time, CPU seconds and errors; the knob values the target rules out."""
    targets = [float(t) for t in targets]
    if not targets:
        raise ValueError("accuracy_cost.targets: no target uncertainty given")
    for t in targets:
        if not (np.isfinite(t) and 0 < t < 1):
            raise ValueError(f"accuracy_cost.targets: {t!r} is not a relative uncertainty in (0, 1)")
    options = list(options)
    for qs in quantities:
        for q in qs:
            if q not in ref.sigma:
                raise ValueError(f"decision for {q}: the reference has no error for it")
    candidates = settings(options)
    rows = []
    for target in targets:
        for qs in quantities:
            label = qs[0] if len(qs) == 1 else BOTH if tuple(qs) == QUANTITIES else " and ".join(qs)
            unusable = [_ruled_out(o, qs, target) for o in options
                        if not all(o.bias.get(q, math.inf) < target for q in qs)]
            best = None
            for s in candidates:
                c = _choice(ref, s, target, qs, min_sets)
                if c is not None and (best is None or (c[1], len(s.values)) < (best[1][1], len(best[0].values))):
                    best = (s, c)
            ref_choice = _choice(ref, Setting(), target, qs, min_sets)
            row = {"target": target, "quantity": label, "unusable": "; ".join(unusable),
                   "reference_cpu_s": ref_choice[1] if ref_choice else math.nan}
            if best is None:
                rows.append({**row, "feasible": False, "settings": "",
                             "why": f"every setting's bias bound reaches {100 * target:g} %"})
                continue
            s, (t, cpu, binding, n) = best
            bias = s.bias(binding)
            stat = statistical_error(ref.sigma[binding], ref.t_ref, t)
            rows.append({**row, "feasible": True, "settings": s.name, "sampled_time": t,
                         "sets": n, "set_length": s.set_length(ref), "cpu_s": cpu, "fixed_cpu_s": s.fixed_s(ref),
                         "sampling_cpu_s": s.rate(ref) * t, "total_error": math.hypot(bias, stat),
                         "bias": bias, "stat_error": stat, "why": ""})
    return pd.DataFrame(rows, columns=DECISION_COLUMNS)


# -- from the study's table -----------------------------------------------------------------------

def _required_columns():
    cols = ["knob", "value", "n_sets", *COST_COLUMNS]
    for q in QUANTITIES:
        cols += [q, f"{q}_sem", f"{q}_rel_dev", f"{q}_rel_dev_err"]
    return cols


def reference_and_options(table: pd.DataFrame, quantities=QUANTITIES, *, n_sigma: float):
    """The Reference and the KnobValues of accuracy-cost.csv (one row per setting, `reference` first
    or anywhere), each value's bias bounded at n_sigma (claims.n_sigma) errors and its set length its
    own (sampled_time / n_sets); a clear error where the table is empty, lacks a column, or a row's
    CPU seconds are not a measurement (0 included: a ratio to it would be a guess)."""
    if table is None or len(table) == 0:
        raise ValueError("accuracy-cost table: empty (no reference, no knob values)")
    missing = [c for c in _required_columns() if c not in table.columns]
    if missing:
        raise ValueError(f"accuracy-cost table: missing column(s) {', '.join(missing)}")
    refs = table[table["knob"] == "reference"]
    if len(refs) != 1:
        raise ValueError(f"accuracy-cost table: {len(refs)} reference rows (knob = reference); one is needed")
    r = refs.iloc[0]
    num = lambda row, c: float(pd.to_numeric(row[c], errors="coerce"))  # noqa: E731
    n_sets = num(r, "n_sets")
    if not (np.isfinite(n_sets) and n_sets >= 1):
        raise ValueError(f"accuracy-cost table: the reference's n_sets is {r['n_sets']!r}")
    sigma = {}
    for q in quantities:
        m, e = num(r, q), num(r, f"{q}_sem")
        sigma[q] = abs(e / m) if np.isfinite(m) and m != 0 else math.nan
    ref = Reference(sigma=sigma, t_ref=num(r, "sampled_time"), set_length=num(r, "sampled_time") / n_sets,
                    fill_s=num(r, "fill_cpu_s"), equilibrate_s=num(r, "equilibrate_cpu_s"),
                    sample_s=num(r, "sample_cpu_s"))
    for name, v in (("fill_cpu_s", ref.fill_s), ("equilibrate_cpu_s", ref.equilibrate_s)):
        if not v > 0:
            raise ValueError(f"accuracy-cost table: the reference's {name} is {v!r}: every variant's cost is a "
                             "ratio to it, and a job takes some CPU time (its benchmark file is missing or "
                             "broken); redo the reference's job rather than guess a factor")
    options = []
    for _, row in table[table["knob"] != "reference"].iterrows():
        t = num(row, "sampled_time")
        cost = [num(row, c) for c in ("fill_cpu_s", "equilibrate_cpu_s", "sample_cpu_s")]
        sets = num(row, "n_sets")
        if not (np.isfinite(t) and t > 0 and all(np.isfinite(c) and c > 0 for c in cost)
                and np.isfinite(sets) and sets >= 1):
            raise ValueError(f"accuracy-cost table: {row['knob']}={row['value']}: its CPU seconds, sampling "
                             f"time or sets are not measured "
                             f"({dict(zip(COST_COLUMNS + ('n_sets',), cost + [t, sets]))})")
        options.append(KnobValue(
            knob=str(row["knob"]), value=str(row["value"]),
            bias={q: bias_bound(num(row, f"{q}_rel_dev"), num(row, f"{q}_rel_dev_err"), n_sigma)
                  for q in quantities},
            fill_factor=cost[0] / ref.fill_s, equilibrate_factor=cost[1] / ref.equilibrate_s,
            rate_factor=(cost[2] / t) / ref.rate, sampled_time=t, set_length_factor=(t / sets) / ref.set_length))
    return ref, options


def error_curve(ref: Reference, setting: Setting, quantity: str, times):
    """(CPU seconds, total error) of a setting as its sampling time grows through `times`."""
    times = np.asarray(times, dtype=float)
    return setting.cpu_s(ref, times), total_error(setting.bias(quantity), ref.sigma[quantity], ref.t_ref, times)


# -- the report's table ---------------------------------------------------------------------------

DECISION_HEADER = ["target", "quantity", "cheapest settings", "T (whole sets x the settings' own set length)", "CPU s", "total error (bias, stat.)",
                   "CPU s at the reference settings", "ruled out (bias bound >= target)"]


def decision_rows(decision: pd.DataFrame) -> list[list[str]]:
    """The decision table's rows as text, for REPORT.md (DECISION_HEADER); the knob values ruled out
    by name (their bounds are in the CSV)."""
    rows = []
    for r in decision.itertuples():
        head = [f"{100 * r.target:g} %", r.quantity]
        ruled_out = ", ".join(u.split(" (")[0] for u in str(r.unusable or "").split("; ") if u)
        if not r.feasible:
            rows.append(head + [f"none: {r.why}", "", "", "", "", ruled_out])
            continue
        rows.append(head + [r.settings, f"{r.sampled_time:.3g} ({int(r.sets)} x {r.set_length:.3g})", f"{r.cpu_s:.3g}",
                            f"{100 * r.total_error:.2g} % ({100 * r.bias:.2g} %, {100 * r.stat_error:.2g} %)",
                            f"{r.reference_cpu_s:.3g}", ruled_out])
    return rows


def advice(decision: pd.DataFrame) -> str:
    """One sentence: what to run for each target on both Q and v_c (else on each), and what it costs."""
    rows = decision[decision["quantity"] == BOTH]
    if rows.empty:
        rows = decision
    parts = []
    for r in rows.itertuples():
        what = f"{100 * r.target:g} % on {r.quantity}"
        if not r.feasible:
            parts.append(f"{what}: no setting reaches it ({r.why})")
            continue
        saving = "" if r.settings == "reference" else f", {r.cpu_s / r.reference_cpu_s:.2g}x the reference settings' cost"
        parts.append(f"{what}: {r.settings} sampled for T = {r.sampled_time:.3g} ({int(r.sets)} sets of "
                     f"{r.set_length:.3g}, the settings' own), {r.cpu_s:.3g} CPU s{saving}")
    return ("Advice: for " + "; for ".join(parts) + " (a setting ruled out for a target cannot reach it at any "
            "sampling time; these numbers are as good as the reference's error bars, which bound every bias).")


# -- the figure -----------------------------------------------------------------------------------

QUANTITY_LABELS = {"Q": "flow rate $Q$", "v_c": "exit velocity $v_c$"}
TARGET_MARKERS = ("*", "P", "X", "D", "h", "p")


def setting_label(setting: Setting) -> str:
    if not setting.values:
        return "reference settings"
    return " + ".join(f"{knob_name(v.knob)} = {value_text(v.value)}" for v in setting.values)


def figure_families(options, decision: pd.DataFrame) -> list[Setting]:
    """The curves of the figure: the reference settings, each simulated knob value alone (the analysis
    knobs change no CPU time at a given T: their curves would lie above the reference's), and every
    combination the decision chose that is not among them."""
    families = [Setting()] + [Setting((o,)) for o in options if o.knob in SIMULATED_KNOBS]
    names = {s.name for s in families}
    by_name = {s.name: s for s in settings(options)}
    for name in decision.loc[decision["feasible"].astype(bool), "settings"]:
        if name not in names and name in by_name:
            families.append(by_name[name])
            names.add(name)
    return families


def plot_decision(ref: Reference, options, decision: pd.DataFrame, paths, dpi=200, title=None):
    """Total error against CPU seconds (log-log), one panel per quantity: one curve per setting family
    as its sampling time grows (a dot at the sampling time and CPU seconds of its run in the study),
    the targets as horizontal
    lines, and the cheapest setting for each target marked."""
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D

    from . import plotstyle

    fig, axes = plotstyle.panels(len(QUANTITIES), width_each=4.2, height=3.4)
    colours = [c for c in plt.rcParams["axes.prop_cycle"].by_key()["color"]]
    families = figure_families(options, decision)
    targets = sorted(set(decision["target"]), reverse=True)
    t_min = MIN_SETS * ref.set_length
    t_hi = max([10 * ref.t_ref, 2 * t_min] + [3 * t for t in decision["sampled_time"] if np.isfinite(t)])
    times = np.geomspace(t_min, t_hi, 300)
    handles = []
    for j, s in enumerate(families):
        style = {"color": "black", "linewidth": 1.8} if not s.values else \
            {"color": colours[(j - 1) % len(colours)], "linestyle": "-" if len(s.values) == 1 else "--"}
        handles.append(Line2D([], [], label=setting_label(s), **style))
        for ax, q in zip(axes, QUANTITIES):
            cpu, err = error_curve(ref, s, q, times)
            if not np.isfinite(err).all():
                continue
            ax.plot(cpu, 100 * err, **style)
            t_run = ref.t_ref if not s.values else s.values[0].sampled_time if len(s.values) == 1 else math.nan
            if not np.isfinite(t_run):
                continue
            c0, e0 = error_curve(ref, s, q, [t_run])
            ax.plot(c0, 100 * e0, linestyle="none", marker="o", markersize=4, color=style["color"])
    for ax, (q, label) in zip(axes, QUANTITY_LABELS.items()):
        rows = decision[decision["quantity"] == q]
        for i, target in enumerate(targets):
            ax.axhline(100 * target, color="0.45", linestyle=":", linewidth=1.0)
            r = rows[rows["target"] == target]
            if len(r) and bool(r["feasible"].iloc[0]):
                ax.plot([r["cpu_s"].iloc[0]], [100 * r["total_error"].iloc[0]], linestyle="none",
                        marker=TARGET_MARKERS[i % len(TARGET_MARKERS)], markersize=10, markerfacecolor="gold",
                        markeredgecolor="black", zorder=5)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("CPU seconds")
        ax.set_title(label)
    axes[0].set_ylabel("total relative error (%)")
    handles.append(Line2D([], [], linestyle="none", marker="o", markersize=4, color="0.3",
                          label="the study's runs (their sampling time and CPU seconds)"))
    for i, target in enumerate(targets):
        handles.append(Line2D([], [], linestyle=":", color="0.45", marker=TARGET_MARKERS[i % len(TARGET_MARKERS)],
                              markersize=8, markerfacecolor="gold", markeredgecolor="black",
                              label=f"target {100 * target:g} % and its cheapest settings"))
    plotstyle.legend_below(fig, handles, rows=-(-len(handles) // 2))
    if title:
        fig.suptitle(title)
    plotstyle.save(fig, paths, dpi)

"""What accuracy costs, measured (rule accuracy_cost, workflow/rules/accuracy.smk): error against CPU time.

For every setting: Q, v_c, phi_c (mean and sem over the sets), their relative deviation from the
reference with its combined error, its sampling time (the sets' summed duration) and the CPU seconds
the setting costs, split into its fill, its equilibrate and its sampling: each job is one solver call
(one job per sample set; no shell loop hides an ended child's CPU time), and its CPU seconds are the
cpu_time of its benchmark: file, corrected for Snakemake's last-poll undercount
(analysis.accuracy.job_cpu_seconds). The log also gives the sampling's cost estimated from the
setting's own equilibrate CPU seconds per step scaled by the reference's ratio of sampling to
equilibrate cost per step, as a cross-check, and the benchmark files' uncorrected sums. For the
analysis knobs: the reference's fill and equilibrate plus the share of its sampling time they use.
One CSV (`table`), one figure (`plot_accuracy_cost`); the decision (rule accuracy_decision,
analysis/accuracy.py) reads the CSV.
"""
import math
import os

import numpy as np
import pandas as pd

from analysis.accuracy import benchmark_cpu_seconds, knob_name, paired_relative_error
from analysis.coarse import Kernel, bin_centres, check_support, exit_profile
from analysis.h5md import SampleSet, read_state_info
from analysis.stats import mean_sem

QUANTITIES = ("Q", "v_c", "phi_c")


def raw_cpu_seconds(paths):
    """The benchmark files' cpu_time as written (for the log's comparison)."""
    return sum(float(pd.read_csv(p, sep="\t")["cpu_time"].iloc[-1]) for p in paths)


class Subset:
    """A view of a sample set: frames kept by a boolean mask over frame indices."""

    def __init__(self, path, keep=None):
        self.s = SampleSet(path)
        n = self.s.frames
        self.keep = np.ones(n, bool) if keep is None else keep(np.arange(n), n)

    def quantities(self, w, cg):
        """Q, v_c, phi_c and the sampled duration of the kept frames, coarse-grained at width w."""
        s, p = self.s, self.s.parameters
        kernel = Kernel(cg["kernel"], float(w), float(cg.get("gaussian_cutoff", 3.0)))
        spacing = float(cg["spacing"]) if math.isclose(float(w), float(cg["width"])) else float(w)
        centres = bin_centres(float(p["aperture"]), spacing, float(cg["x_range"]))
        check_support(kernel, centres, p)

        chunks = []
        for ch in s.exit_chunks(chunk_frames=max(1, s.frames)):   # one chunk: all frames of the set
            k = self.keep[ch.frame]
            ch.frames = int(self.keep.sum())
            ch.position, ch.velocity, ch.diameter = ch.position[k], ch.velocity[k], ch.diameter[k]
            chunks.append(ch)
        prof = exit_profile(chunks, centres, kernel, float(p["thickness"]), s.density)
        ic = prof.centre_index()
        last = np.nonzero(self.keep)[0][-1]
        om = s.observables["outflow_mass"]
        duration = s.times[last] - s.start_time
        q = (om[last] - s.start_outflow_mass) / duration
        return float(q), float(prof.v_y[ic]), float(prof.phi[ic]), float(duration)


def summarise(paths, w, cg, keep=None):
    """Mean and sem of Q, v_c, phi_c over the sets that have all three (a set without a grain in the
    central bin has no v_c: it is left out of every mean, and n_sets counts the sets they are over, as
    in runs.csv); the summed sampled time of those sets; the per-set values."""
    vals = np.array([Subset(p, keep).quantities(w, cg) for p in paths])
    complete = np.all(np.isfinite(vals[:, :len(QUANTITIES)]), axis=1)
    out = {}
    for j, name in enumerate(QUANTITIES):
        m, e, n = mean_sem(vals[complete, j])
        out[name], out[f"{name}_sem"] = m, e
    out["n_sets"] = int(complete.sum())
    out["sampled_time"] = float(vals[complete, 3].sum())   # the time those means sample (set_length = it / n_sets)
    out["per_set"] = vals   # popped before the table: the analysis knobs pair them with the reference's
    return out


def sampling_steps(sets):
    return sum(s.end_step - s.start_step for s in map(SampleSet, sets))


def analysis_keeps(acc):
    """(knob, value, frame mask) of the analysis knobs frames and interval (w re-reads every frame)."""
    for f in acc["frames"]:
        f = float(f)
        yield "frames", repr(f), (lambda i, n, f=f: i < max(1, int(round(f * n))))
    for m in acc["interval"]:
        m = int(m)
        yield "interval", repr(m), (lambda i, n, m=m: (i + 1) % m == 0)


def table(ref_sets, ref_states, ref_bench, variants, variant_paths, acc, cg, threads, log):
    """The accuracy-cost table: the reference, each simulated variant (knob, value) and each analysis
    knob, with its CPU seconds (fill, equilibrate, sampling) and its deviation from the reference.
    ref_bench: the reference's fill, equilibrate and per-set benchmark files; variant_paths(knob, value):
    its (sets, fill benchmark, equilibrate benchmark, fill state, equilibrate state, per-set benchmarks)."""
    def cpu_seconds(paths):
        """CPU seconds of these jobs (their benchmark files, corrected for the last poll's undercount)."""
        return benchmark_cpu_seconds(paths, int(threads))

    def eq_rate(eq_bench, fill_state, eq_state):
        """CPU seconds per step of an equilibrate job."""
        return cpu_seconds([eq_bench]) / (read_state_info(eq_state)["step"] - read_state_info(fill_state)["step"])

    # the reference: everything measured; its sampling calibrates the price of the others'
    ref_rate = eq_rate(ref_bench[1], *ref_states)
    ref_fill, ref_eq = cpu_seconds(ref_bench[:1]), cpu_seconds(ref_bench[1:2])
    ref_sample = cpu_seconds(ref_bench[2:])
    ref_cpu = ref_fill + ref_eq + ref_sample
    calibration = ref_sample / (ref_rate * sampling_steps(ref_sets))
    print(f"reference: sampling costs {calibration:.3f} of the equilibrate's CPU seconds per step "
          f"({ref_sample:.1f} CPU s measured in its per-set benchmark files, "
          f"{raw_cpu_seconds(ref_bench[2:]):.1f} as written before the last-poll correction)", file=log)

    def priced(sets, fill_bench, eq_bench, fill_state, eq_state, sample_bench):
        """CPU seconds of the fill, the equilibrate and the sample sets (benchmark files); the log compares
        the sampling with its estimate at the reference's calibration."""
        sample_cpu = cpu_seconds(sample_bench)
        estimate = calibration * eq_rate(eq_bench, fill_state, eq_state) * sampling_steps(sets)
        print(f"{os.path.dirname(sets[0])}: sampling {sample_cpu:.1f} CPU s measured "
              f"({raw_cpu_seconds(sample_bench):.1f} uncorrected), {estimate:.1f} estimated", file=log)
        return {"fill_cpu_s": cpu_seconds([fill_bench]), "equilibrate_cpu_s": cpu_seconds([eq_bench]),
                "sample_cpu_s": sample_cpu}

    w_ref = float(cg["width"])
    ref = summarise(ref_sets, w_ref, cg)
    ref_per_set = ref.pop("per_set")

    def analysed(summary):
        """An analysis of the reference's sets: the error of its deviation from the per-set paired
        differences (the same sets: the two sems are not independent); its cost, the reference's fill and
        equilibrate and the share of its sampling that the analysis's frames span."""
        share = summary["sampled_time"] / ref["sampled_time"]
        per_set = summary.pop("per_set")
        paired = {f"{q}_rel_dev_err": paired_relative_error(per_set[:, j], ref_per_set[:, j])
                  for j, q in enumerate(QUANTITIES)}
        return {"fill_cpu_s": ref_fill, "equilibrate_cpu_s": ref_eq, "sample_cpu_s": share * ref_sample,
                **summary, **paired}

    rows = [{"knob": "reference", "value": "", "fill_cpu_s": ref_fill, "equilibrate_cpu_s": ref_eq,
             "sample_cpu_s": ref_sample, **ref}]
    for knob, value in variants:
        paths = variant_paths(knob, value)
        summary = summarise(paths[0], w_ref, cg)
        summary.pop("per_set")
        rows.append({"knob": knob, "value": value, **priced(*paths), **summary})
    for knob, value, keep in analysis_keeps(acc):
        rows.append({"knob": knob, "value": value, **analysed(summarise(ref_sets, w_ref, cg, keep))})
    for w in acc["w"]:
        rows.append({"knob": "w", "value": repr(float(w)), **analysed(summarise(ref_sets, float(w), cg))})

    df = pd.DataFrame(rows)
    df.insert(2, "cpu_s", df["fill_cpu_s"] + df["equilibrate_cpu_s"] + df["sample_cpu_s"])
    for q in QUANTITIES:
        df[f"{q}_rel_dev"] = df[q] / ref[q] - 1.0
        independent = np.sqrt((df[f"{q}_sem"] / ref[q]) ** 2 + (ref[f"{q}_sem"] / ref[q]) ** 2 * (df["knob"] != "reference"))
        df[f"{q}_rel_dev_err"] = df[f"{q}_rel_dev_err"].fillna(independent) if f"{q}_rel_dev_err" in df else independent
    df["cpu_rel"] = df["cpu_s"] / ref_cpu
    return df, ref_cpu


QUANTITY_LABELS = {"Q": "flow rate $Q$", "v_c": "exit velocity $v_c$", "phi_c": r"exit solid fraction $\phi_c$"}


def _value_text(v):
    try:
        return f"{float(v):g}"
    except (TypeError, ValueError):
        return str(v)


def plot_accuracy_cost(df, ref_cpu, reference, paths, dpi, systems=None):
    """Deviation of Q, v_c, phi_c from the reference (%) against CPU seconds, one curve per knob
    (reference to its values), in the shared figure style; the x axis is logarithmic only where the
    CPU seconds span more than a decade, the legend sits below the panels."""
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D

    from analysis import plotstyle

    fig, axes = plotstyle.panels(3, width_each=3.6, height=3.2)
    knobs = [k for k in dict.fromkeys(df.loc[df.knob != "reference", "knob"])]
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    markers = ("o", "s", "^", "D", "v", "P", "<", ">")
    scale = plotstyle.data_scale(df["cpu_s"])
    ref_rows = df[df.knob == "reference"]
    handles = []
    for j, knob in enumerate(knobs):
        g = df[df.knob == knob]
        values = ", ".join(_value_text(v) for v in g["value"])
        style = {"color": colours[j % len(colours)], "marker": markers[j % len(markers)]}
        handles.append(Line2D([], [], label=f"{knob_name(knob, 'legend')}: {values}", **style))
        for ax, q in zip(axes, QUANTITY_LABELS):
            c = pd.concat([g, ref_rows]).sort_values("cpu_s")
            plotstyle.errorbar(ax, c["cpu_s"], 100 * c[f"{q}_rel_dev"], 100 * c[f"{q}_rel_dev_err"], **style)
    for ax, (q, label) in zip(axes, QUANTITY_LABELS.items()):
        ax.axhline(0, color="black", linewidth=0.6)
        ax.plot([ref_cpu], [0], linestyle="none", marker="*", color="black", markersize=11, zorder=5)
        ax.set_xscale(scale)
        ax.set_xlabel("CPU seconds")
        ax.set_title(label)
    axes[0].set_ylabel("deviation from the reference (%)")
    handles.append(Line2D([], [], linestyle="none", marker="*", color="black", markersize=9,
                          label=f"reference ({ref_cpu:.3g} CPU s)"))
    plotstyle.legend_below(fig, handles, rows=-(-len(handles) // 3))
    walls = plotstyle.system_label(str(reference["system"]), systems)
    h_o = reference["h_o"]
    where = "no obstacle" if h_o is None or str(h_o) == "none" else f"$h_o = {float(h_o):g}\\,d$"
    fig.suptitle(f"What accuracy costs: each setting against the reference ({walls}, {where})")
    plotstyle.save(fig, paths, dpi)



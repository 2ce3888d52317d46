"""Cost as the work grows (issue 19, item 5): the table bench/scaling.sh writes, read and drawn.

    /usr/bin/python3 -m analysis.scaling TABLE.csv FIGURE.png

TABLE.csv has one row per measurement: grains, threads, ns_per_particle_step, bytes_per_grain (the
best of the repeats is kept per grains and threads). The figure: ns per particle-step and memory per
grain against the grain count, one line per thread count, log-scaled grain axis.
"""
from __future__ import annotations

import sys

import pandas as pd

COLUMNS = ("grains", "threads", "ns_per_particle_step", "bytes_per_grain")


def read(path) -> pd.DataFrame:
    """The best (fastest) repeat per (grains, threads); a missing column is an error naming the file."""
    table = pd.read_csv(path)
    missing = [c for c in COLUMNS if c not in table.columns]
    if missing:
        raise ValueError(f"{path}: missing column(s) {', '.join(missing)}; expected {', '.join(COLUMNS)}")
    if table.empty:
        raise ValueError(f"{path}: no measurements")
    best = table.sort_values("ns_per_particle_step").groupby(["grains", "threads"], as_index=False).first()
    return best.sort_values(["threads", "grains"]).reset_index(drop=True)


def plot(table: pd.DataFrame, out) -> None:
    from analysis import plotstyle
    plotstyle.apply()
    fig, (cost, memory) = plotstyle.panels(2, width_each=3.6, height=3.0)
    for threads, rows in table.groupby("threads"):
        label = f"{threads} thread" + ("s" if threads > 1 else "")
        cost.plot(rows.grains, rows.ns_per_particle_step, marker="o", label=label)
        memory.plot(rows.grains, rows.bytes_per_grain / 1024, marker="o", label=label)
    for ax, ylabel in ((cost, "ns per particle-step"), (memory, "memory per grain (KiB)")):
        ax.set_xscale("log")
        ax.set_xlabel("grains")
        ax.set_ylabel(ylabel)
        ax.set_ylim(bottom=0)
    plotstyle.legend_below(fig, cost.get_lines())
    fig.savefig(str(out), dpi=200, bbox_inches="tight")  # the legend sits below the panels
    plotstyle.plt.close(fig)


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) != 2:
        print(__doc__.strip().splitlines()[2], file=sys.stderr)
        return 2
    try:
        table = read(argv[0])
    except (OSError, ValueError) as e:
        print(f"analysis.scaling: {e}", file=sys.stderr)
        return 2
    plot(table, argv[1])
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""Coarse-grain one sample set: the exit-plane profile and the set's scalars (Q, v_c, phi_c, ...), and
with --series the per-frame series (time, outflow mass, Q, the central bin's v_c and phi_c) whose
frame average the scalars are (analysis/coarse.py), for the independence check.

Run from the shell rather than through Snakemake's `script:` so that a job imports only numpy and
h5py: the DAG has one such job per set, and Snakemake's script preamble and pandas would triple its
cost. Usage: coarse_grain.py FRAMES PROFILE.csv SCALARS.csv [--series SERIES.csv] --walls W --h-o H
--set K --fill F --kernel ...

A set the checked reader refuses (analysis/h5md.py, SampleSetError: not HDF5, truncated, a non-finite
value in a slot that holds a grain, steps that disagree) ends the job with that one line on stderr and
exit status 1, before any output is written.
"""
import argparse
import math
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))  # the repository, for `analysis`

from analysis.coarse import Kernel, central_series, coarse_grain_set, set_tables, write_columns  # noqa: E402
from analysis.h5md import SampleSetError  # noqa: E402

ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
ap.add_argument("frames")
ap.add_argument("profile")
ap.add_argument("scalars")
ap.add_argument("--series", help="also write the per-frame series of the central bin to this CSV")
ap.add_argument("--walls", required=True)
ap.add_argument("--h-o", required=True, help="placement label: a number or 'none'")
ap.add_argument("--set", type=int, required=True)
ap.add_argument("--fill", type=int, required=True, help="the fill the set was sampled from (analysis/sampling.py)")
ap.add_argument("--kernel", required=True)
ap.add_argument("--width", type=float, required=True)
ap.add_argument("--spacing", type=float, required=True)
ap.add_argument("--x-range", type=float, required=True)
ap.add_argument("--gaussian-cutoff", type=float, required=True)
a = ap.parse_args()

try:   # everything computed (and checked) before the first output is opened
    kernel = Kernel(a.kernel, a.width, a.gaussian_cutoff)
    profile, scalars, s = coarse_grain_set(a.frames, kernel, a.spacing, a.x_range)
    series = central_series(profile.series, s) if a.series else None
except SampleSetError as e:
    sys.exit(f"coarse_grain.py: {e}")
except ValueError as e:   # a kernel the set's exit region cannot hold (config_check refuses it before)
    sys.exit(f"coarse_grain.py: {a.frames}: {e}")
keys = {"walls": a.walls, "h_o_label": a.h_o, "h_o": "" if a.h_o == "none" else a.h_o, "set": a.set, "fill": a.fill}
profile_columns, row = set_tables(profile, scalars, s, keys)
write_columns(a.profile, profile_columns)
write_columns(a.scalars, row)
if series is not None:
    write_columns(a.series, {**keys, **series})
print(f"{a.frames}: {s.frames} frames, kernel {kernel.name} w={kernel.width:g}, Q={row['Q']:.6g} "
      f"(from profile {row['Q_profile']:.6g}), v_c={row['v_c']:.4g}, phi_c={row['phi_c']:.4g}"
      + ("" if math.isfinite(row["v_c"]) else " (no grain in the central bin)"))

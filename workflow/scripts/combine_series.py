"""Concatenate the sample sets' per-frame series (set=K.series.csv) into tables/series.csv, in run, set
and frame order. Run from the shell (no pandas): a plain concatenation of CSVs with one header.

Usage: combine_series.py OUT.csv SERIES.csv ...
"""
import sys

out, paths = sys.argv[1], sys.argv[2:]
if not paths:
    sys.exit("combine_series.py: no series files")
header = None
with open(out, "w") as f:
    for p in paths:
        with open(p) as g:
            first = g.readline()
            if header is None:
                header = first
                f.write(header)
            elif first != header:
                sys.exit(f"{p}: columns {first.strip()!r} differ from {header.strip()!r}")
            f.writelines(g)
print(f"{out}: {len(paths)} sets")

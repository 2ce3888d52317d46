"""Snakemake script of rule validation_table: our solver against LAMMPS, one CSV (docs/lammps.md).

Without `lmp` on PATH it writes a one-row CSV with status `skipped` and the reason, and says so."""
import csv
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import lammps_compare as lcmp  # noqa: E402

sm = snakemake  # noqa: F821
out = sm.output[0]
log = open(sm.log[0], "w")
if sm.params.lmp is None:
    msg = ("validation against LAMMPS skipped: `lmp` is not on PATH (install Debian's `lammps` package or a "
           "LAMMPS build with the GRANULAR package, then delete this file and rerun the target)")
    print(msg, file=sys.stderr)
    print(msg, file=log)
    with open(out, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["status", "reason"])
        w.writerow(["skipped", "lmp not on PATH"])
    sys.exit(0)

cg = sm.params.cg or {}
kw = dict(w=float(cg.get("width", 1.0)), spacing=float(cg.get("spacing", cg.get("width", 1.0))),
          x_range=float(cg.get("x_range", 1.0)), kernel=cg.get("kernel", "heaviside"),
          cutoff=float(cg.get("gaussian_cutoff", 3.0)))
val = os.path.dirname(out)
rows = []
for walls, h_o in sm.params.runs:
    name = f"walls={walls}/h_o={h_o}"
    ours = [f"{val}/ours/{name}/set={k}.h5" for k in sm.params.sets]
    lam = [f"{val}/lammps/{name}/set={k}.h5" for k in sm.params.sets]
    r = lcmp.compare_rows(name, lcmp.engine_summary(ours, **kw), lcmp.engine_summary(lam, **kw), sm.params.nsigma)
    rows += r
with open(out, "w", newline="") as fh:
    wr = csv.DictWriter(fh, fieldnames=["status"] + lcmp.FIELDS)
    wr.writeheader()
    for r in rows:
        wr.writerow({"status": "compared", **{k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in r.items()}})
for r in rows:
    if r["quantity"] in ("Q", "v_c", "phi_c"):
        print(f"{r['variant']:>22} {r['quantity']:>6}: ours {r['ours']:.4g} +- {r['ours_err']:.2g}  lammps "
              f"{r['lammps']:.4g} +- {r['lammps_err']:.2g}  z = {r['z']:.2f} {'agree' if r['agree'] else 'DISAGREE'}",
              file=log)

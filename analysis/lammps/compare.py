"""Cross-validation: compare sample sets of our solver and of LAMMPS (both in the H5MD layout of
docs/output-format.md) for one or more variants, and write one CSV.

  python3 -m analysis.lammps.compare --variant NAME --ours A/set_000.h5 A/set_001.h5 ... --lammps B/set_000.h5 ... \
                                     [--variant NAME2 ...] --out lammps.csv [--w 1.0] [--nbins 21] [--nsigma 2]

Per set (the sets are the blocks of the error bars), with the pipeline's own analysis
(analysis/coarse.py, analysis/stats.py), so both engines are measured exactly as the paper's runs:
flow rate Q from the outflow counter; exit profiles v_y(x) and phi(x) with the Heaviside kernel of
width w; v_c, phi_c = the profiles at x = 0. Mean over sets, error = standard error of the mean.
Two engines agree on a quantity when |ours - lammps| <= nsigma * sqrt(err_ours^2 + err_lammps^2).
"""
import argparse
import csv
import math
import sys

import numpy as np

from analysis.coarse import Kernel, coarse_grain_set  # the pipeline's own definitions
from analysis.stats import mean_sem


def engine_summary(paths, w=1.0, spacing=None, x_range=1.0, kernel="heaviside", cutoff=3.0):
    """Per-set Q, v_y(x), phi(x) with the pipeline's coarse graining; mean and sem over the sets."""
    k = Kernel(kernel, w, cutoff)
    spacing = spacing or w
    qs, phis, vys, xs = [], [], [], None
    for pth in paths:
        prof, sc, s = coarse_grain_set(pth, k, spacing, x_range)
        xs, R = prof.x, 0.5 * float(s.parameters["aperture"])
        qs.append(sc["Q"])
        phis.append(prof.phi)
        vys.append(prof.v_y)

    def ms(rows):
        a = np.asarray(rows, dtype=float)
        if a.ndim == 1:
            m, e, _ = mean_sem(a)
            return m, e
        cols = [mean_sem(a[:, j]) for j in range(a.shape[1])]
        return np.array([c[0] for c in cols]), np.array([c[1] for c in cols])

    ic = int(np.argmin(np.abs(xs)))
    return {"xs": xs, "R": R, "Q": ms(qs), "phi": ms(phis), "vy": ms(vys), "ic": ic, "nsets": len(paths)}


def compare_rows(variant, ours, lam, nsigma):
    rows = []

    def row(quantity, xr, a, ea, b, eb):
        comb = math.sqrt(ea ** 2 + eb ** 2) if np.isfinite(ea) and np.isfinite(eb) else float("nan")
        diff = b - a
        z = abs(diff) / comb if comb and np.isfinite(comb) and comb > 0 else float("nan")
        agree = bool(np.isfinite(z) and z <= nsigma) or (comb == 0 and diff == 0)
        rows.append(dict(variant=variant, quantity=quantity, x_over_R=xr, ours=a, ours_err=ea, lammps=b,
                         lammps_err=eb, diff=diff, rel_diff=diff / a if a else float("nan"),
                         combined_err=comb, z=z, agree=agree, sets_ours=ours["nsets"], sets_lammps=lam["nsets"]))

    row("Q", "", ours["Q"][0], ours["Q"][1], lam["Q"][0], lam["Q"][1])
    ic = ours["ic"]
    row("v_c", 0.0, ours["vy"][0][ic], ours["vy"][1][ic], lam["vy"][0][ic], lam["vy"][1][ic])
    row("phi_c", 0.0, ours["phi"][0][ic], ours["phi"][1][ic], lam["phi"][0][ic], lam["phi"][1][ic])
    for i, x in enumerate(ours["xs"]):
        xr = float(x / ours["R"])
        row("v_y", xr, ours["vy"][0][i], ours["vy"][1][i], lam["vy"][0][i], lam["vy"][1][i])
        row("phi", xr, ours["phi"][0][i], ours["phi"][1][i], lam["phi"][0][i], lam["phi"][1][i])
    return rows


FIELDS = ["variant", "quantity", "x_over_R", "ours", "ours_err", "lammps", "lammps_err", "diff", "rel_diff",
          "combined_err", "z", "agree", "sets_ours", "sets_lammps"]



# The validation table's row when `lmp` is absent: the rule still ends, and the table says why.
SKIPPED = ("validation against LAMMPS skipped: `lmp` is not on PATH (install Debian's `lammps` package or a "
           "LAMMPS build with the GRANULAR package, then delete this file and rerun the target)")


def kernel_options(cg):
    """engine_summary's coarse-graining options from a config's `coarse_graining:` section."""
    cg = cg or {}
    return dict(w=float(cg.get("width", 1.0)), spacing=float(cg.get("spacing", cg.get("width", 1.0))),
                x_range=float(cg.get("x_range", 1.0)), kernel=cg.get("kernel", "heaviside"),
                cutoff=float(cg.get("gaussian_cutoff", 3.0)))


def validation_table(out, val_dir, runs, sets, cg, nsigma, lmp_found, log):
    """Rule validation_table: both engines' sets of every (system, h_o) run under val_dir, compared
    (docs/lammps.md) into the CSV `out`; a summary line per scalar to `log`. Without `lmp` a one-row
    CSV with status `skipped` and the reason (printed to stderr and the log as well)."""
    if not lmp_found:
        print(SKIPPED, file=sys.stderr)
        print(SKIPPED, file=log)
        with open(out, "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(["status", "reason"])
            w.writerow(["skipped", "lmp not on PATH"])
        return
    kw = kernel_options(cg)
    rows = []
    for walls, h_o in runs:
        name = f"walls={walls}/h_o={h_o}"
        ours = [f"{val_dir}/ours/{name}/set={k}.h5" for k in sets]
        lam = [f"{val_dir}/lammps/{name}/set={k}.h5" for k in sets]
        rows += compare_rows(name, engine_summary(ours, **kw), engine_summary(lam, **kw), nsigma)
    with open(out, "w", newline="") as fh:
        wr = csv.DictWriter(fh, fieldnames=["status"] + FIELDS)
        wr.writeheader()
        for r in rows:
            wr.writerow({"status": "compared", **{k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in r.items()}})
    for r in rows:
        if r["quantity"] in ("Q", "v_c", "phi_c"):
            print(f"{r['variant']:>22} {r['quantity']:>6}: ours {r['ours']:.4g} +- {r['ours_err']:.2g}  lammps "
                  f"{r['lammps']:.4g} +- {r['lammps_err']:.2g}  z = {r['z']:.2f} {'agree' if r['agree'] else 'DISAGREE'}",
                  file=log)


def family_disagrees(rows, alpha):
    """Do the two engines differ on any of these rows (each: diff, ours_err, lammps_err, sets_ours,
    sets_lammps), the rows one family? Welch's t of each difference, its degrees of freedom from the
    two engines' sets (Welch-Satterthwaite: a few sets give heavy tails), then Holm's step-down at alpha.
    The per-row `agree` (|z| <= nsigma) is a per-quantity reading; over three quantities from 3 sets each
    it calls a difference in about 30 % of the runs where there is none (tests/python/test_lammps_compare.py).
    Returns (any difference, the p-values)."""
    from scipy import stats

    from analysis.inference import holm_levels

    p = []
    for r in rows:
        ea, eb, d = float(r["ours_err"]), float(r["lammps_err"]), float(r["diff"])
        na, nb = int(r["sets_ours"]), int(r["sets_lammps"])
        var = ea ** 2 + eb ** 2
        if var == 0:
            p.append(1.0 if d == 0 else 0.0)
            continue
        dof = var ** 2 / (ea ** 4 / (na - 1) + eb ** 4 / (nb - 1))
        p.append(float(2 * stats.t.sf(abs(d) / math.sqrt(var), dof)))
    _, resolved = holm_levels(p, alpha)
    return any(resolved), p


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--variant", action="append", required=True)
    p.add_argument("--ours", action="append", nargs="+", required=True)
    p.add_argument("--lammps", action="append", nargs="+", required=True)
    p.add_argument("--out", required=True)
    p.add_argument("--w", type=float, default=1.0, help="coarse-graining width")
    p.add_argument("--spacing", type=float, help="bin spacing (default w)")
    p.add_argument("--x-range", type=float, default=1.0, help="bins over |x| <= x_range * R")
    p.add_argument("--kernel", default="heaviside")
    p.add_argument("--nsigma", type=float, default=2.0)
    a = p.parse_args(argv)
    if not (len(a.variant) == len(a.ours) == len(a.lammps)):
        p.error("give --ours and --lammps once per --variant")
    rows = []
    for name, o, lmp in zip(a.variant, a.ours, a.lammps):
        rows += compare_rows(name, engine_summary(o, a.w, a.spacing, a.x_range, a.kernel),
                             engine_summary(lmp, a.w, a.spacing, a.x_range, a.kernel), a.nsigma)
    with open(a.out, "w", newline="") as fh:
        wr = csv.DictWriter(fh, fieldnames=FIELDS)
        wr.writeheader()
        for r in rows:
            wr.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in r.items()})
    for r in rows:
        if r["quantity"] in ("Q", "v_c", "phi_c"):
            print(f"{r['variant']:>14} {r['quantity']:>6}: ours {r['ours']:.4g} +- {r['ours_err']:.2g}  "
                  f"lammps {r['lammps']:.4g} +- {r['lammps_err']:.2g}  z = {r['z']:.2f}  "
                  f"{'agree' if r['agree'] else 'DISAGREE'}")
    prof = [r for r in rows if r["quantity"] in ("v_y", "phi")]
    nbad = sum(not r["agree"] for r in prof)
    print(f"profiles: {len(prof) - nbad}/{len(prof)} points agree within {a.nsigma} combined sigma")
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""tables/calibration.csv: every kind of the claims' tests on synthetic truths (analysis/calibration.py).
params: sets (per run), fills (sampling.fills), bins (profile bins), tolerance (claims.tolerance), trials
(claims.calibration_trials)."""
from analysis.calibration import BOUND, calibrate

p = snakemake.params
table = calibrate(sets=int(p.sets), bins=int(p.bins), trials=int(p.trials), tolerance=float(p.tolerance),
                  fills=int(p.fills))
table.to_csv(snakemake.output[0], index=False)
errors = table[table["what"] != "power"]
with open(snakemake.log[0], "w") as log:
    log.write(table.to_string(index=False) + "\n")
    log.write(f"largest ratio to nominal {errors['ratio'].max():.3f} (bound {BOUND:g}); "
              f"{int((~errors['within_bound'].astype(bool)).sum())} rows beyond it\n")

"""Snakemake script of rule accuracy_decision (workflow/rules/accuracy.smk): the cheapest settings.

Reads accuracy-cost.csv (rule accuracy_cost); for every target of accuracy_cost.targets and Q, v_c
and both, the cheapest settings, their sampling time and CPU seconds (analysis/accuracy.py says how);
one CSV and one figure.
"""
import pandas as pd

from analysis import plotstyle
from analysis.accuracy import decide, plot_decision, reference_and_options

sm = snakemake  # noqa: F821
with open(sm.log[0], "w") as log:
    table = pd.read_csv(sm.input.csv, dtype={"value": str})
    table["value"] = table["value"].fillna("")
    n_sigma = float(sm.params.n_sigma)
    ref, options = reference_and_options(table, n_sigma=n_sigma)
    print(f"reference: T_ref = {ref.t_ref:.4g} ({ref.t_ref / ref.set_length:.0f} sets of {ref.set_length:.4g}), "
          f"relative sem {', '.join(f'{q} {100 * s:.3g} %' for q, s in ref.sigma.items())}; "
          f"fill {ref.fill_s:.1f} + equilibrate {ref.equilibrate_s:.1f} CPU s, "
          f"sampling {ref.rate:.3g} CPU s per time unit", file=log)
    for o in options:
        print(f"{o.name}: bias bound (|dev| + {n_sigma:g} err) {', '.join(f'{q} {100 * b:.3g} %' for q, b in o.bias.items())}; "
              f"cost x{o.fill_factor:.3g} fill, x{o.equilibrate_factor:.3g} equilibrate, "
              f"x{o.rate_factor:.3g} sampling rate; sets of {o.set_length_factor * ref.set_length:.4g}", file=log)
    decision = decide(ref, options, sm.params.targets)
    decision.to_csv(sm.output.csv, index=False)
    print(decision.to_string(), file=log)

    r = sm.params.reference
    walls = plotstyle.system_label(str(r["system"]), sm.config.get("systems") or {})
    where = "no obstacle" if r["h_o"] is None or str(r["h_o"]) == "none" else f"$h_o = {float(r['h_o']):g}\\,d$"
    plot_decision(ref, options, decision, [sm.output.png], sm.params.dpi,
                  title=f"What accuracy costs: the cheapest settings for a target ({walls}, {where})")

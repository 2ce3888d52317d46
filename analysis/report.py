"""results/<run>/REPORT.md: setup, runs, cost of each stage (from the benchmark files), figures, claims,
and, where the config's `report:` asks for them, the LAMMPS cross-validation and what accuracy costs.
The systems are the config's (`systems:`, in its order); the figure captions (workflow/report/*.rst)
are Jinja templates, as Snakemake's own report renders them, here with the same config.

`render(inputs, cfg, roles, validation, accuracy, out_dir)` is the whole page; `inputs` maps the
report rule's input names (workflow/rules/report.smk: runs, sets, costs, claims, ...) to their files,
and an optional section is in the page when its input is there. Each section is a function of its
tables, tested on synthetic ones (tests/python/test_report.py)."""
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace

import jinja2
import numpy as np
import pandas as pd

from analysis import figures, paper
from analysis.accuracy import DECISION_HEADER, advice, decision_rows, knob_name
from analysis.calibration import markdown_section as calibration_section
from analysis.claims import STATEMENTS, Settings, comparison_markdown, criteria_markdown
from analysis.costs import elapsed_s
from analysis.independence import markdown_section as independence_section
from analysis.power import report_section as power_section
from analysis.stats import SEM_NOTE
from analysis.steadiness import markdown as steadiness_section
from analysis.symmetry import mirror_correlation, symmetry_section
from analysis.tables import fill_markdown, read

# the names the figures give the paper's two (analysis/plotstyle.py WALL_STYLE), without importing matplotlib
PAPER_LABELS = {"smooth": "smooth walls", "rough": "rough walls"}
# Where the previous rule's verdicts come from (workflow/report/previous_rule.csv)
PREVIOUS_RULE = ("published in docs/reproduction/ at commit 176f8ac from the same simulations "
                 "(n = 2 normal errors; a \"no\" needed only the point estimate outside the "
                 "criterion; noise-inflated profile distances; workflow/report/previous_rule.csv)")


def label(systems, name):
    """A system's label in the report: the config's `label:`, the paper's name, or the system's name."""
    return (systems.get(name) or {}).get("label") or PAPER_LABELS.get(name, name)


def flat(mapping, prefix=""):
    """'contact.mu = 0.2, ...' of a system's scene overrides."""
    items = []
    for k, v in mapping.items():
        if isinstance(v, dict):
            items.append(flat(v, f"{prefix}{k}."))
        else:
            items.append(f"{prefix}{k} = {v:g}" if isinstance(v, (int, float)) and not isinstance(v, bool)
                         else f"{prefix}{k} = {v}")
    return ", ".join(i for i in items if i)


def author_text(author):
    if not author:
        return "not set in the config: the solver's passwd entry (or $H5MD_AUTHOR of the caller)"
    if isinstance(author, dict):
        return author["name"] + (f" <{author['email']}>" if author.get("email") else "")
    return str(author)


def table(header, rows):
    lines = ["| " + " | ".join(header) + " |", "|" + " --- |" * len(header)]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return "\n".join(lines)


def pm(v, s, digits=4):
    return f"{v:.{digits}g} ± {s:.2g}" if np.isfinite(s) else f"{v:.{digits}g}"


def obstacle_text(ob):
    """The config's obstacle in one line: shape, size, bumps, the h_o reference."""
    shape = str(ob.get("shape", "circle")).replace("_", " ")
    size = f"d_o = {ob['diameter']:g}" + (f" x {ob['height']:g}" if "height" in ob else "")
    turned = f", rotated {ob['rotation']:g} deg" if float(ob.get("rotation", 0)) else ""
    return (f"{shape}, {size}{turned}, bumps {ob['bump_diameter']:g}, "
            f"h_o measured to the {ob['h_o_reference'].replace('_', ' ')}")



def set_length(scene):
    """The length of one sample set in time units: frames x frame_interval x dt."""
    smp = scene["sample"]
    return smp["frames"] * smp["frame_interval"] * float(scene["integration"]["dt"])


def setup_table(cfg, sets):
    """The setup in one table: the silo, grains, obstacle, law, stages, sampling, error bars, solver."""
    sc = cfg["scene"]
    smp = sc["sample"]
    dt = float(sc["integration"]["dt"])
    eq = sc["equilibrate"]
    equilibrate = (f"fixed time {eq['time']:g}" if eq["criterion"] == "fixed_time" else
                   f"steady flow: at least {eq['time']:g}, until {eq['windows']} windows of {eq['window']:g} agree "
                   f"within {eq['tolerance']:g} (at most {eq['max_time']:g})")
    cg = cfg["coarse_graining"]
    versions = ", ".join(sorted(set(map(str, sets.get("solver_version", pd.Series(["?"])).dropna()))))
    return table(["quantity", "value"], [
        ["silo W × t, aperture D", f"{sc['silo']['width']:g} × {sc['silo']['thickness']:g}, D = {sc['silo']['aperture']:g}"],
        ["grains", f"d in [{sc['grains']['diameter_min']:g}, {sc['grains']['diameter_max']:g}]; count per system: below"],
        ["obstacle", obstacle_text(sc["obstacle"])],
        ["h_o", ", ".join(f"{h:g}" for h in cfg["h_o"]) + " and no obstacle"],
        ["contact", f"k_n = {sc['contact']['k_n']:g}, gamma_n = {sc['contact']['gamma_n']:g}, "
                    f"k_t = {sc['contact']['k_t']:.6g}, mu = {sc['contact']['mu']:g}; dt = {dt:g}"],
        ["recirculation", f"exit_y = {sc['recirculation']['exit_y']:g}, top_y = {sc['recirculation']['top_y']:g}"],
        ["fill", f"until kinetic energy per grain < {sc['fill']['kinetic_energy_per_grain']:g} (at most {sc['fill']['max_time']:g})"],
        ["equilibrate", equilibrate],
        ["sampling", f"{cfg['sampling']['sets']} sets × {smp['frames']} frames, every {smp['frame_interval']} steps "
                     f"= {set_length(sc):g} time units per set"],
        ["coarse graining", f"{cg['kernel']} kernel, width w = {cg['width']:g}, bins every {cg['spacing']:g} "
                            f"over |x| <= {cg['x_range']:g} R"],
        ["error bars", SEM_NOTE],
        ["solver", versions or "?"],
        ["author of the sample sets (h5md/author)", author_text(cfg.get("author"))],
    ])


def systems_table(systems, roles):
    """One row a system: its label, grains, walls' friction, scene overrides and the claims' roles it plays."""
    def row(name):
        s = systems[name]
        played = [r for r, w in roles.items() if w == name]
        return [f"`{name}`", label(systems, name), s["count"], f"{s['front']:g} / {s['rear']:g}",
                flat(s.get("scene") or {}) or "none",
                ", ".join(f"the {r} role" for r in played) or "none (not in the claims)"]
    return table(["system", "label", "grains", "front / rear friction", "scene overrides", "in the claims"],
                 [row(n) for n in systems])


def runs_table(runs, systems):
    """Every run's Q, Q/Q_n, v_c, phi_c and drift, the systems in the config's order."""
    order = {name: i for i, name in enumerate(systems)}
    runs = runs.assign(_order=runs["walls"].map(lambda w: order.get(w, len(order))))
    rows = [[r.walls, r.h_o_label, r.n_sets, pm(r.Q, r.Q_sem), pm(r.Q_profile, r.Q_profile_sem),
             pm(r.Q_ratio, r.Q_ratio_sem, 3), pm(r.v_c, r.v_c_sem, 3), pm(r.phi_c, r.phi_c_sem, 3),
             pm(r.Q_slope, r.Q_slope_sem, 2)]
            for r in runs.sort_values(["_order", "walls", "h_o"], na_position="first").itertuples()]
    return table(["walls", "h_o", "sets", "Q", "Q from profile", "Q/Q_n", "v_c", "phi_c", "Q drift per set"], rows)


def cost_table(costs):
    """Each stage's jobs, wall and CPU seconds and memory, with the sums."""
    rows = [[r.stage, r.jobs, f"{r.wall_s:.1f}", f"{r.wall_s_max_job:.1f}", f"{r.cpu_s:.1f}", f"{r.max_rss_mb:.0f}"]
            for r in costs.itertuples()]
    rows.append(["**all priced stages**", "", f"**{costs['wall_s'].sum():.1f}**", "", f"**{costs['cpu_s'].sum():.1f}**", ""])
    return table(["stage", "jobs", "wall s (sum)", "wall s (max job)", "CPU s (sum)", "max RSS MB"], rows)


# -- cross-validation against LAMMPS (validation.smk) ------------------------------------------
def validation_section(path, vcfg, out_dir):
    """The LAMMPS cross-validation (validation.smk; analysis/lammps/compare.py), from its table."""
    df = pd.read_csv(path)
    head = "## Cross-validation against LAMMPS\n\n"
    if df["status"].iloc[0] == "skipped":
        return head + f"Skipped: {df['reason'].iloc[0]} (`{os.path.relpath(path, out_dir)}`).\n"
    ns = float(vcfg["nsigma"])
    key = df[df["quantity"].isin(["Q", "v_c", "phi_c"])]
    rows = [[r.variant, r.quantity, pm(r.ours, r.ours_err), pm(r.lammps, r.lammps_err),
             f"{100 * r.rel_diff:+.1f} %", f"{r.z:.2f}", "yes" if r.agree else "**no**"] for r in key.itertuples()]
    prof = df[df["quantity"].isin(["v_y", "phi"])]
    prof_rows = [[v, q, f"{int(g['agree'].sum())} / {len(g)}", f"{g['z'].max():.2f}"]
                 for (v, q), g in prof.groupby(["variant", "quantity"], sort=False)]
    bad = key[~key["agree"].astype(bool)]
    verdict = (f"All {len(key)} key quantities agree within {ns:g} combined standard errors."
               if bad.empty else
               f"{len(bad)} of {len(key)} key quantities differ by more than {ns:g} combined standard errors: "
               + ", ".join(f"{r.variant} {r.quantity} (z = {r.z:.1f})" for r in bad.itertuples())
               + ". docs/lammps.md lists the known differences between the engines.")
    sets = int(key["sets_ours"].iloc[0])
    return (head + f"Both engines from the same equilibrated state of a reduced silo (the paper's width, aperture "
            f"and obstacle, {100 * float(vcfg['count_fraction']):g} % of the grains, top_y = {float(vcfg['top_y']):g}), "
            f"{sets} sets each; ± is the standard error over the sets, z = |difference| / combined error. "
            f"{verdict}\n\n"
            + table(["run", "quantity", "ours", "LAMMPS", "LAMMPS - ours", "z", "agree"], rows)
            + "\n\nExit profiles, point by point (|x| <= x_range R):\n\n"
            + table(["run", "profile", f"points within {ns:g} sigma", "largest z"], prof_rows)
            + f"\n\nTable: `{os.path.relpath(path, out_dir)}`.\n")

# -- what accuracy costs (accuracy.smk) ---------------------------------------------------------
def accuracy_section(csv_path, png_path, ns, reference, systems, out_dir):
    """What accuracy costs (accuracy.smk): each knob's deviation from the reference and its CPU seconds."""
    df = pd.read_csv(csv_path, dtype={"value": str})
    ref = df[df["knob"] == "reference"].iloc[0]
    acc_ref = reference
    ref_name = f"`{acc_ref['system']}` ({label(systems, acc_ref['system'])}), h_o = {acc_ref['h_o']}"
    rows, relax, keep = [], [], []
    for r in df[df["knob"] != "reference"].itertuples():
        devs = [(q, getattr(r, f"{q}_rel_dev"), getattr(r, f"{q}_rel_dev_err")) for q in ("Q", "v_c", "phi_c")]
        biased = [q for q, d, e in devs if np.isfinite(e) and abs(d) > ns * e]
        cells = [f"{100 * d:+.1f} ± {100 * e:.1f} %" + (" *" if q in biased else "") for q, d, e in devs]
        rows.append([knob_name(r.knob, "text"), r.value, f"{r.cpu_s:.0f}", f"{r.cpu_rel:.2f}", *cells])
        what = f"{r.knob} = {r.value} (CPU x{r.cpu_rel:.2f})"
        (keep if biased else relax).append(what + (f": {', '.join(biased)} move" if biased else ""))
    para = ("Within the error bars of these runs (no deviation beyond "
            f"{ns:g} combined standard errors): " + ("; ".join(relax) if relax else "none") + ". "
            "Beyond them (a bias the error bars resolve, marked *): " + ("; ".join(keep) if keep else "none") + ". "
            "A setting whose deviation stays inside its error bars can be relaxed at that resolution; where the "
            "error bars are wide (few frames, a short reference), agreement says little, and the reference's own "
            "error is the floor of what can be resolved. The analysis knobs (frames, interval, w) re-read the "
            "reference's own sets, so the error of their deviation is the sem of the per-set paired "
            "differences (the two sems are not independent).")
    return ("## What accuracy costs\n\n"
            f"Against the reference run (walls = {ref_name}, CPU {ref.cpu_s:.0f} s for fill, equilibrate and "
            f"sampling: Q = {pm(ref.Q, ref.Q_sem)}, v_c = {pm(ref.v_c, ref.v_c_sem)}, "
            f"phi_c = {pm(ref.phi_c, ref.phi_c_sem)}): the deviation of each quantity from the reference with its "
            "combined standard error, and the CPU seconds of each setting, read from the `benchmark:` files of its "
            "own jobs: its fill, its equilibrate and each of its sample sets (one job per set, so each set's CPU "
            "time is measured, corrected for the benchmark's last-poll undercount; the job's log compares it "
            "with the older estimate from the equilibrate's CPU "
            "seconds per step); the analysis knobs reuse the reference's sets and are priced at the reference's "
            "fill and equilibrate plus the share of its sampling they use. The jobs shared the machine with "
            "others: read the CPU seconds to about ±30 %.\n\n"
            + table(["knob", "value", "CPU s", "CPU / ref", "Q", "v_c", "phi_c"], rows)
            + f"\n\n{para}\n\n![What accuracy costs: each setting against the reference, error and CPU seconds]({os.path.relpath(png_path, out_dir)})\n\n"
            f"Table: `{os.path.relpath(csv_path, out_dir)}`.\n")



def decision_section(csv_path, png_path, n_sigma, out_dir):
    """The decision (rule accuracy_decision, analysis/accuracy.py): the cheapest settings per target."""
    d = pd.read_csv(csv_path, keep_default_na=False, na_values=["", "nan"])
    d["unusable"], d["why"] = d["unusable"].fillna(""), d["why"].fillna("")
    return ("### The cheapest settings for a target uncertainty\n\n"
            "For each target total uncertainty on Q, on v_c and on both: the cheapest combination of one value "
            "per knob, the sampling time T it needs and its CPU seconds. The reference's relative sem falls as "
            f"1/sqrt(T), T in whole sets of the settings' own length; each knob value's bias is bounded by "
            f"|deviation| + {n_sigma:g} x its error (claims.n_sigma), the bounds of combined "
            "knobs added; total error = sqrt(bias^2 + sem^2) (docs/performance.md, \"What accuracy costs\").\n\n"
            + table(DECISION_HEADER, decision_rows(d))
            + f"\n\n{advice(d)}\n\n![The cheapest settings for each target uncertainty]({os.path.relpath(png_path, out_dir)})\n\n"
            f"Table: `{os.path.relpath(csv_path, out_dir)}`.\n")



def figures_section(pngs, captions, registry, cfg, out_dir):
    """Each figure with its caption and what the paper's own figure shows (the registry's `paper:`,
    workflow/report/figures.yaml).
    Snakemake's report renders the captions as Jinja templates with `snakemake.config` (its
    Environment's settings); the same here, so that both name the config's systems."""
    env = jinja2.Environment(trim_blocks=True, lstrip_blocks=True)
    declared = figures.load(registry, claim_numbers=set(STATEMENTS))
    figs = []
    for png, caption in zip(pngs, captions):
        name = Path(png).stem
        text = env.from_string(Path(caption).read_text()).render(snakemake=SimpleNamespace(config=cfg))
        text = " ".join(text.split())
        rel = os.path.relpath(png, out_dir)
        heading = name.replace("fig", "Fig. ")
        figs.append(f"### {heading}\n\n![{heading}: {declared[name].title}]({rel})\n\n{text} "
                    f"(also as [PDF]({rel[:-4]}.pdf))\n\n{paper.render(declared[name].paper)}")
    return "\n".join(figs)


def symmetry_markdown(inputs, cfg):
    """The symmetry finding (analysis/symmetry.py): the bumps' asymmetry from the bumps the solver laid
    (a sample set's particles/obstacle, input `obstacle_set`), not from a layout."""
    from analysis.h5md import SampleSet

    sc = cfg["scene"]
    profiles_sets = read(inputs["profiles_sets"])
    rho, _ = mirror_correlation(profiles_sets)
    obstacle_set = list(inputs.get("obstacle_set", []))
    obstacle = SampleSet(obstacle_set[0]).obstacle() if obstacle_set else None
    return symmetry_section(
        read(inputs["claims_tests"]), profiles_sets, sets=int(cfg["sampling"]["sets"]),
        rho=rho, scene={"width": float(sc["silo"]["width"]), "diameter_max": float(sc["grains"]["diameter_max"]),
                        "bumps": None if obstacle is None else obstacle["position"],
                        "shape": "none" if obstacle is None else obstacle["shape"],
                        "rotation": 0.0 if obstacle is None else obstacle["rotation"]},
        tolerance=float(cfg["claims"]["tolerance"]))


def optional_sections(inputs, cfg, validation, accuracy, out_dir):
    """The sections whose inputs are there: {name: markdown}, each ending in a newline where present."""
    ns = float(cfg["claims"]["n_sigma"])
    md = {}
    extra = []
    if "validation" in inputs:
        extra.append(validation_section(inputs["validation"], validation, out_dir))
    if "accuracy_csv" in inputs:
        extra.append(accuracy_section(inputs["accuracy_csv"], inputs["accuracy_png"], ns, accuracy["reference"],
                                      cfg["systems"], out_dir))
    if "accuracy_decision_csv" in inputs:
        extra.append(decision_section(inputs["accuracy_decision_csv"], inputs["accuracy_decision_png"], ns, out_dir))
    for key in ("claim3_md", "extension_md")[::-1]:   # the claims' own sections first
        if key in inputs:
            extra.insert(0, Path(inputs[key]).read_text())
    md["extra"] = "\n".join(extra)
    md["power"] = (power_section(read(inputs["power"]), read(inputs["power_claims"]), read(inputs["power_cost"]),
                                 fills=int(cfg["sampling"].get("fills", 1))) + "\n"
                   if "power" in inputs else "")
    md["steadiness"] = (steadiness_section(read(inputs["steadiness"]), inputs["steadiness_png"], out_dir,
                                           csv=inputs["steadiness"], n_sigma=ns) + "\n"
                        if "steadiness" in inputs else "")
    # the claims rule widens the error bars (analysis.independence.widen, workflow/scripts/claims.py)
    md["independence"] = (independence_section(read(inputs["independence"]), widened=True,
                                               path=os.path.relpath(inputs["independence"], out_dir),
                                               over_fills=int(cfg["sampling"].get("fills", 1)) > 1) + "\n"
                          if "independence" in inputs else "")
    md["symmetry"] = symmetry_markdown(inputs, cfg) + "\n" if "claims_tests" in inputs else ""
    md["fills"] = (fill_markdown(read(inputs["fills"]), path=os.path.relpath(inputs["fills"], out_dir)) + "\n"
                   if "fills" in inputs else "")
    return md


def error_sentence(sampling) -> str:
    """What every ± of the figures and run tables is, for this config's sampling."""
    sets, fills = int(sampling["sets"]), int(sampling.get("fills", 1))
    if fills > 1:
        return (f"Every ± in the figures and run tables is the standard error of a run's mean over its {fills} "
                f"independent fills ({sets // fills} sample sets each): the standard deviation of the fills' means "
                f"(ddof = 1) divided by sqrt({fills}), which holds the fill-to-fill spread (\"Fill to fill\", below).")
    return (f"Every ± in the figures and run tables is the standard error of the mean over the {sets} sample sets of "
            "a run (std with ddof = 1, divided by sqrt(n)).")


def jackknife_text(sampling) -> str:
    """How the claims' estimates treat the units, for this config's sampling."""
    if int(sampling.get("fills", 1)) > 1:
        return ("a jackknife over each system's fills, deleting a fill from every run of that system at once, so "
                "that the fill-to-fill spread is in every error")
    return "a jackknife over each run's sets; errors widened where consecutive sets are correlated"


def render(inputs, cfg, roles, validation, accuracy, out_dir):
    """REPORT.md's text. inputs: the report rule's named inputs (paths; figures and captions lists)."""
    systems = cfg["systems"]
    roles = dict(roles)
    runs, sets, costs = read(inputs["runs"]), read(inputs["sets"]), read(inputs["costs"])
    setup, systems_md = setup_table(cfg, sets), systems_table(systems, roles)
    runs_md, cost, span = runs_table(runs, systems), cost_table(costs), elapsed_s(costs)
    opt = optional_sections(inputs, cfg, validation, accuracy, out_dir)
    steadiness_md, independence_md, fills_md = opt["steadiness"], opt["independence"], opt["fills"]
    power_md, symmetry_md, extra_md = opt["power"], opt["symmetry"], opt["extra"]
    criteria_md = criteria_markdown(Settings.from_config(cfg["claims"]))
    claims_tests = read(inputs["claims_tests"])
    claims_family = len(claims_tests)
    claims_alpha = float(claims_tests["alpha"].iloc[0]) if len(claims_tests) else float(cfg["claims"]["alpha"])
    extension_note = (f" (round 0 of the budgeted extension's {int(cfg['claims']['extend']['rounds'])} rounds, whose "
                      f"levels sum to alpha = {cfg['claims']['alpha']:g}: section \"A budgeted extension\")"
                      if int((cfg["claims"].get("extend") or {}).get("rounds", 0)) else "")
    if cfg["report"].get("claim3_study"):
        extension_note += ("; the section \"Claim 3 at every placement\" is a family of its own at its own alpha, "
                           "so with it the report's bound is the sum of the two")
    comparison_md = comparison_markdown(read(inputs["previous_rule"]), read(inputs["claims_csv"]), PREVIOUS_RULE,
                                        cfg["run"])
    calibration_md = calibration_section(read(inputs["calibration"]),
                                         path=os.path.relpath(inputs["calibration"], out_dir))
    figs = figures_section(inputs["figures"], inputs["captions"], inputs["registry"], cfg, out_dir)
    return f"""# Reproduction report: run `{cfg['run']}`

Sharma & Bhateja, *Impact of an obstacle on granular flow through apertures* — DEM of a quasi-2D silo
with an obstacle above the outlet, for {len(systems)} system{'s' * (len(systems) > 1)} of front/rear walls:
{', '.join(f'{label(systems, n)} (`{n}`)' for n in systems)}. Units: d, rho d^3, sqrt(d/g).
{error_sentence(cfg['sampling'])} Ratios there carry first-order propagated errors. The claims use intervals
of their own (below, "Claims").

## Setup

{setup}

Systems (config `systems:`; each runs every h_o and no obstacle; the claims take those of
`claims.roles`):

{systems_md}

## Runs

{runs_md}

"Q from profile" integrates the coarse-grained mass flux over the exit plane; it should agree with the
counted Q. "Q drift per set" is the least-squares slope of Q over the set index (steady runs: near 0).

## Cost of each stage

Wall and CPU seconds from the `benchmark:` files under `benchmarks/{cfg['run']}/`. Jobs run in parallel:
from the start of the first priced job to the end of the last, **{span:.0f} s ({span / 60:.1f} min)** elapsed
(including any pause between invocations of Snakemake).

{cost}

## Figures

{figs}
{steadiness_md}{independence_md}{fills_md}## Claims

{Path(inputs['claims']).read_text()}
How a claim is decided (docs/statistics.md, "How a claim is decided"): every test estimates one quantity
from the per-set values of the runs it reads ({jackknife_text(cfg['sampling'])}, bias-corrected, with
Welch-Satterthwaite degrees of freedom) and
compares its Student-t interval with the criterion's region: **yes** when the whole interval lies inside,
**no** when it lies wholly outside, unresolved otherwise. The {claims_family} tests of all seven claims are
one family: Holm's step-down sets each test's level so that the chance of any wrong verdict in this report
is at most alpha = {claims_alpha:g}{extension_note}. A claim holds when all its tests say yes and fails when one
says no. Every test's numbers: `tables/claims_tests.csv`.

### Criteria from the paper's sentences

Fixed before the run (analysis/claims.py CRITERIA; tolerance {cfg['claims']['tolerance']:g}):

{criteria_md}
### The previous rule's verdicts

{comparison_md}
{calibration_md}
{power_md}{symmetry_md}{extra_md}
## Files

- `tables/runs.csv`, `tables/profiles.csv`: per run means and standard errors; `tables/sets.csv`,
  `tables/profiles_sets.csv`: per sample set; `tables/claims.csv`: the claims above, one row each
  (verdict, roles, reason); `tables/claims_tests.csv`: every test's numbers (docs/tables.md);
  `tables/power.csv`, `power_claims.csv`, `power_cost.csv`: the set length each test and claim needs;
  `tables/steadiness.csv`: each run's transient against its equilibration; `tables/independence.csv`:
  whether consecutive sets are independent, from `tables/series.csv` (the central bin frame by frame);
  `tables/fills.csv`: the fill-to-fill share of each run's variance.
- `figures/steadiness.png|pdf` and `figures/steadiness/<walls>_h_o=<h>_fill=<f>.png`: the outflow record of
  every run on every fill.
- `figures/fig*.png|pdf`; `vtu/walls=*/h_o=*/run.pvd`: snapshot runs for ParaView.
- `validation/lammps.csv` and `accuracy-cost/accuracy-cost.csv|png`, where the config's `report:` asks
  for them.
- `scenes/`, `states/`, `frames/`: solver inputs and outputs; logs under `logs/{cfg['run']}/`.
"""


def write(out, inputs, cfg, roles, validation, accuracy):
    """render() into `out` (REPORT.md), its links relative to out's folder."""
    out = Path(out)
    out.write_text(render(inputs, cfg, roles, validation, accuracy, out.parent))


# -- REPORT.html: the same page in one file, for a browser, offline ------------------------------
# a link to a file beside REPORT.md (not an image, not a URL, not an anchor)
RELATIVE_LINK = re.compile(r"(?<!!)\[([^\]]+)\]\((?![a-zA-Z][a-zA-Z0-9+.-]*:|#)([^)\s]+)\)")
# pandoc's page is a 36em column of 20px text: wider here, for the tables
HTML_STYLE = ("<style>body { max-width: 60em; font-size: 16px } table { border-collapse: collapse }"
              " th, td { border-bottom: 1px solid #ccc; padding: 0.1em 0.6em }</style>")
OFFLINE_NOTE = ("*This page holds its figures; the files it names in `code` (tables, the figures' PDFs) lie "
                "beside REPORT.md in the results folder.*\n\n")


def offline_markdown(text):
    """REPORT.md for REPORT.html, a page that travels alone: pandoc embeds its images, but a link to a file
    beside the report (a figure's PDF, a table) breaks once the page is moved or mailed, so each becomes
    the file's name in code ("PDF: `figures/fig1.pdf`"), under a line that says where those files lie."""
    def plain(m):
        label, path = m.group(1), m.group(2)
        return f"`{path}`" if label.strip("`") == path else f"{label}: `{path}`"
    body = RELATIVE_LINK.sub(plain, text)
    head, sep, rest = body.partition("\n\n")   # after the title line
    return f"{head}{sep}{OFFLINE_NOTE}{rest}" if sep else OFFLINE_NOTE + body


def pandoc_embed_options():
    """Debian 12's pandoc 2.17 embeds with --self-contained; from 2.19 on, --embed-resources --standalone."""
    help_text = subprocess.run(["pandoc", "--help"], capture_output=True, text=True, check=True).stdout
    return ["--embed-resources", "--standalone"] if "--embed-resources" in help_text else ["--self-contained"]


def write_html(md, out, title):
    """REPORT.html from REPORT.md (`md`): offline_markdown() through pandoc with every image embedded as
    data, so that the page works moved, mailed and without a network. A missing pandoc: a RuntimeError
    that says how to install it; a failed pandoc: its message, and no page left."""
    md, out = Path(md), Path(out)
    if shutil.which("pandoc") is None:
        raise RuntimeError("pandoc is missing: bash .ci/install-deps.sh")
    r = subprocess.run(["pandoc", "--from=markdown", "--to=html5", *pandoc_embed_options(),
                        f"--resource-path={md.parent}", "--metadata", f"pagetitle={title}",
                        "--variable", f"header-includes={HTML_STYLE}", f"--output={out}"],
                       input=offline_markdown(md.read_text()), capture_output=True, text=True)
    if r.returncode != 0:
        out.unlink(missing_ok=True)
        raise RuntimeError(f"{md}: pandoc failed (exit {r.returncode}): {r.stderr.strip()}")
    return r.stderr


def main(argv=None):
    """python3 -m analysis.report --html REPORT.md REPORT.html [--title T] (the report_html rule)."""
    import argparse

    ap = argparse.ArgumentParser(description="REPORT.html from REPORT.md: one file, its figures inside")
    ap.add_argument("--html", nargs=2, metavar=("REPORT_MD", "REPORT_HTML"), required=True)
    ap.add_argument("--title", default="Reproduction report")
    a = ap.parse_args(argv)
    try:
        warnings = write_html(*a.html, a.title)
    except RuntimeError as e:
        print(f"report_html: {e}", file=sys.stderr)
        return 1
    if warnings:
        print(warnings, file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())

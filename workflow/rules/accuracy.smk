# What accuracy costs in time (issue 4, part 4):
#
#   snakemake results/<run>/accuracy-cost/accuracy-cost.csv   (+ accuracy-cost.png, .pdf)
#   snakemake results/<run>/accuracy-cost/decision.csv        (+ decision.png)
#
# Against the reference run of the main pipeline (accuracy_cost.reference: walls and h_o; its sets,
# frames and benchmark: files), how Q, v_c and phi_c (with error bars from the sets) move, and what
# each setting costs in CPU seconds (the cpu_time of the benchmark: files of its fill, equilibrate
# and each sample set, one job each), when one changes
#   dt               the time step (simulated: own fill, equilibrate, sets), the solver's guard
#                    integration.min_steps_per_collision scaled by dt_ref/dt (t_c/dt falls so)
#   k_n              the stiffness, with dt scaled by sqrt(k_ref/k_n) so the collision stays as well
#                    resolved, and gamma_n, gamma_t by sqrt(k_n/k_ref) so e_n stays the same; k_t = k_n k_t_ref/k_ref
#                    (in contact: and in every surface's or the obstacle's own law);
#                    the overlap guard integration.max_overlap by sqrt(k_ref/k_n), as a collision's peak
#                    overlap at a given speed (a softer grain overlaps more; the guard stops runs, it
#                    changes no force)
#   fill             the fill height (grains as a fraction of systems.<walls>.count, top_y scaled)
#   frames           frames per set (analysis of the reference's sets: the first fraction of each)
#   interval         the frame interval (analysis: every m-th frame of the reference's sets)
#   w                the coarse-graining width (analysis of the reference's sets)
# From these, the decision (rule accuracy_decision, analysis/accuracy.py): for each target uncertainty
# of accuracy_cost.targets on Q, on v_c and on both, the cheapest settings (one value per knob), the
# sampling time they need and their CPU seconds: the reference's sem falling as 1/sqrt(T), each knob
# value's bias bounded by |deviation| + claims.n_sigma x its error, the bounds of combined knobs added;
# T in whole sets of the setting's own length.
# Every solver call is its own job (fill, equilibrate, each sample set: no shell loop of solver calls,
# whose ended children's CPU time the benchmark would miss); the CPU seconds are the benchmark files'
# cpu_time, corrected for Snakemake's last-poll undercount (analysis.accuracy.job_cpu_seconds).
# Config: the optional `accuracy_cost:` section (keys and defaults in workflow/schemas/config.schema.yaml);
# the variants' scenes: analysis/studies.py. The stages are those of simulate.smk.

localrules: acc_scene, acc_fill_scene, accuracy_cost, accuracy_decision

if study_on("accuracy_cost"):
    refusing(check_accuracy_cost, config, ACC_CFG)

# The scenes this file builds, for the solver's check before any job (SCENE_CHECKS, common.smk).
if study_on("accuracy_cost"):
    SCENE_CHECKS += studies.accuracy_checks(config, f"{ACC}/scenes")


use rule scene as acc_scene with:
    output:
        f"{ACC}/scenes/{ACC_DIR}.yaml",
    log:
        f"{LOGS}/accuracy-cost/scenes/{ACC_DIR}.log",
    params:
        scene=acc_scene,


use rule scene as acc_fill_scene with:
    output:
        f"{ACC}/scenes/{ACC_DIR}.fill.yaml",
    log:
        f"{LOGS}/accuracy-cost/scenes/{ACC_DIR}.fill.log",
    params:
        scene=fill_of(acc_scene),


use rule fill as acc_fill with:
    input:
        **SOLVER_INPUT,
        scene=f"{ACC}/scenes/{ACC_DIR}.fill.yaml",
        checked=SCENE_CHECK_INPUT,
    output:
        state=f"{ACC}/states/{ACC_DIR}/fill.h5",
    log:
        f"{LOGS}/accuracy-cost/fill/{ACC_DIR}.log",
    benchmark:
        f"{BENCH}/accuracy-cost/fill/{ACC_DIR}.tsv"
    resources:
        **solver_resources("fill", fill_of(acc_scene)),


use rule equilibrate as acc_equilibrate with:
    input:
        **SOLVER_INPUT,
        scene=f"{ACC}/scenes/{ACC_DIR}.yaml",
        state=f"{ACC}/states/{ACC_DIR}/fill.h5",
    output:
        state=f"{ACC}/states/{ACC_DIR}/equilibrate.h5",
    log:
        f"{LOGS}/accuracy-cost/equilibrate/{ACC_DIR}.log",
    benchmark:
        f"{BENCH}/accuracy-cost/equilibrate/{ACC_DIR}.tsv"
    resources:
        **solver_resources("equilibrate", acc_scene),


# The same sampling as the reference, one job per set (its benchmark file is that set's CPU time);
# the states between the sets are temporary.
use rule sample as acc_sample with:
    input:
        **SOLVER_INPUT,
        scene=f"{ACC}/scenes/{ACC_DIR}.yaml",
        state=chained_state(f"{ACC}/states/{ACC_DIR}/equilibrate.h5", f"{ACC}/states/{ACC_DIR}/set={{k}}.h5", SETS),
    output:
        state=temp(f"{ACC}/states/{ACC_DIR}/set={{k}}.h5"),
        frames=f"{ACC}/frames/{ACC_DIR}/set={{k}}.h5",
    log:
        f"{LOGS}/accuracy-cost/sample/{ACC_DIR}/set={{k}}.log",
    benchmark:
        f"{BENCH}/accuracy-cost/sample/{ACC_DIR}/set={{k}}.tsv"
    resources:
        **solver_resources("sample", acc_scene),


rule accuracy_cost:
    input:
        ref_sets=acc_reference()["sets"],
        ref_bench=acc_reference()["bench"],
        ref_states=acc_reference()["states"],
        sets=[f"{ACC}/frames/knob={k}/value={v}/set={s}.h5" for k, v in ACC_VARIANTS for s in SETS],
        states=[f"{ACC}/states/knob={k}/value={v}/{st}.h5" for k, v in ACC_VARIANTS for st in ("fill", "equilibrate")],
        bench=[f"{BENCH}/accuracy-cost/{stage}/knob={k}/value={v}.tsv"
               for k, v in ACC_VARIANTS for stage in ("fill", "equilibrate")],
        sample_bench=[f"{BENCH}/accuracy-cost/sample/knob={k}/value={v}/set={s}.tsv" for k, v in ACC_VARIANTS for s in SETS],
        code=code("analysis/coarse.py", "analysis/h5md.py", "analysis/stats.py", "analysis/accuracy.py",
                  "analysis/accuracy_cost.py", "analysis/costs.py"),
    output:
        csv=report(f"{ACC}/accuracy-cost.csv", category="Accuracy and cost"),
        png=report(f"{ACC}/accuracy-cost.png", category="Accuracy and cost"),
        pdf=f"{ACC}/accuracy-cost.pdf",
    log:
        f"{LOGS}/accuracy-cost/table.log",
    params:
        variants=ACC_VARIANTS,
        sets=SETS,
        dpi=config["figures"]["dpi"],
        cfg=ACC_CFG,
        cg=config["coarse_graining"],
        threads=config["solver"]["threads"],
        # the folders of the variants' frames and benchmark files (the script composes their paths)
        acc=lambda wildcards, output: str(Path(output.csv).parent),
        bench=lambda wildcards, input: str(Path(input.bench[0]).parents[2]) if input.bench else "",
    resources:
        **analysis_resources(ACC_FRAMES),
    script:
        "../scripts/accuracy_cost.py"


# The decision: the cheapest settings for each target uncertainty, from the table above.
rule accuracy_decision:
    input:
        csv=f"{ACC}/accuracy-cost.csv",
        code=code("analysis/accuracy.py", "analysis/plotstyle.py"),
    output:
        csv=report(f"{ACC}/decision.csv", category="Accuracy and cost"),
        png=report(f"{ACC}/decision.png", category="Accuracy and cost"),
    log:
        f"{LOGS}/accuracy-cost/decision.log",
    params:
        targets=ACC_CFG["targets"],
        reference=ACC_CFG["reference"],
        n_sigma=config["claims"]["n_sigma"],
        dpi=config["figures"]["dpi"],
    resources:
        **ANALYSIS_RESOURCES,
    script:
        "../scripts/accuracy_decision.py"

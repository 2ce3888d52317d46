# Cross-validation against LAMMPS (issue 4, part 2): a reduced silo (the paper's width, aperture
# and obstacle, a lower fill), the systems and placements of validation.runs (default: both wall
# types, no obstacle and h_o = 5 d); both engines run the same number of sample sets from the same
# equilibrated state, and the steady flow rate and the exit v_y and phi profiles are compared with
# error bars from the sets (docs/lammps.md).
#
#   snakemake results/<run>/validation/lammps.csv
#
# Where `lmp` is not on PATH the target is still made: a one-row CSV that says the comparison was
# skipped and why (and nothing is simulated). Config: the optional `validation:` section (keys and
# defaults in workflow/schemas/config.schema.yaml); its scenes: analysis/studies.py.
# Our solver's stages are those of simulate.smk, on these scenes and paths.

localrules: validation_scene, validation_table

if study_on("validation"):   # its runs name systems of the config (the default names smooth and rough)
    refusing(check_validation, config, VAL_CFG)
VAL_RUN_DIR = "walls={system}/h_o={h_o}"

# The scenes this file builds, for the solver's check before any job (SCENE_CHECKS, common.smk):
# the runs and the fill scene (h_o=none) of each system in them.
if study_on("validation"):
    SCENE_CHECKS += studies.validation_checks(config, f"{VAL}/scenes/{VAL_RUN_DIR}.yaml")


use rule scene as validation_scene with:
    output:
        f"{VAL}/scenes/{VAL_RUN_DIR}.yaml",
    log:
        f"{LOGS}/validation/scenes/{VAL_RUN_DIR}.log",
    params:
        scene=validation_scene,


use rule fill as validation_fill with:
    input:
        **SOLVER_INPUT,
        scene=f"{VAL}/scenes/walls={{system}}/h_o=none.yaml",
        checked=SCENE_CHECK_INPUT,
    output:
        state=f"{VAL}/states/walls={{system}}/fill.h5",
    log:
        f"{LOGS}/validation/fill/walls={{system}}.log",
    benchmark:
        f"{BENCH}/validation/fill/walls={{system}}.tsv"
    resources:
        **solver_resources("fill", fill_of(validation_scene)),


use rule equilibrate as validation_equilibrate with:
    input:
        **SOLVER_INPUT,
        scene=f"{VAL}/scenes/{VAL_RUN_DIR}.yaml",
        state=f"{VAL}/states/walls={{system}}/fill.h5",
    output:
        state=f"{VAL}/states/{VAL_RUN_DIR}/equilibrate.h5",
    log:
        f"{LOGS}/validation/equilibrate/{VAL_RUN_DIR}.log",
    benchmark:
        f"{BENCH}/validation/equilibrate/{VAL_RUN_DIR}.tsv"
    resources:
        **solver_resources("equilibrate", validation_scene),


# Our solver: the sets one after the other from the equilibrated state, one job each (as the main
# pipeline does); the states between them are temporary.
use rule sample as validation_sample with:
    input:
        **SOLVER_INPUT,
        scene=f"{VAL}/scenes/{VAL_RUN_DIR}.yaml",
        state=chained_state(f"{VAL}/states/{VAL_RUN_DIR}/equilibrate.h5",
                            f"{VAL}/states/{VAL_RUN_DIR}/set={{k}}.h5", VAL_SETS),
    output:
        state=temp(f"{VAL}/states/{VAL_RUN_DIR}/set={{k}}.h5"),
        frames=f"{VAL}/ours/{VAL_RUN_DIR}/set={{k}}.h5",
    log:
        f"{LOGS}/validation/sample/{VAL_RUN_DIR}/set={{k}}.log",
    benchmark:
        f"{BENCH}/validation/sample/{VAL_RUN_DIR}/set={{k}}.tsv"
    resources:
        **solver_resources("sample", validation_scene),


# LAMMPS: the same sets from the same state (tangential histories start at zero, docs/lammps.md).
# The deck's obstacle: the bumps the solver laid (the state's obstacle/position); its header's t_c and
# e_n: the solver's (silo check --format json).
rule validation_lammps:
    input:
        **SOLVER_INPUT,
        code=code("analysis/lammps/run.py", "analysis/lammps/deck.py", "analysis/lammps/convert.py",
                  "analysis/contacts.py"),
        scene=f"{VAL}/scenes/{VAL_RUN_DIR}.yaml",
        state=f"{VAL}/states/{VAL_RUN_DIR}/equilibrate.h5",
    output:
        sets=[f"{VAL}/lammps/{VAL_RUN_DIR}/set={k}.h5" for k in VAL_SETS],
        work=directory(f"{VAL}/lammps/{VAL_RUN_DIR}/run"),
    log:
        f"{LOGS}/validation/lammps/{VAL_RUN_DIR}.log",
    benchmark:
        f"{BENCH}/validation/lammps/{VAL_RUN_DIR}.tsv"
    params:
        sets=len(VAL_SETS),
        ranks=int(VAL_CFG["lammps_ranks"]),
        out=lambda wc: f"{VAL}/lammps/walls={wc.system}/h_o={wc.h_o}/set={{}}.h5",  # {} = set index
    threads: int(VAL_CFG["lammps_ranks"])
    resources:
        mem_mb=int(RES_CFG["analysis_mem_mb"]),
        runtime=lammps_resources,
    shell:
        "$SILO_PYTHON -m analysis.lammps.run --scene {input.scene} --state {input.state}"
        " --work-dir {output.work} --mode sample --sets {params.sets} --ranks {params.ranks}"
        " --solver {input.solver} --out '{params.out}' > {log} 2>&1"


rule validation_table:
    input:
        validation_inputs,
    output:
        f"{VAL}/lammps.csv",
    log:
        f"{LOGS}/validation/table.log",
    params:
        runs=VAL_RUNS,
        sets=VAL_SETS,
        cg=config["coarse_graining"],
        nsigma=float(VAL_CFG["nsigma"]),
        lmp=LMP,
    resources:
        **analysis_resources(VAL_FRAMES),
    script:
        "../scripts/lammps_validation_table.py"

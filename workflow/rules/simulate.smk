# The solver's stages: build, scenes, fill, equilibrate, ten consecutive sample sets, a snapshot run.

localrules: build_solver, scene, check_scenes


# Runs when build/bin/silo is missing; see warn_if_solver_is_stale in common.smk for why it has no inputs.
rule build_solver:
    output:
        SOLVER,
    log:
        f"{LOGS}/build_solver.log",
    benchmark:
        BENCHMARK["build_solver"]
    params:
        build_type=config["solver"]["build_type"],
    threads: config["solver"]["build_jobs"]
    shell:
        "(cmake -S {REPO} -B {REPO}/build -DCMAKE_BUILD_TYPE={params.build_type}"
        " && cmake --build {REPO}/build -j{threads}) > {log} 2>&1"


# The scene is a parameter of its rule, so a config change redoes exactly the scenes it alters (and
# what follows from them), not every scene. A `run:` block rather than a script: Snakemake reruns a
# script rule whenever the script's mtime is newer (a checkout does that), and a new scene file would
# redo every simulation after it.
rule scene:
    output:
        SCENE,
    params:
        scene=lambda wildcards: build_scene(config, wildcards.walls, wildcards.h_o),
    run:
        Path(output[0]).write_text(dump_scene(params.scene))


# Every scene of the DAG through `silo check` (SCENE_CHECKS, common.smk) before the first simulation.
# At parse time the Snakefile does the same when the solver exists; this rule is for a fresh clone,
# where build_solver makes the solver first, and it is an input of the first simulations only then
# (or once it has been: see SCENE_CHECK_INPUT). A refusal names the config key, in the log and here.
rule check_scenes:
    input:
        solver=SOLVER,
    output:
        SCENES_CHECKED,
    log:
        f"{LOGS}/check_scenes.log",
    benchmark:
        f"{BENCH}/check_scenes.tsv"
    resources:
        mem_mb=200,
        runtime=5,
    run:
        from analysis.config_check import ConfigError
        try:
            checked, cached = check_scenes(SCENE_CHECKS, input.solver, SCENE_CHECK_CACHE)
        except ConfigError as e:
            Path(log[0]).write_text(f"{e}\n")
            raise WorkflowError(str(e)) from None
        Path(log[0]).write_text(f"{len(SCENE_CHECKS)} scenes: {checked} checked by {input.solver}, {cached} cached\n")
        Path(output[0]).write_text("".join(f"{c.label}\n" for c in SCENE_CHECKS))


# The fill is done once per wall type, without the obstacle; equilibrate carves each obstacle in and
# moves the grains it displaces onto free sites above the free surface (docs/cli.md), so every run
# keeps the paper's grain count.
rule fill:
    input:
        solver=SOLVER_INPUT,
        scene=SCENE.replace("{h_o}", "none"),
        checked=SCENE_CHECK_INPUT,
    output:
        state=FILL_STATE,
    log:
        f"{LOGS}/fill/walls={{walls}}.log",
    benchmark:
        BENCHMARK["fill"]
    threads: config["solver"]["threads"]
    shell:
        solver_cmd("fill", "--scene {input.scene} --out {output.state}")


rule equilibrate:
    input:
        solver=SOLVER_INPUT,
        scene=SCENE,
        state=FILL_STATE,
    output:
        state=EQUIL_STATE,
    log:
        f"{LOGS}/equilibrate/{RUN_DIR}.log",
    benchmark:
        BENCHMARK["equilibrate"]
    threads: config["solver"]["threads"]
    shell:
        solver_cmd("equilibrate", "--scene {input.scene} --state {input.state} --out {output.state}")


rule sample:
    input:
        solver=SOLVER_INPUT,
        scene=SCENE,
        state=previous_state,
    output:
        state=SET_STATE,
        frames=SET_FRAMES,
    log:
        f"{LOGS}/sample/{RUN_DIR}/set={{k}}.log",
    benchmark:
        BENCHMARK["sample"]
    threads: config["solver"]["threads"]
    shell:
        solver_cmd("sample", "--scene {input.scene} --state {input.state} --out {output.state}"
                   " --frames-out {output.frames}")


# A short side run from the equilibrated state with full snapshots, for Fig. 1 and the VTU export;
# it branches off the steady run, so the sample sets are not disturbed.
rule snapshot:
    input:
        solver=SOLVER_INPUT,
        scene=SCENE,
        state=EQUIL_STATE,
    output:
        frames=SNAPSHOT,
        state=temp(f"{RES}/snapshots/{RUN_DIR}.state.h5"),
    log:
        f"{LOGS}/snapshot/{RUN_DIR}.log",
    benchmark:
        BENCHMARK["snapshot"]
    params:
        frames=config["snapshot"]["frames"],
        interval=config["snapshot"]["frame_interval"],
    threads: config["solver"]["threads"]
    shell:
        solver_cmd("sample", "--scene {input.scene} --state {input.state} --out {output.state}"
                   " --frames-out {output.frames} --frames {params.frames}"
                   " --frame-interval {params.interval} --snapshot-every 1")

# The solver's stages: build, scenes, fill, equilibrate, consecutive sample sets, a snapshot run.
# fill, equilibrate, sample and scene are the one rule per stage: validation.smk and accuracy.smk
# reuse them (`use rule ... as ... with:`) with their own scenes and paths.

localrules: build_solver, scene, check_scenes


# Builds build/bin/silo when it is missing or its sources' key changed (SOLVER_KEY, common.smk), and
# copies the key next to it (SOLVER_STAMP): the simulations depend on that copy. Its input is the
# key, not the sources: a touch or a checkout that changes no content rebuilds nothing. The source
# and build folders are the binary's grandparent and parent (build/bin/silo). Only the solver is built
# (the tests and benchmarks are outside CMake's default target: tests/run.sh builds them); the command
# itself stays as it was, since a changed command would redo every simulation of a results folder.
rule build_solver:
    input:
        solver_key=SOLVER_KEY,
    output:
        solver=SOLVER,
        stamp=SOLVER_STAMP,
    log:
        f"{LOGS}/build_solver.log",
    benchmark:
        BENCHMARK["build_solver"]
    params:
        build_type=config["solver"]["build_type"],
        source=lambda wildcards, output: Path(output.solver).parents[2],
        build=lambda wildcards, output: Path(output.solver).parents[1],
    threads: config["solver"]["build_jobs"]
    resources:
        **BUILD_RESOURCES,
    shell:
        "(cmake -S {params.source} -B {params.build} -DCMAKE_BUILD_TYPE={params.build_type}"
        " && cmake --build {params.build} -j{threads} && cp {input.solver_key} {output.stamp}) > {log} 2>&1"


# The scene is a parameter of its rule, so a config change redoes exactly the scenes it alters (and
# what follows from them), not every scene; analysis/scene.py (which builds and writes it) is an
# input, so a change of its content redoes them all. write_scene (common.smk) says why `run:`.
rule scene:
    input:
        code=code("analysis/scene.py"),
    output:
        SCENE,
    log:
        f"{LOGS}/scenes/{RUN_DIR}/fill={{fill}}.log",
    params:
        scene=run_scene,
    resources:
        **ANALYSIS_RESOURCES,
    run:
        write_scene(output, params, log)


# Every scene of the DAG through `silo check` (SCENE_CHECKS, common.smk) before the first simulation.
# At parse time the Snakefile does the same when the solver exists; this job is for a fresh clone,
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
        **ANALYSIS_RESOURCES,
    run:
        check_scenes_job(input, output, log)


# The fill is done sampling.fills times per wall type (each its own seed: analysis/sampling.py), without
# the obstacle; equilibrate carves each obstacle into each fill and moves the grains it displaces onto
# free sites above the free surface (docs/cli.md), so every run keeps the paper's grain count.
# The fills and then the equilibrations go first (priority): every set waits on them, and a fill left
# for last makes the whole DAG wait on its chain.
rule fill:
    input:
        **SOLVER_INPUT,
        scene=FILL_SCENE,
        checked=SCENE_CHECK_INPUT,
    output:
        state=FILL_STATE,
    log:
        f"{LOGS}/fill/walls={{system}}/fill={{fill}}.log",
    benchmark:
        BENCHMARK["fill"]
    threads: config["solver"]["threads"]
    priority: 2
    resources:
        **solver_resources("fill", fill_of(run_scene)),
    shell:
        solver_shell("fill", "--scene {input.scene} --out {output.state}")


rule equilibrate:
    input:
        **SOLVER_INPUT,
        scene=SCENE,
        state=FILL_STATE,
    output:
        state=EQUIL_STATE,
    log:
        f"{LOGS}/equilibrate/{RUN_DIR}/fill={{fill}}.log",
    benchmark:
        BENCHMARK["equilibrate"]
    threads: config["solver"]["threads"]
    priority: 1
    resources:
        **solver_resources("equilibrate", run_scene),
    shell:
        solver_shell("equilibrate", "--scene {input.scene} --state {input.state} --out {output.state}")


# One job per set: its benchmark file measures that set (a loop of solver calls in one job would hide
# the CPU time of the calls that have ended), and a killed set is redone alone. Set k runs on the
# scene of its fill, in that fill's chain (analysis/sampling.py).
rule sample:
    input:
        **SOLVER_INPUT,
        scene=scene_of_fill,
        state=chained_state(EQUIL_STATE, SET_STATE, SETS, len(FILLS), EXTRA_FILLS),
    output:
        state=SET_STATE,
        frames=SET_FRAMES,
    log:
        f"{LOGS}/sample/{RUN_DIR}/set={{k}}.log",
    benchmark:
        BENCHMARK["sample"]
    threads: config["solver"]["threads"]
    resources:
        **solver_resources("sample", run_scene),
    shell:
        solver_shell("sample", "--scene {input.scene} --state {input.state} --out {output.state}"
                     " --frames-out {output.frames}")


# A short side run from the equilibrated state of the first fill with full snapshots, for Fig. 1 and
# the VTU export; it branches off the steady run, so the sample sets are not disturbed.
rule snapshot:
    input:
        **SOLVER_INPUT,
        scene=on_fill(SCENE, 0),
        state=on_fill(EQUIL_STATE, 0),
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
    resources:
        **solver_resources("snapshot", run_scene),
    shell:
        solver_shell("sample", "--scene {input.scene} --state {input.state} --out {output.state}"
                     " --frames-out {output.frames} --frames {params.frames}"
                     " --frame-interval {params.interval} --snapshot-every 1")


# Any stretch of a run as full snapshots, for ParaView (report.smk exports it): sample sets first..last
# again, in one solver call from the state set `first` began from, so the same trajectory bit for bit
# (docs/reliability.md: a stopped and continued run gives the same bits), with a full snapshot every
# `every`-th frame. Nothing is kept but the VTU export: the frames and state are temporary.
#   snakemake -c2 results/<run>/vtu-sets/walls=smooth/h_o=5/sets=3-4_every=10/run.pvd
rule stretch_snapshots:
    input:
        **SOLVER_INPUT,
        scene=scene_of_fill,
        state=stretch_start,
    output:
        frames=temp(f"{RES}/snapshots/{STRETCH}.h5"),
        state=temp(f"{RES}/snapshots/{STRETCH}.state.h5"),
    log:
        f"{LOGS}/stretch_snapshots/{STRETCH}.log",
    benchmark:
        f"{BENCH}/stretch_snapshots/{STRETCH}.tsv"
    params:
        frames=stretch_frames,
    threads: config["solver"]["threads"]
    resources:
        **solver_resources("sample", run_scene),
    shell:
        solver_shell("sample", "--scene {input.scene} --state {input.state} --out {output.state}"
                     " --frames-out {output.frames} --frames {params.frames} --snapshot-every {wildcards.every}")

# Paths, run lists and helpers shared by the rule files. REPO comes from the Snakefile.
import itertools
import sys
from pathlib import Path

from snakemake.common import Mode

from analysis.config_check import H_O_LABEL_PATTERN, SceneCheck, check_scenes
from analysis.scene import build_scene, dump_scene, h_o_label

# Scripts run as separate Python processes; they import the analysis package from the repository.
os.environ["PYTHONPATH"] = os.pathsep.join(p for p in (REPO, os.environ.get("PYTHONPATH")) if p)

RUN = config["run"]
RES = f"results/{RUN}"
LOGS = f"logs/{RUN}"
BENCH = f"benchmarks/{RUN}"
SOLVER = f"{REPO}/build/bin/silo"
PYTHON = sys.executable  # the interpreter running Snakemake (Debian's, with numpy, h5py, ...)

WALLS = ["smooth", "rough"]
H_O = [h_o_label(h) for h in config["h_o"]]
H_O_ALL = ["none"] + H_O                       # the no-obstacle reference is always run
SETS = list(range(config["sampling"]["sets"]))
RUNS = list(itertools.product(WALLS, H_O_ALL))
SNAPSHOT_RUNS = [(s["walls"], h_o_label(s["h_o"])) for s in config["snapshot"]["runs"]]  # checked: check_config

wildcard_constraints:
    walls="smooth|rough",
    h_o="none|" + H_O_LABEL_PATTERN,
    k=r"\d+",

# Where everything lies (docs/pipeline.md). Wildcards name the physics.
RUN_DIR = "walls={walls}/h_o={h_o}"
SCENE = f"{RES}/scenes/walls={{walls}}/h_o={{h_o}}.yaml"
FILL_STATE = f"{RES}/states/walls={{walls}}/fill.h5"
EQUIL_STATE = f"{RES}/states/{RUN_DIR}/equilibrate.h5"
SET_STATE = f"{RES}/states/{RUN_DIR}/set={{k}}.h5"
SET_FRAMES = f"{RES}/frames/{RUN_DIR}/set={{k}}.h5"
SET_PROFILE = f"{RES}/cg/{RUN_DIR}/set={{k}}.profile.csv"
SET_SCALARS = f"{RES}/cg/{RUN_DIR}/set={{k}}.scalars.csv"
SNAPSHOT = f"{RES}/snapshots/{RUN_DIR}.h5"
VTU_DIR = f"{RES}/vtu/{RUN_DIR}"
TABLES = f"{RES}/tables"
FIGURES = f"{RES}/figures"
FIGURE_NAMES = ["fig1", "fig2", "fig3", "fig4", "fig5"]
BENCHMARK = {   # one file per job, read back by the report's cost table
    "build_solver": f"{BENCH}/build_solver.tsv",
    "fill": f"{BENCH}/fill/walls={{walls}}.tsv",
    "equilibrate": f"{BENCH}/equilibrate/{RUN_DIR}.tsv",
    "sample": f"{BENCH}/sample/{RUN_DIR}/set={{k}}.tsv",
    "snapshot": f"{BENCH}/snapshot/{RUN_DIR}.tsv",
    "coarse_grain": f"{BENCH}/coarse_grain/{RUN_DIR}/set={{k}}.tsv",
    "combine_sets": f"{BENCH}/combine_sets.tsv",
    "figure": f"{BENCH}/figures/{{fig}}.tsv",
}

# A rebuilt solver does not by itself redo the simulations (it would throw away hours of runs for a
# refactoring); force them with `-R fill` after a change of physics. See docs/pipeline.md.
SOLVER_INPUT = ancient(SOLVER)


def warn_if_solver_is_stale():
    """build_solver runs when the binary is missing (a fresh clone). It has no source inputs on
    purpose: Snakemake 7.21 schedules nothing downstream of an ancient() input in the run that
    rebuilds it, so an automatic rebuild would stop the pipeline after the build. Say so instead."""
    if not os.path.exists(SOLVER):
        return
    root, built = Path(REPO), os.path.getmtime(SOLVER)
    sources = [root / "CMakeLists.txt", *(p for p in (root / "solver").rglob("*") if p.is_file())]
    newer = [str(p.relative_to(root)) for p in sources if p.exists() and p.stat().st_mtime > built]
    if newer:
        logger.warning(f"{SOLVER} is older than {', '.join(newer[:3])}{' ...' if len(newer) > 3 else ''}: "
                       "rebuild it (cmake --build build, or snakemake -R build_solver) if that matters")


warn_if_solver_is_stale()


def code(*paths):
    """Code a rule's output depends on, as inputs, so that a job reruns when it changes: Snakemake 7.21
    compares the mtime of a rule's own `script:` file, but not of the modules it imports, nor of a
    script called from `shell:` or named through a placeholder."""
    return [f"{REPO}/{p}" for p in paths]


def per_set(pattern):
    """pattern expanded over every run and sample set."""
    return [pattern.format(walls=w, h_o=h, k=k) for w, h in RUNS for k in SETS]


def per_run(pattern):
    return [pattern.format(walls=w, h_o=h) for w, h in RUNS]


def previous_state(wildcards):
    """Set k continues from the state set k-1 left (set 0 from the equilibrated state), so the sets
    are consecutive stretches of one steady run and a killed set is redone alone."""
    k = int(wildcards.k)
    if k >= len(SETS):
        raise WorkflowError(f"set={k} is beyond sampling.sets={len(SETS)}")
    if k == 0:
        return EQUIL_STATE.format(walls=wildcards.walls, h_o=wildcards.h_o)
    return SET_STATE.format(walls=wildcards.walls, h_o=wildcards.h_o, k=k - 1)


def stage_benchmarks(wildcards=None):
    """The benchmark file of every job the report prices, by stage. The build is priced only when
    this pipeline ran it (see report_md): requiring its benchmark would force a rebuild."""
    return {
        "fill": [BENCHMARK["fill"].format(walls=w) for w in WALLS],
        "equilibrate": per_run(BENCHMARK["equilibrate"]),
        "sample": per_set(BENCHMARK["sample"]),
        "snapshot": [BENCHMARK["snapshot"].format(walls=w, h_o=h) for w, h in SNAPSHOT_RUNS],
        "coarse_grain": per_set(BENCHMARK["coarse_grain"]),
        "combine_sets": [BENCHMARK["combine_sets"]],
        "figures": [BENCHMARK["figure"].format(fig=f) for f in FIGURE_NAMES],
    }


def solver_cmd(stage, args):
    """One solver call; its progress lines and errors go to the job's log."""
    return f"{SOLVER} {stage} {args} --threads {{threads}} > {{log}} 2>&1"


def all_targets(wildcards):
    figures = [f"{FIGURES}/{f}.{ext}" for f in FIGURE_NAMES for ext in ("png", "pdf")]
    vtu = [VTU_DIR.format(walls=w, h_o=h) for w, h in SNAPSHOT_RUNS]
    return figures + vtu + [f"{TABLES}/claims.csv", f"{RES}/REPORT.md"]


# Every scene the DAG builds (the rule files add theirs: validation.smk, accuracy.smk), checked by the
# solver itself (`silo check`) before any job: at parse time when build/bin/silo exists (the Snakefile
# calls check_scenes_now after including the rule files; scenes it accepted are cached by content in
# .snakemake/silo-check/), else by the check_scenes rule, on which every first simulation depends.
SCENE_CHECKS = [
    SceneCheck(SCENE.format(walls=w, h_o=h), build_scene(config, w, h), w,
               "h_o" if h == "none" else f"h_o[{H_O.index(h)}]")
    for w, h in RUNS
]
SCENES_CHECKED = f"{RES}/scenes/checked.txt"
# The flag is an input of the first simulations only where it can matter (no solver yet) or already
# is one: a new input would make Snakemake 7.21 rerun every existing fill (the set of inputs changed).
# ancient(): a re-check (after a rebuild) does not redo them.
SCENE_CHECK_INPUT = [ancient(SCENES_CHECKED)] if not os.path.exists(SOLVER) or os.path.exists(SCENES_CHECKED) else []
SCENE_CHECK_CACHE = ".snakemake/silo-check"


def check_scenes_now():
    """At parse time, in the Snakemake the user started: a job's own Snakemake (a run: job, a cluster
    job) reads this file again, and check_scenes must then report into its log."""
    if os.path.exists(SOLVER) and workflow.mode == Mode.default:
        check_scenes(SCENE_CHECKS, SOLVER, SCENE_CHECK_CACHE)

# Paths, run lists, the scenes of every study, the cost model behind `resources:`, and every helper
# function the rule files use (they define none). REPO and the validated config come before it.
import itertools
import math
import re
import shutil
from pathlib import Path

from snakemake.common import Mode

from analysis.config_check import (H_O_LABEL_PATTERN, author_env, check_accuracy_cost,
                                   check_scenes, check_validation, resolve_roles)
from analysis import extension, figures, solver_key, studies
from analysis.claims import STATEMENTS
from analysis.coarse import bin_centres
from analysis.sampling import fill_of_set, sets_of_fill, sets_per_fill, starts_chain
from analysis.scene import build_scene, dump_scene, h_o_label

PYTHON = sys.executable  # the interpreter running Snakemake (Debian's, with numpy, h5py, ...)
# Scripts run as separate Python processes: they import the analysis package from the repository, and
# a `shell:` calls them with $SILO_PYTHON, PYTHON (in the environment rather than in `params:`, where
# another path to the same interpreter would redo the jobs).
os.environ.update(PYTHONPATH=os.pathsep.join(p for p in (REPO, os.environ.get("PYTHONPATH")) if p),
                  SILO_PYTHON=PYTHON)
# The sample sets' author (h5md/author, docs/output-format.md): the config's `author:` as H5MD_AUTHOR
# and H5MD_EMAIL in every job's environment (an email of the caller's environment does not outlive
# another name); none: what the caller's environment has, else the solver's passwd entry. Metadata:
# a change redoes nothing, the sets made from then on carry it.
AUTHOR_ENV = author_env(config["author"])
if AUTHOR_ENV:
    if "H5MD_EMAIL" not in AUTHOR_ENV:
        os.environ.pop("H5MD_EMAIL", None)
    os.environ.update(AUTHOR_ENV)

RUN = config["run"]
RES = f"results/{RUN}"
LOGS = f"logs/{RUN}"
BENCH = f"benchmarks/{RUN}"
SOLVER = f"{REPO}/build/bin/silo"

SYSTEMS = list(config["systems"])               # the systems, in the config's order (names checked by the schema)
H_O = [h_o_label(h) for h in config["h_o"]]
H_O_ALL = ["none"] + H_O                       # the no-obstacle reference is always run
SETS = list(range(config["sampling"]["sets"]))
# independent fills per system; a run's sets are split evenly over them (analysis/sampling.py)
FILLS = list(range(config["sampling"]["fills"]))
# the budgeted extension (extend.smk, analysis/extension.py): its rounds may add fills beyond FILLS, each
# numbered on (analysis/sampling.py:extension_fills); round r's claims are decided at LOOK_LEVELS[r]
EXT_CFG = config["claims"]["extend"]
ROUNDS = int(EXT_CFG["rounds"])
EXTRA_FILLS = ROUNDS * int(EXT_CFG["fills_per_round"])
LOOK_LEVELS = extension.look_levels(float(config["claims"]["alpha"]), ROUNDS)
RUNS = list(itertools.product(SYSTEMS, H_O_ALL))
SNAPSHOT_RUNS = [(s["system"], h_o_label(s["h_o"])) for s in config["snapshot"]["runs"]]  # checked: check_config
# The systems that play the claims' smooth and rough roles (claims.roles; None: no system plays it)
CLAIM_ROLES = resolve_roles(config, USER_ROLES)

wildcard_constraints:
    system="|".join(re.escape(w) for w in SYSTEMS),
    h_o=f"none|{H_O_LABEL_PATTERN}",
    k="[0-9]+",
    fill="[0-9]+",
    first="[0-9]+",
    last="[0-9]+",
    every="[1-9][0-9]*",
    knob="dt|k_n|fill",
    value=r"[0-9.eE+-]+",

# Where everything lies (docs/pipeline.md). Wildcards name the physics.
RUN_DIR = "walls={system}/h_o={h_o}"
# a scene, fill and equilibrated state per fill (its seed: analysis/sampling.py); the sets of a run
# are numbered over all its fills' chains
SCENE = f"{RES}/scenes/walls={{system}}/h_o={{h_o}}/fill={{fill}}.yaml"
FILL_SCENE = f"{RES}/scenes/walls={{system}}/h_o=none/fill={{fill}}.yaml"
FILL_STATE = f"{RES}/states/walls={{system}}/fill={{fill}}.h5"
EQUIL_STATE = f"{RES}/states/{RUN_DIR}/fill={{fill}}/equilibrate.h5"
SET_STATE = f"{RES}/states/{RUN_DIR}/set={{k}}.h5"
SET_FRAMES = f"{RES}/frames/{RUN_DIR}/set={{k}}.h5"
SET_PROFILE = f"{RES}/cg/{RUN_DIR}/set={{k}}.profile.csv"
SET_SCALARS = f"{RES}/cg/{RUN_DIR}/set={{k}}.scalars.csv"
SET_SERIES = f"{RES}/cg/{RUN_DIR}/set={{k}}.series.csv"   # the central bin frame by frame (independence)
SNAPSHOT = f"{RES}/snapshots/{RUN_DIR}.h5"
VTU_DIR = f"{RES}/vtu/{RUN_DIR}"
# Any stretch of a run for ParaView: sample sets first..last again from the state set `first` began from
# (bitwise the same trajectory), every `every`-th frame a full snapshot (simulate.smk, report.smk)
STRETCH = f"{RUN_DIR}/sets={{first}}-{{last}}_every={{every}}"
STRETCH_VTU_DIR = f"{RES}/vtu-sets/{STRETCH}"
TABLES = f"{RES}/tables"
FIGURES = f"{RES}/figures"
# The report's figures, each declared once (workflow/report/figures.yaml, analysis/figures.py)
try:
    FIGURE_REGISTRY = figures.load(f"{REPO}/workflow/report/figures.yaml", claim_numbers=set(STATEMENTS))
except ValueError as e:
    refuse(e)
FIGURE_NAMES = list(FIGURE_REGISTRY)
BENCHMARK = {   # one file per job, read back by the report's cost table
    "build_solver": f"{BENCH}/build_solver.tsv",
    "fill": f"{BENCH}/fill/walls={{system}}/fill={{fill}}.tsv",
    "equilibrate": f"{BENCH}/equilibrate/{RUN_DIR}/fill={{fill}}.tsv",
    "sample": f"{BENCH}/sample/{RUN_DIR}/set={{k}}.tsv",
    "snapshot": f"{BENCH}/snapshot/{RUN_DIR}.tsv",
    "coarse_grain": f"{BENCH}/coarse_grain/{RUN_DIR}/set={{k}}.tsv",
    "combine_sets": f"{BENCH}/combine_sets.tsv",
    "figure": f"{BENCH}/figures/{{fig}}.tsv",
}

# ------------------------------------------------------------------------------ the solver and its key
# The solver's sources by content (analysis/solver_key.py): SOLVER_KEY is rewritten at parse
# time only when a source changed, and is the input of build_solver, which copies it next to the
# binary (SOLVER_STAMP: what the binary was built from). Every job that runs the solver takes the
# stamp as an input: a rebuild after a source change redoes them in the same invocation, while a
# touch or a checkout with the same content rebuilds and redoes nothing. The binary itself is an
# ancient() input of those jobs: a missing binary is built first, and one rebuilt by hand
# (cmake --build build) from the same sources does not by itself redo hours of simulations.
# Not the binary alone: Snakemake 7.21 schedules nothing downstream of a job whose outputs reach
# the next jobs only through ancient() inputs, even jobs that must run for reasons of their own.
SOLVER_KEY = f"{RES}/solver.sha256"
SOLVER_STAMP = f"{SOLVER}.sha256"
SOLVER_INPUT = {"solver": ancient(SOLVER), "solver_stamp": SOLVER_STAMP}


def refresh_solver_key():
    """In the Snakemake the user started (not in a cluster job's own Snakemake, which reads this file
    again): rewrite the key when the sources changed; say so."""
    if workflow.mode == Mode.default and solver_key.refresh(SOLVER_KEY, REPO):
        logger.info(f"{SOLVER_KEY}: the solver's sources changed (or a new run): what uses the solver is redone")


def solver_shell(stage, args):
    """One solver call; its progress lines and errors go to the job's log."""
    return f"{{input.solver}} {stage} {args} --threads {{threads}} > {{log}} 2>&1"


# --------------------------------------------------------------------------------------- the studies
# Optional sections: every key has a default in the schema (validate(..., set_default=True)).
VAL_CFG = config["validation"]
ACC_CFG = config["accuracy_cost"]
RES_CFG = config["resources"]


def study_on(name):
    """validation / accuracy_cost: in the DAG's default target (report.<name>) or configured by the user."""
    return bool(config["report"][name]) or name in USER_SECTIONS


VAL = f"{RES}/validation"
VAL_SETS = list(range(int(VAL_CFG["sets"])))
VAL_RUNS = studies.validation_runs(config)
LMP = shutil.which("lmp")

ACC = f"{RES}/accuracy-cost"
ACC_REF = studies.accuracy_reference(config)
ACC_VARIANTS = studies.accuracy_variants(config)
ACC_DIR = studies.ACCURACY_DIR


def system_overrides(system):
    """The `scene:` overrides of `system` (a refusal of a key they set names systems.<system>.scene.<key>)."""
    return studies.system_overrides(config, system)


def on_fill(pattern, fill):
    """pattern with its {fill} set (the other wildcards left to format)."""
    return pattern.replace("{fill}", str(int(fill)))


def fill_index(wildcards):
    """The fill a job works on: its `fill` wildcard, else that of its set `k` (analysis/sampling.py),
    else that of a stretch's first set, else fill 0 (the snapshot runs)."""
    if wildcards.get("fill") is not None:
        return int(wildcards.fill)
    k = wildcards.get("k", wildcards.get("first"))
    return fill_of_set(int(k), len(SETS), len(FILLS), EXTRA_FILLS) if k is not None else 0


def run_scene(wildcards, h_o=None):
    """The scene of one run of the main DAG on its fill (h_o="none": the fill's)."""
    return build_scene(config, wildcards.system, h_o or wildcards.h_o, fill_index(wildcards))


def scene_of_fill(wildcards):
    """The scene file of a job's run on its fill (fill_index)."""
    return SCENE.format(system=wildcards.system, h_o=wildcards.h_o, fill=fill_index(wildcards))


def validation_scene(wildcards, h_o=None):
    """A run of the cross-validation (analysis/studies.py): the main scene, a lower fill, its own sampling."""
    return studies.validation_scene(config, wildcards.system, h_o or wildcards.h_o)


def acc_scene(wildcards, h_o=None):
    """The accuracy-cost reference scene with one knob changed (h_o="none": its fill; analysis/studies.py)."""
    return studies.accuracy_scene(config, wildcards.knob, wildcards.value, h_o=h_o)


def fill_of(scene_of):
    """The fill scene (no obstacle) of a study's scene function."""
    return lambda wildcards: scene_of(wildcards, h_o="none")


def write_scene(output, params, log):
    """The `run:` of the scene rules: a scene is a parameter of its job (so a config change redoes
    exactly the scenes it alters), written in Snakemake's own process: a `script:` would be redone
    whenever the script file is newer (a checkout), and every simulation after it."""
    Path(output[0]).write_text(dump_scene(params.scene))
    Path(log[0]).write_text(f"{output[0]}: {params.scene['name']}, {params.scene['grains']['count']} grains\n")


def chained_state(equilibrated, set_state, sets, fills=1, extra_fills=0):
    """The input state of sample set k: set k continues from the state set k-1 left, and the first set
    of each fill's chain from that fill's equilibrated state (analysis/sampling.py), so the sets are
    consecutive stretches of one steady run per fill and a killed set is redone alone. extra_fills: the
    fills the extension's rounds may add (their sets numbered on)."""
    def state(wildcards):
        k = int(wildcards.k)
        most = len(sets) + extra_fills * sets_per_fill(len(sets), fills)
        if k >= most:
            raise WorkflowError(f"set={k} is beyond the {len(sets)} sample sets of this study"
                                + (f" and the {most - len(sets)} of its extension" if extra_fills else ""))
        if starts_chain(k, len(sets), fills, extra_fills):
            return equilibrated.format(**wildcards, fill=fill_of_set(k, len(sets), fills, extra_fills))
        return set_state.format(**{**wildcards, "k": k - 1})
    return state


def code(*paths):
    """Code a rule's output depends on, as inputs, so that a job reruns when it changes: Snakemake 7.21
    compares the mtime of a rule's own `script:` file, but not of the modules it imports, nor of a
    script called from `shell:` or named through a placeholder. Small files: a touch or a checkout
    with the same content reruns nothing (their content is recorded)."""
    return [f"{REPO}/{p}" for p in paths]


def stretch_start(wildcards):
    """The state sample set `first` of a stretch began from; first..last must be sets of one fill's
    chain of the run."""
    first, last = int(wildcards.first), int(wildcards.last)
    if not 0 <= first <= last < len(SETS):
        raise WorkflowError(f"sets={first}-{last}: expected 0 <= first <= last < {len(SETS)} (sampling.sets)")
    fill = fill_of_set(first, len(SETS), len(FILLS))
    if fill_of_set(last, len(SETS), len(FILLS)) != fill:
        m = sets_per_fill(len(SETS), len(FILLS))
        raise WorkflowError(f"sets={first}-{last}: a stretch is one fill's consecutive sets (fill {fill}: sets "
                            f"{fill * m}-{fill * m + m - 1}; sampling.fills = {len(FILLS)})")
    run = {"system": wildcards.system, "h_o": wildcards.h_o}
    if starts_chain(first, len(SETS), len(FILLS)):
        return EQUIL_STATE.format(**run, fill=fill)
    return SET_STATE.format(**run, k=first - 1)


def stretch_frames(wildcards):
    """Frames of a stretch: the sets' frames together (the scene's sample.frames each)."""
    return (int(wildcards.last) - int(wildcards.first) + 1) * int(run_scene(wildcards)["sample"]["frames"])


def per_set(pattern):
    """pattern expanded over every run and sample set."""
    return [pattern.format(system=w, h_o=h, k=k) for w, h in RUNS for k in SETS]


def per_run(pattern):
    return [pattern.format(system=w, h_o=h) for w, h in RUNS]


def per_fill(pattern):
    """pattern expanded over every system and fill (the fills)."""
    return [pattern.format(system=w, fill=f) for w in SYSTEMS for f in FILLS]


def per_run_fill(pattern):
    """pattern expanded over every run and fill (the equilibrated states)."""
    return [pattern.format(system=w, h_o=h, fill=f) for w, h in RUNS for f in FILLS]


def sample_design(system):
    """A system's sampling, for the power analysis (statistics.smk): the set length in time units
    (frames x frame_interval x dt of its scene), frames per set, runs and sets."""
    sc = build_scene(config, system, "none")
    smp = sc["sample"]
    return {"set_length": float(smp["frames"]) * float(smp["frame_interval"]) * float(sc["integration"]["dt"]),
            "frames": int(smp["frames"]), "runs": len(H_O_ALL), "sets": len(SETS), "fills": len(FILLS)}


def stage_benchmarks():
    """The benchmark file of every job the report prices, by stage. The build is priced only when
    this pipeline ran it (see report_md): requiring its benchmark would force a rebuild."""
    return {
        "fill": per_fill(BENCHMARK["fill"]),
        "equilibrate": per_run_fill(BENCHMARK["equilibrate"]),
        "sample": per_set(BENCHMARK["sample"]),
        "snapshot": [BENCHMARK["snapshot"].format(system=w, h_o=h) for w, h in SNAPSHOT_RUNS],
        "coarse_grain": per_set(BENCHMARK["coarse_grain"]),
        "combine_sets": [BENCHMARK["combine_sets"]],
        "figures": [BENCHMARK["figure"].format(fig=f) for f in FIGURE_NAMES],
    }


def report_sections(wildcards):
    """The optional sections of REPORT.md (config `report:`): their tables and figure."""
    files = {}
    if config["report"]["validation"]:
        files["validation"] = f"{RES}/validation/lammps.csv"
    if config["report"]["accuracy_cost"]:
        files["accuracy_csv"] = f"{ACC}/accuracy-cost.csv"
        files["accuracy_png"] = f"{ACC}/accuracy-cost.png"
        files["accuracy_decision_csv"] = f"{ACC}/decision.csv"
        files["accuracy_decision_png"] = f"{ACC}/decision.png"
    if ROUNDS:
        files.update({f"extension_{k}": f"{EXT}/{name}" for k, name in
                      (("rounds", "rounds.csv"), ("plans", "plans.csv"), ("calibration", "calibration.csv"),
                       ("md", "extension.md"))})
    if config["report"]["claim3_study"]:
        files.update({f"claim3_{k}": f"{TABLES}/{name}" for k, name in
                      (("csv", "claim3.csv"), ("tests", "claim3_tests.csv"), ("engines", "claim3_engines.csv"),
                       ("md", "claim3.md"))})
    return files


# What publish.smk copies into report.publish, as {path relative to results/<run>/ -> source}
PUBLISH_DIR = config["report"]["publish"]
# with the per-set values every verdict reads (sets, profiles_sets, series, independence): a test
# recomputes every verdict from the published copy alone
PUBLISHED_TABLES = ["runs", "profiles", "sets", "profiles_sets", "series", "claims", "claims_tests", "calibration",
                    "power", "power_claims", "power_cost", "independence", "steadiness", "costs", "fills"]
PUBLISHED_FIGURES = FIGURE_NAMES + ["steadiness"]


def published():
    files = {"REPORT.md": f"{RES}/REPORT.md"}
    files.update({f"figures/{f}.png": f"{FIGURES}/{f}.png" for f in PUBLISHED_FIGURES})
    files.update({f"tables/{t}.csv": f"{TABLES}/{t}.csv" for t in PUBLISHED_TABLES})
    # the optional sections' tables and figures (config report:), which REPORT.md links
    files.update({os.path.relpath(p, RES): p for p in report_sections(None).values()})
    return files


def published_inputs():
    """published() as named inputs (a name may not hold a dot or a slash)."""
    return {re.sub(r"\W", "_", rel): src for rel, src in published().items()}


def all_targets(wildcards):
    figures = [f"{FIGURES}/{f}.{ext}" for f in FIGURE_NAMES for ext in ("png", "pdf")]
    vtu = [VTU_DIR.format(system=w, h_o=h) for w, h in SNAPSHOT_RUNS]
    publish = [f"{PUBLISH_DIR}/{rel}" for rel in published()] if PUBLISH_DIR else []
    steadiness = [f"{FIGURES}/steadiness.png", f"{FIGURES}/steadiness.pdf", f"{TABLES}/steadiness.csv"]
    return figures + vtu + steadiness + [f"{TABLES}/claims.csv", f"{TABLES}/power.csv", f"{TABLES}/independence.csv",
                                         f"{TABLES}/calibration.csv",
                                         f"{RES}/REPORT.md", f"{RES}/REPORT.html"] + publish


def validation_inputs(wildcards):
    """Both engines' sets of every validation run; nothing where `lmp` is absent (the table says so)."""
    if LMP is None:
        return []
    return [f"{VAL}/{eng}/walls={w}/h_o={h}/set={k}.h5"
            for w, h in VAL_RUNS for eng in ("ours", "lammps") for k in VAL_SETS]


def acc_reference():
    """The reference run of the accuracy-cost study: its sets, the fill and equilibrated states of its
    first fill and the benchmark files of that fill, its equilibration and each set (a setting is
    priced as one chain: one fill, one equilibration and the sets, as its variants run)."""
    w, h = ACC_REF
    return {
        "sets": [SET_FRAMES.format(system=w, h_o=h, k=k) for k in SETS],
        "states": [FILL_STATE.format(system=w, fill=0), EQUIL_STATE.format(system=w, h_o=h, fill=0)],
        "bench": [BENCHMARK["fill"].format(system=w, fill=0), BENCHMARK["equilibrate"].format(system=w, h_o=h, fill=0)]
        + [BENCHMARK["sample"].format(system=w, h_o=h, k=k) for k in SETS],
    }


# ------------------------------------------------------------- the budgeted extension (extend.smk)
EXT = f"{RES}/extension"
ROUND_DIR = f"{EXT}/round={{round}}"
PLAN = f"{ROUND_DIR}/plan.yaml"


def plan_of(round_):
    """The plan written after round `round_` (its checkpoint: the DAG waits for it)."""
    return extension.read_plan(checkpoints.extension_plan.get(round=round_).output[0])


def run_of(name):
    """(system, h_o label) of a run named walls/h_o, as the plans name them."""
    w, h = name.split("/")
    return w, h


def round_sets(q, patterns):
    """patterns over every set round q >= 1 added (its plan, written after round q - 1, says which runs and fills)."""
    p = plan_of(q - 1)
    return [pat.format(system=w, h_o=h, k=k) for w, h in map(run_of, p["runs"]) for f in p["fills"]
            for k in sets_of_fill(f, len(SETS), len(FILLS)) for pat in patterns]


def extension_sets(wildcards, patterns):
    """patterns over every set the rounds 1..round added."""
    return [x for q in range(1, int(wildcards.round) + 1) for x in round_sets(q, patterns)]


def extension_job_benchmarks(q):
    """The benchmark files of the jobs round q >= 1 added: a fill per system it extends, and per run an
    equilibration, the sets and their coarse graining."""
    p = plan_of(q - 1)
    runs = list(map(run_of, p["runs"]))
    return ([BENCHMARK["fill"].format(system=w, fill=f) for w in dict.fromkeys(w for w, _ in runs) for f in p["fills"]]
            + [BENCHMARK["equilibrate"].format(system=w, h_o=h, fill=f) for w, h in runs for f in p["fills"]]
            + round_sets(q, [BENCHMARK["sample"], BENCHMARK["coarse_grain"]]))


def round_tables(wildcards):
    """A round's per-set tables: the base design's (round 0) or the extension's (extension_tables)."""
    if int(wildcards.round) == 0:
        return {"sets": f"{TABLES}/sets.csv", "profiles_sets": f"{TABLES}/profiles_sets.csv"}
    return {"sets": f"{ROUND_DIR}/sets.csv".format(round=wildcards.round),
            "profiles_sets": f"{ROUND_DIR}/profiles_sets.csv".format(round=wildcards.round)}


def round_claims_inputs(wildcards):
    r = int(wildcards.round)
    if r > ROUNDS:
        raise WorkflowError(f"round={r}: claims.extend.rounds is {ROUNDS}")
    out = round_tables(wildcards)
    if r > 0:   # the tests decided before keep their verdicts
        out["previous"] = f"{EXT}/round={r - 1}/claims_tests.csv"
    return out


# ----------------------------------------------------------------------------------- resources
# What a job asks a cluster for (mem_mb, runtime in minutes), from the config's sizes and the cost
# model in the config's `resources:` section (defaults in the schema, from the measured costs of
# docs/performance.md): overhead_minutes + margin x the estimated seconds. A solver job's time is
# grains x steps x solver_ns_per_particle_step at one thread (more threads only shorten it), its
# steps the bound of its stage: fill.max_time / dt (it stops earlier once at rest), equilibrate's
# time (fixed_time) or max_time (steady_flow) / dt, a set's frames x frame_interval.

def minutes(seconds):
    return int(math.ceil(float(RES_CFG["overhead_minutes"]) + float(RES_CFG["margin"]) * seconds / 60.0))


def stage_steps(scene, stage):
    dt = float(scene["integration"]["dt"])
    if stage == "fill":
        return float(scene["fill"]["max_time"]) / dt
    if stage == "equilibrate":
        eq = scene["equilibrate"]
        return float(eq["time"] if eq["criterion"] == "fixed_time" else eq["max_time"]) / dt
    if stage == "sample":
        return float(scene["sample"]["frames"]) * float(scene["sample"]["frame_interval"])
    if stage == "snapshot":
        return float(config["snapshot"]["frames"]) * float(config["snapshot"]["frame_interval"])
    raise ValueError(stage)


def solver_runtime(stage, scene_of):
    """runtime (minutes) of a solver job of `stage`, whose scene is scene_of(wildcards)."""
    def runtime(wildcards):
        sc = scene_of(wildcards)
        particle_steps = float(sc["grains"]["count"]) * stage_steps(sc, stage)
        return minutes(particle_steps * float(RES_CFG["solver_ns_per_particle_step"]) * 1e-9)
    return runtime


def solver_mem_mb(scene_of):
    return lambda wildcards: int(math.ceil(float(RES_CFG["solver_mem_mb"])
                                           + float(RES_CFG["solver_kb_per_grain"]) * scene_of(wildcards)["grains"]["count"] / 1000.0))


def solver_resources(stage, scene_of):
    return {"mem_mb": solver_mem_mb(scene_of), "runtime": solver_runtime(stage, scene_of)}


def analysis_resources(frames=0):
    """An analysis job that coarse-grains `frames` frames (0: tables, figures, the report)."""
    return {"mem_mb": int(RES_CFG["analysis_mem_mb"]),
            "runtime": minutes(frames * float(RES_CFG["analysis_ms_per_frame"]) * 1e-3)}


ANALYSIS_RESOURCES = analysis_resources()
BUILD_RESOURCES = {"mem_mb": int(RES_CFG["build_mem_mb"]) * int(config["solver"]["build_jobs"]),
                   "runtime": int(RES_CFG["build_minutes"])}
FRAMES = int(config["scene"]["sample"]["frames"])
VAL_FRAMES = len(VAL_RUNS) * len(VAL_SETS) * int(VAL_CFG["frames"]) * 2    # both engines' sets
ACC_FRAMES = len(SETS) * FRAMES * (1 + sum(len(ACC_CFG[k]) for k in ("frames", "interval", "w")) + len(ACC_VARIANTS))


def lammps_resources(wildcards):
    """validation_lammps: every set of one run in LAMMPS (one rank's time), then their conversion."""
    sc = validation_scene(wildcards)
    particle_steps = float(sc["grains"]["count"]) * len(VAL_SETS) * stage_steps(sc, "sample")
    frames = len(VAL_SETS) * int(sc["sample"]["frames"])
    return minutes(particle_steps * float(RES_CFG["lammps_ns_per_particle_step"]) * 1e-9
                   + frames * float(RES_CFG["analysis_ms_per_frame"]) * 1e-3)


# ------------------------------------------------------------------------------- the solver's check
# Every scene the DAG builds (validation.smk and accuracy.smk add theirs), checked by the solver
# itself (`silo check`) before any job: at parse time when build/bin/silo exists (the Snakefile calls
# check_scenes_now after including the rule files; scenes it accepted are cached by content in
# .snakemake/silo-check/), else by the check_scenes job, on which every first simulation depends.
SCENE_CHECKS = studies.main_checks(config, SCENE)
SCENES_CHECKED = f"{RES}/scenes/checked.txt"
# The flag is an input of the first simulations only where it can matter (no solver yet) or already
# is one: a new input would make Snakemake 7.21 rerun every existing fill (the set of inputs changed).
# ancient(): a re-check (after a rebuild) does not redo them.
SCENE_CHECK_INPUT = [ancient(SCENES_CHECKED)] if not os.path.exists(SOLVER) or os.path.exists(SCENES_CHECKED) else []
SCENE_CHECK_CACHE = ".snakemake/silo-check"


def check_scenes_now():
    """At parse time, in the Snakemake the user started: a job's own Snakemake (a cluster job) reads
    this file again, and check_scenes must then report into its log."""
    if os.path.exists(SOLVER) and workflow.mode == Mode.default:
        check_scenes(SCENE_CHECKS, SOLVER, SCENE_CHECK_CACHE)


def check_scenes_job(input, output, log):
    """The `run:` of check_scenes: every scene through the freshly built solver; a refusal names the
    config key, in the log and on the terminal."""
    try:
        checked, cached = check_scenes(SCENE_CHECKS, input.solver, SCENE_CHECK_CACHE)
    except ConfigError as e:
        Path(log[0]).write_text(f"{e}\n")
        raise WorkflowError(str(e)) from None
    Path(log[0]).write_text(f"{len(SCENE_CHECKS)} scenes: {checked} checked by {input.solver}, {cached} cached\n")
    Path(output[0]).write_text("".join(f"{c.label}\n" for c in SCENE_CHECKS))

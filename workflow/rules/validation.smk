# Cross-validation against LAMMPS (issue 4, part 2): a reduced silo (the paper's width, aperture
# and obstacle, a lower fill), both wall types, no obstacle and h_o = 5 d; both engines run the
# same number of sample sets from the same equilibrated state, and the steady flow rate and the
# exit v_y and phi profiles are compared with error bars from the sets (docs/lammps.md).
#
#   snakemake results/<run>/validation/lammps.csv
#
# Where `lmp` is not on PATH the target is still made: a one-row CSV that says the comparison was
# skipped and why (and nothing is simulated). Config (all optional), under `validation:`:
#   count_fraction  grains as a fraction of systems.<walls>.count (lower fill)     [0.3]
#   top_y           top of the periodic box of the reduced silo                   [150]
#   runs            [[walls, h_o], ...]                                 [smooth/rough x none/5]
#   sets, frames, frame_interval   sampling of both engines         [5, 100, scene's interval]
#   lammps_ranks    MPI ranks for LAMMPS                                             [1]
#   nsigma          agreement threshold in combined standard errors                 [2]
import shutil
from types import SimpleNamespace

from analysis.config_check import SceneCheck, check_validation, section_on
from analysis.scene import build_scene, h_o_label

localrules: validation_scene, validation_table

_VAL_DEFAULTS = {
    "count_fraction": 0.3,
    "top_y": 150,
    "runs": [["smooth", "none"], ["smooth", 5], ["rough", "none"], ["rough", 5]],
    "sets": 5,
    "frames": 100,
    "frame_interval": None,
    "lammps_ranks": 1,
    "nsigma": 2.0,
}
VAL_CFG = {**_VAL_DEFAULTS, **(config.get("validation") or {})}
refusing(check_validation, config, VAL_CFG)
VAL = f"{RES}/validation"
VAL_RUN_DIR = "walls={walls}/h_o={h_o}"
VAL_SETS = list(range(int(VAL_CFG["sets"])))
VAL_RUNS = [(str(w), h_o_label(h)) for w, h in VAL_CFG["runs"]]
LMP = shutil.which("lmp")


def validation_scene(wildcards):
    sc = build_scene(config, wildcards.walls, wildcards.h_o)
    sc["grains"]["count"] = int(round(float(VAL_CFG["count_fraction"]) * sc["grains"]["count"]))
    sc["recirculation"]["top_y"] = VAL_CFG["top_y"]
    sc["name"] = f"{sc['name']}-validation"
    sc["sample"]["frames"] = int(VAL_CFG["frames"])
    if VAL_CFG["frame_interval"]:
        sc["sample"]["frame_interval"] = int(VAL_CFG["frame_interval"])
    sc["sample"]["snapshot_every"] = 0
    return sc


# The scenes this file builds, for the solver's check before any job (SCENE_CHECKS, common.smk):
# the runs and the fill scene (h_o=none) of each wall type in them.
if section_on(config, "validation"):
    _val_keys = {"grains.count": "validation.count_fraction (of systems.{walls}.count)",
                 "recirculation.top_y": "validation.top_y", "sample.frames": "validation.frames",
                 "sample.frame_interval": "validation.frame_interval"}
    for _w, _h in dict.fromkeys([(w, "none") for w, _ in VAL_RUNS] + VAL_RUNS):
        _h_key = next((f"validation.runs[{j}][1]" for j, r in enumerate(VAL_RUNS) if r == (_w, _h)), "validation.runs")
        SCENE_CHECKS.append(SceneCheck(
            f"{VAL}/scenes/walls={_w}/h_o={_h}.yaml",
            validation_scene(SimpleNamespace(walls=_w, h_o=_h)), _w, _h_key,
            {k: v.format(walls=_w) for k, v in _val_keys.items()}))


rule validation_scene:
    output:
        f"{VAL}/scenes/{VAL_RUN_DIR}.yaml",
    params:
        scene=validation_scene,
    script:
        "../scripts/make_scene.py"


rule validation_fill:
    input:
        solver=SOLVER_INPUT,
        scene=f"{VAL}/scenes/walls={{walls}}/h_o=none.yaml",
        checked=SCENE_CHECK_INPUT,
    output:
        state=f"{VAL}/states/walls={{walls}}/fill.h5",
    log:
        f"{LOGS}/validation/fill/walls={{walls}}.log",
    benchmark:
        f"{BENCH}/validation/fill/walls={{walls}}.tsv"
    threads: config["solver"]["threads"]
    shell:
        solver_cmd("fill", "--scene {input.scene} --out {output.state}")


rule validation_equilibrate:
    input:
        solver=SOLVER_INPUT,
        scene=f"{VAL}/scenes/{VAL_RUN_DIR}.yaml",
        state=f"{VAL}/states/walls={{walls}}/fill.h5",
    output:
        state=f"{VAL}/states/{VAL_RUN_DIR}/equilibrate.h5",
    log:
        f"{LOGS}/validation/equilibrate/{VAL_RUN_DIR}.log",
    benchmark:
        f"{BENCH}/validation/equilibrate/{VAL_RUN_DIR}.tsv"
    threads: config["solver"]["threads"]
    shell:
        solver_cmd("equilibrate", "--scene {input.scene} --state {input.state} --out {output.state}")


# Our solver: the sets one after the other from the equilibrated state (as the main pipeline does).
rule validation_ours:
    input:
        solver=SOLVER_INPUT,
        scene=f"{VAL}/scenes/{VAL_RUN_DIR}.yaml",
        state=f"{VAL}/states/{VAL_RUN_DIR}/equilibrate.h5",
    output:
        sets=[f"{VAL}/ours/{VAL_RUN_DIR}/set={k}.h5" for k in VAL_SETS],
        state=temp(f"{VAL}/ours/{VAL_RUN_DIR}/last.state.h5"),
    log:
        f"{LOGS}/validation/ours/{VAL_RUN_DIR}.log",
    benchmark:
        f"{BENCH}/validation/ours/{VAL_RUN_DIR}.tsv"
    params:
        n=len(VAL_SETS),
        d=f"{VAL}/ours/{VAL_RUN_DIR}",
    threads: config["solver"]["threads"]
    shell:
        "prev={input.state}; : > {log}; "
        "for k in $(seq 0 $(({params.n} - 1))); do "
        "  {SOLVER} sample --scene {input.scene} --state $prev --out {params.d}/state_$k.h5 "
        "    --frames-out {params.d}/set=$k.h5 --threads {threads} >> {log} 2>&1 || exit 1; "
        "  [ $k -gt 0 ] && rm -f $prev; prev={params.d}/state_$k.h5; "
        "done; mv $prev {output.state}"


# LAMMPS: the same sets from the same state (tangential histories start at zero, docs/lammps.md).
rule validation_lammps:
    input:
        scene=f"{VAL}/scenes/{VAL_RUN_DIR}.yaml",
        state=f"{VAL}/states/{VAL_RUN_DIR}/equilibrate.h5",
        ours0=f"{VAL}/ours/{VAL_RUN_DIR}/set=0.h5",   # its /particles/obstacle: the solver's bumps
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
        out=lambda wc: f"{VAL}/lammps/walls={wc.walls}/h_o={wc.h_o}/set={{}}.h5",  # {} = set index
    threads: int(VAL_CFG["lammps_ranks"])
    shell:
        "/usr/bin/python3 {REPO}/workflow/scripts/lammps_run.py --scene {input.scene} --state {input.state}"
        " --work-dir {output.work} --mode sample --sets {params.sets} --ranks {params.ranks}"
        " --obstacle-from {input.ours0} --out '{params.out}' > {log} 2>&1"


def validation_inputs(wildcards):
    if LMP is None:
        return []
    files = []
    for w, h in VAL_RUNS:
        for eng in ("ours", "lammps"):
            files += [f"{VAL}/{eng}/walls={w}/h_o={h}/set={k}.h5" for k in VAL_SETS]
    return files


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
        cg=config.get("coarse_graining", {}),
        nsigma=float(VAL_CFG["nsigma"]),
        lmp=LMP,
    script:
        "../scripts/lammps_validation_table.py"

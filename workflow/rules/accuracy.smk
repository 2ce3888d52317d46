# What accuracy costs in time (issue 4, part 4):
#
#   snakemake results/<run>/accuracy-cost/accuracy-cost.csv   (+ accuracy-cost.png, .pdf)
#
# Against the reference run of the main pipeline (accuracy_cost.reference: walls and h_o; its sets,
# frames and benchmark: files), how Q, v_c and phi_c (with error bars from the sets) move, and what
# each setting costs in CPU seconds (the cpu_time of the benchmark: files of fill and equilibrate,
# and the sampling at the equilibrate's CPU seconds per step: workflow/scripts/accuracy_cost.py says
# why), when one changes
#   dt               the time step (simulated: own fill, equilibrate, sets)
#   k_n              the stiffness, with dt scaled by sqrt(k_ref/k_n) so the collision stays as well
#                    resolved, and gamma_n, gamma_t by sqrt(k_n/k_ref) so e_n stays the same; k_t = k_n k_t_ref/k_ref;
#                    the overlap guard integration.max_overlap by sqrt(k_ref/k_n), as a collision's peak
#                    overlap at a given speed (a softer grain overlaps more; the guard stops runs, it
#                    changes no force)
#   fill             the fill height (grains as a fraction of systems.<walls>.count, top_y scaled)
#   frames           frames per set (analysis of the reference's sets: the first fraction of each)
#   interval         the frame interval (analysis: every m-th frame of the reference's sets)
#   w                the coarse-graining width (analysis of the reference's sets)
# Config (all optional), under `accuracy_cost:` (the keys below are the defaults).
import math
from types import SimpleNamespace

from analysis.config_check import SceneCheck, check_accuracy_cost, section_on
from analysis.scene import build_scene, h_o_label

_ACC_DEFAULTS = {
    "reference": {"walls": "smooth", "h_o": 5},
    "dt": [5.0e-5, 2.0e-4],
    "k_n": [1.0e5, 1.0e4],
    "fill": [0.43, 0.7],
    "frames": [0.1, 0.25, 0.5],
    "interval": [2, 5],
    "w": [0.5, 2.0],
}
ACC_CFG = {**_ACC_DEFAULTS, **(config.get("accuracy_cost") or {})}
if section_on(config, "accuracy_cost"):
    refusing(check_accuracy_cost, config, ACC_CFG)
ACC = f"{RES}/accuracy-cost"
ACC_REF = (str(ACC_CFG["reference"]["walls"]), h_o_label(ACC_CFG["reference"]["h_o"]))
ACC_SIM_KNOBS = ("dt", "k_n", "fill")
ACC_VARIANTS = [(k, repr(float(v))) for k in ACC_SIM_KNOBS for v in ACC_CFG[k]]
ACC_DIR = "knob={knob}/value={value}"

wildcard_constraints:
    knob="dt|k_n|fill",
    value=r"[0-9.eE+-]+",

localrules: acc_scene, accuracy_cost


def acc_scene(wildcards, h_o=None):
    """The reference scene with one knob changed."""
    walls, ref_h_o = ACC_REF
    sc = build_scene(config, walls, ref_h_o if h_o is None else h_o)
    v = float(wildcards.value)
    integ, c = sc["integration"], sc["contact"]
    if wildcards.knob == "dt":
        integ["dt"] = v
    elif wildcards.knob == "k_n":
        s = v / float(c["k_n"])
        integ["dt"] = float(integ["dt"]) / math.sqrt(s)
        c["k_t"] = float(c["k_t"]) * s
        c["gamma_n"] = float(c["gamma_n"]) * math.sqrt(s)
        c["gamma_t"] = float(c["gamma_t"]) * math.sqrt(s)
        c["k_n"] = v
        integ["max_overlap"] = float(integ["max_overlap"]) / math.sqrt(s)
    elif wildcards.knob == "fill":
        sc["grains"]["count"] = int(round(v * sc["grains"]["count"]))
        rc = sc["recirculation"]
        rc["top_y"] = float(rc["exit_y"]) + v * (float(rc["top_y"]) - float(rc["exit_y"])) + 20.0
    # a coarser step must not be refused by the solver's guard (the knob is what we measure)
    m1 = math.pi / 6 * float(sc["grains"]["diameter_min"]) ** 3 * float(sc["grains"]["density"])
    w2 = float(c["k_n"]) / (m1 / 2) - float(c["gamma_n"]) ** 2 / 4
    steps = math.pi / math.sqrt(w2) / float(integ["dt"])
    integ["min_steps_per_collision"] = min(int(integ["min_steps_per_collision"]), max(1, int(steps * 0.9)))
    sc["name"] = f"{sc['name']}-acc-{wildcards.knob}"
    return sc


# The scenes this file builds, for the solver's check before any job (SCENE_CHECKS, common.smk).
if section_on(config, "accuracy_cost"):
    for _knob, _vals in ((k, list(ACC_CFG[k])) for k in ACC_SIM_KNOBS):
        for _i, _v in enumerate(_vals):
            _key = f"accuracy_cost.{_knob}[{_i}]"
            _keys = {"dt": {"integration.dt": _key, "integration.min_steps_per_collision": _key},
                     "k_n": {k: f"{_key} (scene.{k} scaled with it)" for k in
                             ("contact.k_n", "contact.k_t", "contact.gamma_n", "contact.gamma_t",
                              "integration.dt", "integration.max_overlap")},
                     "fill": {"grains.count": f"{_key} (of systems.{ACC_REF[0]}.count)",
                              "recirculation.top_y": f"{_key} (scene.recirculation.top_y scaled with it)"},
                     }[_knob]
            _wc = SimpleNamespace(knob=_knob, value=repr(float(_v)))
            for _h, _name in ((None, f"{ACC_DIR}.yaml"), ("none", f"{ACC_DIR}.fill.yaml")):
                SCENE_CHECKS.append(SceneCheck(
                    f"{ACC}/scenes/{_name}".format(knob=_wc.knob, value=_wc.value), acc_scene(_wc, h_o=_h),
                    ACC_REF[0], "accuracy_cost.reference.h_o", _keys))


rule acc_scene:
    output:
        obstacle=f"{ACC}/scenes/{ACC_DIR}.yaml",
        fill=f"{ACC}/scenes/{ACC_DIR}.fill.yaml",
    run:
        from analysis.scene import dump_scene
        Path(output.obstacle).write_text(dump_scene(acc_scene(wildcards)))
        Path(output.fill).write_text(dump_scene(acc_scene(wildcards, h_o="none")))


rule acc_fill:
    input:
        solver=SOLVER_INPUT,
        scene=f"{ACC}/scenes/{ACC_DIR}.fill.yaml",
        checked=SCENE_CHECK_INPUT,
    output:
        state=f"{ACC}/states/{ACC_DIR}/fill.h5",
    log:
        f"{LOGS}/accuracy-cost/fill/{ACC_DIR}.log",
    benchmark:
        f"{BENCH}/accuracy-cost/fill/{ACC_DIR}.tsv"
    threads: config["solver"]["threads"]
    shell:
        solver_cmd("fill", "--scene {input.scene} --out {output.state}")


rule acc_equilibrate:
    input:
        solver=SOLVER_INPUT,
        scene=f"{ACC}/scenes/{ACC_DIR}.yaml",
        state=f"{ACC}/states/{ACC_DIR}/fill.h5",
    output:
        state=f"{ACC}/states/{ACC_DIR}/equilibrate.h5",
    log:
        f"{LOGS}/accuracy-cost/equilibrate/{ACC_DIR}.log",
    benchmark:
        f"{BENCH}/accuracy-cost/equilibrate/{ACC_DIR}.tsv"
    threads: config["solver"]["threads"]
    shell:
        solver_cmd("equilibrate", "--scene {input.scene} --state {input.state} --out {output.state}")


rule acc_sample:
    input:
        solver=SOLVER_INPUT,
        scene=f"{ACC}/scenes/{ACC_DIR}.yaml",
        state=f"{ACC}/states/{ACC_DIR}/equilibrate.h5",
    output:
        sets=[f"{ACC}/frames/{ACC_DIR}/set={k}.h5" for k in SETS],
        state=temp(f"{ACC}/states/{ACC_DIR}/last.h5"),
    log:
        f"{LOGS}/accuracy-cost/sample/{ACC_DIR}.log",
    benchmark:
        f"{BENCH}/accuracy-cost/sample/{ACC_DIR}.tsv"
    params:
        n=len(SETS),
        d=f"{ACC}/frames/{ACC_DIR}",
    threads: config["solver"]["threads"]
    shell:
        "prev={input.state}; : > {log}; "
        "for k in $(seq 0 $(({params.n} - 1))); do "
        "  {SOLVER} sample --scene {input.scene} --state $prev --out {params.d}/state_$k.h5 "
        "    --frames-out {params.d}/set=$k.h5 --threads {threads} >> {log} 2>&1 || exit 1; "
        "  [ $k -gt 0 ] && rm -f $prev; prev={params.d}/state_$k.h5; "
        "done; mv $prev {output.state}"


def _ref_paths():
    w, h = ACC_REF
    return {
        "sets": [SET_FRAMES.format(walls=w, h_o=h, k=k) for k in SETS],
        "states": [FILL_STATE.format(walls=w), EQUIL_STATE.format(walls=w, h_o=h)],
        "bench": [f"{BENCH}/fill/walls={w}.tsv", f"{BENCH}/equilibrate/walls={w}/h_o={h}.tsv"]
        + [f"{BENCH}/sample/walls={w}/h_o={h}/set={k}.tsv" for k in SETS],
    }


rule accuracy_cost:
    input:
        ref_sets=_ref_paths()["sets"],
        ref_bench=_ref_paths()["bench"],
        ref_states=_ref_paths()["states"],
        sets=[f"{ACC}/frames/knob={k}/value={v}/set={s}.h5" for k, v in ACC_VARIANTS for s in SETS],
        states=[f"{ACC}/states/knob={k}/value={v}/{st}.h5" for k, v in ACC_VARIANTS for st in ("fill", "equilibrate")],
        bench=[f"{BENCH}/accuracy-cost/{stage}/knob={k}/value={v}.tsv"
               for k, v in ACC_VARIANTS for stage in ("fill", "equilibrate")],  # sampling: priced, see the script
    output:
        csv=report(f"{ACC}/accuracy-cost.csv", category="Accuracy and cost"),
        png=report(f"{ACC}/accuracy-cost.png", category="Accuracy and cost"),
        pdf=f"{ACC}/accuracy-cost.pdf",
    log:
        f"{LOGS}/accuracy-cost/table.log",
    params:
        variants=ACC_VARIANTS,
        sets=SETS,
        cfg=ACC_CFG,
        cg=config["coarse_graining"],
        acc=ACC,
        bench=f"{BENCH}/accuracy-cost",
    script:
        "../scripts/accuracy_cost.py"

#!/usr/bin/python3
"""Run the whole CI-config DAG (config/ci.yaml) in a temporary folder and check what it made:
every figure and table exists, every number is finite, every error bar is positive, the ten sample
sets of each run are distinct consecutive stretches, the claims table is complete, the report, its
offline HTML (REPORT.html, figures inside) and the VTU export are there, and `snakemake --report`
builds (offline: without the scripts it downloads). Then a third system: a config derived from
config/ci.yaml with `mu02` (front/rear mu = 0.2, a label, a scene override, an author), one h_o and
three sets, run on a copy of the finished folder (the same run name: the smooth and rough jobs are done,
only mu02's simulations run), checking its rows in the tables, its curves and panels in the figures,
REPORT.md, the claims (unchanged roles) and the author of its sample sets. Then the budgeted extension
(two rounds of more fills for the open claims) on another copy: its plans, fills, kept verdicts and report
section. Then, on the first finished
DAG, what reruns when something changes (docs/pipeline.md): nothing for docs or tests, the scenes and
what follows for analysis/scene.py, the build and every simulation for a solver source. Last, the
other physics: the Hertzian law and a vibrating base from a derived config to the LAMMPS validation
of the smooth silo (its own run): the scenes and the deck carry both, and Q, v_c and phi_c agree with
LAMMPS within error.

    /usr/bin/python3 tests/pipeline/run_ci.py [--keep] [--workdir DIR] [--cores N]

The DAG runs on a CI copy of the repository (its tracked and untracked-but-not-ignored files, as
`git ls-files` lists them, in DIR/repo; the run itself in DIR/run), so that the stale-result checks
can edit sources there. build/bin/silo is copied into it and taken as built from those sources (the
test builds nothing; tests/run.sh builds the solver first). Without build/bin/silo the DAG's
build_solver rule builds one in the copy. Exit status 0 when every check passes; the failures are
listed otherwise.
"""
import argparse
import collections
import importlib.util
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
import xml.etree.ElementTree as ET
from copy import deepcopy
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO))

import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
import yaml  # noqa: E402

from analysis.claims import is_verdict  # noqa: E402
from analysis.figures import load as figure_registry  # noqa: E402
from analysis.h5md import read_state_info  # noqa: E402
from analysis.lammps.compare import family_disagrees  # noqa: E402
from analysis.tables import read  # noqa: E402

CONFIG = REPO / "config" / "ci.yaml"
FIGURES = list(figure_registry())   # every figure the registry declares (workflow/report/figures.yaml)
SIGNATURES = {".png": b"\x89PNG", ".pdf": b"%PDF"}
TABLES = ["sets", "profiles_sets", "runs", "profiles", "claims", "claims_tests", "calibration", "power",
          "power_claims", "power_cost", "independence", "steadiness", "series", "costs", "fills"]
OUTCOMES = {"yes", "no", "unresolved"}
# The third system of check_third_system (the first system beyond smooth and rough gets this colour:
# analysis/plotstyle.py SYSTEM_CYCLE[0], tab:green)
THIRD = "mu02"
THIRD_SYSTEM = {"count": 400, "front": 0.2, "rear": 0.2, "label": "walls at mu = 0.2",
                "scene": {"output": {"progress_seconds": 2}}}
THIRD_AUTHOR = ("CI Pipeline", "ci@example.org")
THIRD_RGB = (0x2C, 0xA0, 0x2C)
NAN_ALLOWED = {"h_o"}   # NaN marks the no-obstacle runs
# A set's velocity is undefined in a bin no grain entered (solid fraction 0 there); nowhere else.
EMPTY_BIN = {"sets": {"v_c": "phi_c"}, "profiles_sets": {"v_y": "phi"}}


class Checks:
    def __init__(self):
        self.failures, self.passed = [], 0

    def __call__(self, ok, what):
        if ok:
            self.passed += 1
        else:
            self.failures.append(what)
        return ok


# `snakemake --report` without network: Snakemake 7.21 downloads the report's scripts, styles and
# licenses while it writes the page; here every remote resource is empty text, so the rest (report()
# markers, captions, categories) is built and checked. The page is for this check only: the offline
# report to read is results/<run>/REPORT.html (pandoc).
OFFLINE_REPORT = """
import sys
import snakemake, snakemake.report
from snakemake.common import is_local_file
from snakemake.report.data import common, packages
_fetch = common.get_resource_as_string
def _offline(path_or_uri):
    return _fetch(path_or_uri) if is_local_file(path_or_uri) else ""
for module in (common, packages, snakemake.report):
    module.get_resource_as_string = _offline
sys.argv[0] = "snakemake"
snakemake.main()
"""


def snakemake(copy, run, *args, log, offline_report=False, config=None):
    entry = ["-c", OFFLINE_REPORT] if offline_report else ["-m", "snakemake"]
    cmd = [sys.executable, *entry, "-s", str(copy / "Snakefile"),
           "--configfile", str(config or copy / "config" / CONFIG.name), "-d", str(run), *args]
    with open(log, "w") as f:
        return subprocess.run(cmd, stdout=f, stderr=subprocess.STDOUT).returncode


def ci_copy(dest):
    """The repository's files as git lists them (tracked, and untracked but not ignored), with their
    mtimes, and build/bin/silo with a stamp saying it was built from these sources (SOLVER_STAMP in
    workflow/rules/common.smk), newer than every source: the DAG builds nothing."""
    if dest.exists():
        shutil.rmtree(dest)
    files = subprocess.run(["git", "-C", str(REPO), "ls-files", "-z", "--cached", "--others", "--exclude-standard"],
                           capture_output=True, text=True, check=True).stdout.split("\0")
    for rel in filter(None, files):
        src = REPO / rel
        if src.is_file():
            (dest / rel).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, dest / rel)
    binary = REPO / "build" / "bin" / "silo"
    if not binary.exists():
        print("pipeline: build/bin/silo missing: the DAG builds the solver in the copy")
        return
    key = load_solver_key()
    newest = max(p.stat().st_mtime for p in key.source_files(REPO))
    if binary.stat().st_mtime < newest:
        stale = [str(p.relative_to(REPO)) for p in key.source_files(REPO) if p.stat().st_mtime > binary.stat().st_mtime]
        print(f"pipeline: warning: build/bin/silo is older than {', '.join(stale[:3])}{' ...' if len(stale) > 3 else ''};"
              " the test runs it as if built from them (cmake --build build first for a faithful test)")
    (dest / "build" / "bin").mkdir(parents=True, exist_ok=True)
    shutil.copy(binary, dest / "build" / "bin" / "silo")
    (dest / "build" / "bin" / "silo.sha256").write_text(key.key_text(dest))


def check_stretch(check, copy, work, run, res, cfg):
    """Sets 1-2 of the first snapshot run exported for ParaView (rules stretch_snapshots, export_stretch):
    run again from the state set 1 began from, its exit-region frames and outflow counter are those of
    sets 1 and 2 bit for bit, and the PVD has a full snapshot every 5th frame."""
    import h5py

    s = cfg["snapshot"]["runs"][0]
    run_dir = f"walls={s['system']}/h_o={s['h_o']}"
    target = res / "vtu-sets" / run_dir / "sets=1-2_every=5"
    rc = snakemake(copy, run, "-c2", "--notemp", str(target.relative_to(run)), log=work / "stretch.log")
    if not check(rc == 0 and (target / "run.pvd").exists(), f"the stretch export failed; see {work / 'stretch.log'}"):
        return
    with h5py.File(res / "snapshots" / f"{run_dir}/sets=1-2_every=5.h5") as st:
        pos, mass = st["particles/exit/position/value"][:], st["observables/outflow_mass/value"][:]
        snapshots = st["particles/all/position/value"].shape[0]
    start = 0
    for k in (1, 2):
        with h5py.File(res / "frames" / run_dir / f"set={k}.h5") as f:
            p, m = f["particles/exit/position/value"][:], f["observables/outflow_mass/value"][:]
        n = len(m)
        check(np.array_equal(mass[start:start + n], m) and
              np.array_equal(np.nan_to_num(pos[start:start + n, :p.shape[1]], nan=-1e9), np.nan_to_num(p, nan=-1e9)),
              f"the stretch's frames {start}..{start + n - 1} are not set {k}'s bit for bit")
        start += n
    parts = [e.get("part") for e in ET.parse(target / "run.pvd").getroot().iter("DataSet")]
    check(parts.count("0") == snapshots == start // 5 and parts.count("2") == snapshots,
          f"{target / 'run.pvd'}: {parts.count('0')} grain frames, {snapshots} snapshots, {start} frames")


def check_in_browser(page, check):
    """REPORT.html as headless chromium renders it, moved away from its folder (tests/python/browser.py):
    every figure loaded and not blank, captioned by what it shows (the registry's titles), and nothing
    requested outside the page."""
    sys.path.insert(0, str(REPO / "tests" / "python"))
    from browser import render

    with tempfile.TemporaryDirectory(prefix="silo-mailed-") as tmp:
        mailed = Path(tmp) / "REPORT.html"
        shutil.copy(page, mailed)
        seen = render(mailed)
    images = seen["images"]
    check(len(images) >= len(FIGURES) and all(i["complete"] and i["width"] > 0 and i["flat"] is False for i in images),
          f"{page}: in chromium, a figure is missing or blank: {images}")
    titles = [f"Fig. {name[3:]}: {f.title}" for name, f in figure_registry().items()]
    captions = [c.replace("\u2019", "'") for c in seen["captions"]]   # pandoc's typographic apostrophe
    check(all(t in captions for t in titles), f"{page}: captions {seen['captions']}, expected {titles}")
    check(seen["requests"] == [], f"{page}: requests outside the page: {seen['requests']}")
    check('href="figures/' not in page.read_text() and 'href="tables/' not in page.read_text(),
          f"{page}: links to files beside the report")


def load_solver_key():
    spec = importlib.util.spec_from_file_location("solver_key", REPO / "analysis/solver_key.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def planned(copy, run, log):
    """{rule: jobs} of a dry run on the finished DAG (empty: nothing to be done)."""
    rc = snakemake(copy, run, "-n", log=log)
    text = log.read_text()
    if rc != 0:
        raise RuntimeError(f"dry run failed (exit {rc}): {text[-3000:]}")
    return job_stats(text)


def job_stats(text):
    """{rule: jobs} of the first `Job stats:` table in a Snakemake log."""
    stats = text.split("Job stats:", 1)
    if len(stats) < 2:
        return {}
    table = stats[1].split("\n\n", 1)[0]
    return {m[1]: int(m[2]) for m in re.finditer(r"^(\w+)\s+(\d+)\s", table, re.M) if m[1] != "total"}


def append(path, text):
    path.write_text(path.read_text() + text)


def check_stale(check, copy, run, cfg, logs):
    """What a change reruns, by dry runs on the finished DAG in the CI copy (the last edit, a solver
    source, is left in place: the copy is thrown away or kept for inspection)."""
    first = planned(copy, run, logs / "dry-nothing.log")
    check(first == {}, f"a second invocation on the finished DAG plans {first}")
    # docs and tests: another content, a touch; nothing reruns
    append(copy / "docs" / "pipeline.md", "\n<!-- an edit -->\n")
    append(copy / "tests" / "python" / "test_vtu.py", "\n# an edit\n")
    for p in (copy / "README.md", copy / "tests" / "run.sh"):
        os.utime(p)
    docs = planned(copy, run, logs / "dry-docs.log")
    check(docs == {}, f"an edit of docs/ or tests/ plans {docs}")
    systems = len(cfg["systems"])
    fills = cfg["sampling"]["fills"]
    runs = systems * (len(cfg["h_o"]) + 1)
    sets = runs * cfg["sampling"]["sets"]
    # the scene builder: every scene and what follows, no rebuild; its old content back: nothing
    scene_py = copy / "analysis" / "scene.py"
    original = scene_py.read_text()
    append(scene_py, "\n# an edit\n")
    scenes = planned(copy, run, logs / "dry-scene.log")
    check(scenes.get("scene") == runs * fills and scenes.get("fill") == systems * fills and scenes.get("sample") == sets
          and "build_solver" not in scenes, f"an edit of analysis/scene.py plans {scenes}")
    scene_py.write_text(original)
    back = planned(copy, run, logs / "dry-scene-back.log")
    check(back == {}, f"analysis/scene.py with its old content (a newer mtime) plans {back}")
    # a solver source: the build and every simulation, in this one invocation
    source = sorted((copy / "solver" / "src").rglob("*.cpp"))[0]
    append(source, "\n// an edit\n")
    solver = planned(copy, run, logs / "dry-solver.log")
    want = {"build_solver": 1, "fill": systems * fills, "equilibrate": runs * fills, "sample": sets, "snapshot": len(cfg["snapshot"]["runs"]),
            "coarse_grain": sets, "report_md": 1}
    if cfg["report"]["validation"] and shutil.which("lmp"):
        want.update(validation_fill=len({w for w, _ in cfg["validation"]["runs"]}))
    if cfg["report"]["accuracy_cost"]:
        want.update(acc_fill=sum(len(cfg["accuracy_cost"][k]) for k in ("dt", "k_n", "fill")), accuracy_cost=1)
    missing = {k: (v, solver.get(k)) for k, v in want.items() if solver.get(k) != v}
    check(not missing, f"an edit of {source.relative_to(copy)} plans {solver}; expected (jobs, planned): {missing}")


def check_published(check, res, cfg):
    """The publish rule copied REPORT.md, every figure's PNG and the tables into report.publish, the
    report's links resolve there, and the copies equal their sources."""
    folder = res.parents[1] / cfg["report"]["publish"]
    report = folder / "REPORT.md"
    if not check(report.exists(), f"publish: missing {report}"):
        return
    text = report.read_text()
    check(text.startswith("> Published copy of"), "publish: REPORT.md lacks its first line")
    links = re.findall(r"\]\(([^)#]+)\)", text)
    missing = [l for l in links if not l.startswith("http") and not (folder / l).exists()]
    check(links and not missing, f"publish: REPORT.md links to files not published: {missing[:5]}")
    for p in (folder / "tables").glob("*.csv"):
        check(p.read_bytes() == (res / "tables" / p.name).read_bytes(), f"publish: {p} differs from its source")


def check_statistics(check, tables, cfg):
    """The power, independence and steadiness tables: one power row per claims test and one per claim,
    factors k positive where finite, inflation factors at least 1, a steadiness row per run and fill,
    a fill-to-fill share in [0, 1] per run and quantity."""
    runs = len(cfg["systems"]) * (len(cfg["h_o"]) + 1)
    fills = cfg["sampling"]["fills"]
    if {"power", "claims_tests"} <= tables.keys():
        check(len(tables["power"]) == len(tables["claims_tests"]), "power.csv: not one row per claims test")
    if "power_claims" in tables:
        check(sorted(tables["power_claims"]["claim"]) == list(range(1, 8)), "power_claims.csv: not claims 1..7")
    if "independence" in tables:
        inf = tables["independence"]["inflation"]
        check(bool((inf >= 1).all()), "independence.csv: an inflation factor below 1")
    if "steadiness" in tables:
        check(len(tables["steadiness"]) == runs * fills, f"steadiness.csv: expected {runs} runs x {fills} fills")
        check(sorted(set(tables["steadiness"]["fill"])) == list(range(fills)), "steadiness.csv: not every fill")
    if "fills" in tables and fills > 1:
        share = tables["fills"]["share"]
        check(len(tables["fills"]) == runs * 4 and bool(((share >= 0) & (share <= 1)).all()),
              f"fills.csv: expected {runs} runs x 4 quantities with a share in [0, 1]")


def check_claims_tables(check, res):
    """claims.csv and claims_tests.csv agree: per claim as many test rows as its `tests`, outcomes
    only yes / no / unresolved, the counts of each outcome as claims.csv says; every verdict known."""
    p, q = res / "tables" / "claims.csv", res / "tables" / "claims_tests.csv"
    if not (check(p.exists(), f"missing {p}") and check(q.exists(), f"missing {q}")):
        return None, None
    c, t = read(p), read(q)
    check(list(c["claim"]) == list(range(1, 8)), f"{p} does not list claims 1..7")
    check(all(is_verdict(v) for v in c["verdict"]), f"{p}: unknown verdicts {set(c['verdict'])}")
    rows = t.groupby("claim").size()
    check(list(rows.reindex(c["claim"], fill_value=0)) == list(c["tests"]),
          f"{q}: rows per claim {dict(rows)}, claims.csv says {dict(zip(c['claim'], c['tests']))}")
    check(set(t["outcome"]) <= OUTCOMES, f"{q}: outcomes {set(t['outcome'])}, expected within {OUTCOMES}")
    for r in c.itertuples():
        g = t[t["claim"] == r.claim]["outcome"]
        counts = ((g == "yes").sum(), (g == "no").sum(), (g == "unresolved").sum())
        check(counts == (r.tests_yes, r.tests_no, r.tests_unresolved),
              f"{q}: claim {r.claim} outcomes {counts}, claims.csv says "
              f"{(r.tests_yes, r.tests_no, r.tests_unresolved)}")
    return c, t


def green_pixels(png):
    """Pixels of the third system's colour in a PNG (matplotlib reads it: Pillow)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.image as mpimg
    img = mpimg.imread(str(png))[..., :3]
    if img.dtype != np.uint8:
        img = np.round(img * 255)
    return int((np.abs(img.astype(int) - np.array(THIRD_RGB)).max(axis=-1) <= 12).sum())


def third_config(cfg):
    """config/ci.yaml with the third system, one h_o, three sets, no LAMMPS or accuracy-cost study and
    an author: the same run name, so the smooth and rough jobs it shares with the first run are done."""
    third = deepcopy(cfg)   # in its key order: a scene is a parameter of its job, compared in order
    third["systems"][THIRD] = dict(THIRD_SYSTEM)
    third["h_o"] = cfg["h_o"][:1]
    third["sampling"]["sets"] = 3
    third["sampling"]["fills"] = 1   # one fill: the single-level statistics; smooth and rough's fill 0 reused
    third["report"] = {"validation": False, "accuracy_cost": False}
    third.pop("validation", None)
    third.pop("accuracy_cost", None)
    third["author"] = f"{THIRD_AUTHOR[0]} <{THIRD_AUTHOR[1]}>"
    return third


def other_physics_config(cfg):
    """config/ci.yaml with the Hertzian law and a vibrating base (issue 18's two proofs), its own run,
    only the LAMMPS validation's smooth silo without obstacle: the same scene through both engines."""
    other = deepcopy(cfg)
    other["run"] = f"{cfg['run']}-hertz-vibrating"
    other["scene"]["contact"] = {"law": "hertz_history", "impact_speed": 3.0, **cfg["scene"]["contact"]}
    other["scene"]["surfaces"]["base"] = {**cfg["scene"]["surfaces"]["base"],
                                          "motion": {"amplitude": 0.02, "frequency": 3.0}}   # Gamma = 7.1
    other["validation"]["runs"] = [["smooth", "none"]]
    return other


def check_other_physics(check, copy, work, cores):
    """The Hertzian law and the vibrating base from a pipeline config to the LAMMPS route: its scenes
    carry both, LAMMPS's deck takes both, and the small silo's steady Q, v_c and phi_c agree with
    LAMMPS within error."""
    other = other_physics_config(yaml.safe_load((copy / "config" / CONFIG.name).read_text()))
    path = work / "ci-other-physics.yaml"
    path.write_text(yaml.safe_dump(other, sort_keys=False))
    run = work / "run-other-physics"
    res = run / "results" / other["run"]
    log = work / "snakemake-other-physics.log"
    t0 = time.time()
    rc = snakemake(copy, run, f"-c{cores}", f"results/{other['run']}/validation/lammps.csv", log=log, config=path)
    print(f"pipeline: Hertzian law and vibrating base: snakemake exited {rc} after {time.time() - t0:.0f} s")
    if not check(rc == 0, f"other physics: snakemake failed (exit {rc}); see {log}"):
        print(log.read_text()[-6000:])
        return
    scene = yaml.safe_load(next((res / "validation" / "scenes").rglob("h_o=none.yaml")).read_text())
    check(scene["contact"]["law"] == "hertz_history" and scene["surfaces"]["base"]["motion"]["amplitude"] == 0.02,
          f"other physics: the validation scene {scene['contact']}, base {scene['surfaces']['base']}")
    deck = next((res / "validation").rglob("in.silo")).read_text()
    check("gran/hertz/history" in deck and "move NULL v_base_dy NULL" in deck,
          "other physics: the LAMMPS deck lacks gran/hertz/history or the moving base")
    table = pd.read_csv(res / "validation" / "lammps.csv")
    main = table[table["quantity"].isin(["Q", "v_c", "phi_c"])]
    # One family at the claims' alpha, Welch's t with the sets' degrees of freedom (3 sets an engine
    # here): the rows' 2-sigma `agree` would fail 30 % of these runs with no difference.
    differ, p = family_disagrees(main.to_dict("records"), 0.05)
    check(len(main) == 3 and not differ,
          f"other physics: ours and LAMMPS differ (Welch, Holm at 0.05; p = {[f'{x:.3g}' for x in p]}): "
          f"{main[['quantity', 'ours', 'ours_err', 'lammps', 'lammps_err', 'z']].to_dict('records')}")


def rerun_derived(copy, work, run, derived, name, cores):
    """The DAG of a derived config under the same run name on a copy of the finished run folder (mtimes and
    Snakemake's records kept, so that only what the change needs runs): (the copy, exit status, log)."""
    path = work / f"ci-{name}.yaml"
    path.write_text(yaml.safe_dump(derived, sort_keys=False))
    dest = work / f"run-{name}"
    if dest.exists():
        shutil.rmtree(dest)
    shutil.copytree(run, dest, symlinks=True)
    log = work / f"snakemake-{name}.log"
    t0 = time.time()
    # another config under the same run: its replacement asked for (docs/pipeline.md, "One run, one config")
    rc = snakemake(copy, dest, f"-c{cores}", "--config", "replace=true", log=log, config=path)
    print(f"pipeline: {name}: snakemake exited {rc} after {time.time() - t0:.0f} s")
    return dest, rc, log


def extension_config(cfg):
    """config/ci.yaml with the budgeted extension: two rounds of 4 fills (the CI silos' open claims need
    about 9), no LAMMPS or accuracy-cost study; the same run name, so the base design's jobs are done."""
    ext = deepcopy(cfg)
    ext["claims"]["extend"] = {"rounds": 2, "fills_per_round": 4, "budget_cpu_hours": 1.0}
    ext["report"] = {"validation": False, "accuracy_cost": False}
    ext.pop("validation", None)
    ext.pop("accuracy_cost", None)
    return ext


def check_extension(check, copy, work, run, cfg, cores):
    """The budgeted extension on a copy of the finished run folder: a plan per round, the planned runs'
    sets on the new fills in the next round's tables (the others' fills unchanged), tests decided at a
    round kept after it, the base design's claims at alpha / 2, and the report's section."""
    run_e, rc, log = rerun_derived(copy, work, run, extension_config(cfg), "extension", cores)
    res = run_e / "results" / cfg["run"]
    if not check(rc == 0, f"extension: snakemake failed (exit {rc}); see {log}"):
        print(log.read_text()[-6000:])
        return
    from analysis.extension import read_plan

    ext_dir = res / "extension"
    base = read(res / "tables" / "sets.csv")
    base_fills = base.groupby(["walls", "h_o_label"])["fill"].nunique()
    fills = base_fills.astype(int).to_dict()
    extended = 0
    for r in range(2):
        plan = read_plan(ext_dir / f"round={r}" / "plan.yaml")
        nxt = read(ext_dir / f"round={r + 1}" / "sets.csv")
        now = nxt.groupby(["walls", "h_o_label"])["fill"].nunique().astype(int).to_dict()
        for run_ in plan["runs"]:
            w, h = run_.split("/")
            fills[(w, h)] += len(plan["fills"])
        check(now == fills, f"extension: round {r + 1}'s fills per run {now}, expected {fills} (plan {plan['runs']})")
        extended += len(plan["runs"])
        before = read(ext_dir / f"round={r}" / "claims_tests.csv")
        after = read(ext_dir / f"round={r + 1}" / "claims_tests.csv")
        decided = before[before["outcome"] != "unresolved"]
        kept = after.set_index(["claim", "test"]).loc[list(zip(decided.claim, decided.test)), "outcome"]
        check(list(kept) == list(decided["outcome"]), f"extension: round {r + 1} changed verdicts decided at round {r}")
    check(extended > 0, "extension: no round extended a run (the CI silos' claims 2 and 5 need ~9 fills)")
    # the base design is round 0 as it was: only the planned sets are simulated
    m = cfg["sampling"]["sets"] // cfg["sampling"]["fills"]
    planned = sum(len(p["runs"]) * len(p["fills"]) * m for p in map(read_plan, sorted(ext_dir.glob("round=*/plan.yaml"))))
    # jobs as they ran (the first "Job stats" table predates the checkpoints' jobs)
    jobs = collections.Counter(re.findall(r"^(?:local)?rule (\w+):$", log.read_text(), re.M))
    check(jobs.get("sample") == planned and jobs.get("coarse_grain") == planned,
          f"extension: ran {jobs}; expected {planned} sample and coarse_grain jobs (the planned sets alone)")
    tests = read(res / "tables" / "claims_tests.csv")
    check(float(tests["alpha"].iloc[0]) == cfg["claims"]["alpha"] / 2,
          f"extension: the base design's claims at alpha {tests['alpha'].iloc[0]}, expected alpha / 2")
    # each round's measured CPU hours beside its price: its jobs' benchmarks, none where it extended nothing
    plans = read(ext_dir / "plans.csv")
    took = dict(zip(plans["round"], plans["cpu_hours_measured"]))
    for p in map(read_plan, sorted(ext_dir.glob("round=*/plan.yaml"))):
        check((took[p["round"]] > 0) == bool(p["runs"]),
              f"extension: plan {p['round']} extended {len(p['runs'])} runs, measured {took[p['round']]} CPU h")
    rounds = read(ext_dir / "rounds.csv")
    check(sorted(set(rounds["round"])) == [0, 1, 2] and len(rounds) == 21, f"extension: rounds.csv {rounds.shape}")
    text = (res / "REPORT.md").read_text()
    check("## A budgeted extension" in text and "extension/calibration.csv" in text,
          "extension: REPORT.md lacks its section")


def check_third_system(check, copy, work, run, cfg, cores):
    """A config with a third system through the CI-sized pipeline, to figures and report, on a copy
    of the finished run folder (mtimes and Snakemake's records kept): only the third system's
    simulations run; its rows, curves, panels and label come out; the claims keep their roles."""
    third = third_config(cfg)
    run3, rc, log = rerun_derived(copy, work, run, third, "third", cores)
    res, res3 = run / "results" / cfg["run"], run3 / "results" / cfg["run"]
    if not check(rc == 0, f"third system: snakemake failed (exit {rc}); see {log}"):
        print(log.read_text()[-6000:])
        return
    jobs = job_stats(log.read_text())
    sets, runs3 = third["sampling"]["sets"], len(third["h_o"]) + 1
    want = {"fill": 1, "equilibrate": runs3, "sample": runs3 * sets, "coarse_grain": runs3 * sets}
    check(all(jobs.get(k) == v for k, v in want.items()) and "build_solver" not in jobs and "snapshot" not in jobs,
          f"third system: ran {jobs}; expected only its own simulations {want} (smooth and rough reused)")
    scene = yaml.safe_load((res3 / "scenes" / f"walls={THIRD}" / f"h_o={third['h_o'][0]}" / "fill=0.yaml").read_text())
    check(scene["surfaces"]["front"]["mu"] == 0.2 and scene["surfaces"]["rear"]["mu"] == 0.2 and scene["grains"]["count"] == 400
          and scene["output"]["progress_seconds"] == 2
          and scene["contact"] == cfg["scene"]["contact"], f"third system: its scene {scene}")
    runs, sets_t = read(res3 / "tables" / "runs.csv"), read(res3 / "tables" / "sets.csv")
    mine = runs[runs["walls"] == THIRD]
    check(sorted(mine["h_o_label"]) == sorted(["none", *map(str, third["h_o"])]),
          f"third system: runs.csv has {list(mine['h_o_label'])} for {THIRD}")
    check(len(mine) and (mine["Q"] > 0).all() and np.isfinite(mine[["Q", "v_c", "phi_c", "Q_ratio"]]).all().all()
          and (mine["n_sets"] == sets).all(), f"third system: runs.csv rows {mine.to_dict('records')}")
    check(set(runs["walls"]) == set(third["systems"]) and len(runs) == len(third["systems"]) * runs3,
          f"third system: runs.csv runs {sorted(zip(runs['walls'], runs['h_o_label']))}")
    check(sorted(sets_t[sets_t["walls"] == THIRD]["set"].unique()) == list(range(sets)),
          f"third system: sets.csv sets of {THIRD}")
    # Figs. 3 and 4: one panel per system (three side by side: ~1.5x the width of the first run's two);
    # Figs. 2 and 5: the third system's curves in its colour, which the first run's figures lack
    for fig in ("fig3", "fig4"):
        import matplotlib.image as mpimg
        w2, w3 = (mpimg.imread(str(r / "figures" / f"{fig}.png")).shape[1] for r in (res, res3))
        check(1.3 < w3 / w2 < 1.7, f"third system: {fig}.png is {w3} px wide against {w2} px with two systems")
    for fig in ("fig2", "fig5"):
        before, after = green_pixels(res / "figures" / f"{fig}.png"), green_pixels(res3 / "figures" / f"{fig}.png")
        check(before == 0 and after > 30, f"third system: {fig}.png has {after} pixels of its colour ({before} before)")
        check((res3 / "figures" / f"{fig}.pdf").stat().st_mtime > (res / "figures" / f"{fig}.pdf").stat().st_mtime,
              f"third system: {fig}.pdf not redrawn")
    text = (res3 / "REPORT.md").read_text()
    for needle in (f"| {THIRD} |", f"`{THIRD}`", THIRD_SYSTEM["label"], "the smooth role: system `smooth`",
                   f"Not in the claims: `{THIRD}`", "figures/fig3.png"):
        check(needle in text, f"third system: REPORT.md lacks {needle!r}")
    c, t = check_claims_tables(check, res3)
    if c is not None:
        check(set(t["walls"].dropna()) | set(t["reference_walls"].dropna()) <= {"smooth", "rough", "all", ""},
              f"third system: the claims' tests use {set(t['walls'])}")
        check(all(r.startswith("smooth: smooth") for r in c["roles"]), f"third system: roles {list(c['roles'])}")
    import h5py
    frames = res3 / "frames" / f"walls={THIRD}" / f"h_o={third['h_o'][0]}" / "set=0.h5"
    with h5py.File(frames, "r") as f:
        a = f["h5md/author"].attrs
        got = tuple(v.decode() if isinstance(v, bytes) else str(v) for v in (a.get("name"), a.get("email")))
    check(got == THIRD_AUTHOR, f"third system: {frames} author {got}, expected {THIRD_AUTHOR} (config author)")


def check_numbers(check, name, df):
    numeric = df.select_dtypes(include=[np.number])
    for col in numeric.columns:
        if col in NAN_ALLOWED:
            continue
        bad = ~np.isfinite(numeric[col])
        if col in EMPTY_BIN.get(name, {}):
            bad &= numeric[EMPTY_BIN[name][col]] != 0
        check(not bad.any(), f"{name}.csv: non-finite values in {col}")
    for col in (c for c in numeric.columns if c.endswith("_sem")):
        check(np.all(numeric[col] > 0), f"{name}.csv: error bar {col} not positive")


def check_sets(check, sets, n_sets, states, fills=1):
    m = n_sets // fills
    for (walls, h), g in sets.groupby(["walls", "h_o_label"]):
        g = g.sort_values("set")
        run = f"walls={walls} h_o={h}"
        state_dir = states / f"walls={walls}" / f"h_o={h}"
        steps = [read_state_info(state_dir / f"set={k}.h5")["step"] for k in range(n_sets)]
        check(steps == list(g["step_end"]), f"{run}: the state after each set is not where the set ended")
        check(list(g["set"]) == list(range(n_sets)), f"{run}: sets {list(g['set'])}, expected 0..{n_sets - 1}")
        check(list(g["fill"]) == [k // m for k in range(n_sets)], f"{run}: fills {list(g['fill'])}, expected k // {m}")
        check(np.all(g["t_end"].to_numpy() > g["t_start"].to_numpy()), f"{run}: a set ends before it starts")
        for f, c in g.groupby("fill"):   # each fill's chain: consecutive stretches from its equilibrated state
            chain = f"{run} fill {f}"
            check(read_state_info(state_dir / f"fill={f}" / "equilibrate.h5")["step"] == c["step_start"].iloc[0],
                  f"{chain}: its first set does not start from the fill's equilibrated state")
            check(np.array_equal(c["step_start"].to_numpy()[1:], c["step_end"].to_numpy()[:-1]),
                  f"{chain}: sets are not consecutive in steps")
            check(np.allclose(c["outflow_start"].to_numpy()[1:], c["outflow_end"].to_numpy()[:-1]),
                  f"{chain}: outflow counter does not continue across sets")
        if fills > 1:   # the fills are other packings: their first sets differ
            firsts = g.groupby("fill")["Q"].first()
            check(firsts.nunique() == fills, f"{run}: the fills' first sets have the same Q (one packing?)")
        check(g["Q"].nunique() > 1, f"{run}: all sets have the same Q (identical stretches?)")


def check_validation(check, path, cfg):
    """Both engines ran every run of validation.runs (or the table says why LAMMPS was skipped)."""
    if not check(path.exists(), f"missing {path}"):
        return
    df = pd.read_csv(path)
    if shutil.which("lmp") is None:
        check(list(df["status"]) == ["skipped"], f"{path}: lmp is not installed, but the table is not 'skipped'")
        return
    check(set(df["status"]) == {"compared"}, f"{path}: status {set(df['status'])}, expected 'compared'")
    runs = {f"walls={w}/h_o={h}" for w, h in cfg["validation"]["runs"]}
    check(set(df["variant"]) == runs, f"{path}: runs {set(df['variant'])}, expected {runs}")
    key = df[df["quantity"].isin(["Q", "v_c", "phi_c"])]
    check(len(key) == 3 * len(runs), f"{path}: expected Q, v_c, phi_c for every run")
    check(np.isfinite(key[["ours", "lammps", "ours_err", "lammps_err"]].to_numpy(float)).all(),
          f"{path}: non-finite key quantities")
    # grains leave downward: Q > 0, v_c < 0, phi_c > 0 in both engines
    sign = key["quantity"].map({"Q": 1.0, "v_c": -1.0, "phi_c": 1.0})
    check(((key["ours"] * sign) > 0).all() and ((key["lammps"] * sign) > 0).all(),
          f"{path}: a flow rate, exit velocity or solid fraction has the wrong sign")


def check_accuracy(check, acc, cfg):
    """One row per knob value (plus the reference), finite deviations, CPU seconds from benchmark files."""
    p = acc / "accuracy-cost.csv"
    for f in (p, acc / "accuracy-cost.png"):
        check(f.exists(), f"missing {f}")
    if not p.exists():
        return
    df = pd.read_csv(p)
    a = cfg["accuracy_cost"]
    expected = 1 + sum(len(a[k]) for k in ("dt", "k_n", "fill", "frames", "interval", "w"))
    check(len(df) == expected, f"{p}: {len(df)} rows, expected {expected}")
    check((df["cpu_s"] > 0).all(), f"{p}: a setting without CPU seconds")
    for q in ("Q", "v_c", "phi_c"):
        check(np.isfinite(df[f"{q}_rel_dev"]).all(), f"{p}: non-finite deviation of {q}")
    ref = df[df["knob"] == "reference"]
    check(len(ref) == 1 and float(ref["Q_rel_dev"].iloc[0]) == 0.0, f"{p}: the reference deviates from itself")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workdir", help="run here instead of a fresh temporary folder")
    ap.add_argument("--keep", action="store_true", help="keep the temporary folder")
    ap.add_argument("--cores", type=int, default=2)
    args = ap.parse_args()

    work = Path(args.workdir or tempfile.mkdtemp(prefix="silo-ci-pipeline-"))
    work.mkdir(parents=True, exist_ok=True)
    copy, run = work / "repo", work / "run"
    run.mkdir(exist_ok=True)
    cfg = yaml.safe_load(CONFIG.read_text())
    res = run / "results" / cfg["run"]
    check = Checks()
    ci_copy(copy)

    t0 = time.time()
    rc = snakemake(copy, run, f"-c{args.cores}", "--rerun-incomplete", log=work / "snakemake.log")
    elapsed = time.time() - t0
    print(f"pipeline: snakemake exited {rc} after {elapsed:.0f} s (workdir {work})")
    if not check(rc == 0, f"snakemake failed (exit {rc}); see {work / 'snakemake.log'}"):
        print((work / "snakemake.log").read_text()[-6000:])
    else:
        if (REPO / "build" / "bin" / "silo").exists():
            check("build_solver" not in (work / "snakemake.log").read_text(),
                  "the DAG rebuilt the solver it was given (SOLVER_STAMP)")
        rc = snakemake(copy, run, "--report", str(work / "report.html"), log=work / "report.log", offline_report=True)
        html = work / "report.html"
        check(rc == 0 and html.exists() and "Front view" in html.read_text(), "snakemake --report failed")
        page = res / "REPORT.html"
        if check(page.exists(), f"missing {page}"):
            text = page.read_text()
            images = re.findall(r'<img[^>]*src="([^"]*)"', text)
            check(len(images) >= len(FIGURES) and all(i.startswith("data:image/png;base64,") for i in images),
                  f"{page}: figures not embedded ({[i[:40] for i in images]})")
            check("Front view" in text and "<table" in text, f"{page}: no captions or tables")
            check(not re.search(r'<(?:script|link)[^>]*(?:src|href)="https?:', text), f"{page}: loads remote resources")
            check_in_browser(page, check)

        for fig in FIGURES:
            for ext, sig in SIGNATURES.items():
                p = res / "figures" / f"{fig}{ext}"
                check(p.exists() and p.read_bytes()[:4] == sig, f"missing or broken figure {p}")
        tables = {}
        for name in TABLES:
            p = res / "tables" / f"{name}.csv"
            if check(p.exists(), f"missing table {p}"):
                tables[name] = read(p)
        for name in ("sets", "profiles_sets", "runs", "profiles"):
            if name in tables:
                check(len(tables[name]) > 0, f"{name}.csv is empty")
                check_numbers(check, name, tables[name])
        if "sets" in tables:
            check_sets(check, tables["sets"], cfg["sampling"]["sets"], res / "states", cfg["sampling"]["fills"])
            expected_runs = len(cfg["systems"]) * (len(cfg["h_o"]) + 1)
            check(tables["sets"].groupby(["walls", "h_o_label"]).ngroups == expected_runs,
                  f"expected {expected_runs} runs in sets.csv")
        check_claims_tables(check, res)
        report = res / "REPORT.md"
        if check(report.exists(), "missing REPORT.md"):
            text = report.read_text()
            for needle in ["## Setup", "## Cost of each stage", "## Claims", "## Steadiness",
                           "## Are consecutive sets independent?", "## Statistics sized for the claims",
                           "## The symmetry finding", "**The paper:**", "figures/steadiness.png",
                           *(f"figures/{f}.png" for f in FIGURES)]:
                check(needle in text, f"REPORT.md lacks {needle!r}")
            if cfg["report"]["validation"]:
                check("## Cross-validation against LAMMPS" in text, "REPORT.md lacks the LAMMPS cross-validation")
            if cfg["report"]["accuracy_cost"]:
                check("## What accuracy costs" in text and "accuracy-cost/accuracy-cost.png" in text,
                      "REPORT.md lacks the accuracy-cost section")
        check_published(check, res, cfg)
        check_statistics(check, tables, cfg)
        if cfg["report"]["validation"]:
            check_validation(check, res / "validation" / "lammps.csv", cfg)
        if cfg["report"]["accuracy_cost"]:
            check_accuracy(check, res / "accuracy-cost", cfg)
        for s in cfg["snapshot"]["runs"]:
            pvd = res / "vtu" / f"walls={s['system']}" / f"h_o={s['h_o']}" / "run.pvd"
            if check(pvd.exists(), f"missing {pvd}"):
                files = [e.get("file") for e in ET.parse(pvd).getroot().iter("DataSet")]
                check(files and all((pvd.parent / f).exists() for f in files), f"{pvd} names missing files")

        check_stretch(check, copy, work, run, res, cfg)
        if not check.failures:
            check_third_system(check, copy, work, run, cfg, args.cores)
        if not check.failures:
            check_extension(check, copy, work, run, cfg, args.cores)
        if not check.failures:
            check_stale(check, copy, run, cfg, work)
        if not check.failures and cfg["report"]["validation"]:
            check_other_physics(check, copy, work, args.cores)

    print(f"pipeline: {check.passed} checks passed, {len(check.failures)} failed")
    for f in check.failures:
        print(f"  FAIL {f}")
    if not args.workdir and not args.keep and not check.failures:
        shutil.rmtree(work, ignore_errors=True)
    return 1 if check.failures else 0


if __name__ == "__main__":
    sys.exit(main())

"""The README's SLURM command, as a dry run (offline: Snakemake 7.21's built-in --slurm executor submits
nothing in a dry run): every job of the paper's DAG asks for its memory and time, although the
command's --default-resources replaces the profile's (docs/pipeline.md, "SLURM")."""
import math
import re
import subprocess
import sys

import pytest
import yaml

from conftest import REPO

BLOCK = re.compile(r"^(?:local)?rule (\w+):\n((?:    .*\n)+)", re.M)


@pytest.fixture(scope="module")
def paper_dry_run(tmp_path_factory):
    work = tmp_path_factory.mktemp("slurm")
    r = subprocess.run([sys.executable, "-m", "snakemake", "-n", "-s", str(REPO / "Snakefile"), "-d", str(work),
                        "--profile", str(REPO / "workflow/profiles/slurm"), "--configfile", str(REPO / "config/paper.yaml"),
                        "--default-resources", "slurm_account=ACC", "slurm_partition=PART"],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    return r.stdout + r.stderr


def jobs(out):
    """(rule, {resource: value}) of every job the dry run lists."""
    found = []
    for m in BLOCK.finditer(out):
        res = next((line.split(":", 1)[1] for line in m.group(2).splitlines()
                    if line.strip().startswith("resources:")), "")
        found.append((m.group(1), dict(kv.strip().split("=", 1) for kv in res.split(",") if "=" in kv)))
    return found


def test_every_job_asks_for_memory_and_time(paper_dry_run):
    found = jobs(paper_dry_run)
    total = int(re.search(r"^total\s+(\d+)", paper_dry_run, re.M).group(1))
    assert len(found) == total > 100
    bad = [(rule, res) for rule, res in found
           if not (res.get("mem_mb", "").isdigit() and res.get("runtime", "").isdigit())]
    assert not bad, bad[:5]
    assert all(res["slurm_account"] == "ACC" and res["slurm_partition"] == "PART" for _, res in found)


def test_solver_jobs_get_their_cost_model(paper_dry_run):
    """A paper sample set: 10 000 frames x 200 steps x 18 860 grains at the schema's default cost model
    (150 ns per particle-step, x1.5, + 5 min) and 200 MB + 10 kB per grain."""
    cfg = yaml.safe_load((REPO / "config/paper.yaml").read_text())
    smp = cfg["scene"]["sample"]
    grains = cfg["systems"]["smooth"]["count"]
    minutes = math.ceil(5 + 1.5 * grains * smp["frames"] * smp["frame_interval"] * 150e-9 / 60)
    mem = math.ceil(200 + 10 * grains / 1000)
    sample = [res for rule, res in jobs(paper_dry_run) if rule == "sample"]
    assert len(sample) == 2 * (len(cfg["h_o"]) + 1) * cfg["sampling"]["sets"]
    assert {"runtime": str(minutes), "mem_mb": str(mem)} in [{k: r[k] for k in ("runtime", "mem_mb")} for r in sample]
    # the measured cost of such a set on this project's machine is ~35 min of one core (config/paper.yaml)
    assert minutes > 2 * 35

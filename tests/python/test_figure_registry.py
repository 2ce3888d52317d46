"""The figure registry (workflow/report/figures.yaml, analysis/figures.py): every figure declared once,
its entry checked, and a new figure added with three files (script, caption, entry) reaching the DAG,
REPORT.md and the published copy (docs/extending.md, "Adding a figure")."""
import re
import shutil
import subprocess
import sys

import pytest
import yaml

from analysis import figures, paper
from analysis.claims import STATEMENTS
from analysis.config_check import ConfigError
from conftest import REPO


def test_the_registry_declares_the_papers_figures_with_their_files():
    reg = figures.load(claim_numbers=set(STATEMENTS))
    assert list(reg) == [f"fig{i}" for i in range(1, 6)]
    for name, f in reg.items():
        assert f.script == f"workflow/scripts/{name}.py" and (REPO / f.script).is_file()
        assert f.caption == f"workflow/report/{name}.rst" and (REPO / f.caption).is_file()
        assert f.paper is not None and f.reads
    assert reg["fig1"].reads == ("snapshot",) and reg["fig3"].reads == ("profiles",)
    assert reg["fig1"].modules == ("analysis/front_view.py",) and reg["fig2"].modules == ()


def write(tmp_path, data):
    (tmp_path / "workflow" / "report").mkdir(parents=True, exist_ok=True)
    (tmp_path / "s.py").write_text("")
    (tmp_path / "c.rst").write_text("A caption.")
    path = tmp_path / "workflow" / "report" / "figures.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


GOOD = {"title": "Q once more", "script": "s.py", "caption": "c.rst", "reads": ["runs"], "paper": None}


@pytest.mark.parametrize("change, message", [
    (lambda e: e.pop("reads"), "figures.yaml: figX lacks `reads`"),
    (lambda e: e.update(script="missing.py"), "figures.yaml: figX.script: 'missing.py' is not a file of the repository"),
    (lambda e: e.update(reads=[]), "figures.yaml: figX.reads: expected a non-empty list of names, got []"),
    (lambda e: e.update(paper="yes"), "figures.yaml: figX.paper: expected the paper's entry (shows, numbers, claims) or null"),
    (lambda e: e.update(paper={"shows": "x"}), "figures.yaml: figX lacks `numbers`"),
    (lambda e: e.update(colour="red"), "figures.yaml: figX: unknown key(s) colour"),
    (lambda e: e.update(title=" "), "figures.yaml: figX.title: expected a line saying what the figure shows"),
    (lambda e: e.update(modules=["analysis/nowhere.py"]), "figures.yaml: figX.modules: 'analysis/nowhere.py' is not a file"),
])
def test_a_bad_entry_is_refused_naming_the_figure_and_key(tmp_path, change, message):
    entry = dict(GOOD)
    change(entry)
    with pytest.raises(ValueError, match=re.escape(message)):
        figures.load(write(tmp_path, {"figX": entry}))


def test_reads_must_be_what_the_dag_can_hand_a_figure(tmp_path):
    reg = figures.load(write(tmp_path, {"figX": {**GOOD, "reads": ["runs", "weather"]}}))
    with pytest.raises(ConfigError, match=r"figX\.reads: weather is not something a figure can read "
                                          r"\(expected one of snapshot, runs\)"):
        figures.check_reads(reg, {"snapshot": "s.h5", "runs": "runs.csv"})
    figures.check_reads({"figY": reg["figX"].__class__("figY", "Y", "s.py", "c.rst", ("runs",), None)}, {"runs": "r"})


def test_a_figure_the_paper_lacks_says_so_in_the_report(tmp_path):
    reg = figures.load(write(tmp_path, {"figX": GOOD}))
    assert reg["figX"].paper is None
    assert paper.render(None) == paper.NOT_IN_PAPER


def repo_copy(dest):
    """The repository's tracked and untracked-but-not-ignored files (as tests/pipeline/run_ci.py copies it)."""
    files = subprocess.run(["git", "-C", str(REPO), "ls-files", "-z", "--cached", "--others", "--exclude-standard"],
                           capture_output=True, check=True).stdout.decode().split("\0")
    for f in filter(None, files):
        src = REPO / f
        if src.is_file():
            (dest / f).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, dest / f)
    return dest


def test_adding_a_figure_takes_three_files(tmp_path):
    """A script, a caption and a registry entry: the figure's own rule, REPORT.md's inputs and the
    published copy follow (a dry run of the CI config in a copy of the repository)."""
    repo = repo_copy(tmp_path / "repo")
    (repo / "workflow/scripts/fig6.py").write_text((REPO / "workflow/scripts/fig5.py").read_text())
    (repo / "workflow/report/fig6.rst").write_text("Q against h_o once more.\n")
    with open(repo / "workflow/report/figures.yaml", "a") as fh:
        fh.write("\nfig6:\n  title: Q against h_o once more\n  script: workflow/scripts/fig6.py\n  caption: workflow/report/fig6.rst\n"
                 "  reads: [runs]\n  paper: null\n")
    r = subprocess.run([sys.executable, "-m", "snakemake", "-n", "-c1", "--configfile", "config/ci.yaml",
                        "--directory", str(tmp_path / "run")], cwd=repo, capture_output=True, text=True)
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]
    out = r.stdout + r.stderr
    assert re.search(r"^figure_fig6\s+1\b", out, re.M), out[-3000:]
    r = subprocess.run([sys.executable, "-m", "snakemake", "-n", "-c1", "--configfile", "config/ci.yaml",
                        "--directory", str(tmp_path / "run"), "--printshellcmds", "-r", "results/ci/published/figures/fig6.png"],
                       cwd=repo, capture_output=True, text=True)
    assert r.returncode == 0 and "figure_fig6" in r.stdout, r.stdout[-2000:] + r.stderr[-2000:]

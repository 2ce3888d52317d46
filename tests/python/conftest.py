import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO))            # the analysis package
sys.path.insert(0, str(Path(__file__).parent))  # synth


def workflow_copy(dest):
    """The files the Snakefile reads (Snakefile, workflow/, analysis/, config/) copied to dest, for a test
    that edits one of them; returns dest."""
    import shutil

    for part in ("Snakefile", "workflow", "analysis", "config"):
        src = REPO / part
        if src.is_dir():
            shutil.copytree(src, dest / part, ignore=shutil.ignore_patterns("__pycache__"))
        else:
            dest.mkdir(parents=True, exist_ok=True)
            shutil.copy(src, dest / part)
    return dest


def dry_run_lines(copy_, work):
    """`snakemake -n` of the copy's Snakefile in a new working folder: the result and its non-empty lines."""
    import subprocess

    work.mkdir()
    r = subprocess.run([sys.executable, "-m", "snakemake", "-n", "-s", str(copy_ / "Snakefile"), "-d", str(work)],
                       capture_output=True, text=True, timeout=120)
    return r, [line for line in (r.stdout + r.stderr).splitlines() if line.strip()]

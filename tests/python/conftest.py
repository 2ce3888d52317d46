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

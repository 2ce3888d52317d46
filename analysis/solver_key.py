"""The content key of the solver's sources: `results/<run>/solver.sha256`.

Snakemake 7.21 reruns a job when an input is newer than its outputs and its content differs from the
content recorded when the job ran (small files). The key file holds one SHA-256 per source that can
change what build/bin/silo computes (the top-level CMakeLists.txt and everything under solver/: src,
app, cmake, CMakeLists.txt; not tests/, bench/ or docs/) and one over all of them. The Snakefile
rewrites it at parse time only when that text changes, so
- a changed source gives the key new content and a new mtime: `build_solver` (an input) rebuilds the
  binary and every rule that runs the solver (an input too) runs again, in the same invocation;
- a source saved, checked out or touched with the same content leaves the key as it is: nothing reruns;
- a key made for the first time (a new results folder) gets the mtime of the newest source, not now,
  so that a binary built after the last source change is not rebuilt for a new run or working folder.

    /usr/bin/python3 -m analysis.solver_key [REPO]    # prints the key text
"""
import hashlib
import os
import sys
from pathlib import Path

ROOT_FILES = ("CMakeLists.txt",)
TREES = ("solver",)


def source_files(repo):
    """The hashed sources, sorted by their path relative to repo (editor droppings skipped)."""
    repo = Path(repo)
    files = [repo / f for f in ROOT_FILES if (repo / f).is_file()]
    for tree in TREES:
        for p in (repo / tree).rglob("*"):
            rel = p.relative_to(repo)
            if p.is_file() and not any(part.startswith(".") or part == "__pycache__" for part in rel.parts) \
                    and not p.name.endswith(("~", ".swp", ".orig", ".rej")):
                files.append(p)
    return sorted(files, key=lambda p: p.relative_to(repo).as_posix())


def key_text(repo):
    """`<sha256>  <path>` per source, then the hash over those lines; the text of the key file."""
    repo = Path(repo)
    lines = [f"{hashlib.sha256(p.read_bytes()).hexdigest()}  {p.relative_to(repo).as_posix()}\n"
             for p in source_files(repo)]
    total = hashlib.sha256("".join(lines).encode()).hexdigest()
    return f"{total}  (all of the below)\n" + "".join(lines)


def refresh(key_path, repo):
    """Rewrite key_path when the sources' key changed (atomically); True when it was written."""
    text = key_text(repo)
    key = Path(key_path)
    try:
        old = key.read_text()
    except (FileNotFoundError, NotADirectoryError):
        old = None
    if old == text:
        return False   # same content: the mtime stays, nothing downstream reruns
    key.parent.mkdir(parents=True, exist_ok=True)
    tmp = key.with_name(f".{key.name}.{os.getpid()}.tmp")
    tmp.write_text(text)
    if old is None:
        newest = max((p.stat().st_mtime_ns for p in source_files(repo)), default=None)
        if newest is not None:
            os.utime(tmp, ns=(newest, newest))
    os.replace(tmp, key)
    return True


if __name__ == "__main__":
    sys.stdout.write(key_text(sys.argv[1] if len(sys.argv) > 1 else Path(__file__).resolve().parents[2]))

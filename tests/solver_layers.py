"""The solver's layers and its include graph: each folder of solver/src is a layer, and a file may
include only its own layer's headers and those of the layers below (docs/architecture.md).

    /usr/bin/python3 tests/solver_layers.py          # the graph by layer, and any upward include
    /usr/bin/python3 tests/solver_layers.py --dot    # the same as Graphviz DOT

Exit status 1 when an include runs upwards or a file lies outside the layers;
tests/python/test_solver_layers.py runs the check.
"""
from __future__ import annotations

import re
import sys
from pathlib import Path

# bottom to top; app/ (the command line) sits above them all
LAYERS = ("base", "law", "particles", "geometry", "scene", "core", "io", "stages")
WHAT = {
    "base": "errors, random numbers, the thread governor",
    "law": "contact laws: force, collision time, restitution (Eqs. 1-2)",
    "particles": "grains and fixed grains as flat arrays",
    "geometry": "where a contact is: surfaces, the obstacle's outline",
    "scene": "parsing and checking a scene file",
    "core": "the simulation: neighbour lists, force passes, integration",
    "io": "HDF5, atomic outputs, state and sample-set files",
    "stages": "fill, equilibrate, sample, check; progress lines",
    "app": "the command line, solver/app",
}
INCLUDE = re.compile(r'^\s*#\s*include\s+"([^"]+)"', re.M)


def layer_of(path: Path, src: Path) -> str | None:
    rel = path.relative_to(src.parent) if path.is_relative_to(src.parent / "app") else path.relative_to(src)
    top = rel.parts[0]
    return top if top in LAYERS or top == "app" else None


def rank(layer: str) -> int:
    return len(LAYERS) if layer == "app" else LAYERS.index(layer)


def graph(solver: Path):
    """(edges, problems): edges (file, included file) between the solver's own files, paths relative
    to solver/src (app files as app/<name>); problems one line each."""
    src = solver / "src"
    files = sorted(p for p in src.rglob("*") if p.suffix in (".hpp", ".cpp")) + \
        sorted((solver / "app").glob("*.cpp"))
    edges, problems = [], []
    for f in files:
        layer = layer_of(f, src)
        name = f.relative_to(solver / "src") if layer != "app" else Path("app") / f.name
        if layer is None:
            problems.append(f"{name}: outside the layers (solver/src/<layer>/, layers: {', '.join(LAYERS)})")
            continue
        for inc in INCLUDE.findall(f.read_text()):
            target = src / inc
            if not target.exists():
                found = sorted(p.relative_to(src) for p in src.rglob(Path(inc).name))
                if found:
                    problems.append(f"{name}: includes \"{inc}\": name its layer, \"{found[0]}\"")
                continue   # a generated header (silo_revision.hpp)
            to = layer_of(target, src)
            edges.append((str(name), inc))
            if to is None:
                problems.append(f"{name}: includes {inc}, outside the layers")
            elif rank(to) > rank(layer):
                problems.append(f"{name} ({layer}) includes {inc} ({to}): an include runs upwards")
    return edges, problems


def drawing(edges) -> str:
    """The graph by layer, top first: each file with the files it includes."""
    by = {}
    for a, b in edges:
        by.setdefault(a, []).append(b)
    out = []
    for layer in ("app", *reversed(LAYERS)):
        out.append(f"{layer}/  ({WHAT[layer]})")
        for f in sorted(k for k in by if k.split("/")[0] == layer):
            out.append(f"    {f.split('/', 1)[1]:<22} -> {', '.join(sorted(by[f]))}")
    return "\n".join(out)


def dot(edges) -> str:
    lines = ["digraph solver {", "  rankdir=BT; node [shape=box, fontsize=10];"]
    for layer in ("app", *LAYERS):
        nodes = sorted({n for e in edges for n in e if n.split("/")[0] == layer})
        lines.append(f'  subgraph "cluster_{layer}" {{ label="{layer}"; ' + " ".join(f'"{n}";' for n in nodes) + " }")
    lines += [f'  "{a}" -> "{b}";' for a, b in edges]
    return "\n".join(lines + ["}"])


def main(argv) -> int:
    solver = Path(__file__).resolve().parents[1] / "solver"
    edges, problems = graph(solver)
    print(dot(edges) if "--dot" in argv else drawing(edges))
    for p in problems:
        print(p, file=sys.stderr)
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))

"""The solver's folders are layers and no include runs upwards (tests/solver_layers.py): on the real
tree, and on small trees that break the rule, to show that the check sees each kind of break."""
import os
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "tests"))
import solver_layers  # noqa: E402


def test_the_solver_has_no_upward_include():
    edges, problems = solver_layers.graph(solver_layers.Path(ROOT) / "solver")
    assert problems == []
    assert len(edges) > 30
    # every layer is used, and the drawing names each
    used = {a.split("/")[0] for a, _ in edges} | {b.split("/")[0] for _, b in edges}
    assert used == set(solver_layers.LAYERS) | {"app"}
    text = solver_layers.drawing(edges)
    assert all(f"{layer}/" in text for layer in used)


def tree(tmp_path, files):
    for rel, text in files.items():
        p = tmp_path / "solver" / rel
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(text)
    return tmp_path / "solver"


@pytest.mark.parametrize("files, expected", [
    ({"src/geometry/a.hpp": '#include "core/b.hpp"\n', "src/core/b.hpp": ""},
     "geometry/a.hpp (geometry) includes core/b.hpp (core): an include runs upwards"),
    ({"src/misc/a.hpp": ""}, "misc/a.hpp: outside the layers"),
    ({"src/core/a.cpp": '#include "b.hpp"\n', "src/core/b.hpp": ""}, 'name its layer, "core/b.hpp"'),
    ({"src/law/a.hpp": '#include "io/h5.hpp"\n', "src/io/h5.hpp": ""}, "an include runs upwards"),
])
def test_each_kind_of_break_is_reported(tmp_path, files, expected):
    files = {"app/main.cpp": '#include "stages/s.hpp"\n#include "silo_revision.hpp"\n', "src/stages/s.hpp": "", **files}
    _, problems = solver_layers.graph(tree(tmp_path, files))
    assert len(problems) == 1 and expected in problems[0], problems


def test_downward_and_same_layer_includes_are_fine(tmp_path):
    files = {"app/main.cpp": '#include "stages/s.hpp"\n', "src/stages/s.hpp": '#include "base/e.hpp"\n',
             "src/base/e.hpp": "", "src/core/a.cpp": '#include "core/a.hpp"\n#include "law/l.hpp"\n',
             "src/core/a.hpp": "", "src/law/l.hpp": ""}
    edges, problems = solver_layers.graph(tree(tmp_path, files))
    assert problems == [] and ("core/a.cpp", "law/l.hpp") in edges


def test_the_documented_graph_is_the_tree_s():
    """docs/architecture.md shows the drawing of the tree as it is (remake it with the script)."""
    edges, _ = solver_layers.graph(solver_layers.Path(ROOT) / "solver")
    text = (solver_layers.Path(ROOT) / "docs" / "architecture.md").read_text()
    block = text.split("## The include graph", 1)[1].split("```", 2)[1].strip("\n")
    assert block == solver_layers.drawing(edges), \
        "docs/architecture.md: the include graph is stale: /usr/bin/python3 tests/solver_layers.py"

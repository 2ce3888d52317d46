"""pyproject.toml (the `analysis` package), CITATION.cff and LICENSE: they parse, and they agree with the
repository (the package list with the analysis/ folder, the dependencies with what it imports)."""
import ast
import re
import sys
import tomllib
from pathlib import Path

import yaml

REPO = Path(__file__).resolve().parents[2]
# import name -> distribution name, where they differ
DISTRIBUTION = {"yaml": "pyyaml", "MDAnalysis": "mdanalysis"}   # import name -> distribution (lower case)


def pyproject():
    with open(REPO / "pyproject.toml", "rb") as f:
        return tomllib.load(f)


def requirement_names(reqs):
    return {re.split(r"[<>=!~;\[ ]", r, maxsplit=1)[0].strip().lower() for r in reqs}


def test_pyproject_parses_and_describes_the_analysis_package():
    p = pyproject()
    assert p["build-system"]["build-backend"] == "setuptools.build_meta"
    proj = p["project"]
    assert proj["version"] == "0.1.0" and proj["requires-python"] == ">=3.11" and proj["name"]
    assert requirement_names(proj["dependencies"]) >= {"numpy", "pandas", "h5py", "matplotlib", "scipy", "meshio"}


def test_pyproject_package_list_matches_the_analysis_folder():
    listed = set(pyproject()["tool"]["setuptools"]["packages"])
    found = {".".join(d.relative_to(REPO).parts) for d in (REPO / "analysis").rglob("*")
             if d.is_dir() and (d / "__init__.py").exists()} | {"analysis"}
    assert listed == found


def test_pyproject_dependencies_cover_what_the_analysis_package_imports():
    imported = set()
    for path in (REPO / "analysis").rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                imported |= {a.name.split(".")[0] for a in node.names}
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                imported.add(node.module.split(".")[0])
    third_party = {DISTRIBUTION.get(m, m) for m in imported - set(sys.stdlib_module_names) - {"analysis", "__future__"}}
    optional = set().union(*(requirement_names(v) for v in pyproject()["project"]["optional-dependencies"].values()))
    assert third_party <= requirement_names(pyproject()["project"]["dependencies"]) | optional, third_party


def test_citation_file_names_the_software_and_the_paper():
    cff = yaml.safe_load((REPO / "CITATION.cff").read_text())
    assert cff["cff-version"] == "1.2.0" and cff["message"] and cff["title"] and cff["authors"]
    assert str(cff["version"]) == pyproject()["project"]["version"]
    paper = cff["references"][0]
    assert paper["title"] == "Impact of an obstacle on granular flow through apertures"
    assert [a["family-names"] for a in paper["authors"]] == ["Sharma", "Bhateja"]
    notes = REPO.parent / "shared" / "paper" / "sharma-bhateja-obstacle-silo.txt"
    if notes.exists():   # beside a checkout of the project: the title as the paper gives it
        assert paper["title"] in notes.read_text()[:500]


def test_license_agrees_with_the_metadata():
    text = (REPO / "LICENSE").read_text()
    assert text.startswith("MIT License")
    assert yaml.safe_load((REPO / "CITATION.cff").read_text())["license"] == "MIT"
    assert pyproject()["project"]["license"] == {"text": "MIT"}


def test_the_package_has_its_own_readme_whose_example_runs(tmp_path):
    """pyproject's readme is analysis/README.md (not the pipeline's), and its example runs as written on a
    synthetic set (tests/python/synth.py) put where the example reads it."""
    assert pyproject()["project"]["readme"] == "analysis/README.md"
    text = (REPO / "analysis" / "README.md").read_text()
    for module in re.findall(r"`(analysis\.[a-z_.]+)`", text):
        __import__(module.split(" ")[0])          # every module the README names exists
    example = re.search(r"```python\n(.*?)```", text, re.S).group(1)
    import numpy as np
    from synth import lattice, write_set

    pos, dia = lattice(0.5, 0.4, x_half=5.0, y_half=2.0, z=0.6)
    path = tmp_path / "results/ci/frames/walls=smooth/h_o=3/set=0.h5"
    path.parent.mkdir(parents=True)
    vel = np.tile((0.0, -1.0, 0.0), (len(dia), 1))
    write_set(path, [(pos, vel, dia)] * 3, np.arange(1, 4) * 1000, 0.1 * np.arange(1, 4), np.array([0.5, 1.0, 1.5]))
    import contextlib
    import io
    import os

    out, cwd = io.StringIO(), os.getcwd()
    try:
        os.chdir(tmp_path)
        with contextlib.redirect_stdout(out):
            exec(compile(example, "analysis/README.md", "exec"), {})
    finally:
        os.chdir(cwd)
    lines = out.getvalue().split("\n")
    from synth import PARAMS
    assert float(lines[0].split()[0]) == PARAMS["aperture"] and float(lines[0].split()[1]) > 0   # D, Q
    q, v_c, phi_c = map(float, lines[1].split())
    assert v_c == -1.0 and 0 < phi_c < 1

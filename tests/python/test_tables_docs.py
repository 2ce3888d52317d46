"""The tables' data dictionary (docs/tables.md) names every column the pipeline writes, and the claims
script writes its three tables: the summary, the long table of tests, the Markdown for the report."""
import re
import runpy
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from synth import FallingColumns
from test_stats_claims import paper_like_sets

from analysis.claims import SUMMARY_COLUMNS, TEST_COLUMNS
from analysis.tables import combine_profiles, combine_runs, read

REPO = Path(__file__).resolve().parents[2]
DOC = REPO / "docs" / "tables.md"
CELL = re.compile(r"(?<!\\)\|")


def documented_columns():
    """{table file name: set of columns} from the first cell of the tables under each '## ... `x.csv`'."""
    out, names = {}, []
    for line in DOC.read_text().splitlines():
        if line.startswith("## "):
            names = [Path(p).name for p in re.findall(r"`([^`]+\.csv)`", line)]
            for n in names:
                out.setdefault(n, set())
        elif names and line.startswith("|") and not line.startswith("| ---"):
            first = CELL.split(line)[1]
            cols = set(re.findall(r"`([^`]+)`", first))
            if first.strip() != "column":
                for n in names:
                    out[n] |= cols
    return out


@pytest.fixture(scope="module")
def per_set_tables(tmp_path_factory):
    """The coarse_grain script's two tables for a synthetic set."""
    d = tmp_path_factory.mktemp("cg")
    path = FallingColumns().write_sets(d, sets=1, frames=20)[0]
    prof, scal = d / "p.csv", d / "s.csv"
    subprocess.run([sys.executable, str(REPO / "workflow/scripts/coarse_grain.py"), path, str(prof), str(scal),
                    "--walls", "smooth", "--h-o", "none", "--set", "0", "--kernel", "heaviside", "--width", "1",
                    "--spacing", "1", "--x-range", "1", "--gaussian-cutoff", "3"], check=True, capture_output=True)
    return read(scal), read(prof)


def test_docs_name_every_column_of_the_per_set_tables(per_set_tables):
    doc = documented_columns()
    scalars, profile = per_set_tables
    for name in ("set=K.scalars.csv", "sets.csv"):
        assert doc[name] == set(scalars.columns), name
    for name in ("set=K.profile.csv", "profiles_sets.csv"):
        assert doc[name] == set(profile.columns), name


def test_docs_name_every_column_of_the_combined_and_claims_tables():
    doc = documented_columns()
    sets, prof = paper_like_sets()
    assert doc["runs.csv"] == set(combine_runs(sets).columns)
    assert doc["profiles.csv"] == set(combine_profiles(prof).columns)
    assert doc["claims.csv"] == set(SUMMARY_COLUMNS)
    assert doc["claims_tests.csv"] == set(TEST_COLUMNS)


def test_docs_name_every_column_of_the_validation_table():
    sys.path.insert(0, str(REPO / "workflow" / "scripts"))
    try:
        import lammps_compare
    finally:
        sys.path.remove(str(REPO / "workflow" / "scripts"))
    assert documented_columns()["lammps.csv"] == {"status", *lammps_compare.FIELDS}


def test_docs_name_the_accuracy_cost_columns():
    # accuracy_cost.py builds its rows inline (needs a whole run to call): its columns, as it writes them
    cols = {"knob", "value", "cpu_s", "cpu_rel", "n_sets"}
    cols |= {f"{q}{s}" for q in ("Q", "v_c", "phi_c") for s in ("", "_sem", "_rel_dev", "_rel_dev_err")}
    assert documented_columns()["accuracy-cost.csv"] == cols


class Files(dict):
    __getattr__ = dict.__getitem__


@pytest.mark.parametrize("declared", [True, False])
def test_claims_script_writes_summary_long_table_and_markdown(tmp_path, declared):
    sets, prof = paper_like_sets()
    combine_runs(sets).to_csv(tmp_path / "runs.csv", index=False)
    combine_profiles(prof).to_csv(tmp_path / "profiles.csv", index=False)
    out = Files(csv=str(tmp_path / "claims.csv"), md=str(tmp_path / "claims.md"))
    tests_path = tmp_path / ("declared_tests.csv" if declared else "claims_tests.csv")
    if declared:
        out["tests"] = str(tests_path)
    sm = type("Snakemake", (), {})()
    sm.input = Files(runs=str(tmp_path / "runs.csv"), profiles=str(tmp_path / "profiles.csv"))
    sm.output = out
    sm.params = Files(claims={"n_sigma": 2.0, "tolerance": 0.05, "smooth_deficit": 0.10,
                              "smooth_deficit_tolerance": 0.05, "unchanged_above": 10})
    sm.log = [str(tmp_path / "claims.log")]
    runpy.run_path(str(REPO / "workflow" / "scripts" / "claims.py"), init_globals={"snakemake": sm})

    summary = read(tmp_path / "claims.csv")
    assert list(summary.columns) == SUMMARY_COLUMNS and list(summary["claim"]) == list(range(1, 8))
    assert set(summary["verdict"]) == {"holds"}
    assert "numbers" not in summary.columns    # the numbers live in the long table
    tests = read(tests_path)
    assert list(tests.columns) == TEST_COLUMNS and len(tests) == summary["tests"].sum()
    assert np.issubdtype(tests["value"].dtype, np.floating)
    md = (tmp_path / "claims.md").read_text().splitlines()
    assert md[0].startswith("| # | claim |") and len(md) == 2 + 7 and "**holds**" in md[2]
    log = (tmp_path / "claims.log").read_text()
    assert ("not an output of the rule" in log) == (not declared)

"""The tables' data dictionary (docs/tables.md) names every column the pipeline writes, and the claims
script writes its three tables: the summary, the long table of tests, the Markdown for the report."""
import re
import runpy
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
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
                    "--walls", "smooth", "--h-o", "none", "--set", "0", "--fill", "0", "--kernel", "heaviside", "--width", "1",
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
    from analysis.lammps import compare
    assert documented_columns()["lammps.csv"] == {"status", *compare.FIELDS}


def test_docs_name_the_accuracy_cost_columns():
    # accuracy_cost.py builds its rows inline (needs a whole run to call): its columns, as it writes them
    cols = {"knob", "value", "cpu_s", "cpu_rel", "n_sets", "fill_cpu_s", "equilibrate_cpu_s", "sample_cpu_s",
            "sampled_time"}
    cols |= {f"{q}{s}" for q in ("Q", "v_c", "phi_c") for s in ("", "_sem", "_rel_dev", "_rel_dev_err")}
    assert documented_columns()["accuracy-cost.csv"] == cols


class Files(dict):
    __getattr__ = dict.__getitem__


def run_claims_script(tmp_path, sets, prof, roles, systems):
    sets.to_csv(tmp_path / "sets.csv", index=False)
    prof.to_csv(tmp_path / "profiles_sets.csv", index=False)
    out = Files(csv=str(tmp_path / "claims.csv"), tests=str(tmp_path / "claims_tests.csv"),
                md=str(tmp_path / "claims.md"))
    sm = type("Snakemake", (), {})()
    sm.input = Files(sets=str(tmp_path / "sets.csv"), profiles_sets=str(tmp_path / "profiles_sets.csv"))
    sm.output = out
    sm.params = Files(claims={"alpha": 0.05, "tolerance": 0.05, "smooth_deficit": 0.10,
                              "smooth_deficit_tolerance": 0.05, "unchanged_above": 10},
                      roles=roles, systems=systems)
    sm.log = [str(tmp_path / "claims.log")]
    runpy.run_path(str(REPO / "workflow" / "scripts" / "claims.py"), init_globals={"snakemake": sm})
    return read(tmp_path / "claims.csv"), read(tmp_path / "claims_tests.csv"), (tmp_path / "claims.md").read_text()


SYSTEMS = {"smooth": {"count": 18860, "front": 0.0, "rear": 0.0}, "rough": {"count": 18560, "front": 0.4, "rear": 0.4}}


def test_claims_script_writes_summary_long_table_and_markdown(tmp_path):
    sets, prof = paper_like_sets()
    summary, tests, md = run_claims_script(tmp_path, sets, prof, {"smooth": "smooth", "rough": "rough"}, SYSTEMS)
    assert list(summary.columns) == SUMMARY_COLUMNS and list(summary["claim"]) == list(range(1, 8))
    assert set(summary["verdict"]) == {"holds"}
    assert "numbers" not in summary.columns    # the numbers live in the long table
    assert list(tests.columns) == TEST_COLUMNS and len(tests) == summary["tests"].sum()
    assert np.issubdtype(tests["estimate"].dtype, np.floating)
    lines = md.splitlines()
    assert lines[0].startswith("Roles of the systems in the claims") and "the smooth role: system `smooth`" in lines[0]
    assert "the rough role: system `rough` (18560 grains" in lines[0] and "Not in the claims" not in lines[0]
    assert lines[2].startswith("| # | claim |") and len(lines) == 4 + 7 and "**holds**" in lines[4]
    assert summary.loc[summary.claim == 3, "roles"].iloc[0] == "smooth: smooth"
    assert set(summary.loc[summary.claim != 3, "roles"]) == {"smooth: smooth; rough: rough"}


def test_claims_script_with_a_third_system_and_a_missing_role(tmp_path):
    sets, prof = paper_like_sets()
    extra_s, extra_p = sets[sets.walls == "rough"].assign(walls="mu02"), prof[prof.walls == "rough"].assign(walls="mu02")
    systems = {**SYSTEMS, "mu02": {"count": 400, "front": 0.2, "rear": 0.2, "label": "walls at mu = 0.2"}}
    both = run_claims_script(tmp_path, sets, prof, {"smooth": "smooth", "rough": "rough"}, SYSTEMS)
    (tmp_path / "three").mkdir()
    three = run_claims_script(tmp_path / "three", pd.concat([sets, extra_s]), pd.concat([prof, extra_p]),
                              {"smooth": "smooth", "rough": "rough"}, systems)
    assert three[0].equals(both[0]) and three[1].equals(both[1])   # an extra system changes no claim
    assert "Not in the claims: `mu02`." in three[2].splitlines()[0]
    (tmp_path / "one").mkdir()
    summary, tests, md = run_claims_script(tmp_path / "one", sets[sets.walls == "smooth"],
                                           prof[prof.walls == "smooth"], {"smooth": "smooth", "rough": None},
                                           {"smooth": SYSTEMS["smooth"]})
    verdicts = dict(zip(summary["claim"], summary["verdict"]))
    assert verdicts.pop(3) == "holds"
    assert set(verdicts.values()) == {"not resolved: no system plays the rough role"}
    assert list(tests.groupby("claim").size()) == list(summary["tests"])
    assert "the rough role: no system of the config (`claims.roles.rough`), so claims 1, 2, 4, 5, 6, 7" in md

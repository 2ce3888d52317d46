"""REPORT.md's sections (analysis/report.py) on synthetic tables with known numbers: the systems in the
config's order, plus-minus only where an error exists, the cost sums, the validation's verdict naming what
disagrees, the accuracy study's bias marks, and links relative to the report's folder."""
import math

import pandas as pd
import pytest

from analysis import report

SYSTEMS = {"rough": {"count": 10, "front": 0.5, "rear": 0.5},
           "smooth": {"count": 10, "front": 0.0, "rear": 0.0},
           "mu02": {"count": 12, "front": 0.2, "rear": 0.2, "label": "walls at mu = 0.2",
                    "scene": {"contact": {"mu": 0.25}, "output": {"progress_seconds": 2}}}}


def run_row(walls, h_o, Q, Q_sem=0.1):
    label = "none" if math.isnan(h_o) else f"{h_o:g}"
    return {"walls": walls, "h_o_label": label, "h_o": h_o, "Q": Q, "Q_sem": Q_sem, "Q_profile": Q,
            "Q_profile_sem": Q_sem, "Q_ratio": 1.0, "Q_ratio_sem": 0.0, "v_c": 2.0, "v_c_sem": 0.05,
            "phi_c": 0.6, "phi_c_sem": 0.01, "n_sets": 10, "Q_slope": 0.0, "Q_slope_sem": 0.01}


def rows_of(md):
    """The body rows of a markdown table, as lists of cells."""
    return [[c.strip() for c in line.strip("|").split("|")] for line in md.splitlines()[2:]]


def test_pm_shows_an_error_only_where_there_is_one():
    assert report.pm(1.23456, 0.0123) == "1.235 ± 0.012"
    assert report.pm(1.23456, math.nan) == "1.235"
    assert report.pm(0.98765, 0.0344, 3) == "0.988 ± 0.034"


def test_label_takes_the_config_then_the_papers_name_then_the_system():
    assert report.label(SYSTEMS, "mu02") == "walls at mu = 0.2"
    assert report.label(SYSTEMS, "smooth") == "smooth walls"
    assert report.label({"x": {}}, "x") == "x"


def test_runs_table_in_the_configs_order_no_obstacle_first():
    runs = pd.DataFrame([run_row("smooth", 5.0, 3.0), run_row("smooth", math.nan, 4.0), run_row("mu02", 5.0, 1.0),
                         run_row("rough", 10.0, 2.5), run_row("rough", 5.0, 2.0)])
    rows = rows_of(report.runs_table(runs, SYSTEMS))
    assert [(r[0], r[1]) for r in rows] == [("rough", "5"), ("rough", "10"), ("smooth", "none"), ("smooth", "5"),
                                            ("mu02", "5")]
    assert rows[2][3] == "4 ± 0.1" and rows[2][2] == "10"


def test_cost_table_sums_wall_and_cpu_seconds():
    costs = pd.DataFrame({"stage": ["fill", "sample"], "jobs": [2, 20], "wall_s": [10.25, 100.0],
                          "wall_s_max_job": [6.0, 7.5], "cpu_s": [20.0, 150.5], "max_rss_mb": [40.0, 41.4]})
    rows = rows_of(report.cost_table(costs))
    assert rows[-1] == ["**all priced stages**", "", "**110.2**", "", "**170.5**", ""]
    assert rows[1] == ["sample", "20", "100.0", "7.5", "150.5", "41"]


def test_systems_table_names_roles_and_overrides():
    rows = rows_of(report.systems_table(SYSTEMS, {"smooth": "smooth", "rough": "rough"}))
    assert rows[2] == ["`mu02`", "walls at mu = 0.2", "12", "0.2 / 0.2", "contact.mu = 0.25, output.progress_seconds = 2",
                       "none (not in the claims)"]
    assert rows[0][-1] == "the rough role"


def test_author_text():
    assert report.author_text({"name": "A B", "email": "a@b.org"}) == "A B <a@b.org>"
    assert report.author_text("A B") == "A B"
    assert report.author_text(None).startswith("not set in the config")


def validation_table(tmp_path, agree):
    rows = []
    for q, ours, lam, z in (("Q", 10.0, 10.2, 0.5), ("v_c", 2.0, 2.5 if not agree else 2.01, 4.2 if not agree else 0.1),
                            ("phi_c", 0.6, 0.61, 0.3)):
        rows.append({"status": "compared", "variant": "walls=smooth/h_o=5", "quantity": q, "bin": "", "ours": ours,
                     "ours_err": 0.1, "lammps": lam, "lammps_err": 0.1, "rel_diff": lam / ours - 1, "z": z,
                     "agree": z <= 2, "sets_ours": 5})
    for z in (0.5, 2.5):
        rows.append({"status": "compared", "variant": "walls=smooth/h_o=5", "quantity": "v_y", "bin": 0, "ours": 1,
                     "ours_err": 0.1, "lammps": 1, "lammps_err": 0.1, "rel_diff": 0, "z": z, "agree": z <= 2,
                     "sets_ours": 5})
    path = tmp_path / "validation" / "lammps.csv"
    path.parent.mkdir()
    pd.DataFrame(rows).to_csv(path, index=False)
    return path


@pytest.mark.parametrize("agree", [True, False])
def test_validation_section_says_what_disagrees(tmp_path, agree):
    md = report.validation_section(validation_table(tmp_path, agree), {"nsigma": 2, "count_fraction": 0.5, "top_y": 30},
                                   tmp_path)
    if agree:
        assert "All 3 key quantities agree within 2 combined standard errors." in md
    else:
        assert "1 of 3 key quantities differ by more than 2 combined standard errors: walls=smooth/h_o=5 v_c (z = 4.2)" in md
        assert "| walls=smooth/h_o=5 | v_c | 2 ± 0.1 | 2.5 ± 0.1 | +25.0 % | 4.20 | **no** |" in md
    assert "| walls=smooth/h_o=5 | v_y | 1 / 2 | 2.50 |" in md
    assert "50 % of the grains" in md and "5 sets each" in md
    assert md.endswith("Table: `validation/lammps.csv`.\n")


def test_validation_section_skipped(tmp_path):
    path = tmp_path / "lammps.csv"
    pd.DataFrame({"status": ["skipped"], "reason": ["lmp not on PATH"]}).to_csv(path, index=False)
    md = report.validation_section(path, {"nsigma": 2}, tmp_path)
    assert md == "## Cross-validation against LAMMPS\n\nSkipped: lmp not on PATH (`lammps.csv`).\n"


def test_accuracy_section_marks_a_resolved_bias(tmp_path):
    rows = [{"knob": "reference", "value": "", "cpu_s": 1000.0, "cpu_rel": 1.0, "Q": 10.0, "Q_sem": 0.1,
             "v_c": 2.0, "v_c_sem": 0.02, "phi_c": 0.6, "phi_c_sem": 0.01}]
    for knob, value, dev in (("dt", "0.0002", 0.001), ("k_n", "20000", 0.05)):
        rows.append({"knob": knob, "value": value, "cpu_s": 500.0, "cpu_rel": 0.5, "Q": 10.0, "Q_sem": 0.1,
                     "v_c": 2.0, "v_c_sem": 0.02, "phi_c": 0.6, "phi_c_sem": 0.01,
                     **{f"{q}_rel_dev": dev for q in ("Q", "v_c", "phi_c")},
                     **{f"{q}_rel_dev_err": 0.01 for q in ("Q", "v_c", "phi_c")}})
    csv = tmp_path / "accuracy-cost" / "accuracy-cost.csv"
    csv.parent.mkdir()
    pd.DataFrame(rows).to_csv(csv, index=False)
    md = report.accuracy_section(csv, tmp_path / "accuracy-cost" / "accuracy-cost.png", 2.0,
                                 {"system": "smooth", "h_o": 5}, SYSTEMS, tmp_path)
    assert "| time step dt | 0.0002 | 500 | 0.50 | +0.1 ± 1.0 % | +0.1 ± 1.0 % | +0.1 ± 1.0 % |" in md
    assert "+5.0 ± 1.0 % *" in md
    assert "Within the error bars of these runs (no deviation beyond 2 combined standard errors): dt = 0.0002 (CPU x0.50)." in md
    assert "k_n = 20000 (CPU x0.50): Q, v_c, phi_c move" in md
    assert "walls = `smooth` (smooth walls), h_o = 5" in md
    assert "](accuracy-cost/accuracy-cost.png)" in md


def test_set_time_is_frames_times_interval_times_dt():
    assert report.set_length({"sample": {"frames": 200, "frame_interval": 50}, "integration": {"dt": 1e-4}}) == pytest.approx(1.0)

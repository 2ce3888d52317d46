"""Every kind of test the claims use, on synthetic truths (analysis/calibration.py): a wrong verdict at
no more than 1.5 times its nominal level where the truth is on the criterion's edge or equal, and the
power the design gives; the published table says the same."""
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from analysis.calibration import BOUND, COLUMNS, calibrate, markdown_section

PUBLISHED = Path(__file__).resolve().parents[2] / "docs" / "reproduction" / "tables" / "calibration.csv"


@pytest.fixture(scope="module")
def table():
    # 1500 trials: at level 0.05 the bound 0.075 lies 2.8 Monte Carlo errors (0.0090 at 0.075) above nominal
    return calibrate(sets=10, bins=11, trials=1500, levels=(0.05,), seed=11)


def test_every_kind_is_calibrated(table):
    assert list(table.columns) == COLUMNS
    errors = table[table["what"] != "power"]
    assert set(errors["kind"]) == set(table["kind"])     # every kind has an error row
    assert len(set(table["kind"])) == 9
    bad = errors[errors["rate"] > BOUND * errors["nominal"]]
    assert bad.empty, bad[["kind", "truth", "what", "rate", "nominal"]].to_string()
    assert errors["within_bound"].all()


def test_the_rates_are_not_conservative_to_uselessness(table):
    """Where the truth is exactly on a one-sided criterion's edge, the t interval is near its level
    (a test that never erred would also never resolve)."""
    edge = table[(table["kind"] == "difference of two runs") & (table["what"] != "power")]
    assert ((edge["rate"] > 0.5 * edge["nominal"]) & (edge["rate"] < BOUND * edge["nominal"])).all()


def test_power_where_the_truth_is_a_tolerance_away(table):
    p = table[table["what"] == "power"].set_index(["kind", "truth"])["rate"]
    assert p[("difference of two runs", "a - b = 5 (sd 1 and 2 per set)")] > 0.99
    assert p[("pooled asymmetry D over 12 runs", "D = 0 (noise 0.08 per set)")] > 0.9
    d = table[(table["kind"] == "profile distance D of two runs") & (table["what"] == "power")]
    assert (d["rate"] > 0).all()


def test_markdown_section(table):
    md = markdown_section(table)
    assert md.startswith("## Are the tests calibrated?") and "every kind within the bound: **True**" in md
    assert md.count("\n| ") == len(table) + 2   # the header, its rule, one line a row


def test_published_table_within_the_bound():
    if not PUBLISHED.exists():
        pytest.skip("no published calibration table yet")
    t = pd.read_csv(PUBLISHED)
    assert list(t.columns) == COLUMNS
    # the contrast rows (sets as units where there are fills) have no nominal level and decide nothing
    contrast = t["what"].str.contains("for contrast")
    assert t.loc[contrast, "nominal"].isna().all() and t.loc[~contrast & (t["what"] != "power"), "nominal"].notna().all()
    err = t[(t["what"] != "power") & ~contrast]
    assert (err["rate"] <= BOUND * err["nominal"]).all(), err[err["rate"] > BOUND * err["nominal"]].to_string()
    assert np.allclose(err["ratio"], err["rate"] / err["nominal"])


def test_two_levels_are_calibrated_and_the_sets_as_units_are_not():
    """With 2 fills of 5 sets and a fill share of 0.3 (analysis/calibration.py FILL_SHARE): the grouped
    jackknife over the fills and the fill-wise sign flips err at most at the bound; taking the sets as the
    units (the contrast rows, no nominal level) errs well above the level."""
    t = calibrate(sets=10, bins=5, trials=1500, levels=(0.05,), seed=13, fills=2)
    two = t[t["kind"].str.contains("same fills|fills flipped")]
    assert len(set(two["kind"])) == 3
    decisive = two[two["nominal"].notna()]
    assert len(decisive) == 5 and decisive["within_bound"].all(), decisive[["kind", "what", "rate"]].to_string()
    contrast = two[two["what"].str.contains("sets as units")]
    assert len(contrast) == 5 and (contrast["rate"] > BOUND * 0.05).all(), contrast[["kind", "what", "rate"]].to_string()
    assert contrast["within_bound"].all()   # not decisive: never a row beyond the bound

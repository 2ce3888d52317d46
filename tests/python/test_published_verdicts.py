"""Every verdict of the published reproduction (docs/reproduction/) recomputed from its own tables alone:
the per-set values (sets.csv, profiles_sets.csv) and the independence table give back claims_tests.csv
and claims.csv, with the default config's criteria."""
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from analysis.claims import Settings, evaluate, long_frame, summary_frame
from analysis.tables import read

REPO = Path(__file__).resolve().parents[2]
TABLES = REPO / "docs" / "reproduction" / "tables"
# Columns renamed since the publication (issue 22: one name for the set length), until it is made again
RENAMED = {"T_set": "set_length"}


@pytest.fixture(scope="module")
def recomputed():
    cfg = yaml.safe_load((REPO / "config" / "config.yaml").read_text())["claims"]
    settings = Settings.from_config(cfg)
    claims = evaluate(read(TABLES / "sets.csv"), read(TABLES / "profiles_sets.csv"), settings,
                      independence=read(TABLES / "independence.csv"))
    return long_frame(claims, settings), summary_frame(claims, settings)


def test_every_test_recomputed(recomputed):
    tests, _ = recomputed
    published = read(TABLES / "claims_tests.csv")
    assert list(published.columns) == list(tests.columns) and len(published) == len(tests)
    for col in ("label", "criterion_key", "outcome", "runs", "holm_rank"):
        assert list(published[col].fillna("")) == list(tests[col].fillna("")), col
    for col in ("estimate", "error", "dof", "level", "interval_low", "interval_high", "p_holds", "p_fails"):
        assert np.allclose(published[col], tests[col], rtol=1e-9, atol=1e-12, equal_nan=True), col


def test_every_verdict_recomputed(recomputed):
    _, summary = recomputed
    published = read(TABLES / "claims.csv")
    assert list(published["verdict"]) == list(summary["verdict"])
    assert list(published["reason"]) == list(summary["reason"])


def test_independence_recomputed_from_the_series():
    """The error bars' widening factors the claims read come back from the per-frame series."""
    from analysis.independence import independence_table

    published = read(TABLES / "independence.csv").rename(columns=RENAMED)
    again = independence_table(read(TABLES / "series.csv"), read(TABLES / "sets.csv"))
    if "fill" not in published:   # published from one fill, before the chains had a column: fill 0
        again = again.drop(columns="fill")
    assert list(again.columns) == list(published.columns) and len(again) == len(published)
    assert list(again["inflation"]) == pytest.approx(list(published["inflation"]), rel=1e-9)
    assert list(again["correlated"]) == list(published["correlated"])


STUDY = REPO / "docs" / "studies" / "claim3" / "tables"


def test_the_claim3_study_recomputed():
    """The published claim 3 study (config/claim3.yaml, docs/studies/claim3/): its deficits, its own family's
    tests and the engines' deficits come back from its per-set tables and LAMMPS table alone."""
    from analysis.claim3_study import run

    cfg = yaml.safe_load((REPO / "config" / "claim3.yaml").read_text())["claims"]
    deficits, tests, engines = run(read(STUDY / "sets.csv"), read(STUDY / "profiles_sets.csv"),
                                   Settings.from_config(cfg), "smooth", read(STUDY.parent / "validation" / "lammps.csv"))
    for name, frame in (("claim3", deficits), ("claim3_tests", tests), ("claim3_engines", engines)):
        published = read(STUDY / f"{name}.csv")
        assert list(published.columns) == list(frame.columns) and len(published) == len(frame), name
        for col in frame.columns:
            if pd.api.types.is_numeric_dtype(frame[col]):
                assert np.allclose(published[col], frame[col], rtol=1e-9, equal_nan=True), (name, col)
            else:
                assert list(published[col].astype(str)) == list(frame[col].astype(str)), (name, col)

"""The `paper:` entries of workflow/report/figures.yaml, what the paper's figures show (the report's
"**The paper:** ..."): the paper's five figures have an entry, every number its quantity, value and source, and nothing in
it is invented: each "quote" occurs in the paper's text and each number of a value in its quote.
analysis/paper.py's checks on known good and bad input."""
import re
from pathlib import Path

import pytest
import yaml

from analysis import figures as registry
from analysis import paper
from analysis.claims import STATEMENTS

REPO = Path(__file__).resolve().parents[2]
REGISTRY = REPO / "workflow" / "report" / "figures.yaml"
PAPER_NAME = "sharma-bhateja-obstacle-silo.txt"
# the project's shared folder: beside the repository (CI: ../shared), or /work/shared on the work machine
PAPER_CANDIDATES = [REPO.parent / "shared" / "paper" / PAPER_NAME, Path("/work/shared/paper") / PAPER_NAME]


PAPER_FIGURES = [f"fig{i}" for i in range(1, 6)]   # the paper's Figs. 1-5 (reproduction-notes.md)


@pytest.fixture(scope="module")
def figures():
    """The paper's entries of the registry's figures (analysis/figures.py checks them with analysis/paper.py)."""
    return {n: f.paper for n, f in registry.load(REGISTRY, set(STATEMENTS)).items() if f.paper is not None}


@pytest.fixture(scope="module")
def paper_text():
    for p in PAPER_CANDIDATES:
        if p.exists():
            return p.read_text()
    pytest.skip("the paper's text is not here (looked for " + ", ".join(map(str, PAPER_CANDIDATES))
                + "): the quotes of figures.yaml cannot be checked against it")


# -- the file ---------------------------------------------------------------------------------------
def test_each_of_the_papers_figures_has_an_entry(figures):
    assert list(figures)[:5] == PAPER_FIGURES
    for fig, entry in figures.items():
        assert len(entry["shows"]) > 40, fig      # words, not a placeholder


def test_every_number_has_quantity_value_and_a_quoted_source():
    raw = yaml.safe_load(REGISTRY.read_text())
    for fig, entry in raw.items():
        for num in (entry["paper"] or {"numbers": []})["numbers"]:
            assert set(num) == set(paper.NUMBER_FIELDS), (fig, num)
            assert all(str(num[k]).strip() for k in paper.NUMBER_FIELDS), (fig, num)
            assert paper.quotes(num["where"]), f"{fig}: the source of {num['quantity']!r} quotes nothing"


def test_every_quote_occurs_in_the_paper(figures, paper_text):
    assert sum(len(paper.entry_quotes(e)) for e in figures.values()) >= 10
    assert paper.missing_quotes(figures, paper_text) == []


def test_no_number_is_missing_from_its_quote(figures):
    assert paper.ungrounded_numbers(figures) == []


def test_the_figures_bear_on_every_claim(figures):
    covered = set().union(*(set(e["claims"]) for e in figures.values()))
    assert covered == set(STATEMENTS)


# -- the checks, on known input ---------------------------------------------------------------------
def good():
    return {"fig1": {"shows": "A silo.", "numbers": [], "claims": []},
            "fig2": {"shows": "Q grows.", "numbers": [
                {"quantity": "drop", "value": "nearly 10 %", "where": '§3.1: "decreases by nearly 10%"'}],
                "claims": [2, 3]}}


def test_validate_keeps_a_good_file_and_collapses_whitespace():
    data = good()
    data["fig1"]["shows"] = "A   silo\n seen from the front."
    out = paper.validate(data, ["fig1", "fig2"], {1, 2, 3})
    assert out["fig1"]["shows"] == "A silo seen from the front."
    assert out["fig2"]["numbers"][0]["value"] == "nearly 10 %"


@pytest.mark.parametrize("change, message", [
    (lambda d: d["fig2"].pop("shows"), "fig2 lacks `shows`"),
    (lambda d: d["fig1"].pop("numbers"), "fig1 lacks `numbers`"),
    (lambda d: d["fig2"]["numbers"][0].pop("where"), "fig2.numbers[0] lacks `where`"),
    (lambda d: d["fig2"]["numbers"][0].update(value=" "), "fig2.numbers[0].value"),
    (lambda d: d["fig2"].update(claims=[9]), "no claim 9"),
    (lambda d: d["fig2"].update(numbers="none"), "fig2.numbers: expected a list"),
    (lambda d: d["fig1"].update(caption="x"), "unknown key(s) caption"),
    (lambda d: d.pop("fig2"), "no entry for fig2"),
    (lambda d: d.update(fig9=d["fig1"]), "fig9 is not a figure of the report"),
])
def test_validate_names_the_key_at_fault(change, message):
    data = good()
    change(data)
    with pytest.raises(ValueError, match=re.escape(message)):
        paper.validate(data, ["fig1", "fig2"], {1, 2, 3})


def test_load_names_the_file(tmp_path):
    p = tmp_path / "paper.yaml"
    p.write_text("fig1: {numbers: [], claims: []}\n")
    with pytest.raises(ValueError, match=r"paper\.yaml: fig1 lacks `shows`"):
        paper.load(p, ["fig1"])


def test_missing_quotes_matches_across_line_breaks_and_finds_an_invented_one():
    text = "The flow rate decreases by nearly\n10% for the highest   obstacle location."
    figs = paper.validate({"fig2": {"shows": 'It says "nearly 10% for the highest obstacle".', "numbers": [
        {"quantity": "q", "value": "9 %", "where": '"decreases by nearly 9%"'}], "claims": []}})
    assert paper.missing_quotes(figs, text) == [("fig2", "decreases by nearly 9%")]


def test_ungrounded_numbers_reports_a_number_its_quote_lacks():
    figs = paper.validate({"fig2": {"shows": "x", "numbers": [
        {"quantity": "at h_o = 25 d", "value": "0.9 or 10 %", "where": 'text: "nearly 10% at $25d$"'}],
        "claims": []}})
    assert paper.ungrounded_numbers(figs) == [("fig2", "at h_o = 25 d", "0.9")]
    assert paper.numbers_in("$0.3d$ and 1.2 d, 50") == {"0.3", "1.2", "50"}


def test_render_lists_the_numbers_or_says_there_are_none():
    figs = paper.validate(good())
    assert paper.render(figs["fig1"]) == f"**The paper:** A silo. {paper.NO_NUMBERS}\n"
    two = paper.render(figs["fig2"])
    assert two.startswith("**The paper:** Q grows. Bears on claims 2, 3 (see Claims).")
    assert '- drop: **nearly 10 %** (§3.1: "decreases by nearly 10%")' in two


def test_every_criterion_of_the_claims_quotes_the_paper(paper_text):
    """analysis/claims.py CRITERIA: each sentence a criterion is read from occurs in the paper's text
    (whitespace aside)."""
    from analysis.claims import CRITERIA

    text = " ".join(paper_text.split())
    missing = [key for key, (quote, _, _) in CRITERIA.items() if " ".join(quote.split()) not in text]
    assert not missing, f"CRITERIA sentences not in the paper: {missing}"

"""What the paper's own figures show (the `paper:` entries of workflow/report/figures.yaml), for the
report's "**The paper:** ..." paragraph after each of our figures (issue 11, item 7).

The file is hand-written from the paper's text; these functions keep it honest: validate() refuses an
entry without the words (`shows`), a number without its quantity, value or source, an unknown claim;
quotes() and missing_quotes() find the verbatim "..." snippets and those absent from the paper's text
(the test runs it on the paper: nothing quoted is invented); numbers_in() lets the test check that every
number of a value occurs in the quotes of its source; render() writes the Markdown.
"""
from __future__ import annotations

import re
from pathlib import Path

import yaml

FIELDS = ("shows", "numbers", "claims")
NUMBER_FIELDS = ("quantity", "value", "where")
NO_NUMBERS = "The paper gives no numbers for this figure."
# a figure of ours with no counterpart in the paper (its entry's `paper: null`)
NOT_IN_PAPER = "**The paper:** has no such figure; this one is the reproduction's own.\n"
# a quote: straight double quotes around at least one character that is not one
QUOTE = re.compile(r'"([^"]+)"')
NUMBER = re.compile(r"\d+(?:\.\d+)?")



def _exact_keys(mapping, fields, at):
    """Every key of `fields` present and no other, else a ValueError naming the place and the key."""
    for key in fields:
        if key not in mapping:
            raise ValueError(f"{at} lacks `{key}`")
    extra = set(mapping) - set(fields)
    if extra:
        raise ValueError(f"{at}: unknown key(s) {', '.join(sorted(map(str, extra)))} (allowed: {', '.join(fields)})")

def _text(value, where):
    """A non-empty string (YAML may hand a number for `value: 10`: kept as its text)."""
    if isinstance(value, bool) or not isinstance(value, (str, int, float)) or not str(value).strip():
        raise ValueError(f"{where}: needs a non-empty text, got {value!r}")
    return " ".join(str(value).split())


def validate(data, figure_names=None, claim_numbers=None, source="figures.yaml") -> dict:
    """{figure: {shows, numbers: [{quantity, value, where}], claims: [int]}}, checked and with its
    whitespace collapsed; a ValueError names the figure and key at fault. figure_names: the figures the
    report shows (each needs an entry, no other is allowed); claim_numbers: the claims that exist."""
    if not isinstance(data, dict):
        raise ValueError(f"{source}: expected a mapping from figure name to its entry, got {type(data).__name__}")
    if figure_names is not None:
        missing = [f for f in figure_names if f not in data]
        unknown = [f for f in data if f not in figure_names]
        if missing:
            raise ValueError(f"{source}: no entry for {', '.join(missing)} (every figure of the report needs one)")
        if unknown:
            raise ValueError(f"{source}: {', '.join(map(str, unknown))} is not a figure of the report "
                             f"({', '.join(figure_names)})")
    out = {}
    for fig, entry in data.items():
        at = f"{source}: {fig}"
        if not isinstance(entry, dict):
            raise ValueError(f"{at}: expected a mapping with {', '.join(FIELDS)}, got {entry!r}")
        _exact_keys(entry, FIELDS, at)
        shows = _text(entry["shows"], f"{at}.shows")
        if not isinstance(entry["numbers"], list):
            raise ValueError(f"{at}.numbers: expected a list (empty: the paper gives none), got {entry['numbers']!r}")
        numbers = []
        for i, num in enumerate(entry["numbers"]):
            if not isinstance(num, dict):
                raise ValueError(f"{at}.numbers[{i}]: expected a mapping with {', '.join(NUMBER_FIELDS)}")
            _exact_keys(num, NUMBER_FIELDS, f"{at}.numbers[{i}]")
            numbers.append({k: _text(num[k], f"{at}.numbers[{i}].{k}") for k in NUMBER_FIELDS})
        claims = entry["claims"]
        if not isinstance(claims, list) or any(isinstance(c, bool) or not isinstance(c, int) for c in claims):
            raise ValueError(f"{at}.claims: expected a list of claim numbers, got {claims!r}")
        if claim_numbers is not None:
            bad = [c for c in claims if c not in claim_numbers]
            if bad:
                raise ValueError(f"{at}.claims: no claim {', '.join(map(str, bad))} "
                                 f"(the claims are {', '.join(map(str, sorted(claim_numbers)))})")
        out[fig] = {"shows": shows, "numbers": numbers, "claims": sorted(set(claims))}
    return out


def load(path, figure_names=None, claim_numbers=None) -> dict:
    """validate() on the YAML file at path (its name in the errors)."""
    path = Path(path)
    return validate(yaml.safe_load(path.read_text()), figure_names, claim_numbers, source=path.name)


def normalise(text) -> str:
    """Whitespace collapsed to single spaces: the paper's text breaks lines where a quote does not."""
    return " ".join(str(text).split())


def quotes(text) -> list:
    """The "..." snippets of a text, whitespace collapsed."""
    return [normalise(q) for q in QUOTE.findall(text)]


def entry_quotes(entry) -> list:
    """Every quote of an entry: in its `shows` and in each number's `where`."""
    return quotes(entry["shows"]) + [q for num in entry["numbers"] for q in quotes(num["where"])]


def missing_quotes(figures, paper_text) -> list:
    """[(figure, quote)] of the quotes that do not occur in the paper's text (whitespace collapsed)."""
    paper = normalise(paper_text)
    return [(fig, q) for fig, entry in figures.items() for q in entry_quotes(entry) if q not in paper]


def numbers_in(text) -> set:
    """The decimal numbers written in a text ('0.3 d', '$0.3d$' -> {'0.3'}): to check that a value
    gives no number its quoted source lacks."""
    return set(NUMBER.findall(str(text)))


def ungrounded_numbers(figures) -> list:
    """[(figure, quantity, number)] of the numbers in a quantity or value that none of its where's
    quotes contains."""
    bad = []
    for fig, entry in figures.items():
        for num in entry["numbers"]:
            quoted = set().union(*(numbers_in(q) for q in quotes(num["where"])))
            given = numbers_in(num["quantity"]) | numbers_in(num["value"])
            bad += [(fig, num["quantity"], n) for n in sorted(given - quoted)]
    return bad


def render(entry) -> str:
    """The report's Markdown for one figure: '**The paper:** <shows> Bears on claim(s) ...', then its
    numbers as a list (quantity: **value**, where), or the sentence that it gives none; None (a figure
    the paper does not have): the sentence that says so."""
    if entry is None:
        return NOT_IN_PAPER
    claims = entry["claims"]
    bears = (f" Bears on claim{'s' * (len(claims) > 1)} {', '.join(map(str, claims))} (see Claims)."
             if claims else "")
    text = f"**The paper:** {entry['shows']}{bears}"
    if not entry["numbers"]:
        return f"{text} {NO_NUMBERS}\n"
    items = "\n".join(f"- {n['quantity']}: **{n['value']}** ({n['where']})" for n in entry["numbers"])
    return f"{text} Its numbers:\n\n{items}\n"

"""Every relative link of the README and docs/ (and of the published report) reaches a file of the
repository, and every #anchor a heading of that file (GitHub's slugs): a moved or renamed page breaks
no link unnoticed."""
import re

import pytest

from conftest import REPO

LINK = re.compile(r"!?\[[^\]]*\]\(([^)\s]+)(?:\s+\"[^\"]*\")?\)")
SKIP = {"build", "results", "logs", ".snakemake", "benchmarks", ".git"}


def pages():
    return sorted(p for p in REPO.rglob("*.md")
                  if not (set(p.relative_to(REPO).parts) & SKIP) and not p.relative_to(REPO).parts[0].startswith("build-"))


def slug(heading):
    """GitHub's anchor of a heading: lower case, punctuation dropped (not - or _), spaces as -."""
    text = re.sub(r"[`*]", "", heading.strip().lower())
    return re.sub(r"[^\w\- ]", "", text).replace(" ", "-")


def anchors(page):
    text = re.sub(r"```.*?```", "", page.read_text(), flags=re.S)
    return {slug(m.group(1)) for m in re.finditer(r"^#+\s+(.*)$", text, re.M)}


def links(page):
    text = re.sub(r"```.*?```", "", page.read_text(), flags=re.S)   # code blocks are not links
    text = re.sub(r"`[^`\n]*`", "", text)
    return [m.group(1) for m in LINK.finditer(text) if not re.match(r"^[a-z][a-z0-9+.-]*:", m.group(1))]


def test_slug_is_githubs():
    assert slug("Systems, roles and the author") == "systems-roles-and-the-author"
    assert slug("What accuracy costs (`snakemake -c2 results/<run>/accuracy-cost/accuracy-cost.csv`)") == \
        "what-accuracy-costs-snakemake--c2-resultsrunaccuracy-costaccuracy-costcsv"


@pytest.mark.parametrize("page", pages(), ids=lambda p: str(p.relative_to(REPO)))
def test_every_relative_link_reaches_its_file_and_heading(page):
    assert pages(), "no Markdown pages found"
    broken = []
    for target in links(page):
        path, _, anchor = target.partition("#")
        dest = (page.parent / path).resolve() if path else page
        if not dest.exists():
            broken.append(f"{target} (no file {dest.relative_to(REPO) if REPO in dest.parents else dest})")
        elif anchor and dest.suffix == ".md" and anchor not in anchors(dest):
            broken.append(f"{target} (no heading #{anchor} in {dest.relative_to(REPO)})")
    assert not broken, f"{page.relative_to(REPO)}: " + "; ".join(broken)

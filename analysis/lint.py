"""`snakemake --lint` (Snakemake 7.21's linter) against the findings docs/pipeline.md justifies: exit 1 on
any finding that is not in that list, and on any listed finding that no longer occurs (the list is
kept exact). The justified findings are the rows of the table between the markers
`<!-- lint: justified -->` and `<!-- lint: end -->`: `| rule names in backticks | finding | why |`,
the finding as one of the short names in FINDINGS below.

    /usr/bin/python3 -m analysis.lint [--configfile FILE]      (from the repository's root)

Runs in a temporary working folder (the Snakefile writes results/<run>/solver.sha256 when it is read).
7.21's `--lint json` cannot serialise its own findings, so the text output is parsed.
"""
import argparse
import fnmatch
import re
import subprocess
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
DOC = REPO / "docs" / "pipeline.md"
BEGIN, END = "<!-- lint: justified -->", "<!-- lint: end -->"
FINDINGS = {"conda": "Specify a conda environment or container for each rule."}
ITEM = re.compile(r"^Lints for (rule \S+|snakefile \S+)")
TITLE = re.compile(r"^    \* (.*):$")


def justified(doc=DOC):
    text = doc.read_text()
    if BEGIN not in text or END not in text:
        raise SystemExit(f"{doc}: no {BEGIN} ... {END} table")
    allowed = set()
    for line in text[text.index(BEGIN) + len(BEGIN):text.index(END)].splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) < 3 or not cells[0].startswith("`"):
            continue
        if cells[1] not in FINDINGS:
            raise SystemExit(f"{doc}: unknown finding {cells[1]!r} (known: {', '.join(FINDINGS)})")
        allowed |= {(f"rule {name}", FINDINGS[cells[1]]) for name in re.findall(r"`([^`]+)`", cells[0])}
    return allowed


def findings(extra_args=()):
    with tempfile.TemporaryDirectory(prefix="silo-lint-") as work:
        r = subprocess.run([sys.executable, "-m", "snakemake", "--lint", "-s", str(REPO / "Snakefile"), "-d", work,
                            *extra_args], capture_output=True, text=True, timeout=300)
    out = r.stdout + r.stderr
    found, item = set(), None
    for line in out.splitlines():
        m = ITEM.match(line)
        if m:
            item = re.sub(r" \(line \d+, .*", "", m.group(1))
            continue
        m = TITLE.match(line)
        if m and item:
            found.add((item, m.group(1)))
    if r.returncode not in (0, 1) or (r.returncode == 1 and not found):
        raise SystemExit(f"snakemake --lint failed (exit {r.returncode}):\n{out[-3000:]}")
    return found


def compare(found, allowed):
    """(new, gone): the findings no row justifies, and the rows that justify none. A row's rule name may be
    a pattern (`figure_*`: every figure's rule, so that a new figure of the registry needs no new row)."""
    def covers(row, item):
        return row[1] == item[1] and fnmatch.fnmatchcase(item[0], row[0])
    new = sorted(f for f in found if not any(covers(a, f) for a in allowed))
    gone = sorted(a for a in allowed if not any(covers(a, f) for f in found))
    return new, gone


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--configfile", help="lint with this config (default: config/config.yaml)")
    args = ap.parse_args()
    allowed = justified()
    found = findings(["--configfile", args.configfile] if args.configfile else [])
    new, gone = compare(found, allowed)
    for item, title in new:
        print(f"lint: new finding, fix it or justify it in docs/pipeline.md: {item}: {title}")
    for item, title in gone:
        print(f"lint: justified in docs/pipeline.md but no longer found (remove the row): {item}: {title}")
    print(f"lint: {len(found)} findings, {len(found) - len(new)} justified, {len(new)} new, {len(gone)} gone")
    return 1 if new or gone else 0


if __name__ == "__main__":
    sys.exit(main())

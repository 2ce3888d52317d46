"""The report's figures, declared once in workflow/report/figures.yaml: each figure's script, caption,
what it reads and what the paper's own figure shows (or that the paper has none). The figure rules
(workflow/rules/figures.smk), REPORT.md (analysis/report.py), the published copy (publish.smk) and the
pipeline's test read this list; adding a figure is its script, its caption and its entry
(docs/extending.md, "Adding a figure")."""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import yaml

from analysis import paper

REPO = Path(__file__).resolve().parents[1]
REGISTRY = REPO / "workflow" / "report" / "figures.yaml"
FIELDS = ("title", "script", "caption", "reads", "paper")
OPTIONAL = ("modules",)   # analysis/ modules the script draws with, beyond plotstyle (a change redoes it)


@dataclass(frozen=True)
class Figure:
    name: str
    title: str           # what it shows, in a line (REPORT.md's alt text: the HTML's caption)
    script: str          # relative to the repository
    caption: str         # relative to the repository
    reads: tuple         # names of what it plots (figures.smk FIGURE_SOURCES)
    paper: dict | None   # analysis/paper.py's entry; None: the paper has no such figure
    modules: tuple = ()  # relative to the repository


def load(path=REGISTRY, claim_numbers=None, repo=None) -> dict:
    """{name: Figure}, in the file's order, checked: the four keys of each entry, its script and caption
    files present (under `repo`: the registry's repository by default), `reads` a non-empty list of
    names (check_reads: of what the DAG can hand a figure), and the paper's entries as analysis/paper.py
    validates them. A ValueError names the file, the figure and the key."""
    path = Path(path)
    repo = Path(repo) if repo is not None else path.resolve().parents[2]
    data = yaml.safe_load(path.read_text())
    if not isinstance(data, dict) or not data:
        raise ValueError(f"{path.name}: expected a mapping from figure name to its entry, got {data!r}")
    figures = {}
    for name, entry in data.items():
        at = f"{path.name}: {name}"
        if not isinstance(entry, dict):
            raise ValueError(f"{at}: expected a mapping with {', '.join(FIELDS)}, got {entry!r}")
        paper._exact_keys({k: v for k, v in entry.items() if k not in OPTIONAL}, FIELDS, at)
        modules = entry.get("modules", [])
        if not isinstance(modules, list):
            raise ValueError(f"{at}.modules: expected a list of files, got {modules!r}")
        for key, value in [("script", entry["script"]), ("caption", entry["caption"])] + [("modules", m) for m in modules]:
            if not isinstance(value, str) or not (repo / value).is_file():
                raise ValueError(f"{at}.{key}: {value!r} is not a file of the repository")
        reads = entry["reads"]
        if not isinstance(reads, list) or not reads or not all(isinstance(r, str) for r in reads):
            raise ValueError(f"{at}.reads: expected a non-empty list of names, got {reads!r}")
        if entry["paper"] is not None and not isinstance(entry["paper"], dict):
            raise ValueError(f"{at}.paper: expected the paper's entry (shows, numbers, claims) or null, "
                             f"got {entry['paper']!r}")
        if not isinstance(entry["title"], str) or not entry["title"].strip():
            raise ValueError(f"{at}.title: expected a line saying what the figure shows, got {entry['title']!r}")
        figures[name] = Figure(str(name), " ".join(entry["title"].split()), entry["script"], entry["caption"],
                               tuple(reads), entry["paper"], tuple(modules))
    in_paper = {n: f.paper for n, f in figures.items() if f.paper is not None}
    checked = paper.validate(in_paper, list(in_paper), claim_numbers, source=path.name)
    return {n: Figure(f.name, f.title, f.script, f.caption, f.reads, checked.get(n), f.modules)
            for n, f in figures.items()}


def check_reads(registry, sources):
    """Every figure's `reads:` a name of `sources` (what the DAG can hand a figure); a ConfigError names
    the figure and what it can read."""
    from analysis.config_check import ConfigError

    for f in registry.values():
        unknown = [r for r in f.reads if r not in sources]
        if unknown:
            raise ConfigError(f"workflow/report/figures.yaml: {f.name}.reads: {', '.join(unknown)} is not something "
                              f"a figure can read (expected one of {', '.join(sources)})")

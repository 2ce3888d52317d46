"""A results folder bound to the config that made it (issue 21, item 4; docs/pipeline.md, "One run, one
config").

`results/<run>/config.yaml` holds the run's resolved config (the schema's defaults filled in) and its
fingerprint, the SHA-256 of the keys that change results. The Snakefile compares a new config with it
before any job (also in a dry run): a config whose counted keys differ is refused in one line naming
them, unless the caller asks for the replacement (`--config replace=true`). The file is written when
Snakemake is about to run jobs (its `onstart` hook: not by `-n`, `--lint`, `--report`, `--list`...),
after a probe that the folders the jobs write to take a file: a read-only or full folder is refused
there in one line, before any job starts (so none is left "incomplete").

Keys that change no number of the results are not counted (IGNORED): the cost model behind
`resources:`, the solver's thread count (a step's bits are the same whatever it is) and build
parallelism, the progress cadence of the logs, the sets' author (metadata), the figures' styling and the
systems' plot labels (a view of the same tables), and where the reproduction is published.
"""
from __future__ import annotations

import copy
import errno
import hashlib
import json
import os
import re
import tempfile
from pathlib import Path

import yaml

from .config_check import ConfigError, check_schema

FILE = "config.yaml"
# dotted key paths, `*` for any one key (a system's name)
IGNORED = ("resources", "solver.threads", "solver.build_jobs", "scene.output", "systems.*.scene.output",
           "systems.*.label", "author", "figures", "report.publish")
PROBE_BYTES = 1 << 20   # a folder that cannot take a MiB is full for the jobs that write there
SHOWN_KEYS = 6


def _ignored(key: str) -> bool:
    return any(re.fullmatch(p.replace(".", r"\.").replace("*", r"[^.]+"), key) for p in IGNORED)


def counted(config: dict, prefix: str = "") -> dict:
    """The config without the IGNORED keys (a copy)."""
    out = {}
    for k, v in config.items():
        key = f"{prefix}{k}"
        if _ignored(key):
            continue
        out[k] = counted(v, f"{key}.") if isinstance(v, dict) else copy.deepcopy(v)
    return out


def fingerprint(config: dict) -> str:
    """SHA-256 of the counted keys, independent of key order."""
    text = json.dumps(counted(config), sort_keys=True, separators=(",", ":"), default=str)
    return hashlib.sha256(text.encode()).hexdigest()


def differing_keys(old: dict, new: dict) -> list[str]:
    """The counted keys whose values differ, each with what it was and is: 'sampling.sets (10, now 3)',
    'systems.mu02 (new)', 'h_o ([3, 6], now [3])'. A list is one value; a mapping only one side has is
    one key."""
    def walk(a, b, prefix):
        for k in list(a) + [k for k in b if k not in a]:
            key = f"{prefix}{k}"
            if k not in b:
                yield f"{key} (gone)"
            elif k not in a:
                yield f"{key} (new)"
            elif isinstance(a[k], dict) and isinstance(b[k], dict):
                yield from walk(a[k], b[k], f"{key}.")
            elif a[k] != b[k]:
                yield f"{key} ({_short(a[k])}, now {_short(b[k])})"
    return list(walk(counted(old), counted(new), ""))


def _short(value, limit=40) -> str:
    text = " ".join(repr(value).split()) if not isinstance(value, (list, dict)) else json.dumps(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def read_bound(results_dir) -> dict | None:
    """The config results_dir was made with, None if it has none (a new folder, or one made before the
    binding: it is bound by its next run)."""
    path = Path(results_dir) / FILE
    if not path.exists():
        return None
    try:
        bound = yaml.safe_load(path.read_text())
    except (OSError, yaml.YAMLError) as e:
        raise ConfigError(f"{path}: unreadable ({' '.join(str(e).split())[:120]}): it records the config "
                          "this folder was made with; restore it, or replace the results with --config "
                          "replace=true") from None
    if not isinstance(bound, dict):
        raise ConfigError(f"{path}: not a config mapping: restore it, or replace the results with --config replace=true")
    try:
        check_schema(bound, str(path))   # today's defaults filled in: a new optional key is no difference
    except ConfigError:
        pass                             # a key this schema refuses: compared as it is, and named
    return bound


def check_bound(results_dir, config: dict, replace: bool = False) -> str:
    """Refuse a config whose counted keys differ from those results_dir was made with (ConfigError, one
    line) unless replace. Returns what happens: 'new', 'same' or 'replace'."""
    bound = read_bound(results_dir)
    if bound is None:
        return "new"
    keys = differing_keys(bound, config)
    if not keys:
        return "same"
    if replace:
        return "replace"
    shown = ", ".join(keys[:SHOWN_KEYS]) + (f" and {len(keys) - SHOWN_KEYS} more" if len(keys) > SHOWN_KEYS else "")
    run = config.get("run", "?")
    raise ConfigError(
        f"{results_dir}: made with another config ({Path(results_dir) / FILE}): {shown}; give this config "
        f"its own run: (now {run!r}), or replace those results with --config replace=true")


def probe(folder) -> None:
    """The folder (made if missing) takes a file of PROBE_BYTES, written and synced: else ConfigError."""
    folder = Path(folder)
    try:
        folder.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=".write-probe.", dir=folder)
        try:
            with os.fdopen(fd, "wb") as f:
                f.write(b"\0" * PROBE_BYTES)
                f.flush()
                os.fsync(f.fileno())
        finally:
            os.unlink(tmp)
    except OSError as e:
        what = {errno.ENOSPC: "full", errno.EFBIG: "full", errno.EDQUOT: "over its quota",
                errno.EROFS: "read-only", errno.EACCES: "read-only", errno.EPERM: "read-only"}.get(e.errno, "not writable")
        raise ConfigError(f"{folder}: {what} ({e.strerror}): the jobs write there; nothing was run") from None


def write_bound(results_dir, config: dict, folders=()) -> bool:
    """Probe results_dir and the other folders the jobs write to, then record the config in
    results_dir/config.yaml (atomically; only if its content changes). Returns whether it was written."""
    for folder in (results_dir, *folders):
        probe(folder)
    path = Path(results_dir) / FILE
    text = (f"# The resolved config that made {results_dir} (analysis/results_binding.py, docs/pipeline.md).\n"
            f"# fingerprint: sha256:{fingerprint(config)} (the keys that change results)\n"
            + yaml.safe_dump(config, sort_keys=False))
    if path.exists() and path.read_text() == text:
        return False
    tmp = path.with_name(f".{FILE}.tmp")
    try:
        tmp.write_text(text)
        os.replace(tmp, path)
    except OSError as e:
        raise ConfigError(f"{path}: cannot be written ({e.strerror}): nothing was run") from None
    return True


def replace_flag(value) -> bool:
    """`--config replace=...`: true or false, nothing else."""
    if isinstance(value, bool):
        return value
    text = str(value).strip().lower()
    if text in ("true", "yes", "1"):
        return True
    if text in ("false", "no", "0", ""):
        return False
    raise ConfigError(f"config replace: expected true or false, got {value!r}")

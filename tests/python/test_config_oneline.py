"""One-line refusals (issue 21, item 3): the schema's violations and YAML's errors as one line naming the
key path (or the line and column) and what is expected, in `snakemake -n` and in
`python3 -m analysis.config_check`, which applies the schema itself and never crashes on bad input."""
import copy
import math
import subprocess
import sys

import pytest
import yaml

from analysis import config_check
from analysis.config_check import ConfigError, check_schema
from conftest import REPO, dry_run_lines, workflow_copy
from test_config_refusals import assert_refused, ci, dry_run

SCHEMA = str(REPO / "workflow/schemas/config.schema.yaml")


def edited(edit):
    cfg = ci()
    edit(cfg)
    return cfg


def setter(*path, value):
    def edit(cfg):
        d = cfg
        for k in path[:-1]:
            d = d[k]
        d[path[-1]] = value
    return edit


def popper(*path):
    def edit(cfg):
        d = cfg
        for k in path[:-1]:
            d = d[k]
        d.pop(path[-1])
    return edit


SCHEMA_CASES = {
    "sets 'ten'": (setter("sampling", "sets", value="ten"), "sampling.sets: expected an integer >= 2, got 'ten'"),
    "sets 1": (setter("sampling", "sets", value=1), "sampling.sets: expected an integer >= 2, got 1"),
    "h_o 'abc'": (setter("h_o", 1, value="abc"), "h_o[1]: expected a number > 0, got 'abc'"),
    "spacing 0": (setter("coarse_graining", "spacing", value=0), "coarse_graining.spacing: expected a number > 0, got 0"),
    "kernel box": (setter("coarse_graining", "kernel", value="box"),
                   "coarse_graining.kernel: expected one of 'heaviside', 'gaussian', got 'box'"),
    "missing sets": (popper("sampling", "sets"), "sampling.sets: missing (a required key)"),
    "unknown key": (setter("coarse_graining", "widht", value=1.0), "coarse_graining.widht: unknown key (expected "
                    "one of: gaussian_cutoff, kernel, spacing, width, x_range)"),
    "count 1.5": (setter("systems", "smooth", "count", value=1.5), "systems.smooth.count: expected an integer >= 1, got 1.5"),
    "aperture '6'": (setter("scene", "silo", "aperture", value="6"), "scene.silo.aperture: expected a number > 0, got '6'"),
    "empty h_o": (setter("h_o", value=[]), "h_o: expected a list of at least 1 item, got []"),
}


@pytest.mark.parametrize("case", list(SCHEMA_CASES))
def test_a_schema_violation_is_one_line_naming_the_key(tmp_path, case):
    edit, message = SCHEMA_CASES[case]
    with pytest.raises(ConfigError) as e:
        check_schema(edited(edit), "config/x.yaml")
    assert str(e.value) == f"config/x.yaml: {message}"
    rc, out, work = dry_run(tmp_path, edited(edit))
    assert_refused(rc, out, work, f"{tmp_path / 'config.yaml'}: {message}")
    assert len([line for line in out.splitlines() if line.strip()]) == 1, out


def test_check_schema_fills_the_defaults_snakemake_validate_fills():
    """The Snakefile's check_schema replaces snakemake.utils.validate(set_default=True): the same config
    comes out of both, for configs with and without the optional sections."""
    from snakemake.utils import validate
    for name in ("config.yaml", "ci.yaml", "paper.yaml", "claims.yaml"):
        ours = yaml.safe_load((REPO / "config" / name).read_text())
        theirs = copy.deepcopy(ours)
        check_schema(ours, name)
        validate(theirs, SCHEMA, set_default=True)
        assert ours == theirs, name


def cli(*paths):
    r = subprocess.run([sys.executable, "-m", "analysis.config_check", *map(str, paths)], capture_output=True,
                       text=True, cwd=REPO, timeout=120)
    return r.returncode, r.stderr.splitlines()


def write(tmp_path, name, cfg):
    path = tmp_path / name
    path.write_text(cfg if isinstance(cfg, str) else yaml.safe_dump(cfg, sort_keys=False))
    return path


def test_config_check_applies_the_schema_and_refuses_in_one_line_each(tmp_path):
    files = [write(tmp_path, f"{i}.yaml", edited(edit)) for i, (edit, _) in enumerate(SCHEMA_CASES.values())]
    rc, lines = cli(*files)
    assert rc == 1
    assert lines == [f"{path}: {message}" for path, (_, message) in zip(files, SCHEMA_CASES.values())]
    assert cli(REPO / "config/ci.yaml", REPO / "config/config.yaml", REPO / "config/paper.yaml") == (0, [])


def test_config_check_refuses_empty_and_odd_files_in_one_line(tmp_path):
    empty = write(tmp_path, "empty.yaml", "")
    comments = write(tmp_path, "comments.yaml", "# nothing here\n")
    listed = write(tmp_path, "list.yaml", "- 1\n- 2\n")
    absent = tmp_path / "absent.yaml"
    rc, lines = cli(empty, comments, listed, absent)
    assert rc == 1 and lines == [
        f"{empty}: the config file is empty, expected a mapping of keys (config/ci.yaml is one)",
        f"{comments}: the config file is empty, expected a mapping of keys (config/ci.yaml is one)",
        f"{listed}: expected a mapping of keys at the top level, got a list",
        f"{absent}: cannot read the config file: No such file or directory"]


def test_config_check_never_crashes_on_bad_values():
    """Every key of config/ci.yaml given each of a dozen bad values: a ConfigError (one line) or an
    accepted config, never another exception."""
    base = ci()

    def paths(d, path=()):
        items = d.items() if isinstance(d, dict) else enumerate(d) if isinstance(d, list) else ()
        for k, v in items:
            yield path + (k,)
            yield from paths(v, path + (k,))

    cases = 0
    for path in paths(base):
        for bad in ("ten", 0, -1, None, [], {}, math.nan, math.inf, 1e300, True, "none", [1, "x"], 1e-4):
            cfg = copy.deepcopy(base)
            setter(*path, value=bad)(cfg)
            cases += 1
            try:
                config_check.check_changed_keys(cfg)
                check_schema(cfg, "f")
                config_check.check_config(cfg)
                config_check.check_validation(cfg, cfg["validation"])
                config_check.check_accuracy_cost(cfg, cfg["accuracy_cost"])
            except ConfigError as e:
                assert "\n" not in str(e), (path, bad, str(e))
    assert cases > 1000


def test_an_empty_default_config_is_one_line(tmp_path):
    """config/config.yaml is read by the Snakefile itself (no --configfile): empty, it is one line."""
    copy_ = workflow_copy(tmp_path / "repo")
    (copy_ / "config" / "config.yaml").write_text("# emptied\n")
    work = tmp_path / "work"
    r, lines = dry_run_lines(copy_, work)
    assert r.returncode == 1
    assert lines == [f"{copy_ / 'config' / 'config.yaml'}: the config file is empty, expected a mapping of keys "
                     "(config/ci.yaml is one)"]
    assert not (work / "results").exists()

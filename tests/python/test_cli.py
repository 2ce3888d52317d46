"""The command line of the solver (issue 10): docs/cli.md and docs/silo.1 agree with the binary's help,
and bad command lines are refused with exit status 2 and a one-line message naming what is wrong.

The binary is build/bin/silo (CI builds it there before the tests); SILO_BINARY names another one
(CTest passes the binary of the build it tests). After a change to the help (solver/app/main.cpp):

    SILO_BINARY=build/bin/silo /usr/bin/python3 tests/python/test_cli.py --write

rewrites docs/cli.md and, when help2man is installed, docs/silo.1.
"""
import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
SILO = Path(os.environ.get("SILO_BINARY", REPO / "build" / "bin" / "silo")).resolve()
CLI_MD = REPO / "docs" / "cli.md"
MAN_PAGE = REPO / "docs" / "silo.1"
COMMANDS = ["fill", "equilibrate", "sample", "run", "check", "info"]

HEADER = """\
# build/bin/silo command line

This page is the binary's own help (`silo --help`, `silo COMMAND --help`), written by
`SILO_BINARY=build/bin/silo /usr/bin/python3 tests/python/test_cli.py --write` together with the man page
`docs/silo.1` (help2man; `man -l docs/silo.1`). Edit the help in `solver/app/main.cpp` and regenerate:
`tests/python/test_cli.py` fails while the two differ.

`silo --version` (or `-V`) prints the version, the git revision the binary was built from (`, dirty` when
tracked files differed from that revision, `unknown` when it was not built from a git checkout) and the
instruction set of the copies the loader picked of the contact law's lanes and of the per-grain visit
(avx512f, avx2 or sse2: the same bits on each; the sanitizer build has one copy of the visit, sse2), and
how the pair pass tests its listed pairs (avx512f: 8 at a time, where the CPU has it; scalar elsewhere;
the same bits), e.g.
`silo 0.1.0 (git 50ed51d, dirty) (contact law on avx2, per-grain visit on avx2, pair test scalar)`. The
revision is found at build time, so a rebuild after a commit prints the new one.
"""


def silo(*args, check=False):
    return subprocess.run([str(SILO), *args], capture_output=True, text=True, check=check, timeout=120)


def help_of(*command):
    return silo(*command, "--help", check=True).stdout


def commands_listed(global_help):
    """The names under `Commands:` in `silo --help`."""
    part = global_help.split("\nCommands:\n", 1)[1].split("\n\n", 1)[0]
    return [m.group(1) for m in re.finditer(r"^  (\S+)", part, re.M)]


def cli_markdown():
    top = help_of()
    parts = [HEADER, "## silo --help\n\n```\n" + top.rstrip("\n") + "\n```\n"]
    for c in commands_listed(top):
        parts.append(f"## silo {c} --help\n\n```\n" + help_of(c).rstrip("\n") + "\n```\n")
    return "\n".join(parts)


def roff_lines(text):
    """Plain text as roff lines of a no-fill block (backslashes and minus signs escaped)."""
    return ".nf\n" + text.rstrip("\n").replace("\\", "\\e").replace("-", "\\-") + "\n.fi\n"


def man_page():
    """docs/silo.1 from the same help (help2man), or None without help2man."""
    if shutil.which("help2man") is None:
        return None
    top = help_of()
    version = silo("--version", check=True).stdout.split()[1]
    synopsis = top.split("\nSynopsis:\n", 1)[1].split("\n\n", 1)[0]
    # help2man reflows an indented block as a list: the synopsis goes into SYNOPSIS as it is printed.
    include = "[SYNOPSIS]\n" + roff_lines(re.sub(r"^  ", "", synopsis, flags=re.M))
    include += "[COMMANDS]\n" + "".join(f".SS silo {c}\n" + roff_lines(help_of(c)) for c in commands_listed(top))
    with tempfile.NamedTemporaryFile("w", suffix=".h2m") as inc:
        inc.write(include)
        inc.flush()
        page = subprocess.run(
            ["help2man", "-N", "-n", "discrete-element silo with an obstacle", "--version-string", version,
             "-i", inc.name, str(SILO)],
            capture_output=True, text=True, check=True,
        ).stdout
    # ... and out of DESCRIPTION, where help2man made a list of it.
    page = re.sub(r'^\.SS "Synopsis:"\n.*?(?=^\.PP\n)', "", page, count=1, flags=re.M | re.S)
    # No path of this machine in the page: help2man names the program by the path it ran.
    return page.replace(str(SILO), "silo")


def without_date(page):
    return re.sub(r'^\.TH .*$', ".TH", page, flags=re.M)


def write():
    CLI_MD.write_text(cli_markdown())
    print(f"wrote {CLI_MD}")
    page = man_page()
    if page is None:
        print("help2man not installed: docs/silo.1 left as it is")
        return
    # The date help2man stamps changes nothing else: keep the page as it is then.
    if not MAN_PAGE.exists() or without_date(MAN_PAGE.read_text()) != without_date(page):
        MAN_PAGE.write_text(page)
        print(f"wrote {MAN_PAGE}")


# --- tests -----------------------------------------------------------------------------------------

SCENE = """\
name: cli-test
grains: {count: 20, diameter_min: 0.9, diameter_max: 1.1, density: 1.0, seed: 7}
silo: {width: 10, thickness: 1.2, aperture: 4}
recirculation: {exit_y: -7, top_y: 30}
surfaces: {front: {mu: 0.0}, rear: {mu: 0.0}, left: {mu: 0.4}, right: {mu: 0.4}, base: {mu: 0.4}}
contact: {k_n: 1.0e6, gamma_n: 200, k_t: 285714.2857142857, gamma_t: 200, mu: 0.4}
gravity: 1.0
integration: {dt: 1.0e-4, min_steps_per_collision: 10, skin: 0.2, max_overlap: 0.05}
fill: {kinetic_energy_per_grain: 1.0e-3, max_time: 200}
equilibrate: {criterion: fixed_time, time: 0.2, window: 1, windows: 3, tolerance: 0.1, max_time: 10}
sample: {frames: 10, frame_interval: 10, snapshot_every: 0, exit_region: {margin: 1.0, half_height: 1.0}}
output: {progress_seconds: 1000}
"""


@pytest.fixture(scope="module", autouse=True)
def binary():
    if not SILO.is_file():
        pytest.fail(f"no solver binary at {SILO}: build it (cmake --build build) or set SILO_BINARY")
    return SILO


@pytest.fixture(scope="module")
def work(tmp_path_factory):
    """A tiny scene, filled and equilibrated through the command line (both value forms)."""
    d = tmp_path_factory.mktemp("cli")
    (d / "s.yaml").write_text(SCENE)
    r = silo("fill", f"--scene={d / 's.yaml'}", "--out", str(d / "fill.h5"), "--threads=1")
    assert r.returncode == 0, r.stderr
    r = silo("equilibrate", "--scene", str(d / "s.yaml"), f"--state={d / 'fill.h5'}", f"--out={d / 'eq.h5'}")
    assert r.returncode == 0, r.stderr
    return d


def refused(*args):
    """Runs a bad command line: exit status 2, one line on stderr, nothing on stdout; the line."""
    r = silo(*args)
    assert r.returncode == 2, (args, r.returncode, r.stdout, r.stderr)
    assert r.stdout == "", r.stdout
    lines = r.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("silo: error: "), r.stderr
    return lines[0]


def test_docs_cli_md_is_the_binary_help():
    assert commands_listed(help_of()) == COMMANDS
    assert CLI_MD.read_text() == cli_markdown(), (
        "docs/cli.md differs from the binary's help: run "
        "`SILO_BINARY=build/bin/silo /usr/bin/python3 tests/python/test_cli.py --write`")


def test_man_page_is_the_binary_help():
    page = man_page()
    if page is None:
        pytest.skip("help2man is not installed")
    assert MAN_PAGE.exists(), "no docs/silo.1: run tests/python/test_cli.py --write"
    assert without_date(MAN_PAGE.read_text()) == without_date(page), (
        "docs/silo.1 differs from the binary's help: run tests/python/test_cli.py --write")


def test_help_and_version():
    for args in (["--help"], ["-h"]):
        r = silo(*args)
        assert r.returncode == 0 and r.stderr == ""
        assert "Commands:" in r.stdout and all(f"\n  {c} " in r.stdout for c in COMMANDS)
    for flag in ("-V", "--version"):
        r = silo(flag)
        assert r.returncode == 0, r.stderr
        m = re.fullmatch(r"silo (\d+\.\d+\.\d+) \(git ([0-9a-f]{7,}(?:, dirty)?|unknown)\) "
                         r"\(contact law on (avx512f|avx2|sse2), per-grain visit on (avx512f|avx2|sse2), "
                         r"pair test (avx512f|scalar)\)\n", r.stdout)
        assert m, r.stdout
    revision = m.group(2)
    inside_git = subprocess.run(["git", "-C", str(REPO), "rev-parse", "--show-toplevel"],
                                capture_output=True, text=True).stdout.strip() == str(REPO)
    if inside_git:
        assert revision != "unknown", "built from this checkout: the revision is known"
        commit = revision.split(",")[0]
        assert subprocess.run(["git", "-C", str(REPO), "cat-file", "-e", commit + "^{commit}"]).returncode == 0, (
            f"{commit} is no commit of this repository")


def test_each_command_help_shows_its_own_options_only():
    expected = {
        "fill": {"--scene", "--out", "--threads"},
        "equilibrate": {"--scene", "--state", "--out", "--threads"},
        "sample": {"--scene", "--state", "--out", "--frames-out", "--frames", "--frame-interval",
                   "--snapshot-every", "--threads"},
        "run": {"--scene", "--state", "--out", "--steps", "--threads"},
        "check": {"--scene", "--format"},
        "info": {"--state", "--threads"},
    }
    for c, options in expected.items():
        for flag in ("--help", "-h"):
            r = silo(c, flag)
            assert r.returncode == 0, r.stderr
            assert f"Usage: silo {c} [OPTIONS]" in r.stdout
            listed = set(re.findall(r"^  (--[a-z-]+)", r.stdout, re.M))
            assert listed == options, (c, listed)
            assert "Commands:" not in r.stdout and "--version" not in r.stdout


def test_both_value_forms_and_the_run_line(work):
    d = work
    s = d / "s.yaml"
    r = silo("check", f"--scene={s}")
    assert r.returncode == 0 and "scene cli-test" in r.stdout, r.stderr
    r = silo("run", "--scene", str(s), f"--state={d / 'eq.h5'}", "--steps=20", "--threads", "1",
             "--out", str(d / "run.h5"))
    assert r.returncode == 0, r.stderr
    last = r.stdout.splitlines()[-1]
    assert re.fullmatch(r"seconds=\d+\.\d{6} steps=20 grains=20 threads=1 ns_per_particle_step=\d+\.\d{3}", last), last
    r = silo("sample", f"--scene={s}", "--state", str(d / "eq.h5"), "--out", str(d / "s0.h5"),
             f"--frames-out={d / 'f0.h5'}", "--frames", "2", "--frame-interval=5", "--snapshot-every=0")
    assert r.returncode == 0, r.stderr
    r = silo("info", f"--state={d / 's0.h5'}")
    assert r.returncode == 0 and '"grains"' in r.stdout, r.stderr


def test_unknown_options_commands_and_arguments_are_named():
    assert "unknown command 'frobnicate'" in refused("frobnicate")
    assert "no command given" in refused()
    assert "unknown option --scene" in refused("--scene", "s.yaml", "fill")
    assert "unknown option -x" in refused("-x")
    # docs/cli.md once documented `fill --snapshot`: the binary has no such option
    assert "silo fill: unknown option --snapshot" in refused("fill", "--scene", "s.yaml", "--out", "o.h5", "--snapshot", "x.h5")
    assert "silo fill: unknown option --snapshot" in refused("fill", "--snapshot=x.h5", "--scene", "s.yaml")
    assert "silo check: unknown option --threads" in refused("check", "--scene", "s.yaml", "--threads", "2")
    assert "silo fill: unknown option -V" in refused("fill", "-V")
    assert "silo fill: unexpected argument 'extra'" in refused("fill", "--scene", "s.yaml", "--out", "o.h5", "extra")
    assert "silo fill: unexpected argument 'info'" in refused("fill", "--scene", "s.yaml", "--out", "o.h5", "info")


def test_missing_options_and_values_are_named():
    assert "silo fill: missing option --scene" in refused("fill", "--out", "o.h5")
    assert "silo sample: missing option --frames-out" in refused(
        "sample", "--scene", "s.yaml", "--state", "e.h5", "--out", "o.h5")
    assert "silo run: missing option --steps" in refused("run", "--scene", "s.yaml", "--state", "e.h5")
    assert "silo fill: option --scene needs a value" in refused("fill", "--out", "o.h5", "--scene")
    assert "silo sample: option --frames needs a value" in refused("sample", "--frames=")


def test_options_given_twice_are_refused():
    assert "silo fill: option --out given twice" in refused("fill", "--scene", "s.yaml", "--out", "a.h5", "--out=b.h5")


@pytest.mark.parametrize("option, value, low, high", [
    ("--frames", "0", 1, 2**63 - 1),
    ("--frames", "99999999999999999999", 1, 2**63 - 1),
    ("--frames", "abc", 1, 2**63 - 1),
    ("--frame-interval", "0", 1, 2**63 - 1),
    ("--frame-interval", "3.5", 1, 2**63 - 1),
    ("--snapshot-every", "-1", 0, 2**63 - 1),
    ("--threads", "0", 1, 1024),
    ("--threads", "1025", 1, 1024),
    ("--threads", "2x", 1, 1024),
])
def test_integers_out_of_range_are_refused_naming_the_option(option, value, low, high, tmp_path):
    # Refused before any file is read: these files do not exist.
    line = refused("sample", "--scene", str(tmp_path / "s.yaml"), "--state", str(tmp_path / "e.h5"),
                   "--out", str(tmp_path / "o.h5"), "--frames-out", str(tmp_path / "f.h5"), f"{option}={value}")
    assert f"option {option}: expected an integer from {low} to {high}, got '{value}'" in line
    assert list(tmp_path.iterdir()) == []


def test_steps_out_of_range_is_refused():
    assert "option --steps: expected an integer from 1 to" in refused(
        "run", "--scene", "s.yaml", "--state", "e.h5", "--steps", "0")
    assert "option --steps: expected an integer from 1 to" in refused(
        "run", "--scene", "s.yaml", "--state", "e.h5", "--steps=99999999999999999999")


def test_an_output_naming_an_input_is_refused(work):
    d = work
    line = refused("equilibrate", "--scene", str(d / "s.yaml"), "--state", str(d / "eq.h5"), "--out", str(d / "eq.h5"))
    assert "--state and --out name the same file" in line


if __name__ == "__main__":
    if sys.argv[1:] != ["--write"]:
        sys.exit(__doc__)
    write()

"""`cmake --install` puts the solver and its man page under a prefix, and the installed solver runs on
its own (it needs nothing from the build tree): the README's install line, tested into a temporary
prefix."""
import os
import subprocess
from pathlib import Path

from conftest import REPO

SILO = Path(os.environ.get("SILO_BINARY", REPO / "build" / "bin" / "silo"))


def test_cmake_install_into_a_prefix(tmp_path):
    build = SILO.parent.parent
    assert (build / "cmake_install.cmake").exists(), f"{build} is not a configured build folder (tests/run.sh)"
    r = subprocess.run(["cmake", "--install", str(build), "--prefix", str(tmp_path)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    silo, man = tmp_path / "bin" / "silo", tmp_path / "share" / "man" / "man1" / "silo.1"
    assert silo.is_file() and os.access(silo, os.X_OK)
    assert man.read_text() == (REPO / "docs" / "silo.1").read_text()
    version = subprocess.run([str(silo), "--version"], capture_output=True, text=True, cwd=tmp_path)
    reference = subprocess.run([str(SILO), "--version"], capture_output=True, text=True)
    assert version.returncode == 0 and version.stdout == reference.stdout and version.stdout.strip()
    checked = subprocess.run([str(silo), "check", "--scene", str(REPO / "tests/python/data/small-smooth-ho5.yaml")],
                             capture_output=True, text=True, cwd=tmp_path)
    assert checked.returncode == 0 and "t_c" in checked.stdout, checked.stdout + checked.stderr

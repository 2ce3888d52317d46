"""What the solver defines once and exports by `silo check --format json`: the contact laws
(solver/src/law/laws.hpp; `laws`: each law's name and scene keys) and the silo's surfaces
(scene/silo_surfaces.cpp; `surfaces`: their names and planes). The pipeline's schema, analysis/ and
the LAMMPS deck must know exactly those: one added to the solver and not to them (or the reverse)
fails here."""
import json
import os
import subprocess
import sys

import pytest
import yaml

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, ROOT)
from analysis.lammps import deck as ld  # noqa: E402
from analysis.scene import SURFACES  # noqa: E402

SILO = os.environ.get("SILO_BINARY", os.path.join(ROOT, "build", "bin", "silo"))
SCENE = os.path.join(HERE, "data", "small-smooth-ho5.yaml")


@pytest.fixture(scope="module")
def check():
    if not os.access(SILO, os.X_OK):
        pytest.skip(f"no solver binary at {SILO} (build it, or set SILO_BINARY)")
    r = subprocess.run([SILO, "check", "--scene", SCENE, "--format", "json"], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout)


@pytest.fixture(scope="module")
def laws(check):
    return {law["name"]: law["parameters"] for law in check["laws"]}


def schema_scene():
    with open(os.path.join(ROOT, "workflow", "schemas", "config.schema.yaml")) as fh:
        return yaml.safe_load(fh)["properties"]["scene"]["properties"]


def schema_contact():
    return schema_scene()["contact"]


def test_the_schema_knows_the_solvers_laws_and_their_keys(laws):
    contact = schema_contact()
    assert set(contact["properties"]["law"]["enum"]) == set(laws)
    keys = set(contact["properties"]) - {"law"}
    assert keys == {k for params in laws.values() for k in params}
    # the keys every law has are required; a law's own (impact_speed) the solver requires for that law
    assert set(contact["required"]) == set.intersection(*(set(p) for p in laws.values()))


def test_the_lammps_deck_has_a_style_for_each_law(laws):
    assert set(ld.LAMMPS_STYLES) == set(laws)
    assert laws["linear_spring_dashpot"] == ["k_n", "gamma_n", "k_t", "gamma_t", "mu"]   # the deck's Law arguments


def test_the_surfaces_are_the_solvers_everywhere(check):
    """The solver's surfaces, in its order, are analysis.scene's, the schema's (scene.surfaces) and the
    LAMMPS deck's walls (it places them from the same JSON)."""
    names = [s["name"] for s in check["surfaces"]]
    assert names == ["front", "rear", "left", "right", "base"]
    assert tuple(names) == SURFACES == ld.SURFACES
    assert set(schema_scene()["surfaces"]["properties"]) == set(names)
    assert set(ld.silo_planes(check, "scene")) == set(names)

"""Tests of the scene -> LAMMPS translation (analysis/lammps/).

Deck-text tests always run: the surfaces of a format-2 scene each with its own law, the obstacle's
bumps taken from the state (or a sample set) as the solver laid them, never recomputed. The
numerical tests run LAMMPS (`lmp`, GRANULAR package) when it is on PATH: a head-on grain-grain
collision, a grain hitting a side wall and a grain hitting a frozen obstacle grain must give the
restitution the solver's contact law gives for m_e = m/2, m, m (`silo check --format json`: the last proves
that `fix freeze` makes LAMMPS use the moving grain's mass), within 1 %; and the base's two blocks
must hold grains up, let them through the aperture, and push grains off the aperture edges.

Run with /usr/bin/python3 -m pytest tests/python/test_lammps_export.py
"""
import copy
import math
import os
import re
import shutil
import subprocess
import sys

import h5py
import numpy as np
import pytest
import yaml

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, ROOT)
from analysis.lammps import convert as lc  # noqa: E402
from analysis.lammps import deck as ld  # noqa: E402
from analysis.contacts import contact, solver_check  # noqa: E402

SCENE = os.path.join(HERE, "data", "small-smooth-ho5.yaml")
LMP = shutil.which("lmp")
needs_lmp = pytest.mark.skipif(LMP is None, reason="lmp (LAMMPS) not on PATH")
SILO = os.environ.get("SILO_BINARY", os.path.join(ROOT, "build", "bin", "silo"))


@pytest.fixture(scope="module")
def check():
    """The solver's contact numbers for the test scene (silo check --format json): t_c, e_n of each contact."""
    if not os.access(SILO, os.X_OK):
        pytest.fail(f"no solver binary at {SILO}: build it (cmake --build build) or set SILO_BINARY")
    return solver_check(SILO, SCENE)


def triangle_bumps(b=0.3, side=6.0, y0=4.0, layers=(0.15, 0.45, 0.75, 1.05)):
    """Some bump centres (not the solver's layout rule: any set the deck must copy as it is), a
    triangle's three edges at b apart, lowest centre at y0 + b/2, in each layer."""
    corners = np.array([[-side / 2, y0], [side / 2, y0], [0.0, y0 + side * math.sqrt(3) / 2]])
    pts = []
    for a, c in zip(corners, np.roll(corners, -1, axis=0)):
        n = int(np.linalg.norm(c - a) // b)
        pts += [a + (c - a) * k / n for k in range(n)]
    xy = np.array(pts) + [0.0, b / 2]
    return np.array([[x, y, z] for z in layers for x, y in xy])


def scene_dict():
    with open(SCENE) as fh:
        return ld.load_yaml(fh.read())


def write_scene(path, sc):
    with open(path, "w") as fh:
        yaml.safe_dump(sc, fh, sort_keys=False)
    return str(path)


def write_state(path, sc, pos, vel=None, omega=None, dia=None, step=0, time=0.0, outlet_open=1,
                outflow_mass=0.0, outflow_count=0, pairs=0, bumps="scene"):
    """A state file in the layout of docs/output-format.md, format version 2 (hand-made, as the solver
    would): bumps: obstacle/position [M, 3] with attribute obstacle/bump_diameter ("scene": some bumps
    where the scene has an obstacle; None: no obstacle group)."""
    pos = np.asarray(pos, dtype=float)
    n = len(pos)
    vel = np.zeros((n, 3)) if vel is None else np.asarray(vel, dtype=float)
    omega = np.zeros((n, 3)) if omega is None else np.asarray(omega, dtype=float)
    dia = np.ones(n) if dia is None else np.asarray(dia, dtype=float)
    with h5py.File(path, "w") as f:
        f.attrs["format"] = "silo-state"
        f.attrs["format_version"] = 2
        f.attrs["stage"] = "equilibrate"
        f.attrs["step"] = np.int64(step)
        f.attrs["time"] = float(time)
        f.attrs["solver_version"] = "test"
        f.attrs["outlet_open"] = int(outlet_open)
        f.create_dataset("scene", data=yaml.safe_dump(sc))
        g = f.create_group("grains")
        g.create_dataset("id", data=np.arange(n, dtype=np.int64))
        for k, v in (("position", pos), ("velocity", vel), ("omega", omega), ("force", np.zeros((n, 3))),
                     ("torque", np.zeros((n, 3))), ("diameter", dia)):
            g.create_dataset(k, data=v)
        c = f.create_group("contacts")
        c.create_dataset("pairs", data=np.zeros((pairs, 2), dtype=np.int64))
        c.create_dataset("shear", data=np.zeros((pairs, 3)))
        cnt = f.create_group("counters")
        cnt.attrs["outflow_mass"] = float(outflow_mass)
        cnt.attrs["outflow_count"] = np.int64(outflow_count)
        f.create_dataset("rng", data=np.zeros(4, dtype=np.uint64))
        if isinstance(bumps, str) and bumps == "scene":
            bumps = triangle_bumps() if "obstacle" in sc else None
        if bumps is not None:
            ob = f.create_group("obstacle")
            ob.create_dataset("position", data=np.asarray(bumps, dtype=float))
            ob.attrs["bump_diameter"] = float(sc["obstacle"]["bump_diameter"]) if "obstacle" in sc else 0.3
    return str(path)


def deck_lines(path):
    with open(path) as fh:
        return [ln.split("#")[0].strip() for ln in fh if ln.split("#")[0].strip()]


# ----------------------------------------------------------------------------------- deck text
@pytest.fixture
def exported(tmp_path):
    sc = scene_dict()
    rng = np.random.default_rng(3)
    n = 50
    pos = np.column_stack([rng.uniform(-9, 9, n), rng.uniform(10, 40, n), np.full(n, 0.6)])
    pos[0, 1] = -8.0  # below exit_y: must be wrapped into the periodic box
    vel = rng.normal(size=(n, 3))
    om = rng.normal(size=(n, 3))
    dia = rng.uniform(0.9, 1.1, n)
    st = write_state(tmp_path / "state.h5", sc, pos, vel, om, dia, step=1234, time=0.1234, pairs=7,
                     outflow_mass=12.5, outflow_count=24)
    out = tmp_path / "deck"
    meta = ld.export(SCENE, str(out), st, opts=ld.DeckOptions(mode="sample", frames=10, frame_interval=50, sets=2), solver=SILO)
    return sc, out, meta, (pos, vel, om, dia)


def test_pair_style_coefficients_and_explicit_gamma_t(exported):
    sc, out, meta, _ = exported
    lines = deck_lines(out / "in.silo")
    pair = [ln for ln in lines if ln.startswith("pair_style")]
    assert len(pair) == 1
    f = pair[0].split()
    assert f[1] == "gran/hooke/history"
    c = sc["contact"]
    kn, kt, gn, gt, mu, damp = map(float, f[2:8])
    assert (kn, kt, gn, mu) == (c["k_n"], c["k_t"], c["gamma_n"], c["mu"])
    assert gt == c["gamma_t"] and gt != 0.5 * gn  # explicit, not LAMMPS' default gamma_n/2
    assert damp == 1
    assert "pair_coeff * *" in lines
    assert f"timestep {sc['integration']['dt']!r}" in lines
    assert "units lj" in lines and "atom_style sphere" in lines
    assert "boundary f p f" in lines and "newton off" in lines and "comm_modify vel yes" in lines


def wall_fixes(path):
    return {ln.split()[1]: ln for ln in deck_lines(path) if ln.startswith("fix") and "wall/gran" in ln}


def law_text(c, **own):
    c = {**c, **own}
    return " ".join(repr(float(c[k])) for k in ("k_n", "k_t", "gamma_n", "gamma_t", "mu"))


def test_walls(exported):
    sc, out, meta, _ = exported
    lines = deck_lines(out / "in.silo")
    c = sc["contact"]
    W, t, D = sc["silo"]["width"], sc["silo"]["thickness"], sc["silo"]["aperture"]
    s = sc["surfaces"]
    walls = wall_fixes(out / "in.silo")
    # equal laws on two parallel planes: one fix for both (one loop over the grains, not two)
    assert walls["wall_front_rear"].endswith(f"{law_text(c, **s['front'])} 1 zplane 0.0 {float(t)!r}")
    assert walls["wall_left_right"].endswith(f"{law_text(c, **s['left'])} 1 xplane {-W / 2!r} {W / 2!r}")
    for side in ("left", "right"):
        assert walls[f"base_{side}"].endswith(f"{law_text(c, **s['base'])} 1 region base_{side}")
        assert "wall/gran/region hooke/history" in walls[f"base_{side}"]
    regions = {ln.split()[1]: ln.split() for ln in lines if ln.startswith("region")}
    left, right = regions["base_left"], regions["base_right"]
    assert float(left[4]) == -D / 2 and float(right[3]) == D / 2     # aperture |x| < D/2 open
    assert float(left[6]) == 0.0 and float(right[6]) == 0.0          # top faces at y = 0
    assert "side out" in " ".join(left) and "side out" in " ".join(right)
    assert all("mobile" == ln.split()[2] for ln in walls.values())   # walls act on moving grains only
    assert not any(ln.startswith("fix base_closed") for ln in lines)  # state has the outlet open
    assert meta["surfaces"]["base"] == {"k_n": c["k_n"], "k_t": c["k_t"], "gamma_n": c["gamma_n"],
                                        "gamma_t": c["gamma_t"], "mu": s["base"]["mu"]}


def test_each_surface_its_own_law(tmp_path):
    """Surfaces with their own k_n, gamma_n, mu: each fix carries exactly its surface's law, the
    parameters it does not give being contact:'s; the pair style keeps contact:'s."""
    sc = scene_dict()
    sc["surfaces"] = {"front": {"mu": 0.0}, "rear": {"mu": 0.0, "k_n": 3.0e6},
                      "left": {"mu": 0.2}, "right": {"mu": 0.4, "gamma_n": 150},
                      "base": {"mu": 0.5, "k_n": 2.0e6, "gamma_t": 50}}
    p = write_scene(tmp_path / "s.yaml", sc)
    st = write_state(tmp_path / "s.h5", sc, [[0.0, 30.0, 0.6]])
    ld.export(p, str(tmp_path / "d"), st, opts=ld.DeckOptions(mode="run"), solver=SILO)
    walls = wall_fixes(tmp_path / "d" / "in.silo")
    c, W, t = sc["contact"], sc["silo"]["width"], sc["silo"]["thickness"]
    assert walls["wall_front"].endswith(f"{law_text(c, mu=0.0)} 1 zplane 0.0 NULL")
    assert walls["wall_rear"].endswith(f"{law_text(c, mu=0.0, k_n=3.0e6)} 1 zplane NULL {float(t)!r}")
    assert walls["wall_left"].endswith(f"{law_text(c, mu=0.2)} 1 xplane {-W / 2!r} NULL")
    assert walls["wall_right"].endswith(f"{law_text(c, mu=0.4, gamma_n=150)} 1 xplane NULL {W / 2!r}")
    for side in ("left", "right"):
        assert walls[f"base_{side}"].endswith(f"{law_text(c, mu=0.5, k_n=2.0e6, gamma_t=50)} 1 region base_{side}")
        assert " 2000000.0 " in walls[f"base_{side}"]
    assert not {"wall_front_rear", "wall_left_right"} & set(walls)
    pair = next(ln for ln in deck_lines(tmp_path / "d" / "in.silo") if ln.startswith("pair_style"))
    assert pair.endswith(f"{law_text(c)} 1")
    # the closed base (a state before equilibrate) has the base's law too
    st = write_state(tmp_path / "c.h5", sc, [[0.0, 30.0, 0.6]], outlet_open=0)
    ld.export(p, str(tmp_path / "c"), st, opts=ld.DeckOptions(mode="run"), solver=SILO)
    assert wall_fixes(tmp_path / "c" / "in.silo")["base_closed"].endswith(
        f"{law_text(c, mu=0.5, k_n=2.0e6, gamma_t=50)} 1 region base_closed")


def test_walls_are_the_solvers_for_either_scene_format(tmp_path):
    """The deck's walls come from the solver (silo check --format json), which reads a format-1 scene
    (walls:) as the format-2 surfaces it stands for: both give the same wall fixes. A scene the solver
    refuses is refused with its message, naming the file and the key, before anything is written."""
    sc = scene_dict()
    sc.pop("surfaces")
    sc["walls"] = {"front": 0.0, "rear": 0.1, "side": 0.4, "base": 0.5}
    p1 = write_scene(tmp_path / "f1.yaml", sc)
    st = write_state(tmp_path / "s.h5", sc, [[0.0, 30.0, 0.6]])
    ld.export(p1, str(tmp_path / "d1"), st, opts=ld.DeckOptions(mode="run"), solver=SILO)
    sc = scene_dict()
    sc["surfaces"] = {"front": {"mu": 0.0}, "rear": {"mu": 0.1}, "left": {"mu": 0.4}, "right": {"mu": 0.4},
                      "base": {"mu": 0.5}}
    p2 = write_scene(tmp_path / "f2.yaml", sc)
    ld.export(p2, str(tmp_path / "d2"), st, opts=ld.DeckOptions(mode="run"), solver=SILO)
    w1, w2 = wall_fixes(tmp_path / "d1" / "in.silo"), wall_fixes(tmp_path / "d2" / "in.silo")
    assert w1 == w2 and w1["wall_rear"].endswith(" 0.1 1 zplane NULL 1.2")
    sc["surfaces"].pop("left")
    p3 = write_scene(tmp_path / "m.yaml", sc)
    with pytest.raises(ValueError, match=re.escape(f"{p3}: surfaces.left: missing key")):
        ld.export(p3, str(tmp_path / "m"), st, opts=ld.DeckOptions(mode="run"), solver=SILO)
    assert not (tmp_path / "m").exists()
    with pytest.raises(ValueError, match=re.escape(f"{p2}: no solver")):
        ld.export(p2, str(tmp_path / "n"), st, opts=ld.DeckOptions(mode="run"), solver=None)


def test_walls_where_the_solver_puts_them(tmp_path):
    """Planes and aperture as silo check --format json gives them (here a hand-made answer with the base
    at y = 2 and the aperture centred at x = 1): the deck copies them, it does not re-derive them from
    silo:; a plane the deck cannot write (not normal to x, y or z) is refused naming the scene file."""
    law = {"k_n": 1e6, "k_t": 2e5, "gamma_n": 100.0, "gamma_t": 100.0, "mu": 0.3}
    check = {"contacts": [{"between": b, "m_e": 1.0, "t_c": 1e-3, "e_n": 0.9, "parameters": law}
                          for b in ["grain-grain"] + [f"grain-{n}" for n in ld.SURFACES]],
             "surfaces": [{"name": "front", "point": [0, 0, -0.5], "normal": [0, 0, 1], "half_aperture": 0.0},
                          {"name": "rear", "point": [0, 0, 1.5], "normal": [0, 0, -1], "half_aperture": 0.0},
                          {"name": "left", "point": [-7.0, 0, 0], "normal": [1, 0, 0], "half_aperture": 0.0},
                          {"name": "right", "point": [9.0, 0, 0], "normal": [-1, 0, 0], "half_aperture": 0.0},
                          {"name": "base", "point": [1.0, 2.0, 0], "normal": [0, 1, 0], "half_aperture": 2.5,
                           "across": [1, 0, 0], "rim_axis": [0, 0, 1]}]}
    sc = scene_dict()
    sc.pop("obstacle")
    grains = ld.read_state(write_state(tmp_path / "s.h5", sc, [[0.0, 30.0, 0.6]]))
    deck = tmp_path / "in.silo"
    ld.write_deck(str(deck), sc, grains, ld.DeckOptions(mode="run"), 0, check, scene_path="my.yaml")
    walls = wall_fixes(deck)
    assert walls["wall_front_rear"].endswith(" 1 zplane -0.5 1.5")
    assert walls["wall_left_right"].endswith(" 1 xplane -7.0 9.0")
    regions = {ln.split()[1]: ln.split() for ln in deck_lines(deck) if ln.startswith("region")}
    assert regions["base_left"][4] == "-1.5" and regions["base_right"][3] == "3.5"     # 1 -+ 2.5
    assert regions["base_left"][5:7] == ["1.9", "2.0"]                                  # y0 - 0.1 .. y0
    check["surfaces"][2]["normal"] = [0.6, 0.8, 0]
    with pytest.raises(ValueError, match=re.escape("my.yaml: surfaces left: normal = [0.6, 0.8, 0] is not a "
                                                   "coordinate axis")):
        ld.write_deck(str(deck), sc, grains, ld.DeckOptions(mode="run"), 0, check, scene_path="my.yaml")


def test_obstacle_frozen_and_excluded(exported):
    sc, out, meta, _ = exported
    lines = deck_lines(out / "in.silo")
    assert "group obstacle type 2" in lines and "group mobile type 1" in lines
    assert "fix freeze obstacle freeze" in lines
    assert "fix integrate mobile nve/sphere" in lines
    assert any(ln.startswith("fix gravity mobile gravity") for ln in lines)
    assert any("exclude type 2 2" in ln for ln in lines)


def test_bumps_are_the_state_files(tmp_path):
    """The deck's bump grains are the state's obstacle/position, bit for bit, with its bump_diameter
    (a triangle here: the deck knows no layout rule); a sample set's particles/obstacle
    (--obstacle-from) wins over the state's."""
    sc = scene_dict()
    sc["obstacle"]["shape"] = "triangle_up"
    p = write_scene(tmp_path / "s.yaml", sc)
    bumps = triangle_bumps()
    st = write_state(tmp_path / "s.h5", sc, [[0.0, 30.0, 0.6], [1.0, 31.0, 0.6]], bumps=bumps)
    meta = ld.export(p, str(tmp_path / "d"), st, opts=ld.DeckOptions(mode="run"), solver=SILO)
    ob = np.loadtxt(tmp_path / "d" / "obstacle.txt")
    assert meta["obstacle_grains"] == len(bumps) == len(ob) and meta["obstacle_source"] == f"file {st}"
    np.testing.assert_array_equal(ob[:, :3], bumps)
    assert np.all(ob[:, 3] == sc["obstacle"]["bump_diameter"])
    atoms = (tmp_path / "d" / "data.silo").read_text().split("Atoms # sphere")[1].split("Velocities")[0]
    atoms = np.array([list(map(float, ln.split())) for ln in atoms.split("\n") if ln.strip()])
    frozen = atoms[atoms[:, 1] == 2]
    np.testing.assert_array_equal(frozen[:, 4:7], bumps)
    assert np.all(frozen[:, 2] == 0.3) and np.array_equal(frozen[:, 0], 3 + np.arange(len(bumps)))
    # a sample set's particles/obstacle instead
    other = bumps[: len(bumps) // 4] + [0.0, 1.0, 0.0]
    with h5py.File(tmp_path / "set.h5", "w") as f:
        f["particles/obstacle/position"] = other
        f["particles/obstacle/diameter"] = np.full(len(other), 0.3)
    meta = ld.export(p, str(tmp_path / "e"), st, obstacle_from=str(tmp_path / "set.h5"),
                     opts=ld.DeckOptions(mode="run"), solver=SILO)
    np.testing.assert_array_equal(np.loadtxt(tmp_path / "e" / "obstacle.txt")[:, :3], other)


def test_bumps_missing_or_not_the_scenes_refused(tmp_path):
    sc = scene_dict()
    p = write_scene(tmp_path / "s.yaml", sc)
    st = write_state(tmp_path / "s.h5", sc, [[0.0, 30.0, 0.6]], bumps=None)   # e.g. the fill's state
    with pytest.raises(ValueError, match="no obstacle/position .* give --obstacle-from"):
        ld.export(p, str(tmp_path / "d"), st, opts=ld.DeckOptions(mode="run"), solver=SILO)
    with pytest.raises(ValueError, match=re.escape(f"{p}: the scene has an obstacle") + ".* give --obstacle-from"):
        # mode full: no state to take them from
        ld.export(p, str(tmp_path / "f"), opts=ld.DeckOptions(mode="full"), solver=SILO)
    other = dict(sc, obstacle={**sc["obstacle"], "bump_diameter": 0.4})
    po = write_scene(tmp_path / "o.yaml", other)
    with pytest.raises(ValueError, match=re.escape(f"are not this scene's ({po}: obstacle.bump_diameter = 0.4)")):
        ld.export(po, str(tmp_path / "o"),
                  write_state(tmp_path / "t.h5", sc, [[0.0, 30.0, 0.6]]), opts=ld.DeckOptions(mode="run"), solver=SILO)
    # no obstacle in the scene: none in the deck, whatever the file holds
    sc.pop("obstacle")
    meta = ld.export(write_scene(tmp_path / "n.yaml", sc), str(tmp_path / "n"),
                     write_state(tmp_path / "n.h5", sc, [[0.0, 30.0, 0.6]], bumps=triangle_bumps()),
                     opts=ld.DeckOptions(mode="run"), solver=SILO)
    assert meta["obstacle_grains"] == 0


def test_full_mode_lattice_clears_the_bumps_outline(tmp_path):
    """Mode full lays its own lattice: no grain on or inside the obstacle's outline (the bumps' convex
    hull), for a triangle as for any shape, and the grains it does lay fill the rows around it."""
    sc = scene_dict()
    sc["grains"]["count"] = 150
    bumps = triangle_bumps(y0=2.0)
    with h5py.File(tmp_path / "set.h5", "w") as f:
        f["particles/obstacle/position"] = bumps
        f["particles/obstacle/diameter"] = np.full(len(bumps), 0.3)
    meta = ld.export(write_scene(tmp_path / "s.yaml", sc), str(tmp_path / "d"), obstacle_from=str(tmp_path / "set.h5"),
                     opts=ld.DeckOptions(mode="full"), solver=SILO)
    assert meta["grains"] == 150 and meta["obstacle_grains"] == len(bumps)
    atoms = (tmp_path / "d" / "data.silo").read_text().split("Atoms # sphere")[1].split("Velocities")[0]
    atoms = np.array([list(map(float, ln.split())) for ln in atoms.split("\n") if ln.strip()])
    grains = atoms[atoms[:, 1] == 1]
    from scipy.spatial import Delaunay
    tri = Delaunay(bumps[:, :2])
    assert not tri.find_simplex(grains[:, 4:6]).max() >= 0               # none inside the outline
    gap = np.min(np.linalg.norm(grains[:, None, 4:6] - bumps[None, :, :2], axis=-1))
    assert gap >= 0.15 + 0.5 * 1.05 * 1.1                                 # none on a bump
    assert grains[:, 5].min() < 2.0 + 0.3 and grains[:, 5].max() > 2.0 + 6 * math.sqrt(3) / 2   # rows beside it


def test_data_file_state_roundtrip(exported):
    sc, out, meta, (pos, vel, om, dia) = exported
    text = (out / "data.silo").read_text()
    n, m = len(pos), meta["obstacle_grains"]
    assert f"{n + m} atoms" in text and "2 atom types" in text
    atoms = text.split("Atoms # sphere")[1].split("Velocities")[0].split("\n")
    atoms = np.array([list(map(float, ln.split())) for ln in atoms if ln.strip()])
    assert atoms.shape == (n + m, 7)
    grains = atoms[atoms[:, 1] == 1]
    assert np.allclose(grains[:, 2], dia) and np.all(grains[:, 3] == 1.0)
    assert np.allclose(grains[1:, 4:7], pos[1:])
    assert np.isclose(grains[0, 5], -8.0 + 67.0)  # wrapped into [exit_y, top_y)
    vels = text.split("Velocities")[1].split("\n")
    vels = np.array([list(map(float, ln.split())) for ln in vels if ln.strip()])
    assert vels.shape == (n + m, 7)
    assert np.allclose(vels[:n, 1:4], vel) and np.allclose(vels[:n, 4:7], om)
    assert np.all(vels[n:, 1:] == 0)
    assert meta["start_step"] == 1234 and meta["start_outflow_count"] == 24
    assert any("tangential" in s for s in meta["notes"])  # the 7 histories are not imported: said so
    assert "NOTE: 7 tangential contact histories" in (out / "in.silo").read_text()


def test_front_rear_with_different_friction(tmp_path):
    sc = scene_dict()
    sc["surfaces"]["rear"]["mu"] = 0.4
    p = write_scene(tmp_path / "s.yaml", sc)
    st = write_state(tmp_path / "s.h5", sc, [[0.0, 30.0, 0.6]])
    ld.export(p, str(tmp_path / "d"), st, opts=ld.DeckOptions(mode="run"), solver=SILO)
    walls = wall_fixes(tmp_path / "d" / "in.silo")
    assert walls["wall_front"].endswith(" 0.0 1 zplane 0.0 NULL")
    assert walls["wall_rear"].endswith(" 0.4 1 zplane NULL 1.2")


def test_closed_outlet_state_gets_closed_base(tmp_path):
    sc = scene_dict()
    st = write_state(tmp_path / "s.h5", sc, [[0.0, 5.0, 0.6]], outlet_open=0)
    ld.export(SCENE, str(tmp_path / "d"), st, opts=ld.DeckOptions(mode="run", steps=10), solver=SILO)
    lines = deck_lines(tmp_path / "d" / "in.silo")
    assert any(ln.startswith("fix base_closed") for ln in lines)
    assert not any(ln.startswith("fix base_left") for ln in lines)
    assert "run ${steps}" in lines


def test_solver_contact_numbers(check, tmp_path):
    """t_c and e_n come from the solver's contact law (silo check --format json), one place: for k_n = 1e6,
    gamma_n = 200 and a grain of d = 1, rho = 1 (m = pi/6), m_e = m/2: t_c = pi / sqrt(k_n/m_e -
    gamma_n^2/4) = 1.60955e-3, e_n = exp(-gamma_n t_c / 2) = 0.85133; a wall (m_e = m): 2.27924e-3,
    0.79619; a wall of k_n = 4e6: 1.13737e-3, 0.89249."""
    m = math.pi / 6
    gg, wall, ob = contact(check, "grain-grain"), contact(check, "grain-left"), contact(check, "grain-obstacle")
    assert math.isclose(gg["m_e"], m / 2, rel_tol=1e-12) and math.isclose(wall["m_e"], m, rel_tol=1e-12)
    assert abs(gg["t_c"] - 1.60955e-3) < 1e-8 and abs(gg["e_n"] - 0.85133) < 1e-5
    assert abs(wall["t_c"] - 2.27924e-3) < 1e-8 and abs(wall["e_n"] - 0.79619) < 1e-5
    assert ob["t_c"] == wall["t_c"] and ob["e_n"] == wall["e_n"]
    assert {c["between"] for c in check["contacts"]} >= {f"grain-{s}" for s in ld.SURFACES}
    # a surface's own k_n is its own t_c (4 x k_n: about half the collision time)
    sc = scene_dict()
    sc["surfaces"]["base"]["k_n"] = 4.0e6
    sc["integration"]["dt"] = 5.0e-5  # the stiffer base needs it: t_c = 0.97e-3 for the smallest grain
    own = solver_check(SILO, write_scene(tmp_path / "s.yaml", sc))
    base = contact(own, "grain-base")
    assert abs(base["t_c"] - 1.13737e-3) < 1e-8 and abs(base["e_n"] - 0.89249) < 1e-5
    assert contact(own, "grain-left")["t_c"] == wall["t_c"]
    # and the deck's header quotes them
    st = write_state(tmp_path / "s.h5", sc, [[0.0, 30.0, 0.6]])
    meta = ld.export(str(tmp_path / "s.yaml"), str(tmp_path / "d"), st, opts=ld.DeckOptions(mode="run"), solver=SILO)
    head = (tmp_path / "d" / "in.silo").read_text()
    assert f"#   grain-base: m_e = {base['m_e']:.6g}, t_c = {base['t_c']:.6g}, e_n = {base['e_n']:.6f}" in head
    assert meta["contacts"] == own["contacts"]


def test_unequal_obstacle_friction_refused(tmp_path):
    sc = scene_dict()
    sc["obstacle"]["mu"] = 0.2
    p = write_scene(tmp_path / "s.yaml", sc)
    st = write_state(tmp_path / "s.h5", sc, [[0.0, 30.0, 0.6]])
    with pytest.raises(NotImplementedError, match=re.escape(f"{p}: obstacle.mu")):
        ld.export(p, str(tmp_path / "d"), st, opts=ld.DeckOptions(mode="run"), solver=SILO)


# ----------------------------------------------------------------------------------- LAMMPS runs
def run_two_body(tmp_path, sc, pos, vel, steps, obstacle=None, name="run"):
    """Export a deck with the generator (mode run) and run it; return final positions/velocities of
    the moving grains (LAMMPS id order = state order)."""
    sp = write_scene(tmp_path / f"{name}.yaml", sc)
    st = write_state(tmp_path / f"{name}.h5", sc, pos, vel)
    d = tmp_path / name
    opts = ld.DeckOptions(mode="run", steps=steps, thermo_every=max(1, steps), balance=False)
    scene, _ = ld.load_scene(sp)
    grains = ld.read_state(st)
    os.makedirs(d)
    obs_pos, obs_dia = obstacle if obstacle is not None else (np.zeros((0, 3)), np.zeros(0))
    ld.write_data(str(d / "data.silo"), scene, grains, obs_pos, obs_dia)
    # the walls and laws of the deck: the solver's; it refuses gravity = 0 (a fill that never settles),
    # on which neither depends, so it is asked about the same scene under gravity
    check = solver_check(SILO, write_scene(tmp_path / f"{name}.g.yaml", {**sc, "gravity": 1.0}))
    ld.write_deck(str(d / "in.silo"), scene, grains, opts, len(obs_pos), check, scene_path=sp)
    r = subprocess.run([LMP, "-in", "in.silo", "-log", "log.lammps", "-screen", "none"], cwd=d,
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, (d / "log.lammps").read_text()[-2000:]
    text = (d / "final.data").read_text()
    atoms = text.split("Atoms # sphere")[1].split("Velocities")[0]
    atoms = np.array([list(map(float, ln.split()[:7])) for ln in atoms.split("\n") if ln.strip()])
    vels = np.array([list(map(float, ln.split())) for ln in text.split("Velocities")[1].split("\n") if ln.strip()])
    atoms = atoms[np.argsort(atoms[:, 0])]
    vels = vels[np.argsort(vels[:, 0])]
    mob = atoms[:, 1] == 1
    return atoms[mob, 4:7], vels[mob, 1:4]


def impact_scene(dt, obstacle=False):
    sc = scene_dict()
    sc["gravity"] = 0.0
    sc["integration"]["dt"] = dt
    if not obstacle:
        sc.pop("obstacle")   # else the deck's bump grains are the ones its test gives, not the scene's
    return sc


@needs_lmp
@pytest.mark.parametrize("dt", [1e-5, 1e-4])
def test_restitution_head_on(tmp_path, dt, check):
    sc = impact_scene(dt)
    gg = contact(check, "grain-grain")   # m_e = m/2
    e_th = gg["e_n"]
    gap, v0 = 0.2, 1.0
    steps = int(round((gap / (2 * v0) + 3 * gg["t_c"]) / dt))
    pos, vel = run_two_body(tmp_path, sc, [[-0.5 - gap / 2, 20, 0.6], [0.5 + gap / 2, 20, 0.6]],
                            [[v0, 0, 0], [-v0, 0, 0]], steps)
    e = (vel[1, 0] - vel[0, 0]) / (2 * v0)
    print(f"head-on dt={dt}: e_n = {e:.5f}, theory {e_th:.5f}, rel {e / e_th - 1:+.2e}")
    tol = 0.01 if dt <= 1e-5 else 0.03
    assert abs(e / e_th - 1) < tol
    assert np.allclose(vel[:, 1:], 0, atol=1e-12)


@needs_lmp
def test_restitution_side_wall(tmp_path, check):
    dt = 1e-5
    sc = impact_scene(dt)
    W = sc["silo"]["width"]
    wall = contact(check, "grain-right")   # wall: m_e = m
    e_th = wall["e_n"]
    gap, v0 = 0.1, 1.0
    steps = int(round((gap / v0 + 3 * wall["t_c"]) / dt))
    pos, vel = run_two_body(tmp_path, sc, [[W / 2 - 0.5 - gap, 20, 0.6]], [[v0, 0, 0]], steps)
    e = -vel[0, 0] / v0
    print(f"side wall: e_n = {e:.5f}, theory {e_th:.5f} (m_e = m)")
    assert abs(e / e_th - 1) < 0.01


@needs_lmp
def test_restitution_frozen_obstacle_grain_uses_moving_mass(tmp_path, check):
    dt = 1e-5
    sc = impact_scene(dt, obstacle=True)
    bump = contact(check, "grain-obstacle")
    e_th = bump["e_n"]                                    # m_e = m_i (frozen partner)
    e_wrong = contact(check, "grain-grain")["e_n"]        # what m_i m_j/(m_i+m_j) would give
    gap, v0 = 0.1, 1.0
    steps = int(round((gap / v0 + 3 * bump["t_c"]) / dt))
    obstacle = (np.array([[0.0, 20.0, 0.6]]), np.array([1.0]))
    pos, vel = run_two_body(tmp_path, sc, [[-1.0 - gap, 20, 0.6]], [[v0, 0, 0]], steps, obstacle=obstacle)
    e = -vel[0, 0] / v0
    print(f"frozen grain: e_n = {e:.5f}, theory {e_th:.5f} (m_e = m_i); two-body would be {e_wrong:.5f}")
    assert abs(e / e_th - 1) < 0.01


@needs_lmp
def test_base_blocks_and_aperture_edges(tmp_path):
    sc = impact_scene(1e-4)
    sc["gravity"] = 1.0
    R = sc["silo"]["aperture"] / 2
    starts = [[R + 3.0, 0.52, 0.6],      # over the base: comes to rest on it
              [0.0, 0.6, 0.6],           # aperture centre: falls through untouched
              [R - 0.2, 0.6, 0.6],       # over the right edge, centre inside the aperture: pushed to -x
              [-(R - 0.2), 0.6, 0.6]]    # mirror image: pushed to +x
    pos, vel = run_two_body(tmp_path, sc, starts, np.zeros((4, 3)), 30000)  # t = 3
    print("base/edges: final positions", pos.round(4).tolist(), "velocities", vel.round(4).tolist())
    assert abs(pos[0, 1] - 0.5) < 0.01 and abs(vel[0, 1]) < 1e-3           # resting on the base y = 0
    assert pos[1, 1] < -0.5 and abs(vel[1, 0]) < 1e-12                       # through the aperture
    assert vel[2, 0] < -0.05 and vel[3, 0] > 0.05                            # deflected by the edges
    assert np.isclose(vel[2, 0], -vel[3, 0], rtol=1e-6)                       # symmetric


@needs_lmp
def test_sample_run_and_convert(tmp_path):
    """A short LAMMPS sample from a hand-made state: the converted sets follow the H5MD layout,
    and the outflow counter equals the crossings of y = 0 seen in the exit dumps."""
    sc = scene_dict()
    sc.pop("obstacle")
    sp = write_scene(tmp_path / "s.yaml", sc)
    # a column of grains falling through the aperture
    n = 40
    rows = np.arange(n) // 3
    pos = np.column_stack([np.tile([-1.5, 0.0, 1.5], n)[:n], 0.2 + 1.1 * rows, np.full(n, 0.6)])
    vel = np.tile([0.0, -3.0, 0.0], (n, 1))
    st = write_state(tmp_path / "st.h5", sc, pos, vel, step=500, time=0.05, outflow_mass=3.0, outflow_count=6)
    d = tmp_path / "lmp"
    ld.export(sp, str(d), st, opts=ld.DeckOptions(mode="sample", frames=20, frame_interval=50, sets=2,
                                                   balance=False), solver=SILO)
    r = subprocess.run([LMP, "-in", "in.silo", "-log", "log.lammps", "-screen", "none"], cwd=d,
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, (d / "log.lammps").read_text()[-2000:]
    sets = lc.convert(str(d), str(tmp_path / "set_{:03d}.h5"))
    assert len(sets) == 2
    frames = lc.read_dump(str(d / "exit.dump"))
    steps = sorted(frames)
    crossings = 0
    for a, b in zip(steps[:-1], steps[1:]):
        ya = {int(r[0]): r[3] for r in frames[a]}
        yb = {int(r[0]): r[3] for r in frames[b]}
        crossings += sum((ya[i] >= 0) and (yb[i] < 0) for i in ya if i in yb)
        crossings -= sum((ya[i] < 0) and (yb[i] >= 0) for i in ya if i in yb)
    with h5py.File(sets[1], "r") as f:
        oc = f["observables/outflow_count"]
        assert oc["value"][-1] == 6 + crossings and crossings > 0
        assert f["observables/outflow_mass"].attrs["start_step"] == 500 + 20 * 50
        assert list(f["particles/exit/position/step"][...]) == [500 + 50 * k for k in range(21, 41)]
        assert np.isclose(f["particles/exit/position/time"][0], 0.05 + 21 * 50 * 1e-4)
        ids = f["particles/exit/id/value"][...]
        assert ids.max() < n and (ids[ids >= 0] >= 0).all()
        assert f["parameters"].attrs["aperture"] == sc["silo"]["aperture"]
    with h5py.File(sets[0], "r") as f:
        assert f["observables/outflow_count"].attrs["start_value"] == 6
    # the pipeline's own reader and coarse graining take the converted sets
    sys.path.insert(0, ROOT)
    from analysis.coarse import Kernel, coarse_grain_set

    prof, scal, _ = coarse_grain_set(sets[0], Kernel("heaviside", 1.0), 1.0, 1.0)
    assert scal["Q"] > 0 and np.isfinite(prof.phi).all()


def hertz_scene(sc, impact_speed):
    """The scene with the Hertzian law (contact.law: hertz_history) for the grains and every surface."""
    sc = copy.deepcopy(sc)
    sc["contact"] = {"law": "hertz_history", **sc["contact"], "impact_speed": impact_speed}
    return sc


def test_deck_takes_the_scenes_law(tmp_path):
    """hertz_history is LAMMPS's gran/hertz/history: the pair style and every wall fix, the same
    arguments (Kn Kt gamma_n gamma_t mu dampflag) as hooke/history."""
    sc = hertz_scene(scene_dict(), 2.0)
    sc.pop("obstacle")
    p = write_scene(tmp_path / "s.yaml", sc)
    st = write_state(tmp_path / "s.h5", sc, [[0.0, 30.0, 0.6]])
    ld.export(p, str(tmp_path / "d"), st, opts=ld.DeckOptions(mode="run"), solver=SILO)
    lines = deck_lines(tmp_path / "d" / "in.silo")
    pair = [ln for ln in lines if ln.startswith("pair_style")]
    assert pair and pair[0].split()[1] == "gran/hertz/history"
    walls = [ln for ln in lines if "wall/gran" in ln]
    assert walls and all(" hertz/history " in ln for ln in walls) and not any("hooke" in ln for ln in lines)
    assert ld.lammps_style({"law": "linear_spring_dashpot"}, "s") == "hooke/history"
    with pytest.raises(ValueError, match="s: contact.law 'jkr' has no LAMMPS style"):
        ld.lammps_style({"law": "jkr"}, "s")


def run_ours(tmp_path, sc, pos, vel, steps, name="ours"):
    """The same two-body run through our solver (silo sample from a hand-made state): final positions
    and velocities in id order."""
    sc = {**sc, "grains": {**sc["grains"], "count": len(pos)}}   # the solver checks the state's count
    sp = write_scene(tmp_path / f"{name}.yaml", sc)
    st = write_state(tmp_path / f"{name}.h5", sc, pos, vel, bumps=None)

    def fixed(text):   # the solver's strings: fixed-length UTF-8 with their NUL (h5py writes variable-length ones)
        b = (text.encode() if isinstance(text, str) else bytes(text)) + b"\0"
        return np.array(b, dtype=h5py.string_dtype("utf-8", len(b)))

    with h5py.File(st, "a") as f:
        for key in ("format", "stage", "solver_version"):
            f.attrs.create(key, fixed(f.attrs[key]))
        text = f["scene"][()]
        del f["scene"]
        f.create_dataset("scene", data=fixed(text))
        f["counters"].attrs["outflow_mass_fixed"] = np.int64(0)
        f["rng"][...] = np.array([1, 2, 3, 4], dtype=np.uint64)   # any state but xoshiro's all-zero one
        for name_, surface in sc["surfaces"].items():   # a frictional surface's history, zero: not touching
            if surface["mu"] > 0:
                f.create_dataset(f"surfaces/{name_}/shear", data=np.zeros((len(pos), 3)))
    out = tmp_path / f"{name}.out.h5"
    r = subprocess.run([SILO, "sample", "--scene", sp, "--state", st, "--out", str(out), "--frames-out",
                        str(tmp_path / f"{name}.frames.h5"), "--frames", "1", "--frame-interval", str(steps),
                        "--threads", "1"], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr[-2000:]
    with h5py.File(out) as f:
        return f["grains/position"][()], f["grains/velocity"][()]


@needs_lmp
@pytest.mark.parametrize("law", ["linear_spring_dashpot", "hertz_history"])
def test_two_grains_agree_with_lammps_to_rounding(tmp_path, law):
    """An oblique frictional collision of two grains (sliding and sticking, spin) run by LAMMPS from the
    deck and by our solver from the same state: the same positions and velocities to rounding."""
    sc = impact_scene(1e-5)
    if law == "hertz_history":
        sc = hertz_scene(sc, 2.0)
    pos = [[-0.55, 20.0, 0.6], [0.55, 20.3, 0.6]]
    vel = [[1.0, 0.1, 0.0], [-1.0, -0.2, 0.0]]
    steps = 10000   # 0.1 time units: touching at t = 0.05 (a gap of 0.1 closing at 2), apart again by 0.07
    p_l, v_l = run_two_body(tmp_path, sc, pos, vel, steps)
    p_o, v_o = run_ours(tmp_path, sc, pos, vel, steps)
    print(f"{law}: |dv| max {np.abs(v_o - v_l).max():.2e} of |v| {np.abs(v_l).max():.2f}; "
          f"velocity change {np.abs(v_l - np.asarray(vel)).max():.3f}")
    assert np.abs(v_l - np.asarray(vel)).max() > 0.1          # they collided
    np.testing.assert_allclose(v_o, v_l, rtol=0, atol=1e-9)
    np.testing.assert_allclose(p_o, p_l, rtol=0, atol=1e-11)


def vibrating_scene(sc, amplitude, frequency):
    sc = copy.deepcopy(sc)
    sc["surfaces"]["base"] = {**sc["surfaces"]["base"], "motion": {"amplitude": amplitude, "frequency": frequency}}
    return sc


def test_a_vibrating_base_moves_its_blocks_on_the_solvers_clock(tmp_path):
    """surfaces.base.motion: the base's region blocks move by u(t) = A sin(2 pi f t), t the solver's
    time (the state's plus LAMMPS' elapsed steps); a still base is written as before; mode full refused."""
    sc = vibrating_scene(scene_dict(), 0.05, 4.0)
    sc.pop("obstacle")
    p = write_scene(tmp_path / "s.yaml", sc)
    st = write_state(tmp_path / "s.h5", sc, [[0.0, 30.0, 0.6]], time=12.5)
    ld.export(p, str(tmp_path / "d"), st, opts=ld.DeckOptions(mode="run"), solver=SILO)
    text = (tmp_path / "d" / "in.silo").read_text()
    assert 'variable base_dy equal "0.05*sin(2*PI*4.0*(12.5+elaplong*dt))"' in text
    blocks = [ln for ln in deck_lines(tmp_path / "d" / "in.silo") if ln.startswith("region base_")]
    assert len(blocks) == 2 and all(" move NULL v_base_dy NULL " in ln for ln in blocks)
    still = scene_dict()
    still.pop("obstacle")
    ps = write_scene(tmp_path / "still.yaml", still)
    ld.export(ps, str(tmp_path / "e"), write_state(tmp_path / "e.h5", still, [[0.0, 30.0, 0.6]]),
              opts=ld.DeckOptions(mode="run"), solver=SILO)
    assert "move" not in (tmp_path / "e" / "in.silo").read_text() and "base_dy" not in (tmp_path / "e" / "in.silo").read_text()
    with pytest.raises(NotImplementedError, match="surfaces.base.motion in mode full"):
        ld.export(p, str(tmp_path / "f"), None, opts=ld.DeckOptions(mode="full"), solver=SILO)


@needs_lmp
@pytest.mark.parametrize("gamma", [0.8, 2.0])
def test_a_grain_on_the_vibrating_base_agrees_with_lammps(tmp_path, gamma):
    """A grain resting on the vibrating base, away from the aperture, through LAMMPS and our solver from
    the same state: Gamma = 0.8 it rides the base (both), 2.0 it is thrown (both), and the two engines'
    heights and velocities agree over a period."""
    sc = impact_scene(1e-5)
    sc["gravity"] = 1.0
    A = 0.02
    f = math.sqrt(gamma / A) / (2 * math.pi)
    sc = vibrating_scene(sc, A, f)
    m, kn = math.pi / 6, float(sc["contact"]["k_n"])
    pos, vel = [[4.0, 0.5 - m / kn, 0.6]], [[0.0, 2 * math.pi * f * A, 0.0]]   # at rest on the base, co-moving
    steps = int(round(0.7 / f / 1e-5))
    p_l, v_l = run_two_body(tmp_path, sc, pos, vel, steps)
    p_o, v_o = run_ours(tmp_path, sc, pos, vel, steps)
    t = steps * 1e-5
    plate = A * math.sin(2 * math.pi * f * t)
    print(f"Gamma {gamma}: heights above the plate LAMMPS {p_l[0, 1] - plate:.6f}, ours {p_o[0, 1] - plate:.6f}; "
          f"v_y {v_l[0, 1]:.6f} / {v_o[0, 1]:.6f}")
    if gamma < 1:
        assert abs(p_o[0, 1] - plate - 0.5) < 1e-4 and abs(p_l[0, 1] - plate - 0.5) < 1e-4   # still on it
    else:
        assert p_o[0, 1] - plate - 0.5 > 1e-3 and p_l[0, 1] - plate - 0.5 > 1e-3           # in flight
    np.testing.assert_allclose(p_o, p_l, rtol=0, atol=1e-6)
    np.testing.assert_allclose(v_o, v_l, rtol=0, atol=1e-5)

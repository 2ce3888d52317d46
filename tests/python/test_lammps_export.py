"""Tests of the scene -> LAMMPS translation (workflow/scripts/lammps_*.py).

Deck-text tests always run. The numerical tests run LAMMPS (`lmp`, GRANULAR package) when it is on
PATH: a head-on grain-grain collision, a grain hitting a side wall and a grain hitting a frozen
obstacle grain must give e_n = exp(-gamma_n t_c / 2) with t_c = pi / sqrt(k_n/m_e - gamma_n^2/4)
and m_e = m/2, m, m (the last proves that `fix freeze` makes LAMMPS use the moving grain's mass),
within 1 %; and the base's two blocks must hold grains up, let them through the aperture, and push
grains off the aperture edges.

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
sys.path.insert(0, os.path.join(ROOT, "workflow", "scripts"))
import lammps_convert as lc  # noqa: E402
import lammps_deck as ld  # noqa: E402

SCENE = os.path.join(HERE, "data", "small-smooth-ho5.yaml")
LMP = shutil.which("lmp")
needs_lmp = pytest.mark.skipif(LMP is None, reason="lmp (LAMMPS) not on PATH")


def scene_dict():
    with open(SCENE) as fh:
        return ld.load_yaml(fh.read())


def write_scene(path, sc):
    with open(path, "w") as fh:
        yaml.safe_dump(sc, fh, sort_keys=False)
    return str(path)


def write_state(path, sc, pos, vel=None, omega=None, dia=None, step=0, time=0.0, outlet_open=1,
                outflow_mass=0.0, outflow_count=0, pairs=0):
    """A state file in the layout of docs/output-format.md (hand-made, as the solver would)."""
    pos = np.asarray(pos, dtype=float)
    n = len(pos)
    vel = np.zeros((n, 3)) if vel is None else np.asarray(vel, dtype=float)
    omega = np.zeros((n, 3)) if omega is None else np.asarray(omega, dtype=float)
    dia = np.ones(n) if dia is None else np.asarray(dia, dtype=float)
    with h5py.File(path, "w") as f:
        f.attrs["format"] = "silo-state"
        f.attrs["format_version"] = 1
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
    meta = ld.export(SCENE, str(out), st, opts=ld.DeckOptions(mode="sample", frames=10, frame_interval=50, sets=2))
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


def test_walls(exported):
    sc, out, meta, _ = exported
    lines = deck_lines(out / "in.silo")
    c = sc["contact"]
    law = f"{float(c['k_n'])!r} {float(c['k_t'])!r} {float(c['gamma_n'])!r} {float(c['gamma_t'])!r}"
    W, t, D = sc["silo"]["width"], sc["silo"]["thickness"], sc["silo"]["aperture"]
    w = sc["walls"]
    walls = {ln.split()[1]: ln for ln in lines if ln.startswith("fix") and "wall/gran" in ln}
    # equal front/rear friction: one fix for both planes (one loop over the grains, not two)
    assert walls["wall_front_rear"].endswith(f"{law} {float(w['front'])!r} 1 zplane 0.0 {float(t)!r}")
    assert walls["wall_side"].endswith(f"{law} {float(w['side'])!r} 1 xplane {-W / 2!r} {W / 2!r}")
    for side in ("left", "right"):
        assert walls[f"base_{side}"].endswith(f"{law} {float(w['base'])!r} 1 region base_{side}")
        assert "wall/gran/region hooke/history" in walls[f"base_{side}"]
    regions = {ln.split()[1]: ln.split() for ln in lines if ln.startswith("region")}
    left, right = regions["base_left"], regions["base_right"]
    assert float(left[4]) == -D / 2 and float(right[3]) == D / 2     # aperture |x| < D/2 open
    assert float(left[6]) == 0.0 and float(right[6]) == 0.0          # top faces at y = 0
    assert "side out" in " ".join(left) and "side out" in " ".join(right)
    assert all("mobile" == ln.split()[2] for ln in walls.values())   # walls act on moving grains only
    assert not any(ln.startswith("fix base_closed") for ln in lines)  # state has the outlet open


def test_obstacle_frozen_and_excluded(exported):
    sc, out, meta, _ = exported
    lines = deck_lines(out / "in.silo")
    assert "group obstacle type 2" in lines and "group mobile type 1" in lines
    assert "fix freeze obstacle freeze" in lines
    assert "fix integrate mobile nve/sphere" in lines
    assert any(ln.startswith("fix gravity mobile gravity") for ln in lines)
    assert any("exclude type 2 2" in ln for ln in lines)
    # geometry: envelope diameter d_o, bumps of 0.3 touching, layers across the thickness
    ob = np.loadtxt(out / "obstacle.txt")
    assert len(ob) == meta["obstacle_grains"] > 0
    yc = sc["obstacle"]["h_o"] + sc["obstacle"]["diameter"] / 2
    r = np.hypot(ob[:, 0], ob[:, 1] - yc) + ob[:, 3] / 2
    assert np.allclose(r, sc["obstacle"]["diameter"] / 2)
    assert np.allclose(ob[:, 3], 0.3)
    zs = np.unique(np.round(ob[:, 2], 9))
    assert len(zs) == 4 and np.isclose(zs.min(), 0.15) and np.isclose(zs.max(), 1.05)
    one = ob[np.isclose(ob[:, 2], zs[0])]
    ang = np.sort(np.arctan2(one[:, 1] - yc, one[:, 0]))
    chord = 2 * (sc["obstacle"]["diameter"] - 0.3) / 2 * np.sin(np.diff(ang) / 2)
    assert chord.min() >= 0.3 - 1e-9 and chord.max() < 0.3 * 1.05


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
    sc["walls"]["rear"] = 0.4
    p = write_scene(tmp_path / "s.yaml", sc)
    st = write_state(tmp_path / "s.h5", sc, [[0.0, 30.0, 0.6]])
    ld.export(p, str(tmp_path / "d"), st, opts=ld.DeckOptions(mode="run"))
    walls = {ln.split()[1]: ln for ln in deck_lines(tmp_path / "d" / "in.silo") if "wall/gran" in ln}
    assert walls["wall_front"].endswith(" 0.0 1 zplane 0.0 NULL")
    assert walls["wall_rear"].endswith(" 0.4 1 zplane NULL 1.2")


def test_closed_outlet_state_gets_closed_base(tmp_path):
    sc = scene_dict()
    st = write_state(tmp_path / "s.h5", sc, [[0.0, 5.0, 0.6]], outlet_open=0)
    ld.export(SCENE, str(tmp_path / "d"), st, opts=ld.DeckOptions(mode="run", steps=10))
    lines = deck_lines(tmp_path / "d" / "in.silo")
    assert any(ln.startswith("fix base_closed") for ln in lines)
    assert not any(ln.startswith("fix base_left") for ln in lines)
    assert "run ${steps}" in lines


def test_physics_numbers():
    m = math.pi / 6
    assert abs(ld.collision_time(1e6, 200, m / 2) - 1.61e-3) < 1e-5
    assert abs(ld.restitution(1e6, 200, m / 2) - 0.851) < 1e-3


def test_unequal_obstacle_friction_refused(tmp_path):
    sc = scene_dict()
    sc["obstacle"]["mu"] = 0.2
    p = write_scene(tmp_path / "s.yaml", sc)
    st = write_state(tmp_path / "s.h5", sc, [[0.0, 30.0, 0.6]])
    with pytest.raises(NotImplementedError):
        ld.export(p, str(tmp_path / "d"), st, opts=ld.DeckOptions(mode="run"))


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
    ld.write_deck(str(d / "in.silo"), scene, grains, opts, len(obs_pos))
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
        sc.pop("obstacle")
    else:
        sc["obstacle"]["h_o"] = 40  # far away; a custom obstacle grain is given below
    return sc


M1 = math.pi / 6  # mass of a grain of diameter 1, density 1


@needs_lmp
@pytest.mark.parametrize("dt", [1e-5, 1e-4])
def test_restitution_head_on(tmp_path, dt):
    sc = impact_scene(dt)
    c = sc["contact"]
    e_th = ld.restitution(c["k_n"], c["gamma_n"], M1 / 2)
    gap, v0 = 0.2, 1.0
    steps = int(round((gap / (2 * v0) + 3 * ld.collision_time(c["k_n"], c["gamma_n"], M1 / 2)) / dt))
    pos, vel = run_two_body(tmp_path, sc, [[-0.5 - gap / 2, 20, 0.6], [0.5 + gap / 2, 20, 0.6]],
                            [[v0, 0, 0], [-v0, 0, 0]], steps)
    e = (vel[1, 0] - vel[0, 0]) / (2 * v0)
    print(f"head-on dt={dt}: e_n = {e:.5f}, theory {e_th:.5f}, rel {e / e_th - 1:+.2e}")
    tol = 0.01 if dt <= 1e-5 else 0.03
    assert abs(e / e_th - 1) < tol
    assert np.allclose(vel[:, 1:], 0, atol=1e-12)


@needs_lmp
def test_restitution_side_wall(tmp_path):
    dt = 1e-5
    sc = impact_scene(dt)
    c = sc["contact"]
    W = sc["silo"]["width"]
    e_th = ld.restitution(c["k_n"], c["gamma_n"], M1)  # wall: m_e = m
    gap, v0 = 0.1, 1.0
    steps = int(round((gap / v0 + 3 * ld.collision_time(c["k_n"], c["gamma_n"], M1)) / dt))
    pos, vel = run_two_body(tmp_path, sc, [[W / 2 - 0.5 - gap, 20, 0.6]], [[v0, 0, 0]], steps)
    e = -vel[0, 0] / v0
    print(f"side wall: e_n = {e:.5f}, theory {e_th:.5f} (m_e = m)")
    assert abs(e / e_th - 1) < 0.01


@needs_lmp
def test_restitution_frozen_obstacle_grain_uses_moving_mass(tmp_path):
    dt = 1e-5
    sc = impact_scene(dt, obstacle=True)
    c = sc["contact"]
    e_th = ld.restitution(c["k_n"], c["gamma_n"], M1)          # m_e = m_i (frozen partner)
    e_wrong = ld.restitution(c["k_n"], c["gamma_n"], M1 / 2)   # what m_i m_j/(m_i+m_j) would give
    gap, v0 = 0.1, 1.0
    steps = int(round((gap / v0 + 3 * ld.collision_time(c["k_n"], c["gamma_n"], M1)) / dt))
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
                                                   balance=False))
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

"""A sample set as an MDAnalysis Universe (analysis/mdanalysis.py, Debian's python3-mdanalysis): one atom
per grain with its radius and mass, the snapshots' positions, velocities, times and box, as the H5MD
file holds them; a set without full snapshots refused with the reason."""
import math

import h5py
import numpy as np
import pytest

from analysis.mdanalysis import universe
from synth import PARAMS, write_set


def snapshot_set(path, n=7, frames=4):
    rng = np.random.default_rng(3)
    pos = rng.uniform(-5, 5, (frames, n, 3))
    vel = rng.normal(0, 1, (frames, n, 3))
    dia = rng.uniform(0.9, 1.1, n)
    steps, times = 1000 + 200 * np.arange(frames), 5.0 + 0.02 * np.arange(frames)
    one = [(pos[0], vel[0], dia)]
    write_set(path, one * frames, steps, times, np.linspace(0, 1, frames), snapshots=(pos, vel, dia, steps, times))
    with h5py.File(path, "a") as f:
        box = f["particles/all"].create_group("box")
        box.attrs.update({"dimension": 3, "boundary": np.array([b"none", b"periodic", b"none"])})
        box["edges"] = [PARAMS["width"], PARAMS["top_y"] - PARAMS["exit_y"], PARAMS["thickness"]]
    return pos, vel, dia, times


def test_universe_holds_the_snapshots(tmp_path):
    pos, vel, dia, times = snapshot_set(tmp_path / "s.h5")
    u = universe(tmp_path / "s.h5")
    assert u.atoms.n_atoms == len(dia) and u.trajectory.n_frames == len(times)
    assert np.allclose(u.atoms.radii, dia / 2) and np.allclose(u.atoms.masses, math.pi * dia ** 3 / 6)
    assert list(u.atoms.types) == ["grain"] * len(dia)
    for i, ts in enumerate(u.trajectory):
        assert ts.time == pytest.approx(times[i])
        assert np.allclose(u.atoms.positions, pos[i], atol=1e-5) and np.allclose(u.atoms.velocities, vel[i], atol=1e-5)
        assert np.allclose(ts.dimensions, [PARAMS["width"], PARAMS["top_y"] - PARAMS["exit_y"], PARAMS["thickness"],
                                           90, 90, 90])
    assert u.trajectory.dt == pytest.approx(0.02)
    # an MDAnalysis selection works on it: the grains left of the outlet's centre in the last snapshot
    u.trajectory[-1]
    assert len(u.select_atoms("prop x < 0")) == int((pos[-1][:, 0] < 0).sum())


def test_a_set_without_snapshots_is_refused(tmp_path):
    write_set(tmp_path / "e.h5", [(np.zeros((2, 3)), np.zeros((2, 3)), np.ones(2))] * 2, [1, 2], [0.1, 0.2], [0.0, 0.0])
    with pytest.raises(ValueError, match=r"e\.h5: no full snapshots .* MDAnalysis needs a fixed set of atoms"):
        universe(tmp_path / "e.h5")


def test_the_snapshots_forces_come_along(tmp_path):
    """Where the solver wrote particles/all/force, the universe's frames carry it (float32, as MDAnalysis keeps)."""
    pos, vel, dia, times = snapshot_set(tmp_path / "s.h5")
    force = np.random.default_rng(5).normal(0, 3, pos.shape)
    with h5py.File(tmp_path / "s.h5", "a") as f:
        g = f["particles/all"].create_group("force")
        g["step"], g["time"], g["value"] = f["particles/all/position/step"][()], times, force
    u = universe(tmp_path / "s.h5")
    for i, ts in enumerate(u.trajectory):
        np.testing.assert_array_equal(u.atoms.forces, force[i].astype(np.float32))

"""A sample set as an MDAnalysis Universe, in one call:

    from analysis.mdanalysis import universe
    u = universe("results/default/snapshots/walls=smooth/h_o=5.h5")

MDAnalysis (Debian's python3-mdanalysis) cannot open our files by itself: a sample set is H5MD without a
topology, and its H5MD reader refuses the reduced units d and sqrt(d/g). So the set is read with
analysis.h5md.SampleSet (the checked reader) and handed to MDAnalysis in memory: one atom per grain of
the full snapshots (particles/all), positions, velocities and (where written) forces frame by frame, the box, and per atom its
id, radius (d/2), mass (rho pi d^3 / 6) and type "grain". The numbers are in the scene's reduced units
(lengths in d, times in sqrt(d/g), velocities in sqrt(g d)), unconverted: MDAnalysis labels them Å and
ps, which here mean d and sqrt(d/g). u.trajectory.dt is the time between snapshots, and
u.trajectory[i].time the set's own time of snapshot i (the snapshots are equally spaced).

Only the full snapshots have a fixed set of grains; a set without them (sample.snapshot_every = 0) is
refused with that reason: its exit-region grains change from frame to frame."""
from __future__ import annotations

import numpy as np

from analysis.h5md import SampleSet, grain_mass


def universe(path):
    """The Universe of the full snapshots of the sample set at `path` (module docstring)."""
    import MDAnalysis as mda
    from MDAnalysis.coordinates.memory import MemoryReader

    s = SampleSet(path)
    frames = s.snapshot_count()
    if frames == 0:
        raise ValueError(f"{path}: no full snapshots (particles/all; sample.snapshot_every = 0): MDAnalysis needs a "
                         "fixed set of atoms, and the exit region's grains change from frame to frame")
    snaps = [s.snapshot(i) for i in range(frames)]
    diameter = np.asarray(snaps[0]["diameter"], dtype=float)
    n = len(diameter)
    box = s.box("all")
    edges = np.asarray(box["edges"], dtype=float).reshape(-1)
    if edges.size != 3 or not np.all(np.isfinite(edges)) or np.any(edges <= 0):
        raise ValueError(f"{path}: particles/all/box/edges {edges}: expected three positive edges")
    times = np.array([float(sn["time"]) for sn in snaps])
    u = mda.Universe.empty(n, n_residues=1, atom_resindex=np.zeros(n, dtype=int), trajectory=False)
    u.add_TopologyAttr("ids", np.arange(n) if "id" not in snaps[0] else np.asarray(snaps[0]["id"]))
    u.add_TopologyAttr("radii", diameter / 2.0)
    u.add_TopologyAttr("masses", grain_mass(diameter, s.density))
    u.add_TopologyAttr("types", ["grain"] * n)
    u.add_TopologyAttr("names", ["G"] * n)
    positions = np.stack([sn["position"] for sn in snaps]).astype(np.float32)
    velocities = np.stack([sn["velocity"] for sn in snaps]).astype(np.float32)
    # the step's force on each grain (gravity included), where the solver wrote it
    forces = np.stack([sn["force"] for sn in snaps]).astype(np.float32) if "force" in snaps[0] else None
    dimensions = np.tile(np.concatenate([edges, [90.0, 90.0, 90.0]]).astype(np.float32), (frames, 1))
    dt = float(np.median(np.diff(times))) if frames > 1 else 0.0
    # the snapshots are equally spaced (sample.snapshot_every): frame i at times[0] + i dt, the set's own time
    u.load_new(positions, format=MemoryReader, velocities=velocities, forces=forces, dimensions=dimensions, dt=dt,
               time_offset=float(times[0]))
    return u

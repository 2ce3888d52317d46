"""Readers for the files of build/bin/silo (layouts in docs/output-format.md).

A sample set is read lazily: `SampleSet.exit_chunks()` yields the exit-region grains of a block of
frames at a time, flattened to the valid rows, so that a 10 000-frame set never sits in memory whole.

Sets are H5MD 1.1 files. An element may be time-dependent (a group with step, time, value) or
time-independent (a plain dataset); the readers take either. Empty slots of `id/value` are those equal
to the dataset's HDF5 fill value (-1); sets written before the fill value was set carry HDF5's default
fill value 0 and mark empty slots -1, which is read the same.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Iterator

import h5py
import numpy as np


def _attr(value):
    """h5py returns numpy scalars and bytes; turn them into plain Python values."""
    if isinstance(value, bytes):
        return value.decode()
    if isinstance(value, np.ndarray):
        return [_attr(v) for v in value.tolist()]
    if isinstance(value, np.generic):
        return value.item()
    return value


def grain_mass(diameter, density):
    """Mass of a sphere of the given diameter(s): rho * pi * d^3 / 6."""
    return density * math.pi * np.asarray(diameter, dtype=float) ** 3 / 6.0


@dataclass
class ExitChunk:
    """Valid exit-region rows of a block of frames, flattened (one entry per grain and frame)."""

    frames: int            # number of frames in the block
    position: np.ndarray   # [G, 3]
    velocity: np.ndarray   # [G, 3]
    diameter: np.ndarray   # [G]
    frame: np.ndarray      # [G] frame index within the set


class SampleSet:
    """One sample set (H5MD), as written by `silo sample --frames-out`."""

    def __init__(self, path):
        self.path = str(path)
        with h5py.File(self.path, "r") as f:
            self.parameters = {k: _attr(v) for k, v in f["parameters"].attrs.items()}
            obs = f["observables"]
            self.observables = {name: np.asarray(obs[name]["value"]) for name in obs}
            self.times = np.asarray(obs["outflow_mass"]["time"], dtype=float)
            self.steps = np.asarray(obs["outflow_mass"]["step"], dtype=np.int64)
            om = obs["outflow_mass"].attrs
            self.start_step = int(om["start_step"])
            self.start_time = float(om["start_time"])
            self.start_outflow_mass = float(om["start_value"])
            self.frames = int(f["particles/exit/position/value"].shape[0])
            self.has_snapshots = "particles/all" in f
            self.has_obstacle = "particles/obstacle" in f

    # -- scalars -------------------------------------------------------------------------------
    @property
    def density(self) -> float:
        return float(self.parameters["density"])

    @property
    def end_time(self) -> float:
        return float(self.times[-1])

    @property
    def end_step(self) -> int:
        return int(self.steps[-1])

    def flow_rate(self) -> float:
        """Mass crossing y = 0 downward per unit time over the set (docs/output-format.md)."""
        mass = self.observables["outflow_mass"]
        return float((mass[-1] - self.start_outflow_mass) / (self.end_time - self.start_time))

    # -- exit-region grains --------------------------------------------------------------------
    def exit_chunks(self, chunk_frames: int = 2000) -> Iterator[ExitChunk]:
        with h5py.File(self.path, "r") as f:
            g = f["particles/exit"]
            pos, vel, dia = g["position/value"], g["velocity/value"], g["diameter/value"]
            ids = g["id/value"]
            absent = absent_id(ids)
            for start in range(0, self.frames, chunk_frames):
                stop = min(start + chunk_frames, self.frames)
                block = np.asarray(ids[start:stop])               # [F, C]
                valid = block != absent if absent is not None else block >= 0
                frame = np.broadcast_to(np.arange(start, stop)[:, None], valid.shape)[valid]
                yield ExitChunk(
                    frames=stop - start,
                    position=np.asarray(pos[start:stop])[valid],
                    velocity=np.asarray(vel[start:stop])[valid],
                    diameter=np.asarray(dia[start:stop])[valid],
                    frame=frame,
                )

    # -- box and metadata ----------------------------------------------------------------------
    def box(self, group: str = "exit") -> dict:
        """particles/<group>/box: dimension, boundary [D] and edges [D] (the first frame's if the
        edges are a time series)."""
        with h5py.File(self.path, "r") as f:
            b = f[f"particles/{group}/box"]
            edges = np.asarray(_read_value(b["edges"])) if "edges" in b else None
            if edges is not None and isinstance(b["edges"], h5py.Group):
                edges = edges[0]
            return {"dimension": int(b.attrs["dimension"]),
                    "boundary": [str(x) for x in _attr(b.attrs["boundary"])],
                    "edges": edges}

    def h5md_metadata(self) -> dict:
        """h5md/creator, h5md/author and the unit system (None if the file has no units module)."""
        with h5py.File(self.path, "r") as f:
            h = f["h5md"]
            units = h.get("modules/units")
            return {"version": _attr(h.attrs["version"]),
                    "creator": {k: _attr(v) for k, v in h["creator"].attrs.items()},
                    "author": {k: _attr(v) for k, v in h["author"].attrs.items()},
                    "unit_system": _attr(units.attrs["system"]) if units is not None else None}

    # -- full snapshots and obstacle -----------------------------------------------------------
    def snapshot_count(self) -> int:
        if not self.has_snapshots:
            return 0
        with h5py.File(self.path, "r") as f:
            return int(f["particles/all/position/value"].shape[0])

    def snapshot(self, index: int = -1) -> dict:
        """Every grain at full-snapshot `index`: position, velocity [N, 3], diameter [N], time, step."""
        if not self.has_snapshots:
            raise ValueError(f"{self.path} has no full snapshots (sample.snapshot_every = 0)")
        with h5py.File(self.path, "r") as f:
            g = f["particles/all"]
            n = g["position/value"].shape[0]
            i = index % n
            return {
                "position": np.asarray(g["position/value"][i]),
                "velocity": np.asarray(g["velocity/value"][i]),
                "diameter": np.asarray(_read_diameter(g["diameter"], i)),
                "time": float(g["position/time"][i]),
                "step": int(g["position/step"][i]),
            }

    def obstacle(self) -> dict | None:
        """The obstacle as the solver laid it, or None: its bumps (position [M, 3], diameter [M],
        particles/obstacle: the outline, never recomputed), their envelope (`outline`, obstacle_outline)
        and what the scene said (parameters/: shape, d_o, height, rotation, h_o; a set written before
        the shapes is a circle, unrotated)."""
        if not self.has_obstacle:
            return None
        with h5py.File(self.path, "r") as f:
            g = f["particles/obstacle"]
            position = np.asarray(_read_value(g["position"]), dtype=float).reshape(-1, 3)
            diameter = np.asarray(_read_value(g["diameter"]), dtype=float).reshape(-1)
        p = self.parameters
        return {
            "position": position,
            "diameter": diameter,
            "outline": obstacle_outline(position, diameter),
            "shape": str(p.get("obstacle_shape", "circle")) or "circle",
            "diameter_o": float(p.get("obstacle_diameter", math.nan)),
            "height": float(p.get("obstacle_height", math.nan)),
            "rotation": float(p.get("obstacle_rotation", 0.0)),
            "h_o": float(p.get("obstacle_h_o", math.nan)),
        }


def obstacle_outline(position, diameter, points_per_bump: int = 32) -> np.ndarray:
    """The bumps' outer envelope in the x-y plane: the convex hull of their discs, [K, 2], counter-
    clockwise (the shapes are convex). Its extents are the obstacle's as the grains see it: the
    lowest point is h_o (lowest_point reference), the width across x is d_o for an unrotated shape."""
    from scipy.spatial import ConvexHull

    xy = np.unique(np.round(np.asarray(position, dtype=float)[:, :2], 12), axis=0)
    r = 0.5 * float(np.max(diameter))   # one bump diameter (obstacle.bump_diameter)
    a = 2.0 * math.pi * np.arange(points_per_bump) / points_per_bump   # includes 0, pi/2, pi, 3pi/2: exact extents
    ring = np.column_stack([np.cos(a), np.sin(a)])
    rim = (xy[:, None, :] + r * ring[None, :, :]).reshape(-1, 2)
    if len(rim) < 3:
        return rim
    return rim[ConvexHull(rim).vertices]


def outside_distance(outline, point) -> float:
    """How far the point (x, y) lies outside a convex outline (obstacle_outline: counter-clockwise): the
    largest distance beyond the lines of its edges; negative inside. Never more than the distance to the
    outline, so `outside_distance(...) > c` keeps a point at least c from it."""
    p = np.asarray(outline, dtype=float)
    edge = np.roll(p, -1, axis=0) - p
    normal = np.column_stack([edge[:, 1], -edge[:, 0]]) / np.linalg.norm(edge, axis=1)[:, None]   # outward
    return float(np.max(((np.asarray(point, dtype=float) - p) * normal).sum(axis=1)))


def absent_id(ids) -> int | None:
    """The id that marks an empty slot of an `id/value` dataset: its HDF5 fill value when the writer
    set one (H5MD 1.1), else None (older sets: empty slots are the negative ids, -1)."""
    plist = ids.id.get_create_plist()
    if plist.fill_value_defined() != h5py.h5d.FILL_VALUE_USER_DEFINED:
        return None
    return int(ids.fillvalue)


def unit_of(dataset) -> str | None:
    """The H5MD units module's `unit` attribute of a dataset, or None."""
    u = dataset.attrs.get("unit")
    return None if u is None else _attr(u)


def _read_value(node):
    """A fixed H5MD element may be a plain dataset or a group with a `value` dataset."""
    return node["value"][()] if isinstance(node, h5py.Group) else node[()]


def _read_diameter(node, index):
    """particles/all/diameter is time-independent ([N]); accept a time series ([S, N]) too."""
    value = _read_value(node)
    return value[index] if value.ndim == 2 else value


def read_state_info(path) -> dict:
    """Root attributes and grain count of a state file (docs/output-format.md)."""
    with h5py.File(path, "r") as f:
        info = {k: _attr(v) for k, v in f.attrs.items()}
        info["grains"] = int(f["grains/id"].shape[0])
        info["outflow_mass"] = float(f["counters"].attrs["outflow_mass"])
    return info

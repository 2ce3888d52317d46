"""Readers for the files of build/bin/silo (layouts in docs/output-format.md).

A sample set is read lazily: `SampleSet.exit_chunks()` yields the exit-region grains of a block of
frames at a time, flattened to the valid rows, so that a 10 000-frame set never sits in memory whole.

Sets are H5MD 1.1 files. An element may be time-dependent (a group with step, time, value) or
time-independent (a plain dataset); the readers take either. Empty slots of `id/value` are those equal
to the dataset's HDF5 fill value (-1); sets written before the fill value was set carry HDF5's default
fill value 0 and mark empty slots -1, which is read the same.

Every read is checked (docs/reliability.md, "Sample sets"): a file that is not HDF5 or is truncated,
a missing dataset, lengths or steps that disagree, or a value that is not finite where the solver
writes finite values (a slot that holds a grain, the outflow counter, the parameters the analysis
uses, snapshots, the obstacle) raises SampleSetError, one line naming the file, the dataset and the
first bad row. Every consumer (coarse graining, steadiness, VTU export, Fig. 1, the accuracy cost,
the report) reads sets through SampleSet and so gains the same checks. An empty slot (id = fill
value) is no grain, and its NaN is expected.
"""
from __future__ import annotations

import math
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Iterator

import h5py
import numpy as np


class SampleSetError(ValueError):
    """A sample set that is not as the solver writes it; str() is the one line to print (the file,
    the dataset, and for a bad value its first bad row)."""


# The parameters the analysis computes with (coarse graining, flow rate, support check): finite, and
# those that are sizes positive. Other parameters (obstacle_h_o, ...) are NaN by design where unused.
FINITE_PARAMETERS = ("width", "thickness", "aperture", "density", "exit_y", "top_y", "dt", "exit_margin",
                     "exit_half_height")
POSITIVE_PARAMETERS = ("width", "thickness", "aperture", "density", "dt", "exit_half_height")
EXIT = "particles/exit"
EXIT_ELEMENTS = ("position", "velocity", "diameter", "id")
# what full snapshots carry besides position and velocity, where the solver wrote it
SNAPSHOT_EXTRAS = ("angular_velocity", "force", "contact_count")
# observables on the full snapshots' steps (a snapshot every k-th frame), not on every frame's
SNAPSHOT_OBSERVABLES = ("contact_normal_force",)


@contextmanager
def open_set(path):
    """The file opened read-only; not HDF5, truncated or unreadable as SampleSetError naming it. Inside,
    an h5py OSError (a block past a truncated end) becomes one too; KeyErrors are the caller's."""
    try:
        f = h5py.File(path, "r")
    except FileNotFoundError:
        raise SampleSetError(f"{path}: no such sample set") from None
    except OSError as e:
        raise SampleSetError(f"{path}: not a readable HDF5 file (truncated, or not a sample set): "
                             f"{_h5_reason(e)}") from None
    try:
        with f:
            yield f
    except OSError as e:
        raise SampleSetError(f"{path}: cannot be read (truncated or damaged): {_h5_reason(e)}") from None


def _h5_reason(e: OSError) -> str:
    """h5py's message in one line, e.g. 'Unable to open file (file signature not found)'."""
    return " ".join(str(e).split()) or type(e).__name__


def _node(f, name, path):
    """f[name], a missing one refused by name."""
    try:
        return f[name]
    except KeyError:
        raise SampleSetError(f"{path}: {name}: missing (not a sample set as the solver writes it)") from None


def _read(f, name, path):
    """The whole dataset `name`, a read error naming it."""
    node = _node(f, name, path)
    if not isinstance(node, h5py.Dataset):
        raise SampleSetError(f"{path}: {name}: expected a dataset, found a group")
    try:
        return node[()]
    except OSError as e:
        raise SampleSetError(f"{path}: {name}: cannot be read (truncated or damaged): {_h5_reason(e)}") from None


def first_bad(ok) -> tuple:
    """Index (row, slot, ...) of the first False of a boolean array in row-major order."""
    return tuple(int(i) for i in np.unravel_index(int(np.argmin(ok)), np.shape(ok)))


def check_finite(values, path, name, what="finite values", positive=False):
    """Every value finite (and > 0 with positive); otherwise SampleSetError naming the first bad row."""
    v = np.asarray(values, dtype=float)
    ok = np.isfinite(v) & (v > 0) if positive else np.isfinite(v)
    if v.ndim > 1:
        ok = ok.reshape(v.shape[0], -1).all(axis=1)
    if not ok.all():
        row = first_bad(ok)[0] if v.ndim else 0
        bad = v[row] if v.ndim else v
        raise SampleSetError(f"{path}: {name}: row {row} is {_shown(bad)}, expected {what}")


def _shown(value) -> str:
    a = np.asarray(value, dtype=float)
    return repr(float(a)) if a.ndim == 0 else "[" + ", ".join(repr(float(x)) for x in a.ravel()) + "]"


def check_series(f, name, path, frames=None, steps=None):
    """A time-dependent element: step, time and value of one length (`frames` where given), steps
    strictly increasing (equal to `steps` where given: the same frames), times finite and increasing."""
    step = np.asarray(_read(f, f"{name}/step", path), dtype=np.int64).reshape(-1)
    time = np.asarray(_read(f, f"{name}/time", path), dtype=float).reshape(-1)
    rows = _node(f, f"{name}/value", path).shape[0] if _node(f, f"{name}/value", path).shape else 0
    n = len(step) if frames is None else frames
    for part, length in (("step", len(step)), ("time", len(time)), ("value", rows)):
        if length != n:
            raise SampleSetError(f"{path}: {name}/{part}: {length} rows, expected {n} (one per frame)")
    if steps is not None and not np.array_equal(step, steps):
        row = first_bad(step == steps)[0]
        raise SampleSetError(f"{path}: {name}/step: row {row} is step {step[row]}, but the frame's step is "
                             f"{steps[row]} (observables/outflow_mass/step)")
    if n > 1 and not np.all(np.diff(step) > 0):
        row = first_bad(np.diff(step) > 0)[0] + 1
        raise SampleSetError(f"{path}: {name}/step: row {row} is step {step[row]}, not after row {row - 1}'s "
                             f"{step[row - 1]} (steps must increase)")
    check_finite(time, path, f"{name}/time", "a finite time")
    if n > 1 and not np.all(np.diff(time) > 0):
        row = first_bad(np.diff(time) > 0)[0] + 1
        raise SampleSetError(f"{path}: {name}/time: row {row} is t = {time[row]!r}, not after row {row - 1}'s "
                             f"{time[row - 1]!r} (times must increase)")
    return step, time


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
        with open_set(self.path) as f:
            self._read_header(f)

    def _read_header(self, f):
        """Parameters, observables and the exit group's shapes, checked (module docstring); the
        exit-region values themselves are checked chunk by chunk as exit_chunks reads them."""
        path = self.path
        self.parameters = {k: _attr(v) for k, v in _node(f, "parameters", path).attrs.items()}
        for key in FINITE_PARAMETERS:
            if key not in self.parameters:
                raise SampleSetError(f"{path}: parameters/{key}: missing (an attribute the analysis needs)")
            try:
                value = float(self.parameters[key])
            except (TypeError, ValueError):
                raise SampleSetError(f"{path}: parameters/{key}: {self.parameters[key]!r}, expected a number") from None
            positive = key in POSITIVE_PARAMETERS
            if not math.isfinite(value) or (positive and not value > 0):
                raise SampleSetError(f"{path}: parameters/{key}: {value!r}, expected a finite"
                                     f"{' positive' if positive else ''} number")
        obs = _node(f, "observables", path)
        om = _node(f, "observables/outflow_mass", path)
        self.steps, self.times = check_series(f, "observables/outflow_mass", path)
        self.frames = len(self.steps)
        if self.frames == 0:
            raise SampleSetError(f"{path}: observables/outflow_mass: no frames")
        self.observables = {}
        for name in obs:
            if name in SNAPSHOT_OBSERVABLES:     # on the full snapshots' steps: contact_network() reads it
                continue
            if name != "outflow_mass":
                check_series(f, f"observables/{name}", path, self.frames, self.steps)
            self.observables[name] = np.asarray(_read(f, f"observables/{name}/value", path))
        check_finite(self.observables["outflow_mass"], path, "observables/outflow_mass/value", "a finite mass")
        for key in ("start_step", "start_time", "start_value"):
            if key not in om.attrs:
                raise SampleSetError(f"{path}: observables/outflow_mass: attribute {key} missing")
        self.start_step = int(om.attrs["start_step"])
        self.start_time = float(om.attrs["start_time"])
        self.start_outflow_mass = float(om.attrs["start_value"])
        for key, value in (("start_time", self.start_time), ("start_value", self.start_outflow_mass)):
            if not math.isfinite(value):
                raise SampleSetError(f"{path}: observables/outflow_mass: attribute {key} is {value!r}, expected finite")
        if not (self.steps[0] > self.start_step and self.times[0] > self.start_time):
            raise SampleSetError(f"{path}: observables/outflow_mass/step: row 0 is step {self.steps[0]} at "
                                 f"t = {self.times[0]!r}, not after the set's start (step {self.start_step}, "
                                 f"t = {self.start_time!r})")
        # the exit group: each element one row per frame, at the frames' steps, of matching slots
        slots = None
        for name in EXIT_ELEMENTS:
            element = f"{EXIT}/{name}"
            check_series(f, element, path, self.frames, self.steps)
            shape = _node(f, f"{element}/value", path).shape
            want = (3,) if name in ("position", "velocity") else ()
            slots = shape[1] if slots is None and len(shape) > 1 else slots
            if len(shape) != 2 + len(want) or shape[1] != slots or tuple(shape[2:]) != want:
                raise SampleSetError(f"{path}: {element}/value: shape {shape}, expected "
                                     f"{(self.frames, slots, *want)} (frames, slots{', 3' if want else ''})")
        self.slots = slots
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
        """The valid rows of each block of frames, checked on the block already read: every slot that
        holds a grain has a finite position and velocity and a finite positive diameter and an id >= 0,
        and each frame holds observables/exit_count grains."""
        counts = self.observables.get("exit_count")
        with open_set(self.path) as f:
            g = f[EXIT]
            pos, vel, dia = g["position/value"], g["velocity/value"], g["diameter/value"]
            ids = g["id/value"]
            absent = absent_id(ids)
            for start in range(0, self.frames, chunk_frames):
                stop = min(start + chunk_frames, self.frames)
                block = np.asarray(ids[start:stop])               # [F, C]
                valid = block != absent if absent is not None else block >= 0
                if counts is not None:
                    self._check_counts(valid, counts[start:stop], start)
                self._check_ids(valid, block, start)
                chunk = ExitChunk(
                    frames=stop - start,
                    position=np.asarray(pos[start:stop])[valid],
                    velocity=np.asarray(vel[start:stop])[valid],
                    diameter=np.asarray(dia[start:stop])[valid],
                    frame=np.broadcast_to(np.arange(start, stop)[:, None], valid.shape)[valid],
                )
                self._check_chunk(chunk, valid, block, start)
                yield chunk

    def _check_chunk(self, ch: ExitChunk, valid, ids, start):
        """The grains' rows finite (vectorised on the rows already read; located only on failure)."""
        for name, values, positive in (("position", ch.position, False), ("velocity", ch.velocity, False),
                                       ("diameter", ch.diameter, True)):
            ok = np.isfinite(values) if not positive else np.isfinite(values) & (values > 0)
            if ok.all():
                continue
            ok = ok.reshape(len(values), -1).all(axis=1)
            i = first_bad(ok)[0]
            frame_in_block, slot = (int(x[i]) for x in np.nonzero(valid))
            raise SampleSetError(
                f"{self.path}: {EXIT}/{name}/value: row {start + frame_in_block} (step "
                f"{self.steps[start + frame_in_block]}), slot {slot} (grain {int(ids[frame_in_block, slot])}) is "
                f"{_shown(values[i])}, expected {'a finite positive diameter' if positive else 'finite values'} "
                "in every slot that holds a grain")

    def _check_ids(self, valid, ids, start):
        """Each slot that holds a grain names one: an id >= 0 (not the solver's fill value -1 where the
        file sets none, nor another negative one)."""
        held = ids[valid]
        if held.size and held.min() < 0:
            f, c = (int(x[int(np.argmax(held < 0))]) for x in np.nonzero(valid))
            raise SampleSetError(f"{self.path}: {EXIT}/id/value: row {start + f}, slot {c} is {int(ids[f, c])}, "
                                 "expected a grain id >= 0 or the fill value")

    def _check_counts(self, valid, counts, start):
        held = valid.sum(axis=1)
        if not np.array_equal(held, counts):
            row = first_bad(held == counts)[0]
            raise SampleSetError(f"{self.path}: {EXIT}/id/value: row {start + row} holds {held[row]} grains, but "
                                 f"observables/exit_count says {counts[row]}")

    # -- box and metadata ----------------------------------------------------------------------
    def box(self, group: str = "exit") -> dict:
        """particles/<group>/box: dimension, boundary [D] and edges [D] (the first frame's if the
        edges are a time series)."""
        with open_set(self.path) as f:
            b = _node(f, f"particles/{group}/box", self.path)
            edges = np.asarray(_read_value(b["edges"])) if "edges" in b else None
            if edges is not None and isinstance(b["edges"], h5py.Group):
                edges = edges[0]
            return {"dimension": int(b.attrs["dimension"]),
                    "boundary": [str(x) for x in _attr(b.attrs["boundary"])],
                    "edges": edges}

    def h5md_metadata(self) -> dict:
        """h5md/creator, h5md/author and the unit system (None if the file has no units module)."""
        with open_set(self.path) as f:
            h = _node(f, "h5md", self.path)
            units = h.get("modules/units")
            return {"version": _attr(h.attrs["version"]),
                    "creator": {k: _attr(v) for k, v in h["creator"].attrs.items()},
                    "author": {k: _attr(v) for k, v in h["author"].attrs.items()},
                    "unit_system": _attr(units.attrs["system"]) if units is not None else None}

    # -- full snapshots and obstacle -----------------------------------------------------------
    def snapshot_count(self) -> int:
        if not self.has_snapshots:
            return 0
        with open_set(self.path) as f:
            return int(_node(f, "particles/all/position/value", self.path).shape[0])

    def snapshot(self, index: int = -1) -> dict:
        """Every grain at full-snapshot `index`: position, velocity [N, 3], diameter [N], time, step;
        and, where the solver wrote them (older sets lack them), angular_velocity and force [N, 3] (the step's last force, gravity included) and contact_count
        [N] (grains, bumps and surfaces touched). Checked: the snapshots' steps increasing, every value
        finite, diameters positive, the extra elements on the position's steps."""
        if not self.has_snapshots:
            raise ValueError(f"{self.path} has no full snapshots (sample.snapshot_every = 0)")
        path = self.path
        with open_set(path) as f:
            g = f["particles/all"]
            step, time = check_series(f, "particles/all/position", path)
            check_series(f, "particles/all/velocity", path, len(step), step)
            n = len(step)
            if n == 0:
                raise SampleSetError(f"{path}: particles/all/position: no snapshots")
            i = index % n
            try:
                snap = {
                    "position": np.asarray(g["position/value"][i]),
                    "velocity": np.asarray(g["velocity/value"][i]),
                    "diameter": np.asarray(_read_diameter(_node(f, "particles/all/diameter", path), i)),
                    "time": float(time[i]),
                    "step": int(step[i]),
                }
            except OSError as e:
                raise SampleSetError(f"{path}: particles/all: snapshot {i} cannot be read: {_h5_reason(e)}") from None
            for name in SNAPSHOT_EXTRAS:
                if f"particles/all/{name}" in f:
                    check_series(f, f"particles/all/{name}", path, len(step), step)
                    try:
                        snap[name] = np.asarray(g[f"{name}/value"][i])
                    except OSError as e:
                        raise SampleSetError(f"{path}: particles/all/{name}: snapshot {i} cannot be read: "
                                             f"{_h5_reason(e)}") from None
        grains = len(snap["position"])
        for name in ("position", "velocity", "diameter", *(x for x in SNAPSHOT_EXTRAS if x in snap)):
            if len(snap[name]) != grains:
                raise SampleSetError(f"{path}: particles/all/{name}: {len(snap[name])} grains in snapshot {i}, "
                                     f"expected {grains} (particles/all/position)")
        where = f" (snapshot {i}, rows are grains)"
        check_finite(snap["position"], path, f"particles/all/position/value{where}")
        check_finite(snap["velocity"], path, f"particles/all/velocity/value{where}")
        check_finite(snap["diameter"], path, f"particles/all/diameter{where}", "a finite positive diameter",
                     positive=True)
        for name in ("angular_velocity", "force"):
            if name in snap:
                check_finite(snap[name], path, f"particles/all/{name}/value{where}")
        if "contact_count" in snap and (snap["contact_count"] < 0).any():
            raise SampleSetError(f"{path}: particles/all/contact_count/value{where}: a negative count")
        return snap

    def contact_network(self, index: int = -1) -> dict | None:
        """The grain-grain contacts at full-snapshot `index`, or None where the file has none
        (connectivity/contacts, observables/contact_normal_force; docs/output-format.md): `pairs` [M, 2]
        of grain ids (lower first), `normal_force` [M] (the pair force's normal part, > 0 pushing
        apart: a linear dashpot can pull while a contact opens), time and step."""
        path = self.path
        with open_set(path) as f:
            if "connectivity/contacts" not in f:
                return None
            step, time = check_series(f, "connectivity/contacts", path)
            snap_step, _ = check_series(f, "particles/all/position", path)
            if not np.array_equal(step, snap_step):
                raise SampleSetError(f"{path}: connectivity/contacts/step: not the snapshots' steps "
                                     "(particles/all/position/step)")
            check_series(f, "observables/contact_normal_force", path, len(step), step)
            i = index % len(step)
            pairs = np.asarray(f["connectivity/contacts/value"][i])
            force = np.asarray(f["observables/contact_normal_force/value"][i])
        used = pairs[:, 0] >= 0
        where = f" (snapshot {i})"
        if len(force) != len(pairs) or not np.array_equal(used, pairs[:, 1] >= 0) or \
                not np.array_equal(used, np.isfinite(force)):
            raise SampleSetError(f"{path}: connectivity/contacts/value{where}: its rows and "
                                 "observables/contact_normal_force's do not mark the same contacts")
        return {"pairs": pairs[used], "normal_force": force[used], "time": float(time[i]), "step": int(step[i])}

    def obstacle(self) -> dict | None:
        """The obstacle as the solver laid it, or None: its bumps (position [M, 3], diameter [M],
        particles/obstacle: the outline, never recomputed), their envelope (`outline`, obstacle_outline)
        and what the scene said (parameters/: shape, d_o, height, rotation, h_o; a set written before
        the shapes is a circle, unrotated)."""
        if not self.has_obstacle:
            return None
        with open_set(self.path) as f:
            g = f["particles/obstacle"]
            position = np.asarray(_read_value(_node(g, "position", self.path)), dtype=float).reshape(-1, 3)
            diameter = np.asarray(_read_value(_node(g, "diameter", self.path)), dtype=float).reshape(-1)
        check_finite(position, self.path, "particles/obstacle/position")
        check_finite(diameter, self.path, "particles/obstacle/diameter", "a finite positive diameter", positive=True)
        if len(position) != len(diameter):
            raise SampleSetError(f"{self.path}: particles/obstacle/diameter: {len(diameter)} bumps, but "
                                 f"particles/obstacle/position has {len(position)}")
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

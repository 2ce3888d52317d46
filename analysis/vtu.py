"""Export of full snapshots to VTU (one file per frame) with a ParaView .pvd collection.

meshio's XDMF time-series writer stores the points once and so freezes moving grains; one VTU per frame
with its own points, tied together by a .pvd file, keeps them moving. Grains are vertex cells with
point data (velocity, speed, diameter, radius, id, and where the set has them angular_velocity, spin,
force, force_magnitude and contact_count), to be drawn with ParaView's Point Gaussian representation
(scale by `radius`). The .pvd gives each time step up to four parts: the grains (part 0), the
obstacle's bumps (part 1, obstacle.vtu, where the set has an obstacle), the silo's surfaces (part 2,
silo.vtu: the side walls, the base either side of the aperture, the front and rear walls, as quads with
cell data `surface` = SILO_SURFACES' index) and, when asked for, the contact network (part 3,
contacts_<i>.vtu: a line from centre to centre per grain-grain contact, cell data normal_force and the
two grains' ids), so that ParaView shows them as one multiblock.
"""
from __future__ import annotations

from pathlib import Path
from xml.sax.saxutils import quoteattr

import meshio
import numpy as np

from .h5md import SampleSet, SampleSetError


def _points_mesh(position, point_data) -> meshio.Mesh:
    n = len(position)
    return meshio.Mesh(np.asarray(position, dtype=float), [("vertex", np.arange(n).reshape(-1, 1))],
                       point_data=point_data)


# the silo's surfaces in silo.vtu, by their index in its cell data `surface`
SILO_SURFACES = ("left", "right", "base", "front", "rear")


def silo_mesh(parameters) -> meshio.Mesh:
    """The silo's surfaces as quads, from a set's parameters: the side walls x = -+W/2 and the base y = 0
    either side of the aperture |x| < D/2, from z = 0 to the thickness t, up to top_y; the front and rear
    walls z = 0 and z = t across the width."""
    W, D, t = float(parameters["width"]), float(parameters["aperture"]), float(parameters["thickness"])
    top = float(parameters["top_y"])
    x0, x1, a = -W / 2, W / 2, D / 2
    quads = {"left": [(x0, 0, 0), (x0, top, 0), (x0, top, t), (x0, 0, t)],
             "right": [(x1, 0, 0), (x1, top, 0), (x1, top, t), (x1, 0, t)],
             "base": [[(x0, 0, 0), (-a, 0, 0), (-a, 0, t), (x0, 0, t)], [(a, 0, 0), (x1, 0, 0), (x1, 0, t), (a, 0, t)]],
             "front": [(x0, 0, 0), (x1, 0, 0), (x1, top, 0), (x0, top, 0)],
             "rear": [(x0, 0, t), (x1, 0, t), (x1, top, t), (x0, top, t)]}
    points, cells, surface = [], [], []
    for index, name in enumerate(SILO_SURFACES):
        for quad in (quads[name] if name == "base" else [quads[name]]):
            cells.append(list(range(len(points), len(points) + 4)))
            points += quad
            surface.append(index)
    return meshio.Mesh(np.asarray(points, dtype=float), [("quad", np.asarray(cells))],
                       cell_data={"surface": [np.asarray(surface, dtype=np.int64)]})


def network_mesh(snap, network, box_height) -> meshio.Mesh:
    """The contact network of one snapshot as lines between the grains' centres (points in id order). A
    contact across the recirculation's periodic seam runs to the partner's image nearest the lower-id
    grain (one extra point), not across the whole box."""
    points = [np.asarray(snap["position"], dtype=float)]
    pairs = np.asarray(network["pairs"], dtype=np.int64).reshape(-1, 2)
    lo, hi = pairs[:, 0], pairs[:, 1].copy()
    dy = points[0][lo, 1] - points[0][hi, 1]
    shift = np.rint(dy / box_height)
    seam = np.flatnonzero(shift != 0)
    if len(seam):
        image = points[0][hi[seam]].copy()
        image[:, 1] += shift[seam] * box_height
        hi[seam] = len(points[0]) + np.arange(len(seam))
        points.append(image)
    return meshio.Mesh(np.vstack(points), [("line", np.column_stack([lo, hi]))],
                       cell_data={"normal_force": [np.asarray(network["normal_force"], dtype=float)],
                                  "id_lower": [pairs[:, 0]], "id_higher": [pairs[:, 1]]})


def write_pvd(path, entries) -> None:
    """entries: (time, file name relative to the .pvd[, part]); part 0 unless given."""
    lines = ['<?xml version="1.0"?>',
             '<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">', "  <Collection>"]
    lines += [f'    <DataSet timestep="{e[0]:.9g}" group="" part="{e[2] if len(e) > 2 else 0}" file={quoteattr(e[1])}/>'
              for e in entries]
    lines += ["  </Collection>", "</VTKFile>", ""]
    Path(path).write_text("\n".join(lines))


def grain_data(snap) -> dict:
    """The point data of a snapshot's grains (module docstring), from what the set holds."""
    v = snap["velocity"]
    data = {"velocity": v, "speed": np.linalg.norm(v, axis=1), "diameter": snap["diameter"],
            "radius": 0.5 * np.asarray(snap["diameter"], dtype=float), "id": np.arange(len(v), dtype=np.int64)}
    if "angular_velocity" in snap:
        data["angular_velocity"] = snap["angular_velocity"]
        data["spin"] = np.linalg.norm(snap["angular_velocity"], axis=1)
    if "force" in snap:
        data["force"] = snap["force"]
        data["force_magnitude"] = np.linalg.norm(snap["force"], axis=1)
    if "contact_count" in snap:
        data["contact_count"] = np.asarray(snap["contact_count"], dtype=np.int64)
    return data


def export_set(frames_path, out_dir, contact_network: bool = False) -> list[Path]:
    """Write frame_<i>.vtu for each full snapshot, obstacle.vtu if any, silo.vtu, with contact_network
    contacts_<i>.vtu, and run.pvd. Returns the files."""
    s = SampleSet(frames_path)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written, entries, times = [], [], []
    box_height = float(s.parameters["top_y"]) - float(s.parameters["exit_y"])
    for i in range(s.snapshot_count()):
        snap = s.snapshot(i)
        name = f"frame_{i:04d}.vtu"
        _points_mesh(snap["position"], grain_data(snap)).write(out / name)
        entries.append((snap["time"], name))
        times.append(snap["time"])
        written.append(out / name)
        if contact_network:
            network = s.contact_network(i)
            if network is None:
                raise SampleSetError(f"{frames_path}: no contact network (connectivity/contacts) to export; "
                                     "it is written by silo sample's full snapshots")
            name = f"contacts_{i:04d}.vtu"
            network_mesh(snap, network, box_height).write(out / name)
            entries.append((snap["time"], name, 3))
            written.append(out / name)
    if not entries:
        raise ValueError(f"{frames_path} has no full snapshots to export")
    obstacle = s.obstacle()
    if obstacle is not None:
        _points_mesh(obstacle["position"], {"diameter": obstacle["diameter"],
                                            "radius": 0.5 * np.asarray(obstacle["diameter"], dtype=float)}
                     ).write(out / "obstacle.vtu")
        written.append(out / "obstacle.vtu")
        entries += [(t, "obstacle.vtu", 1) for t in times]
    silo_mesh(s.parameters).write(out / "silo.vtu")
    written.append(out / "silo.vtu")
    entries += [(t, "silo.vtu", 2) for t in times]
    write_pvd(out / "run.pvd", sorted(entries, key=lambda e: (e[0], e[2] if len(e) > 2 else 0)))
    written.append(out / "run.pvd")
    return written

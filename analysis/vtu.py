"""Export of full snapshots to VTU (one file per frame) with a ParaView .pvd collection.

meshio's XDMF time-series writer stores the points once and so freezes moving grains; one VTU per frame
with its own points, tied together by a .pvd file, keeps them moving. Grains are vertex cells with
point data (velocity, speed, diameter, radius, id), to be drawn with ParaView's Point Gaussian
representation (scale by `radius`). The .pvd gives each time step three parts: the grains (part 0), the
obstacle's bumps (part 1, obstacle.vtu, where the set has an obstacle) and the silo's surfaces (part 2,
silo.vtu: the side walls, the base either side of the aperture, the front and rear walls, as quads with
cell data `surface` = SILO_SURFACES' index), so that ParaView shows them as one multiblock.
"""
from __future__ import annotations

from pathlib import Path
from xml.sax.saxutils import quoteattr

import meshio
import numpy as np

from .h5md import SampleSet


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


def write_pvd(path, entries) -> None:
    """entries: (time, file name relative to the .pvd[, part]); part 0 unless given."""
    lines = ['<?xml version="1.0"?>',
             '<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">', "  <Collection>"]
    lines += [f'    <DataSet timestep="{e[0]:.9g}" group="" part="{e[2] if len(e) > 2 else 0}" file={quoteattr(e[1])}/>'
              for e in entries]
    lines += ["  </Collection>", "</VTKFile>", ""]
    Path(path).write_text("\n".join(lines))


def export_set(frames_path, out_dir) -> list[Path]:
    """Write frame_<i>.vtu for each full snapshot, obstacle.vtu if any, and run.pvd. Returns the files."""
    s = SampleSet(frames_path)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written, entries = [], []
    for i in range(s.snapshot_count()):
        snap = s.snapshot(i)
        v = snap["velocity"]
        name = f"frame_{i:04d}.vtu"
        _points_mesh(snap["position"], {
            "velocity": v,
            "speed": np.linalg.norm(v, axis=1),
            "diameter": snap["diameter"],
            "radius": 0.5 * np.asarray(snap["diameter"], dtype=float),
            "id": np.arange(len(v), dtype=np.int64),
        }).write(out / name)
        entries.append((snap["time"], name))
        written.append(out / name)
    if not entries:
        raise ValueError(f"{frames_path} has no full snapshots to export")
    times = [t for t, _ in entries]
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

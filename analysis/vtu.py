"""Export of full snapshots to VTU (one file per frame) with a ParaView .pvd collection.

meshio's XDMF time-series writer stores the points once and so freezes moving grains; one VTU per frame
with its own points, tied together by a .pvd file, keeps them moving. Grains are vertex cells with
point data (velocity, speed, diameter, id), to be drawn with ParaView's Point Gaussian representation.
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


def write_pvd(path, entries) -> None:
    """entries: (time, file name relative to the .pvd)."""
    lines = ['<?xml version="1.0"?>',
             '<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">', "  <Collection>"]
    lines += [f'    <DataSet timestep="{t:.9g}" group="" part="0" file={quoteattr(f)}/>' for t, f in entries]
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
            "id": np.arange(len(v), dtype=np.int64),
        }).write(out / name)
        entries.append((snap["time"], name))
        written.append(out / name)
    if not entries:
        raise ValueError(f"{frames_path} has no full snapshots to export")
    obstacle = s.obstacle()
    if obstacle is not None:
        _points_mesh(obstacle["position"], {"diameter": obstacle["diameter"]}).write(out / "obstacle.vtu")
        written.append(out / "obstacle.vtu")
    write_pvd(out / "run.pvd", entries)
    written.append(out / "run.pvd")
    return written

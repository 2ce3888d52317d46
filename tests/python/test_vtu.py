"""VTU + PVD export of full snapshots, read back with meshio."""
import xml.etree.ElementTree as ET

import meshio
import numpy as np

from analysis.vtu import export_set
from synth import write_set


def test_snapshots_export_to_one_vtu_per_frame_and_a_pvd(tmp_path):
    n, s = 50, 3
    rng = np.random.default_rng(0)
    pos = rng.uniform(0, 10, (s, n, 3))
    vel = rng.normal(size=(s, n, 3))
    dia = rng.uniform(0.9, 1.1, n)
    frames = [(pos[0, :5], vel[0, :5], dia[:5])] * s
    obstacle = (rng.uniform(0, 1, (20, 3)), np.full(20, 0.3))
    write_set(tmp_path / "snap.h5", frames, [1, 2, 3], [0.1, 0.2, 0.3], [0, 0, 0],
              snapshots=(pos, vel, dia, [1, 2, 3], [0.1, 0.2, 0.3]), obstacle=obstacle)
    export_set(tmp_path / "snap.h5", tmp_path / "vtu")
    entries = ET.parse(tmp_path / "vtu" / "run.pvd").getroot().findall(".//DataSet")
    assert [float(e.get("timestep")) for e in entries] == [0.1, 0.2, 0.3]
    for i, e in enumerate(entries):
        m = meshio.read(tmp_path / "vtu" / e.get("file"))
        np.testing.assert_allclose(m.points, pos[i])                  # the grains move frame to frame
        np.testing.assert_allclose(m.point_data["speed"], np.linalg.norm(vel[i], axis=1))
    assert len(meshio.read(tmp_path / "vtu" / "obstacle.vtu").points) == 20

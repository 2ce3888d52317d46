"""VTU + PVD export of full snapshots, read back with meshio."""
import xml.etree.ElementTree as ET

import meshio
import numpy as np

from analysis.h5md import SampleSet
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
    every = ET.parse(tmp_path / "vtu" / "run.pvd").getroot().findall(".//DataSet")
    entries = [e for e in every if e.get("part") == "0"]
    assert [float(e.get("timestep")) for e in entries] == [0.1, 0.2, 0.3]
    for i, e in enumerate(entries):
        m = meshio.read(tmp_path / "vtu" / e.get("file"))
        np.testing.assert_allclose(m.points, pos[i])                  # the grains move frame to frame
        np.testing.assert_allclose(m.point_data["speed"], np.linalg.norm(vel[i], axis=1))
        np.testing.assert_allclose(m.point_data["radius"], dia / 2)
    # the obstacle (part 1) and the silo (part 2) at every time step of the same series
    for part, name in (("1", "obstacle.vtu"), ("2", "silo.vtu")):
        assert [(float(e.get("timestep")), e.get("file")) for e in every if e.get("part") == part] == \
            [(0.1, name), (0.2, name), (0.3, name)]
    assert len(meshio.read(tmp_path / "vtu" / "obstacle.vtu").points) == 20


def test_the_silo_surfaces_leave_the_aperture_open(tmp_path):
    """silo.vtu: the side walls at x = -+W/2, the base at y = 0 on either side of |x| < D/2 (nothing of it
    inside the aperture), the front and rear walls at z = 0 and t, each quad tagged with its surface."""
    from analysis.vtu import SILO_SURFACES, silo_mesh
    from synth import PARAMS

    m = silo_mesh(PARAMS)
    quads = m.cells_dict["quad"]
    surface = m.cell_data["surface"][0]
    assert [SILO_SURFACES[i] for i in surface] == ["left", "right", "base", "base", "front", "rear"]
    W, D, t = PARAMS["width"], PARAMS["aperture"], PARAMS["thickness"]
    for q, s in zip(quads, surface):
        pts = m.points[q]
        name = SILO_SURFACES[s]
        if name in ("left", "right"):
            assert np.all(pts[:, 0] == (-W / 2 if name == "left" else W / 2))
        elif name == "base":
            assert np.all(pts[:, 1] == 0) and (np.all(pts[:, 0] <= -D / 2) or np.all(pts[:, 0] >= D / 2))
        else:
            assert np.all(pts[:, 2] == (0 if name == "front" else t))
    base = m.points[quads[surface == SILO_SURFACES.index("base")]].reshape(-1, 3)
    assert sorted(set(base[:, 0])) == [-W / 2, -D / 2, D / 2, W / 2]


def test_obstacle_outline_is_the_bumps_envelope(tmp_path):
    """SampleSet.obstacle(): the outline is the convex envelope of the bumps the file holds (any shape:
    a bar of bumps here), its extents those of the bumps' discs; shape and size come from parameters/."""
    b = 0.3
    xs = np.linspace(-3.85, 3.85, 27)
    top, bottom = np.column_stack([xs, np.full(27, 5.85)]), np.column_stack([xs, np.full(27, 5.15)])
    ends = np.array([[-3.85, 5.5], [3.85, 5.5]])
    xy = np.vstack([top, bottom, ends])
    bumps = np.column_stack([np.tile(xy, (2, 1)), np.repeat([0.15, 1.05], len(xy))])
    frames = [(np.zeros((1, 3)), np.zeros((1, 3)), np.ones(1))]
    write_set(tmp_path / "s.h5", frames, [1], [0.1], [0.0], obstacle=(bumps, np.full(len(bumps), b)),
              params={"obstacle_shape": "bar", "obstacle_height": 1.0, "obstacle_diameter": 8.0, "obstacle_h_o": 5.0})
    ob = SampleSet(tmp_path / "s.h5").obstacle()
    out = ob["outline"]
    np.testing.assert_allclose([out[:, 0].min(), out[:, 0].max()], [-4.0, 4.0], atol=1e-12)   # d_o = 8
    np.testing.assert_allclose([out[:, 1].min(), out[:, 1].max()], [5.0, 6.0], atol=1e-12)    # h_o = 5, height 1
    assert (ob["shape"], ob["height"], ob["diameter_o"], ob["h_o"], ob["rotation"]) == ("bar", 1.0, 8.0, 5.0, 0.0)
    # every bump's disc inside the outline (a convex polygon, counter-clockwise)
    edges = np.roll(out, -1, axis=0) - out
    cross = edges[:, 0] * (xy[:, None, 1] - out[:, 1]) - edges[:, 1] * (xy[:, None, 0] - out[:, 0])
    assert (cross / np.linalg.norm(edges, axis=1) >= b / 2 - 1e-3).all()

"""VTU + PVD export of full snapshots, read back with meshio."""
import os
import subprocess
import xml.etree.ElementTree as ET

import h5py
import meshio
import numpy as np
import pytest
import yaml

from analysis.h5md import SampleSet, SampleSetError
from analysis.vtu import export_set
from synth import write_set

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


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


# --------------------------------------------------------------- a solver's snapshots, read back
SILO = os.environ.get("SILO_BINARY", os.path.join(ROOT, "build", "bin", "silo"))


@pytest.fixture(scope="module")
def solver_snapshots(tmp_path_factory):
    """Four full snapshots, every second of eight frames (so the snapshots' steps are not the frames'),
    of a tiny silo with its obstacle (300 grains), from the real solver."""
    if not os.access(SILO, os.X_OK):
        pytest.skip(f"no solver binary at {SILO} (build it, or set SILO_BINARY)")
    d = tmp_path_factory.mktemp("vtu-solver")
    with open(os.path.join(ROOT, "tests", "python", "data", "small-smooth-ho5.yaml")) as fh:
        sc = yaml.safe_load(fh)
    sc["name"] = "tiny-vtu"
    sc["grains"]["count"] = 300
    sc["fill"].update(kinetic_energy_per_grain=1.0e-2, max_time=10)
    sc["equilibrate"]["time"] = 1.5
    (d / "scene.yaml").write_text(yaml.safe_dump(sc, sort_keys=False))
    for args in (["fill", "--scene", "scene.yaml", "--out", "fill.h5"],
                 ["equilibrate", "--scene", "scene.yaml", "--state", "fill.h5", "--out", "eq.h5"],
                 ["sample", "--scene", "scene.yaml", "--state", "eq.h5", "--out", "s.h5", "--frames-out", "snap.h5",
                  "--frames", "8", "--frame-interval", "250", "--snapshot-every", "2"]):
        r = subprocess.run([SILO, *args, "--threads", "1"], cwd=d, capture_output=True, text=True, timeout=120)
        assert r.returncode == 0, r.stderr[-2000:]
    return d / "snap.h5"


def test_spin_force_contacts_and_network_read_back_as_the_h5md_holds_them(solver_snapshots, tmp_path):
    """meshio reads each frame's grains and contact network back with the values h5py reads from the
    H5MD source; the counts agree with the solver's own tally (observables/contacts: each contact once,
    a grain-grain one counted by both grains), and every line of the network joins two grains that touch."""
    export_set(solver_snapshots, tmp_path / "vtu", contact_network=True)
    every = ET.parse(tmp_path / "vtu" / "run.pvd").getroot().findall(".//DataSet")
    grains = {e.get("timestep"): e.get("file") for e in every if e.get("part") == "0"}
    networks = {e.get("timestep"): e.get("file") for e in every if e.get("part") == "3"}
    assert len(grains) == 4 and networks.keys() == grains.keys()
    with h5py.File(solver_snapshots) as f:
        a = f["particles/all"]
        assert a["angular_velocity/value"].attrs["unit"] == "tau-1"
        assert a["force/value"].attrs["unit"] == "rho d+4 tau-2"
        assert f[f["connectivity/contacts"].attrs["particles_group"]].name == "/particles/all"
        tally = dict(zip(f["observables/contacts/step"][:], f["observables/contacts/value"][:]))
        diameter = a["diameter"][:]
        for i, t in enumerate(sorted(grains, key=float)):
            m = meshio.read(tmp_path / "vtu" / grains[t])
            np.testing.assert_array_equal(m.points, a["position/value"][i])
            np.testing.assert_array_equal(m.point_data["angular_velocity"], a["angular_velocity/value"][i])
            np.testing.assert_array_equal(m.point_data["force"], a["force/value"][i])
            np.testing.assert_array_equal(m.point_data["contact_count"], a["contact_count/value"][i])
            pairs = f["connectivity/contacts/value"][i]
            fn = f["observables/contact_normal_force/value"][i]
            used = pairs[:, 0] >= 0
            net = meshio.read(tmp_path / "vtu" / networks[t])
            lines = net.cells_dict["line"]
            assert len(lines) == used.sum() > 0
            np.testing.assert_array_equal(net.cell_data["normal_force"][0], fn[used])
            np.testing.assert_array_equal(np.column_stack([net.cell_data["id_lower"][0], net.cell_data["id_higher"][0]]),
                                          pairs[used])
            # each contact once in the solver's tally, twice over the grains' counts
            step = a["contact_count/step"][i]
            assert a["contact_count/value"][i].sum() - used.sum() == tally[step]
            # a line joins touching grains: its length is below the sum of their radii (the seam's
            # contacts run to the partner's image)
            length = np.linalg.norm(net.points[lines[:, 0]] - net.points[lines[:, 1]], axis=1)
            reach = 0.5 * (diameter[pairs[used, 0]] + diameter[pairs[used, 1]])
            assert (length < reach).all()
            # a grain's count is at least its number of grain-grain contacts
            per_grain = np.bincount(pairs[used].ravel(), minlength=len(diameter))
            assert (a["contact_count/value"][i] >= per_grain).all()


def test_asking_for_a_network_the_set_lacks_is_refused(tmp_path):
    n = 5
    rng = np.random.default_rng(1)
    pos, vel, dia = rng.uniform(0, 10, (1, n, 3)), rng.normal(size=(1, n, 3)), np.ones(n)
    write_set(tmp_path / "snap.h5", [(pos[0], vel[0], dia)], [1], [0.1], [0],
              snapshots=(pos, vel, dia, [1], [0.1]))
    with pytest.raises(SampleSetError, match="no contact network"):
        export_set(tmp_path / "snap.h5", tmp_path / "vtu", contact_network=True)

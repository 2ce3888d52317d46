"""Conformance of the sample-set files with H5MD 1.1 (https://nongnu.org/h5md/h5md.html) and its units
module, for every kind of file the project writes: a solver sample set without snapshots, one with
snapshots (`silo sample --snapshot-every 1`), and a LAMMPS-converted set
(analysis/lammps/convert.py).

Each file is checked against the spec's required structure (h5md group with version, creator and
author; a box with dimension and boundary, and edges, in every particles subgroup; every element a
plain dataset or a step/time/value group of matching lengths; the box's step and time hard links to
position's; id/value with the HDF5 fill value -1; fixed-length strings, but for the units module's
variable-length ASCII `unit` and `system`; unit attributes on position, velocity, time and mass), and
read back by an independent H5MD reader, MDAnalysis' H5MDReader (Debian's python3-mdanalysis).

The solver is build/bin/silo (as CI builds it) unless $SILO_BINARY names another. The LAMMPS set
comes from a real LAMMPS run when `lmp` is on PATH, else from a synthetic LAMMPS run directory (the
exit dump and counters the deck would write) that the converter takes the same way.

Run with /usr/bin/python3 -m pytest tests/python/test_h5md_conformance.py
"""
import json
import os
import pwd
import re
import shutil
import subprocess
import sys

import h5py
import numpy as np
import pytest
import yaml

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, ROOT)
from analysis.lammps import convert as lc  # noqa: E402
from analysis.lammps import deck as ld  # noqa: E402
from analysis.h5md import SampleSet  # noqa: E402

SILO = os.environ.get("SILO_BINARY", os.path.join(ROOT, "build", "bin", "silo"))
SCENE = os.path.join(HERE, "data", "small-smooth-ho5.yaml")
LMP = shutil.which("lmp")
AUTHOR = "Ada Lovelace"

# What the writers put (docs/output-format.md): units of the reduced system d, tau = sqrt(d/g), rho.
UNITS = {"position": "d", "velocity": "d tau-1", "diameter": "d", "time": "tau", "angular_velocity": "tau-1",
         "force": "rho d+4 tau-2"}
OBS_UNITS = {"outflow_mass": "rho d+3", "kinetic_energy": "rho d+5 tau-2", "max_overlap": "d",
             "contact_normal_force": "rho d+4 tau-2"}
VL_STRINGS = {"unit", "system"}   # the units module's variable-length strings; all others fixed-length


def passwd_author():
    """What the writers fall back to without $H5MD_AUTHOR: the passwd entry's full name, else login."""
    try:
        pw = pwd.getpwuid(os.getuid())
    except KeyError:
        return "unknown"
    return pw.pw_gecos.split(",")[0] or pw.pw_name or "unknown"


# ----------------------------------------------------------------------------------------- files
@pytest.fixture(scope="module")
def files(tmp_path_factory):
    """The three file kinds, made on a tiny scene (300 grains, fill ~4 time units, flow 1.5)."""
    if not os.access(SILO, os.X_OK):
        pytest.skip(f"no solver binary at {SILO} (build it, or set SILO_BINARY)")
    d = tmp_path_factory.mktemp("h5md")
    with open(SCENE) as fh:
        sc = yaml.safe_load(fh)
    sc["name"] = "tiny-h5md"
    sc["grains"]["count"] = 300
    sc["fill"].update(kinetic_energy_per_grain=1.0e-2, max_time=10)
    sc["equilibrate"]["time"] = 1.5
    scene = d / "scene.yaml"
    scene.write_text(yaml.safe_dump(sc, sort_keys=False))

    def silo(*args, env=None):
        r = subprocess.run([SILO, *map(str, args), "--threads", "1"], capture_output=True, text=True,
                           timeout=120, env=env)
        assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]

    silo("fill", "--scene", scene, "--out", d / "fill.h5")
    silo("equilibrate", "--scene", scene, "--state", d / "fill.h5", "--out", d / "eq.h5")
    env = dict(os.environ, H5MD_AUTHOR=AUTHOR)
    silo("sample", "--scene", scene, "--state", d / "eq.h5", "--out", d / "s1.h5", "--frames-out", d / "plain.h5",
         "--frames", 10, "--frame-interval", 1000, env=env)
    env = {k: v for k, v in os.environ.items() if k != "H5MD_AUTHOR"}
    silo("sample", "--scene", scene, "--state", d / "eq.h5", "--out", d / "s2.h5", "--frames-out", d / "snap.h5",
         "--frames", 4, "--frame-interval", 500, "--snapshot-every", 1, env=env)
    lammps = make_lammps_sets(d, scene, d / "eq.h5", d / "plain.h5")
    return {"plain": str(d / "plain.h5"), "snapshots": str(d / "snap.h5"), "lammps": lammps}


def make_lammps_sets(d, scene, state, ours):
    """Two LAMMPS-converted sets of 5 frames of 200 steps from the equilibrated state."""
    run = d / "lmp"
    ld.export(str(scene), str(run), str(state), obstacle_from=str(ours),
              opts=ld.DeckOptions(mode="sample", frames=5, frame_interval=200, sets=2, balance=False), solver=SILO)
    if LMP:
        r = subprocess.run([LMP, "-in", "in.silo", "-log", "log.lammps", "-screen", "none", "-nocite"], cwd=run,
                           capture_output=True, text=True, timeout=120)
        assert r.returncode == 0, (run / "log.lammps").read_text()[-2000:]
    else:
        synthetic_lammps_output(run, state)
    return lc.convert(str(run), str(d / "lammps_{:03d}.h5"))


def synthetic_lammps_output(run, state):
    """What the deck's `dump exit` and `fix obs` would write (and the first line of log.lammps), made
    from the state (grains fixed in place): the converter reads it exactly as LAMMPS' own output."""
    with open(run / "meta.json") as fh:
        meta = json.load(fh)
    g = ld.read_state(str(state))
    order = np.asarray(meta["silo_ids_in_lammps_order"])
    row = {int(i): k for k, i in enumerate(g.ids)}
    idx = np.array([row[int(i)] for i in order])
    pos, vel, dia = g.position[idx], g.velocity[idx], g.diameter[idx]
    with open(run / "scene.yaml") as fh:
        sc = yaml.safe_load(fh)
    xr = 0.5 * sc["silo"]["aperture"] + sc["sample"]["exit_region"]["margin"]
    hh = sc["sample"]["exit_region"]["half_height"]
    sel = np.flatnonzero((np.abs(pos[:, 0]) <= xr) & (np.abs(pos[:, 1]) <= hh))
    K, n_frames = meta["frame_interval"], meta["frames"] * meta["sets"]
    (run / "log.lammps").write_text("LAMMPS (7 Jan 2022)\n")   # the first line of LAMMPS' log
    with open(run / "exit.dump", "w") as dump, open(run / "obs.txt", "w") as obs:
        obs.write("# Time-averaged data for fix obs\n# TimeStep v_outflow_mass v_outflow_count v_ke v_contacts\n")
        for k in range(n_frames + 1):
            dump.write(f"ITEM: TIMESTEP\n{k * K}\nITEM: NUMBER OF ATOMS\n{len(sel)}\n"
                       "ITEM: BOX BOUNDS ff pp ff\n0 1\n0 1\n0 1\nITEM: ATOMS id diameter x y z vx vy vz\n")
            for j in sel:
                dump.write(f"{j + 1} {dia[j]!r} {' '.join(map(repr, pos[j]))} {' '.join(map(repr, vel[j]))}\n")
            obs.write(f"{k * K} 0 0 1.5 100\n")


# -------------------------------------------------------------------------------- spec checks
def is_string(t):
    return isinstance(t, h5py.h5t.TypeStringID)


def string_problems(f):
    """Every string attribute and dataset: fixed-length, except the units module's VL ASCII ones."""
    bad = []

    def check(where, name, tid, shape):
        if not is_string(tid):
            return
        if name in VL_STRINGS:
            if not tid.is_variable_str() or tid.get_cset() != h5py.h5t.CSET_ASCII or shape != ():
                bad.append(f"{where}: {name} must be a scalar variable-length ASCII string (units module)")
        elif tid.is_variable_str():
            bad.append(f"{where}: {name} is a variable-length string")

    def visit(name, obj):
        for a in obj.attrs:
            aid = h5py.h5a.open(obj.id, a.encode())
            check(name, a, aid.get_type(), aid.shape)
        if isinstance(obj, h5py.Dataset):
            check(name, name, obj.id.get_type(), obj.shape)

    for a in f.attrs:
        aid = h5py.h5a.open(f.id, a.encode())
        check("/", a, aid.get_type(), aid.shape)
    f.visititems(visit)
    return bad


def scalar_fixed_string(obj, name):
    aid = h5py.h5a.open(obj.id, name.encode())
    t = aid.get_type()
    assert is_string(t) and not t.is_variable_str() and aid.shape == (), f"{obj.name}@{name}"
    v = obj.attrs[name]
    return v.decode() if isinstance(v, bytes) else str(v)


def check_metadata(f, creator, author):
    h = f["h5md"]
    assert list(h.attrs["version"]) == [1, 1] and h.attrs["version"].dtype.kind == "i"
    name = scalar_fixed_string(h["creator"], "name")
    version = scalar_fixed_string(h["creator"], "version")
    assert name == creator
    assert "/" not in version and re.search(r"\d", version), f"creator version {version!r} is not a version"
    assert scalar_fixed_string(h["author"], "name") == author
    mods = h["modules"]
    for m in mods.values():
        v = m.attrs["version"]
        assert v.shape == (2,) and v.dtype.kind == "i"
    u = mods["units"]
    assert list(u.attrs["version"]) == [1, 0]
    assert u.attrs["system"] == "silo-reduced"


def check_element(g, name):
    """An H5MD element: a dataset (time-independent) or a group step/(time)/value with matching
    lengths, steps integer and increasing. Returns (time_dependent, value dataset)."""
    node = g[name]
    if isinstance(node, h5py.Dataset):
        return False, node
    assert {"step", "value"} <= set(node), f"{node.name}: a time-dependent element needs step and value"
    step, value = node["step"], node["value"]
    assert step.dtype.kind == "i", f"{step.name} must be Integer"
    if step.shape == ():                                   # fixed step storage
        assert step[()] > 0
    else:
        assert step.ndim == 1 and value.shape[0] == step.shape[0], f"{node.name}: value and step lengths"
        assert np.all(np.diff(step[()]) > 0), f"{step.name} not increasing"
    if "time" in node:
        time = node["time"]
        assert time.dtype.kind in "fi" and time.shape == step.shape, f"{time.name}"
        if time.shape != ():
            assert np.all(np.diff(time[()]) > 0), f"{time.name} not increasing"
    return True, value


def check_units(f):
    for gname, g in f["particles"].items():
        for e in ("position", "velocity", "diameter", "angular_velocity", "force"):
            if e in g:
                td, value = check_element(g, e)
                assert value.attrs.get("unit") == UNITS[e], f"{value.name}: unit"
                if td:
                    assert g[e]["time"].attrs.get("unit") == UNITS["time"], f"{g[e].name}/time: unit"
        b = g["box"]
        edges = b["edges"]["value"] if isinstance(b["edges"], h5py.Group) else b["edges"]
        assert edges.attrs.get("unit") == "d"
    for oname, og in f["observables"].items():
        assert og["time"].attrs.get("unit") == UNITS["time"], f"observables/{oname}/time: unit"
        if oname in OBS_UNITS:
            assert og["value"].attrs.get("unit") == OBS_UNITS[oname], f"observables/{oname}: unit"
        else:                                               # counts: dimensionless
            assert "unit" not in og["value"].attrs


def check_connectivity(f):
    """H5MD 1.1's connectivity group (proposal 103): each entry a time-dependent list of integer pairs
    [frames, M, 2] padded with the fill value -1, its particles_group an object reference to a
    particles group; the full snapshots' contact network is one, on the snapshots' steps."""
    if "connectivity" not in f:
        return
    for name, node in f["connectivity"].items():
        td, value = check_element(f["connectivity"], name)
        assert td and value.ndim == 3 and value.shape[2] == 2 and value.dtype.kind == "i", value.name
        assert value.fillvalue == -1, f"{value.name}: fill value"
        ref = node.attrs["particles_group"]
        assert isinstance(ref, h5py.Reference) and f[ref].parent.name == "/particles", f"{node.name}@particles_group"
        np.testing.assert_array_equal(node["step"][()], f[ref]["position/step"][()])
        pairs = value[()]
        used = pairs[..., 0] >= 0
        assert np.array_equal(used, pairs[..., 1] >= 0)
        assert (pairs[used][:, 0] < pairs[used][:, 1]).all() and (pairs[used] < f[ref]["position/value"].shape[1]).all()


def check_particles(f):
    """Every particles subgroup: box (dimension, boundary, edges), elements, particle counts, id."""
    groups = f["particles"]
    assert len(groups) > 0
    for gname, g in groups.items():
        assert "box" in g and isinstance(g["box"], h5py.Group), f"particles/{gname} has no box group"
        b = g["box"]
        dim = b.attrs["dimension"]
        assert np.ndim(dim) == 0 and np.asarray(dim).dtype.kind == "i" and int(dim) == 3
        aid = h5py.h5a.open(b.id, b"boundary")
        assert is_string(aid.get_type()) and not aid.get_type().is_variable_str() and aid.shape == (3,)
        boundary = [x.decode() for x in b.attrs["boundary"]]
        assert set(boundary) <= {"periodic", "none"}
        assert boundary == ["none", "periodic", "none"]
        assert "edges" in b, "edges may be left out only when no boundary is periodic"
        td, edges = check_element(b, "edges")
        if td:
            # the box's step and time are hard links to those of position (H5MD 1.1, Simulation box)
            assert "position" in g and isinstance(g["position"], h5py.Group)
            for k in ("step", "time"):
                if k in b["edges"] or k in g["position"]:
                    assert b["edges"][k].id == g["position"][k].id, f"particles/{gname}/box/edges/{k} not a hard link"
            assert edges.shape[1:] in ((3,), (3, 3))
            edges = edges[0]
        assert edges.shape in ((3,), (3, 3))
        assert np.all(np.asarray(edges) > 0)
        n = None
        for e in g:
            if e == "box":
                continue
            td, value = check_element(g, e)
            count = value.shape[1] if td else value.shape[0]   # the particle index axis
            n = count if n is None else n
            assert count == n, f"particles/{gname}/{e}: {count} particles, others {n}"
            if e in ("position", "velocity", "force", "image"):
                assert value.shape[-1] == 3 and value.dtype.kind in "fi"
        if "id" in g:
            td, ids = check_element(g, "id")
            assert ids.dtype.kind == "i"
            plist = ids.id.get_create_plist()
            assert plist.fill_value_defined() == h5py.h5d.FILL_VALUE_USER_DEFINED, f"{ids.name}: no fill value set"
            assert ids.fillvalue == -1, f"{ids.name}: fill value {ids.fillvalue}"
            v = ids[()]
            for row in (v if td else [v]):
                real = row[row != ids.fillvalue]
                assert len(np.unique(real)) == len(real) and (real >= 0).all()


def check_observables(f):
    for oname in f["observables"]:
        check_element(f["observables"], oname)


def spec_exit_rows(f):
    """The exit-region grains as a spec-following reader sees them: slots whose id is the fill value
    are placeholders. Returns per frame (ids, positions)."""
    g = f["particles/exit"]
    ids, pos = g["id/value"], g["position/value"]
    fill = ids.fillvalue
    return [(i[i != fill], p[i != fill]) for i, p in zip(ids[()], pos[()])]


# ------------------------------------------------------------------------------------ MDAnalysis
def mdanalysis_reader(path, monkeypatch):
    """MDAnalysis' H5MDReader on the file. MDAnalysis 2.4 knows a fixed list of unit strings (A, nm,
    ps, ...) and refuses any other even with convert_units=False, so the reduced-unit strings are
    registered as opaque names first; nothing is converted."""
    H5MD = pytest.importorskip("MDAnalysis.coordinates.H5MD", reason="python3-mdanalysis not installed")
    table = H5MD.H5MDReader._unit_translation
    for dim, u in (("length", "d"), ("time", "tau"), ("velocity", "d tau-1"), ("force", "rho d+4 tau-2")):
        monkeypatch.setitem(table[dim], u, u)
    return H5MD.H5MDReader(path, convert_units=False)


def check_mdanalysis(path, monkeypatch):
    """MDAnalysis reads the first particles group (by name): positions, velocities, step and time of
    every frame equal to h5py's (MDAnalysis keeps float32)."""
    r = mdanalysis_reader(path, monkeypatch)
    with h5py.File(path, "r") as f:
        name = sorted(f["particles"])[0]
        g = f["particles"][name]
        pos, vel = g["position/value"][()], g["velocity/value"][()]
        assert r.n_frames == len(pos) and r.n_atoms == pos.shape[1]
        for k, ts in enumerate(r):
            np.testing.assert_array_equal(ts.positions, pos[k].astype(np.float32))
            np.testing.assert_array_equal(ts.velocities, vel[k].astype(np.float32))
            if "force" in g:                                # the full snapshots' forces
                np.testing.assert_array_equal(ts.forces, g["force/value"][k].astype(np.float32))
            assert ts.data["step"] == g["position/step"][k]
            assert np.isclose(ts.time, g["position/time"][k], rtol=1e-12)
            assert ts.dimensions is None   # a cuboid edges vector: MDAnalysis 2.4 sets no box (walls in x, z)
    r.close()
    return name


# ------------------------------------------------------------------------------------------ tests
@pytest.mark.parametrize("kind", ["plain", "snapshots", "lammps"])
def test_h5md_structure(files, kind):
    paths = files[kind] if kind == "lammps" else [files[kind]]
    for path in paths:
        with h5py.File(path, "r") as f:
            if kind == "lammps":
                check_metadata(f, "LAMMPS", passwd_author() if "H5MD_AUTHOR" not in os.environ
                               else os.environ["H5MD_AUTHOR"])
                assert re.fullmatch(r"\d{1,2} \w{3} \d{4}.*", f["h5md/creator"].attrs["version"].decode())
            else:
                check_metadata(f, "silo", AUTHOR if kind == "plain" else passwd_author())
            check_particles(f)
            check_observables(f)
            check_units(f)
            check_connectivity(f)
            assert string_problems(f) == []
            groups = set(f["particles"])
            assert groups == ({"exit", "obstacle", "all"} if kind == "snapshots" else {"exit", "obstacle"})
            assert ("connectivity" in f) == (kind == "snapshots")


@pytest.mark.parametrize("kind", ["plain", "snapshots", "lammps"])
def test_absent_slots_and_grain_zero(files, kind):
    """A spec-following reader (ids equal to the fill value are placeholders) keeps exactly the
    exit_count rows of each frame, grain 0 among them when it is there, and the project's reader
    agrees."""
    path = files[kind][0] if kind == "lammps" else files[kind]
    with h5py.File(path, "r") as f:
        counts = f["observables/exit_count/value"][()]
        ids = f["particles/exit/id/value"][()]
        rows = spec_exit_rows(f)
        for k, (i, p) in enumerate(rows):
            assert len(i) == counts[k]
            np.testing.assert_array_equal(i, ids[k, : counts[k]])
            assert np.isfinite(p).all()
        if kind == "plain":
            assert (ids == -1).any(), "the scene should leave empty slots in some frames"
    s = SampleSet(path)
    got = np.concatenate([c.position for c in s.exit_chunks(chunk_frames=3)])
    np.testing.assert_array_equal(got, np.concatenate([p for _, p in rows]))


def test_grain_zero_is_kept(tmp_path):
    """The issue's case: a reader that follows the spec must keep grain 0 and drop the -1 slots (with
    HDF5's default fill value 0 it did the opposite). Checked on the converter's writer, with grain 0
    in frame 0 and an empty slot in frame 1 (the solver's files: test_absent_slots_and_grain_zero)."""
    run = tmp_path / "run"
    run.mkdir()
    sc = ld.load_yaml(open(SCENE).read())
    sc.pop("obstacle")
    meta = {"start_step": 0, "start_time": 0.0, "dt": 1e-4, "silo_ids_in_lammps_order": [0, 1],
            "start_outflow_mass": 0.0, "start_outflow_count": 0,
            "surfaces": {n: {"mu": sc["surfaces"][n]["mu"]} for n in ld.SURFACES}}
    frames = {10: np.array([[1, 1.0, 0.0, 0.5, 0.6, 0, 0, 0], [2, 1.0, 1.0, 0.5, 0.6, 0, 0, 0]]),
              20: np.array([[2, 1.0, 1.0, 0.4, 0.6, 0, 0, 0]])}
    obs = {10: np.array([0, 0, 1, 1]), 20: np.array([0, 0, 1, 0])}
    path = str(tmp_path / "set.h5")
    lc.write_set(path, sc, yaml.safe_dump(sc), meta, frames, obs, [10, 20], 0,
                 (np.zeros((0, 3)), np.zeros(0)), version="7 Jan 2022")
    with h5py.File(path, "r") as f:
        rows = spec_exit_rows(f)
    assert list(rows[0][0]) == [0, 1] and list(rows[1][0]) == [1]


@pytest.mark.parametrize("kind", ["plain", "snapshots", "lammps"])
def test_mdanalysis_reads_positions(files, kind, monkeypatch):
    path = files[kind][0] if kind == "lammps" else files[kind]
    name = check_mdanalysis(path, monkeypatch)
    assert name == ("all" if kind == "snapshots" else "exit")


def test_mdanalysis_exit_ids_match(files, monkeypatch):
    """MDAnalysis does not read `id`; its positions row by row are those of the ids a spec-following
    reader keeps (the placeholders' positions are NaN)."""
    r = mdanalysis_reader(files["plain"], monkeypatch)
    with h5py.File(files["plain"], "r") as f:
        rows = spec_exit_rows(f)
        fill = f["particles/exit/id/value"].fillvalue
        ids = f["particles/exit/id/value"][()]
    for k, ts in enumerate(r):
        keep = ids[k] != fill
        np.testing.assert_array_equal(ts.positions[keep], rows[k][1].astype(np.float32))
        assert np.isnan(ts.positions[~keep]).all()
    r.close()


def test_project_reader(files):
    """analysis/h5md.py reads every kind: box, metadata, snapshots, obstacle."""
    for path in [files["plain"], files["snapshots"], *files["lammps"]]:
        s = SampleSet(path)
        b = s.box()
        assert b["dimension"] == 3 and b["boundary"] == ["none", "periodic", "none"]
        assert np.allclose(b["edges"], [20.0, 67.0, 1.2])
        assert s.h5md_metadata()["unit_system"] == "silo-reduced"
        assert s.obstacle()["position"].shape[1] == 3
    s = SampleSet(files["snapshots"])
    assert s.snapshot_count() == 4 and s.snapshot(-1)["position"].shape == (300, 3)

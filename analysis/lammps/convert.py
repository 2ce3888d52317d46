"""Convert the output of a LAMMPS sample run (exit.dump, obs.txt in a directory made by
analysis.lammps.export) into sample-set files in the solver's H5MD layout (docs/output-format.md), so
that the same analysis reads both engines.

  python3 -m analysis.lammps.convert --run-dir DIR --out DIR/set_{:03d}.h5     # one file per set

Frames: frame k of set s is LAMMPS step (s*F + k)*K from the start of the run (step 0 = the
state's step, so steps and times are the solver's). Outflow counters continue the state's.
Not available from LAMMPS (written as NaN / -1): max_overlap. `contacts` counts pair contacts
only (grain-grain and grain-obstacle; LAMMPS' compute contact/atom does not see walls).

The files meet H5MD 1.1 as the solver's do: a box in every particles subgroup, id/value with the HDF5
fill value -1, fixed-length strings (but the units module's VL `unit`/`system`), h5md/creator the
LAMMPS version read from the run's log.lammps, h5md/author from $H5MD_AUTHOR or the passwd entry.
"""
import argparse
import json
import os
import pwd
import re
import subprocess
import sys

import h5py
import numpy as np

from analysis.lammps import deck as ld


def read_dump(path):
    """Text dump -> {step: array[n, 8] (id diameter x y z vx vy vz)}."""
    frames = {}
    with open(path) as fh:
        while True:
            line = fh.readline()
            if not line:
                break
            if not line.startswith("ITEM: TIMESTEP"):
                continue
            step = int(fh.readline())
            assert fh.readline().startswith("ITEM: NUMBER OF ATOMS")
            n = int(fh.readline())
            assert fh.readline().startswith("ITEM: BOX BOUNDS")
            for _ in range(3):
                fh.readline()
            head = fh.readline().split()[2:]
            if head != ["id", "diameter", "x", "y", "z", "vx", "vy", "vz"]:
                raise ValueError(f"{path}: unexpected dump columns {head}")
            rows = [fh.readline() for _ in range(n)]
            frames[step] = np.loadtxt(rows, ndmin=2) if n else np.zeros((0, 8))
    return frames


def read_obs(path):
    data = np.loadtxt(path, comments="#", ndmin=2)
    return {int(r[0]): r[1:] for r in data}


# Units (H5MD units module 1.0), as the solver writes them (docs/output-format.md).
UNIT_SYSTEM = "silo-reduced"
UNIT_SYMBOLS = ["d: mean grain diameter", "tau: sqrt(d/g), g the gravity", "rho: grain density (mass unit rho d+3)"]
LENGTH, TIME, VELOCITY, MASS, ENERGY = "d", "tau", "d tau-1", "rho d+3", "rho d+5 tau-2"


def _fixed(text):
    """A fixed-length UTF-8 string (H5MD's String type; h5py would make a Python str variable-length)."""
    raw = str(text).encode()
    return np.array(raw, dtype=h5py.string_dtype("utf-8", max(1, len(raw))))


def _fixed_list(items):
    raw = [str(x).encode() for x in items]
    return np.array(raw, dtype=h5py.string_dtype("utf-8", max([1] + [len(r) for r in raw])))


def _unit(ds, unit):
    """The units module's `unit`: scalar, variable-length, ASCII."""
    ds.attrs.create("unit", data=unit, dtype=h5py.string_dtype("ascii"))


def author_name():
    """h5md/author/name: $H5MD_AUTHOR, else the full name of the user's passwd entry, else the login."""
    name = os.environ.get("H5MD_AUTHOR", "")
    if name:
        return name
    try:
        pw = pwd.getpwuid(os.getuid())
    except KeyError:
        return "unknown"
    return pw.pw_gecos.split(",")[0] or pw.pw_name or "unknown"


def lammps_version(run_dir):
    """LAMMPS' version ("7 Jan 2022") from the run's log.lammps, else from `lmp -h`, else "unknown"."""
    pat = re.compile(r"LAMMPS \(([^)]*)\)")
    log = os.path.join(run_dir, "log.lammps")
    if os.path.exists(log):
        with open(log, errors="replace") as fh:
            m = pat.search(fh.read(4096))
        if m:
            return m.group(1)
    try:
        out = subprocess.run(["lmp", "-h"], capture_output=True, text=True, timeout=30).stdout
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    m = re.search(r"Simulator - (.+)", out) or pat.search(out)
    return m.group(1).strip() if m else "unknown"


def _series(grp, name, steps, times, value, unit=None, fillvalue=None, **attrs):
    g = grp.create_group(name)
    g.create_dataset("step", data=steps)
    g.create_dataset("time", data=times)
    _unit(g["time"], TIME)
    kw = dict(compression="gzip", chunks=True) if np.ndim(value) else {}
    if fillvalue is not None:
        kw["fillvalue"] = fillvalue
    g.create_dataset("value", data=value, **kw)
    if unit:
        _unit(g["value"], unit)
    for k, v in attrs.items():
        g.attrs[k] = v
    return g


def _box(group, edges, time_dependent):
    """H5MD 1.1's box, as the solver writes it: y periodic, walls across x and z; with a time-dependent
    position the edges are a time series whose step and time are hard links to position's."""
    b = group.create_group("box")
    b.attrs["dimension"] = np.int64(3)
    b.attrs["boundary"] = _fixed_list(["none", "periodic", "none"])
    edges = np.asarray(edges, dtype=float)
    if not time_dependent:
        b.create_dataset("edges", data=edges)
        _unit(b["edges"], LENGTH)
        return
    e = b.create_group("edges")
    e["step"] = group["position/step"]   # hard links
    e["time"] = group["position/time"]
    e.create_dataset("value", data=np.tile(edges, (len(group["position/step"]), 1)))
    _unit(e["value"], LENGTH)


def write_set(path, scene, scene_text, meta, frames_dump, obs, steps_rel, start_rel, obstacle, version="unknown"):
    step0, time0, dt = int(meta["start_step"]), float(meta["start_time"]), float(meta["dt"])
    F = len(steps_rel)
    steps = np.array([step0 + s for s in steps_rel], dtype=np.int64)
    times = np.array([time0 + s * dt for s in steps_rel], dtype=float)
    ids_map = np.asarray(meta["silo_ids_in_lammps_order"], dtype=np.int64)
    counts = [len(frames_dump.get(s, ())) for s in steps_rel]
    C = max(1, max(counts) if counts else 1)
    pos = np.full((F, C, 3), np.nan)
    vel = np.full((F, C, 3), np.nan)
    dia = np.full((F, C), np.nan)
    ids = np.full((F, C), -1, dtype=np.int64)
    for k, s in enumerate(steps_rel):
        fr = frames_dump.get(s)
        if fr is None:
            raise ValueError(f"no dump frame at LAMMPS step {s}")
        n = len(fr)
        ids[k, :n] = ids_map[fr[:, 0].astype(np.int64) - 1]
        dia[k, :n] = fr[:, 1]
        pos[k, :n] = fr[:, 2:5]
        vel[k, :n] = fr[:, 5:8]
    m0, n0 = float(meta["start_outflow_mass"]), int(meta["start_outflow_count"])
    om = np.array([m0 + obs[s][0] for s in steps_rel])
    oc = np.array([n0 + int(round(obs[s][1])) for s in steps_rel], dtype=np.int64)
    ke = np.array([obs[s][2] for s in steps_rel])
    nc = np.array([int(round(obs[s][3])) for s in steps_rel], dtype=np.int64)
    start_m = m0 + (obs[start_rel][0] if start_rel else 0.0)
    start_n = n0 + (int(round(obs[start_rel][1])) if start_rel else 0)
    start_step, start_time = step0 + start_rel, time0 + start_rel * dt
    W, t = float(scene["silo"]["width"]), float(scene["silo"]["thickness"])
    rc = scene["recirculation"]
    tmp = path + ".tmp"
    edges = [W, float(rc["top_y"]) - float(rc["exit_y"]), t]
    with h5py.File(tmp, "w") as f:
        h = f.create_group("h5md")
        h.attrs["version"] = np.array([1, 1], dtype=np.int64)
        c = h.create_group("creator")
        c.attrs["name"] = _fixed("LAMMPS")
        c.attrs["version"] = _fixed(version)
        c.attrs["converter"] = _fixed("silo analysis/lammps/convert.py")
        a = h.create_group("author")
        a.attrs["name"] = _fixed(author_name())
        if os.environ.get("H5MD_EMAIL"):
            a.attrs["email"] = _fixed(os.environ["H5MD_EMAIL"])
        u = h.create_group("modules/units")
        u.attrs["version"] = np.array([1, 0], dtype=np.int64)
        u.attrs.create("system", data=UNIT_SYSTEM, dtype=h5py.string_dtype("ascii"))
        u.attrs["symbols"] = _fixed_list(UNIT_SYMBOLS)
        ex = f.create_group("particles/exit")
        _series(ex, "position", steps, times, pos, LENGTH)
        _series(ex, "velocity", steps, times, vel, VELOCITY)
        _series(ex, "diameter", steps, times, dia, LENGTH)
        _series(ex, "id", steps, times, ids, fillvalue=np.int64(-1))
        _box(ex, edges, True)
        if len(obstacle[0]):
            og = f.create_group("particles/obstacle")
            og.create_dataset("position", data=obstacle[0])
            _unit(og["position"], LENGTH)
            og.create_dataset("diameter", data=obstacle[1])
            _unit(og["diameter"], LENGTH)
            _box(og, edges, False)
        o = f.create_group("observables")
        _series(o, "exit_count", steps, times, np.array(counts, dtype=np.int64))
        _series(o, "outflow_mass", steps, times, om, MASS, start_step=np.int64(start_step),
                start_time=start_time, start_value=start_m)
        _series(o, "outflow_count", steps, times, oc, start_step=np.int64(start_step), start_time=start_time,
                start_value=np.int64(start_n))
        _series(o, "kinetic_energy", steps, times, ke, ENERGY)
        _series(o, "contacts", steps, times, nc)
        _series(o, "max_overlap", steps, times, np.full(F, np.nan), LENGTH)
        p = f.create_group("parameters")
        ex_r = scene["sample"]["exit_region"]
        has_ob = ld.has_obstacle(scene)
        ob = scene["obstacle"] if has_ob else {}
        mu = {f"mu_{n}": float(meta["surfaces"][n]["mu"]) for n in ld.SURFACES}   # the solver's (analysis/lammps/deck.py:export)
        pa = dict(
            solver_version="lammps", scene_name=str(scene.get("name", "")), width=W, thickness=t,
            aperture=float(scene["silo"]["aperture"]), density=float(scene["grains"].get("density", 1.0)),
            exit_y=float(rc["exit_y"]), top_y=float(rc["top_y"]), dt=dt,
            exit_margin=float(ex_r["margin"]), exit_half_height=float(ex_r["half_height"]),
            obstacle_h_o=float(ob["h_o"]) if has_ob else np.nan,
            obstacle_diameter=float(ob["diameter"]) if has_ob else np.nan,
            # the centre of each shape is the solver's definition (its sets carry it); the outline
            # itself is particles/obstacle, the bumps the solver laid
            obstacle_centre_y=np.nan,
            obstacle_shape=str(ob.get("shape", "circle")) if has_ob else "none",   # as the solver writes it
            obstacle_rotation=float(ob.get("rotation", 0.0)) if has_ob else np.nan,
            obstacle_height=float(ob["height"]) if "height" in ob else np.nan,
            **mu,
        )
        for k, v in pa.items():
            p.attrs[k] = _fixed(v) if isinstance(v, str) else v
        p.create_dataset("scene", data=_fixed(scene_text))
    os.replace(tmp, path)


def convert(run_dir, out_pattern):
    with open(os.path.join(run_dir, "meta.json")) as fh:
        meta = json.load(fh)
    scene, text = ld.load_scene(os.path.join(run_dir, "scene.yaml"))
    frames_dump = read_dump(os.path.join(run_dir, "exit.dump"))
    obs = read_obs(os.path.join(run_dir, "obs.txt"))
    F, K, S = int(meta["frames"]), int(meta["frame_interval"]), int(meta["sets"])
    obp = os.path.join(run_dir, "obstacle.txt")
    with open(obp) as fh:
        body = [ln for ln in fh if ln.strip() and not ln.startswith("#")]
    ob = np.loadtxt(body, ndmin=2).reshape(-1, 4) if body else np.zeros((0, 4))
    obstacle = (ob[:, :3], ob[:, 3])
    version = lammps_version(run_dir)
    out = []
    for s in range(S):
        steps_rel = [(s * F + k) * K for k in range(1, F + 1)]
        missing = [x for x in steps_rel if x not in obs]
        if missing:
            raise ValueError(f"{run_dir}: obs.txt lacks steps {missing[:3]}... (run incomplete?)")
        path = out_pattern.format(s)
        write_set(path, scene, text, meta, frames_dump, obs, steps_rel, s * F * K, obstacle, version)
        out.append(path)
    return out


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--run-dir", required=True)
    p.add_argument("--out", required=True, help="pattern with {} for the set index, e.g. DIR/set_{:03d}.h5")
    a = p.parse_args(argv)
    for path in convert(a.run_dir, a.out):
        print(f"lammps_convert: wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

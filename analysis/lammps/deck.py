"""Translate a silo scene (docs/scene.md) and optionally a state file (docs/output-format.md)
into a LAMMPS input deck and data file.

This is the library behind `python3 -m analysis.lammps.export`; the translation of every physical parameter is
documented in docs/lammps.md. Nothing here imports LAMMPS: the deck is plain text and runs on the
Debian `lmp` (29 Sep 2021, GRANULAR package) or on any cluster build with the GRANULAR package.

Units: LAMMPS `lj` units with d = 1, rho = 1, g = 1, i.e. exactly the scene's reduced units.
`atom_style sphere` gives a grain of diameter d_i and density rho the mass rho*pi*d_i^3/6.
"""
from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass, field

import numpy as np
import yaml

# atom types in the deck
TYPE_GRAIN = 1
TYPE_OBSTACLE = 2

# thickness of the two blocks that make the base (see docs/lammps.md, "The base and its aperture")
BASE_BLOCK_THICKNESS = 0.1


# --------------------------------------------------------------------------------------- scene
class SceneLoader(yaml.SafeLoader):
    """PyYAML follows YAML 1.1, where `1.0e6` (no sign in the exponent) is a string; the scene
    files use YAML 1.2 floats. This loader reads them as floats."""


SceneLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    __import__("re").compile(r"""^(?:[-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
    |[-+]?(?:[0-9][0-9_]*)(?:[eE][-+]?[0-9]+)
    |\.[0-9_]+(?:[eE][-+]?[0-9]+)?
    |[-+]?\.(?:inf|Inf|INF)
    |\.(?:nan|NaN|NAN))$""", __import__("re").X),
    list("-+0123456789."))


def load_yaml(text):
    return yaml.load(text, Loader=SceneLoader)


def load_scene(path):
    with open(path) as fh:
        text = fh.read()
    scene = load_yaml(text)
    if not isinstance(scene, dict):
        raise ValueError(f"{path}: not a scene mapping")
    return scene, text


def scene_from_text(text):
    return load_yaml(text)


def has_obstacle(scene):
    ob = scene.get("obstacle")
    return isinstance(ob, dict)


# The silo's surfaces (their names: the one Python list, analysis.scene); the deck places and
# parameterises its walls from `silo check --format json` (its `surfaces` and `contacts`), never from
# silo: or surfaces: of the scene.
from analysis.scene import SURFACES
AXES = "xyz"


@dataclass(frozen=True)
class Law:
    """One linear spring-dashpot law with history, in the order fix wall/gran and the pair style take it."""
    k_n: float
    k_t: float
    gamma_n: float
    gamma_t: float
    mu: float

    def args(self):
        return f"{_f(self.k_n)} {_f(self.k_t)} {_f(self.gamma_n)} {_f(self.gamma_t)} {_f(self.mu)}"


# The solver's laws (silo check --format json: laws) as LAMMPS names them: the same arguments
# (Kn Kt gamma_n gamma_t mu dampflag) for pair_style gran/<style> and fix wall/gran <style>.
LAMMPS_STYLES = {"linear_spring_dashpot": "hooke/history", "hertz_history": "hertz/history"}


def lammps_style(check, where):
    """The LAMMPS granular style of the scene's law (silo check --format json: `law`)."""
    law = check.get("law", "linear_spring_dashpot")
    if law not in LAMMPS_STYLES:
        raise ValueError(f"{where}: contact.law {law!r} has no LAMMPS style here (the deck knows "
                         f"{', '.join(LAMMPS_STYLES)})")
    return LAMMPS_STYLES[law]


def solver_law(check, between, where):
    """The Law of one contact ('grain-grain', 'grain-base', 'grain-obstacle') as the solver sets it:
    `contacts[...]["parameters"]` of silo check --format json (each surface's own, or contact:'s)."""
    for c in check["contacts"]:
        if c["between"] == between:
            p = c.get("parameters")
            if not isinstance(p, dict) or not all(k in p for k in ("k_n", "k_t", "gamma_n", "gamma_t", "mu")):
                raise ValueError(f"{where}: silo check --format json gives contact {between!r} without parameters "
                                 "k_n, k_t, gamma_n, gamma_t, mu (a solver older than the surfaces' JSON?)")
            return Law(*(float(p[k]) for k in ("k_n", "k_t", "gamma_n", "gamma_t", "mu")))
    raise ValueError(f"{where}: silo check --format json gives no contact {between!r} "
                     f"(it gives {', '.join(c['between'] for c in check['contacts'])})")


@dataclass(frozen=True)
class Plane:
    """One of the silo's planes, as fix wall/gran takes it: normal along a coordinate axis, grains on the
    side it points to (sign +1: the lower wall of its axis), at coordinate `at` on that axis; the base's
    aperture, a slot of half width `half_aperture` centred at `centre` on the axis `across`."""
    name: str
    axis: str
    sign: int
    at: float
    law: Law
    half_aperture: float = 0.0
    across: str = ""
    centre: float = 0.0
    amplitude: float = 0.0    # its oscillation along the normal, amplitude sin(2 pi frequency t) (the base's)
    frequency: float = 0.0


def _axis_of(vector, what, where):
    """(axis letter, sign) of a unit coordinate vector; anything else refused (LAMMPS' wall/gran planes
    and region blocks are xplane / yplane / zplane)."""
    v = np.asarray(vector, dtype=float)
    k = int(np.argmax(np.abs(v)))
    if v.shape != (3,) or abs(abs(v[k]) - 1.0) > 1e-12 or np.count_nonzero(v) != 1:
        raise ValueError(f"{where}: {what} = {list(vector)} is not a coordinate axis: the deck's fix wall/gran "
                         "takes planes normal to x, y or z only")
    return AXES[k], 1 if v[k] > 0 else -1


def silo_planes(check, where):
    """{name: Plane} of the solver's front, rear, left, right and base (silo check --format json:
    `surfaces` for the geometry, contacts `grain-<name>` for the law). where: the scene file, for errors."""
    got = {s.get("name"): s for s in check.get("surfaces", [])}
    missing = [n for n in SURFACES if n not in got]
    if missing:
        raise ValueError(f"{where}: silo check --format json gives no surface {', '.join(missing)} "
                         f"(it gives {', '.join(map(str, got)) or 'no surfaces list: a solver before it'})")
    planes = {}
    for n in SURFACES:
        s = got[n]
        axis, sign = _axis_of(s["normal"], f"surfaces {n}: normal", where)
        at = float(s["point"][AXES.index(axis)])
        extra = {}
        if float(s.get("half_aperture", 0.0)) > 0.0:
            across, _ = _axis_of(s["across"], f"surfaces {n}: across", where)
            extra = dict(half_aperture=float(s["half_aperture"]), across=across,
                         centre=float(s["point"][AXES.index(across)]))
        motion = s.get("motion") or {}
        if float(motion.get("amplitude", 0.0)) > 0.0:
            if n != "base":
                raise ValueError(f"{where}: the solver's {n} surface moves: the deck moves only the base's blocks")
            extra.update(amplitude=float(motion["amplitude"]), frequency=float(motion["frequency"]))
        planes[n] = Plane(n, axis, sign, at, solver_law(check, f"grain-{n}", where), **extra)
    base = planes["base"]
    if (base.axis, base.sign) != ("y", 1) or base.across != "x":
        raise ValueError(f"{where}: the solver's base is normal to {base.axis} ({base.sign:+d}) with its aperture "
                         f"across {base.across or 'nothing'}: the deck's base blocks lie under y = const with the "
                         "aperture across x (y is the periodic recirculation)")
    rim = got["base"].get("rim_axis")
    if rim is not None and _axis_of(rim, "surfaces base: rim_axis", where)[0] != "z":
        raise ValueError(f"{where}: the aperture's edges run along {list(rim)}: the deck's block edges run along z")
    return planes


def wall_pairs(planes, where):
    """The side planes in pairs along one axis, (lower, upper) by their normals (+, -), in the order of
    SURFACES: [(front, rear), (left, right)] for the silo."""
    sides = [planes[n] for n in SURFACES if n != "base"]
    pairs = []
    for axis in dict.fromkeys(p.axis for p in sides):
        on = [p for p in sides if p.axis == axis]
        lo, hi = [p for p in on if p.sign > 0], [p for p in on if p.sign < 0]
        if len(lo) != 1 or len(hi) != 1:
            raise ValueError(f"{where}: the solver's planes normal to {axis} are {', '.join(p.name for p in on)}: "
                             f"the deck expects one facing +{axis} and one facing -{axis}")
        pairs.append((lo[0], hi[0]))
    return pairs


def read_obstacle(path):
    """The obstacle's bumps (positions [M, 3], diameters [M]) the solver wrote: a state file's
    obstacle/position with attribute bump_diameter (format version 2), or a sample set's
    particles/obstacle. Readers take the outline from here, never recompute it. None where the file
    has no obstacle."""
    import h5py

    with h5py.File(path, "r") as f:
        if "particles/obstacle" in f:
            g = f["particles/obstacle"]
            pos = np.asarray(_value(g["position"]), dtype=float).reshape(-1, 3)
            return pos, np.asarray(_value(g["diameter"]), dtype=float).reshape(-1)
        if "obstacle/position" in f:
            ds = f["obstacle/position"]
            b = f["obstacle"].attrs.get("bump_diameter", ds.attrs.get("bump_diameter"))
            if b is None:
                raise ValueError(f"{path}: obstacle/position without the attribute obstacle/bump_diameter")
            pos = np.asarray(ds[...], dtype=float).reshape(-1, 3)
            return pos, np.full(len(pos), float(b))
    return None


def _value(node):
    import h5py

    return node["value"][()] if isinstance(node, h5py.Group) else node[()]


def obstacle_bumps(scene, state_path=None, obstacle_from=None, scene_path="scene"):
    """(positions, diameters, where from) of the deck's frozen bump grains: from `obstacle_from` (a
    state or sample set) if given, else from the state file; none where the scene has no obstacle."""
    if not has_obstacle(scene):
        return np.zeros((0, 3)), np.zeros(0), "none (the scene has no obstacle)"
    source = obstacle_from or state_path
    if source is None:
        raise ValueError(f"{scene_path}: the scene has an obstacle, whose bumps the solver lays: give --obstacle-from "
                         "(a state file or sample set of this scene)")
    got = read_obstacle(source)
    if got is None:
        raise ValueError(f"{source}: no obstacle/position (nor particles/obstacle): a state of a scene "
                         "without obstacle (the fill?) or written before state format 2; give --obstacle-from "
                         f"a state or sample set of {scene_path}")
    pos, dia = got
    b = float(scene["obstacle"]["bump_diameter"])
    if len(dia) == 0 or not np.allclose(dia, b, rtol=1e-12, atol=0):
        raise ValueError(f"{source}: its obstacle bumps (diameter {np.unique(dia)}) are not this scene's "
                         f"({scene_path}: obstacle.bump_diameter = {b:g})")
    return pos, dia, f"file {source}"


# --------------------------------------------------------------------------------------- state
@dataclass
class Grains:
    ids: np.ndarray
    position: np.ndarray
    velocity: np.ndarray
    omega: np.ndarray
    diameter: np.ndarray
    step: int = 0
    time: float = 0.0
    outflow_mass: float = 0.0
    outflow_count: int = 0
    outlet_open: bool = True
    stage: str = ""
    scene_text: str | None = None
    notes: list = field(default_factory=list)


def read_state(path):
    """Read a silo state file (docs/output-format.md). Tangential histories are NOT imported:
    LAMMPS' fix neigh/history cannot be seeded from outside, so every contact restarts with zero
    tangential spring; this is a transient of about one collision time."""
    import h5py

    with h5py.File(path, "r") as f:
        fmt = f.attrs.get("format", b"")
        if isinstance(fmt, bytes):
            fmt = fmt.decode()
        if fmt != "silo-state":
            raise ValueError(f"{path}: attribute format is {fmt!r}, expected 'silo-state'")
        g = f["grains"]
        ids = np.asarray(g["id"][...], dtype=np.int64)
        gr = Grains(
            ids=ids,
            position=np.asarray(g["position"][...], dtype=float),
            velocity=np.asarray(g["velocity"][...], dtype=float),
            omega=np.asarray(g["omega"][...], dtype=float),
            diameter=np.asarray(g["diameter"][...], dtype=float),
            step=int(f.attrs.get("step", 0)),
            time=float(f.attrs.get("time", 0.0)),
            outlet_open=bool(int(f.attrs.get("outlet_open", 1))),
        )
        st = f.attrs.get("stage", b"")
        gr.stage = st.decode() if isinstance(st, bytes) else str(st)
        if "counters" in f:
            gr.outflow_mass = float(f["counters"].attrs.get("outflow_mass", 0.0))
            gr.outflow_count = int(f["counters"].attrs.get("outflow_count", 0))
        if "scene" in f:
            s = f["scene"][()]
            gr.scene_text = s.decode() if isinstance(s, bytes) else str(s)
        npairs = len(f["contacts/pairs"]) if "contacts/pairs" in f else 0
        if npairs:
            gr.notes.append(
                f"{npairs} tangential contact histories in the state are not imported (LAMMPS starts them at zero)"
            )
    return gr


def outside_outline(obs_pos, obs_dia, clearance):
    """A test of (x, y) points: farther than `clearance` outside the obstacle's outline (analysis.h5md's
    obstacle_outline, the bumps' envelope: the shapes are convex), so that a lattice grain lands neither
    on nor inside the obstacle."""
    if len(obs_pos) == 0:
        return lambda x, y: True
    from analysis.h5md import obstacle_outline, outside_distance

    outline = obstacle_outline(obs_pos, obs_dia)
    return lambda x, y: outside_distance(outline, (x, y)) > clearance


def lattice_fill(scene, obs_pos=np.zeros((0, 3)), obs_dia=np.zeros(0)):
    """Loose lattice of `grains.count` grains above the closed base, avoiding the obstacle (its bumps'
    outline), for a deck that fills the silo itself (no state file). Diameters uniform in [min, max]
    with the scene's seed (numpy's generator: not the solver's stream, so not the same packing)."""
    g = scene["grains"]
    n = int(g["count"])
    dmin, dmax = float(g["diameter_min"]), float(g["diameter_max"])
    rng = np.random.default_rng(int(g.get("seed", 1)))
    dia = rng.uniform(dmin, dmax, n)
    W = float(scene["silo"]["width"])
    t = float(scene["silo"]["thickness"])
    a = 1.05 * dmax
    xs = np.arange(-0.5 * W + 0.5 * a, 0.5 * W - 0.5 * a + 1e-9, a)
    clear = outside_outline(obs_pos, obs_dia, 0.5 * a + 0.05)
    pos = []
    row = 0
    while len(pos) < n:
        y = 0.5 * a + 0.02 + row * a
        shift = 0.25 * a if row % 2 else 0.0
        for x in xs:
            xx = min(x + shift, 0.5 * W - 0.5 * a)
            if not clear(xx, y):
                continue
            pos.append((xx, y, 0.5 * t))
            if len(pos) == n:
                break
        row += 1
    pos = np.asarray(pos)
    pos[:, 0] += rng.uniform(-0.01, 0.01, n)
    z = np.zeros((n, 3))
    return Grains(ids=np.arange(n, dtype=np.int64), position=pos, velocity=z.copy(), omega=z.copy(),
                  diameter=dia, outlet_open=False, stage="lattice")


# --------------------------------------------------------------------------------------- deck
@dataclass
class DeckOptions:
    mode: str = "sample"             # sample | run | full
    frames: int = 1000               # frames per set (sample, full)
    frame_interval: int = 100        # steps between frames
    sets: int = 1                    # number of sets
    steps: int = 1000                # mode run
    equilibrate_time: float | None = None   # mode full (default: scene equilibrate.time)
    thermo_every: int = 10000
    data_file: str = "data.silo"
    write_final: bool = True
    balance: bool = True


def _f(x):
    """A float for the deck, exactly round-tripping."""
    return repr(float(x))


def box_bounds(scene, grains=None):
    W = float(scene["silo"]["width"])
    t = float(scene["silo"]["thickness"])
    rc = scene["recirculation"]
    ylo, yhi = float(rc["exit_y"]), float(rc["top_y"])
    if grains is not None and len(grains.position):
        top = float(np.max(grains.position[:, 1] + grains.diameter))
        yhi = max(yhi, top + 1.0)
    return (-0.5 * W - 1.0, 0.5 * W + 1.0), (ylo, yhi), (-1.0, t + 1.0)


def wrap_y(scene, y):
    rc = scene["recirculation"]
    lo, hi = float(rc["exit_y"]), float(rc["top_y"])
    L = hi - lo
    return lo + np.mod(np.asarray(y) - lo, L)


def write_data(path, scene, grains, obs_pos, obs_dia, box=None):
    """LAMMPS data file, atom_style sphere: `id type diameter density x y z`, Velocities
    `id vx vy vz wx wy wz`. Moving grains get ids 1..N in the state's id order (LAMMPS id =
    silo id + 1); obstacle grains N+1..N+M, type 2."""
    rho = float(scene["grains"].get("density", 1.0))
    (xlo, xhi), (ylo, yhi), (zlo, zhi) = box if box is not None else box_bounds(scene, grains)
    n, m = len(grains.ids), len(obs_pos)
    pos = grains.position.copy()
    if grains.stage != "lattice":
        pos[:, 1] = wrap_y(scene, pos[:, 1])
    order = np.argsort(grains.ids, kind="stable")
    lines = [
        f"LAMMPS data file: scene {scene.get('name', '?')} (written by analysis/lammps/export.py)",
        "",
        f"{n + m} atoms",
        f"{2 if m else 1} atom types",
        "",
        f"{_f(xlo)} {_f(xhi)} xlo xhi",
        f"{_f(ylo)} {_f(yhi)} ylo yhi",
        f"{_f(zlo)} {_f(zhi)} zlo zhi",
        "",
        "Atoms # sphere",
        "",
    ]
    for k, i in enumerate(order):
        p = pos[i]
        lines.append(f"{k + 1} {TYPE_GRAIN} {_f(grains.diameter[i])} {_f(rho)} {_f(p[0])} {_f(p[1])} {_f(p[2])}")
    for j in range(m):
        p = obs_pos[j]
        lines.append(f"{n + j + 1} {TYPE_OBSTACLE} {_f(obs_dia[j])} {_f(rho)} {_f(p[0])} {_f(p[1])} {_f(p[2])}")
    lines += ["", "Velocities", ""]
    for k, i in enumerate(order):
        v, w = grains.velocity[i], grains.omega[i]
        lines.append(f"{k + 1} {_f(v[0])} {_f(v[1])} {_f(v[2])} {_f(w[0])} {_f(w[1])} {_f(w[2])}")
    for j in range(m):
        lines.append(f"{n + j + 1} 0 0 0 0 0 0")
    with open(path, "w") as fh:
        fh.write("\n".join(lines) + "\n")
    return order


def _wall(fix_id, law: Law, wallstyle, style):
    """fix wall/gran with the surface's own law (m_e = grain mass, R_e = grain radius in LAMMPS' walls)."""
    return f"fix {fix_id} mobile wall/gran {style} {law.args()} 1 {wallstyle}"


def _plane_pair(a, lo: Plane, hi: Plane, style):
    """Two parallel planes (lower, upper): one fix where their laws agree (one loop over the grains, not two)."""
    planes = f"{lo.axis}plane"
    if lo.law == hi.law:
        a(_wall(f"wall_{lo.name}_{hi.name}", lo.law, f"{planes} {_f(lo.at)} {_f(hi.at)}", style))
    else:
        a(_wall(f"wall_{lo.name}", lo.law, f"{planes} {_f(lo.at)} NULL", style))
        a(_wall(f"wall_{hi.name}", hi.law, f"{planes} NULL {_f(hi.at)}", style))


def derived_lines(check):
    """The deck's comment lines with the solver's t_c and e_n of each contact (silo check --format json)."""
    return ["# derived by the solver (silo check --format json, grains of d = 1):"] + [
        f"#   {c['between']}: m_e = {c['m_e']:.6g}, t_c = {c['t_c']:.6g}, e_n = {c['e_n']:.6f}"
        for c in check["contacts"]]


def write_deck(path, scene, grains, opts: DeckOptions, n_obstacle: int, check: dict, box=None, scene_path="scene"):
    """in.silo. check: the solver's `silo check --format json` of the scene (analysis.contacts): the walls'
    planes, every law, the header's t_c and e_n. scene_path names the scene in errors."""
    law = solver_law(check, "grain-grain", scene_path)
    style = lammps_style(check, scene_path)
    planes = silo_planes(check, scene_path)
    D = float(scene["silo"]["aperture"])
    rc = scene["recirculation"]
    exit_y, top_y = float(rc["exit_y"]), float(rc["top_y"])
    L = top_y - exit_y
    dt = float(scene["integration"]["dt"])
    skin = float(scene["integration"].get("skin", 0.2))
    g = float(scene.get("gravity", 1.0))
    ex = scene["sample"]["exit_region"]
    xr, yr = 0.5 * D + float(ex["margin"]), float(ex["half_height"])
    if has_obstacle(scene):
        if solver_law(check, "grain-obstacle", scene_path) != law:
            raise NotImplementedError(
                f"{scene_path}: obstacle.mu (or its own k_n, gamma_n, k_t, gamma_t) differs from contact:'s: "
                f"pair_style gran/{style} has a single law; use pair_style granular with per-type pair_coeff "
                "(not generated)")
    (bxlo, bxhi), (bylo, byhi), (bzlo, bzhi) = box if box is not None else box_bounds(scene, grains)
    L_ = []
    a = L_.append
    a(f"# LAMMPS input deck for silo scene '{scene.get('name', '?')}', mode {opts.mode}")
    a("# written by analysis/lammps/export.py; the translation is explained in docs/lammps.md")
    for line in derived_lines(check):
        a(line)
    for note in grains.notes:
        a(f"# NOTE: {note}")
    a("")
    a("# ---- knobs: override with  lmp -var NAME VALUE")
    a(f"variable frames   index {opts.frames}")
    a(f"variable interval index {opts.frame_interval}")
    a(f"variable sets     index {opts.sets}")
    a(f"variable steps    index {opts.steps}")
    a(f"variable datafile index {opts.data_file}")
    a("")
    a("units lj")
    a("atom_style sphere")
    a("dimension 3")
    a("boundary f p f                  # y periodic: exit_y .. top_y is the recirculation")
    a("newton off")
    a("comm_modify vel yes")
    a("processors * * 1")
    a("read_data ${datafile}")
    a(f"group mobile type {TYPE_GRAIN}")
    if n_obstacle:
        a(f"group obstacle type {TYPE_OBSTACLE}")
    a("")
    a(f"neighbor {_f(skin)} bin")
    excl = f" exclude type {TYPE_OBSTACLE} {TYPE_OBSTACLE}" if n_obstacle else ""
    a(f"neigh_modify delay 0 every 1 check yes{excl}")
    a("# the solver's law: Kn Kt gamma_n gamma_t mu dampflag=1 (gamma_t explicit; LAMMPS' default is gamma_n/2);")
    a("# hooke/history is the Silbert law, Eqs (1)-(2); hertz/history the same terms times sqrt(delta R_e)")
    a(f"pair_style gran/{style} {law.args()} 1")
    a("pair_coeff * *")
    a(f"timestep {_f(dt)}")
    a("")
    a("fix integrate mobile nve/sphere")
    a(f"fix gravity mobile gravity {_f(g)} vector 0 -1 0")
    if n_obstacle:
        a("# obstacle bumps: frozen, not integrated; the pair style then uses m_e = moving grain's mass")
        a("fix freeze obstacle freeze")
    a("# surfaces, each with its own law (scene surfaces:): front z = 0, rear z = t, left x = -W/2,")
    a("# right x = +W/2 (m_e = grain mass)")
    for lo, hi in wall_pairs(planes, scene_path):
        _plane_pair(a, lo, hi, style)
    h = BASE_BLOCK_THICKNESS
    base_plane = planes["base"]
    base, y0 = base_plane.law, base_plane.at
    edge_lo, edge_hi = base_plane.centre - base_plane.half_aperture, base_plane.centre + base_plane.half_aperture

    # A vibrating base: its blocks move as one region displacement along y, the solver's u(t) =
    # A sin(2 pi f t) on the solver's clock (the state's time plus LAMMPS' elapsed steps); fix
    # wall/gran/region takes a moving region's velocity at the contact into the force.
    move = ""
    if base_plane.amplitude > 0:
        if opts.mode == "full":
            raise NotImplementedError(f"{scene_path}: surfaces.base.motion in mode full: the solver pours on a still "
                                      "base and a LAMMPS region moves from its first run; export a state instead "
                                      "(mode run or sample)")
        t0 = grains.time
        a(f"variable base_dy equal \"{_f(base_plane.amplitude)}*sin(2*PI*{_f(base_plane.frequency)}*"
          f"({_f(t0)}+elaplong*dt))\"   # the vibrating base (surfaces.base.motion)")
        move = " move NULL v_base_dy NULL"

    def base_open():
        a("# base y = 0 for |x| >= D/2: two thin blocks whose top faces are the base and whose inner top")
        a("# edges are the aperture edges (the base's, with its law); particles are outside them")
        a("# (side out -> exterior surface)")
        a(f"region base_left  block {_f(bxlo - 1)} {_f(edge_lo)} {_f(y0 - h)} {_f(y0)} {_f(bzlo)} {_f(bzhi)} "
          f"side out{move} units box")
        a(f"region base_right block {_f(edge_hi)} {_f(bxhi + 1)} {_f(y0 - h)} {_f(y0)} {_f(bzlo)} {_f(bzhi)} "
          f"side out{move} units box")
        for side in ("left", "right"):
            a(f"fix base_{side} mobile wall/gran/region {style} {base.args()} 1 region base_{side}")

    if grains.outlet_open:
        base_open()
    else:
        a("# outlet closed (state before `silo equilibrate`): the base is one block over the whole width")
        a("# (fix wall/gran yplane is refused in a periodic dimension)")
        a(f"region base_closed block {_f(bxlo - 1)} {_f(bxhi + 1)} {_f(y0 - h)} {_f(y0)} {_f(bzlo)} {_f(bzhi)} "
          f"side out{move} units box")
        a(f"fix base_closed mobile wall/gran/region {style} {base.args()} 1 region base_closed")
    if opts.balance:
        a("fix balance all balance 1000 1.1 shift y 10 1.05   # no-op on one rank")
    a("")
    a("compute ke_t mobile ke")
    a("compute ke_r mobile erotate/sphere")
    a("variable ke equal c_ke_t+c_ke_r")
    a("variable ke_per_grain equal v_ke/count(mobile)")
    a(f"thermo {opts.thermo_every}")
    a("thermo_style custom step time atoms v_ke_per_grain cpu")
    a("thermo_modify norm no lost error")
    a("")
    if opts.mode == "run":
        a("run ${steps}")
    else:
        if opts.mode == "full":
            fill = scene["fill"]
            ylat = float(np.max(grains.position[:, 1])) if len(grains.position) else 0.0
            t_fall = math.sqrt(2.0 * max(ylat, 1.0) / g)
            a("# ---- fill: outlet closed, settle until the mean kinetic energy per grain is below the threshold")
            a(f"run {int(math.ceil(t_fall / dt))}")
            a(f"fix settle all halt 1000 v_ke_per_grain < {_f(fill['kinetic_energy_per_grain'])} error continue")
            a(f"run {int(math.ceil(float(fill['max_time']) / dt))} upto")
            a("unfix settle")
            if byhi > top_y + 1e-9:
                a(f"change_box all y final {_f(exit_y)} {_f(top_y)} units box")
            a("write_data filled.data")
            a("# ---- equilibrate: open the outlet, run a fixed time")
            a("unfix base_closed")
            base_open()
            eq_t = opts.equilibrate_time if opts.equilibrate_time is not None else float(scene["equilibrate"]["time"])
            a(f"run {int(math.ceil(eq_t / dt))}")
            a("write_data equilibrated.data")
            a("reset_timestep 0")
        a("# ---- sample: frames every ${interval} steps; exit-region grains dumped, counters to obs.txt")
        a("compute yu mobile property/atom yu")
        a("fix y0 mobile store/state 0 yu")
        a(f"# net downward crossings of y = 0 since this run began: floor(yu0/L) - floor(yu/L), L = {L!r}")
        a(f"variable cross_n atom floor(f_y0/{_f(L)})-floor(c_yu/{_f(L)})")
        a("variable cross_m atom mass*v_cross_n")
        a("compute out_m mobile reduce sum v_cross_m")
        a("compute out_n mobile reduce sum v_cross_n")
        a("compute ncontact all contact/atom")
        a("compute ncontact_sum all reduce sum c_ncontact")
        a("variable outflow_mass equal c_out_m")
        a("variable outflow_count equal c_out_n")
        a("variable contacts equal c_ncontact_sum/2")
        a("fix obs all ave/time ${interval} 1 ${interval} v_outflow_mass v_outflow_count v_ke v_contacts "
          "file obs.txt format ' %.12g'")
        a("dump exit mobile custom ${interval} exit.dump id diameter x y z vx vy vz")
        a(f"dump_modify exit sort id format float %.10g thresh x >= {_f(-xr)} thresh x <= {_f(xr)} "
          f"thresh y >= {_f(-yr)} thresh y <= {_f(yr)}")
        a("variable nsteps equal v_frames*v_sets*v_interval")
        a("run ${nsteps}")
    if opts.write_final:
        a("write_data final.data")
    with open(path, "w") as fh:
        fh.write("\n".join(L_) + "\n")


def export(scene_path, out_dir, state_path=None, obstacle_from=None, opts=None, *, solver):
    """Write DIR/in.silo, DIR/data.silo and DIR/meta.json. Returns the meta dict. The obstacle's bumps
    come from `obstacle_from` or the state (obstacle_bumps); the walls' planes, every law and the header's
    t_c and e_n from `solver` (build/bin/silo: silo check --format json), which refuses a bad scene
    before anything is written."""
    from analysis.contacts import solver_check

    if not solver:
        raise ValueError(f"{scene_path}: no solver: the deck's walls and laws are the solver's "
                         "(silo check --format json); give --solver build/bin/silo")
    opts = opts or DeckOptions()
    scene, text = load_scene(scene_path)
    check = solver_check(solver, scene_path)
    if opts.mode == "full" and state_path:
        raise ValueError(f"{scene_path}: mode full fills the silo itself: give no state (got {state_path})")
    if opts.mode != "full" and not state_path:
        raise ValueError(f"{scene_path}: mode {opts.mode} needs a state file (or use mode full)")
    obs_pos, obs_dia, obstacle_source = obstacle_bumps(scene, state_path, obstacle_from, scene_path)
    grains = read_state(state_path) if state_path else lattice_fill(scene, obs_pos, obs_dia)
    os.makedirs(out_dir, exist_ok=True)
    box = box_bounds(scene, grains if opts.mode == "full" else None)
    np.savetxt(os.path.join(out_dir, "obstacle.txt"), np.column_stack([obs_pos, obs_dia]).reshape(-1, 4),
               header="x y z diameter (frozen obstacle grains, LAMMPS type 2)")
    order = write_data(os.path.join(out_dir, opts.data_file), scene, grains, obs_pos, obs_dia, box)
    write_deck(os.path.join(out_dir, "in.silo"), scene, grains, opts, len(obs_pos), check, box, scene_path)
    law = solver_law(check, "grain-grain", scene_path)
    meta = {
        "scene_name": scene.get("name"),
        "scene_path": os.path.abspath(scene_path),
        "state_path": os.path.abspath(state_path) if state_path else None,
        "mode": opts.mode,
        "frames": opts.frames,
        "frame_interval": opts.frame_interval,
        "sets": opts.sets,
        "steps": opts.steps,
        "dt": float(scene["integration"]["dt"]),
        "start_step": 0 if opts.mode == "full" else grains.step,
        "start_time": 0.0 if opts.mode == "full" else grains.time,
        "start_outflow_mass": 0.0 if opts.mode == "full" else grains.outflow_mass,
        "start_outflow_count": 0 if opts.mode == "full" else grains.outflow_count,
        "grains": int(len(grains.ids)),
        "obstacle_grains": int(len(obs_pos)),
        "obstacle_source": obstacle_source,
        "silo_ids_in_lammps_order": [int(i) for i in grains.ids[order]],
        "notes": grains.notes,
        "pair": {"k_n": law.k_n, "k_t": law.k_t, "gamma_n": law.gamma_n, "gamma_t": law.gamma_t, "mu": law.mu},
        "surfaces": {n: vars(p.law) for n, p in silo_planes(check, scene_path).items()},
        "contacts": check["contacts"],
    }
    with open(os.path.join(out_dir, "scene.yaml"), "w") as fh:
        fh.write(text)
    with open(os.path.join(out_dir, "meta.json"), "w") as fh:
        json.dump(meta, fh, indent=1)
    return meta

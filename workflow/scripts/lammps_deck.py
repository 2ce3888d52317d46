"""Translate a silo scene (docs/scene.md) and optionally a state file (docs/output-format.md)
into a LAMMPS input deck and data file.

This is the library behind `lammps_export.py`; the translation of every physical parameter is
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


def obstacle_centre_y(scene):
    ob = scene["obstacle"]
    ref = ob.get("h_o_reference", "lowest_point")
    if ref == "lowest_point":
        return float(ob["h_o"]) + 0.5 * float(ob["diameter"])
    if ref == "centre":
        return float(ob["h_o"])
    raise ValueError(f"obstacle.h_o_reference: unknown value {ref!r}")


def obstacle_grains(scene):
    """Fixed bump grains of the obstacle, rebuilt from the scene (state files do not store them).

    Rule (the solver's, solver/src/obstacle.cpp, mirrored here): centres on a ring of radius
    (d_o - b)/2 about the obstacle axis (x = 0, y = centre), so that the outer envelope has
    diameter d_o; per ring max(3, floor(2 pi ring / b)) bumps evenly spaced (arc between centres
    >= b, i.e. touching or nearly); across the thickness max(1, ceil((t - b)/b) + 1) layers from
    z = b/2 to z = t - b/2, evenly spaced (touching each other and the front/rear walls), not
    staggered. A sample set's /particles/obstacle is authoritative: prefer
    `read_obstacle_from_set` (--obstacle-from) whenever one is available.
    """
    if not has_obstacle(scene):
        return np.zeros((0, 3)), np.zeros(0)
    ob = scene["obstacle"]
    d_o = float(ob["diameter"])
    b = float(ob.get("bump_diameter", 0.3))
    t = float(scene["silo"]["thickness"])
    ring = 0.5 * (d_o - b)
    yc = obstacle_centre_y(scene)
    per_ring = max(3, int(math.floor(2.0 * math.pi * ring / b)))
    layers = max(1, int(math.ceil((t - b) / b - 1e-9)) + 1)
    dz = (t - b) / (layers - 1) if layers > 1 else 0.0
    pos = []
    for k in range(layers):
        z = 0.5 * b + k * dz if layers > 1 else 0.5 * t
        for j in range(per_ring):
            a = -0.5 * math.pi + 2.0 * math.pi * j / per_ring   # from the lowest point, as the solver
            pos.append((ring * math.cos(a), yc + ring * math.sin(a), z))
    pos = np.asarray(pos, dtype=float)
    return pos, np.full(len(pos), b)


def read_obstacle_from_set(path):
    import h5py

    with h5py.File(path, "r") as f:
        if "particles/obstacle" not in f:
            return np.zeros((0, 3)), np.zeros(0)
        g = f["particles/obstacle"]
        pos = np.asarray(g["position"][...], dtype=float)
        dia = np.asarray(g["diameter"][...], dtype=float)
    return pos, dia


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


def lattice_fill(scene):
    """Loose lattice of `grains.count` grains above the closed base, avoiding the obstacle, for a
    deck that fills the silo itself (no state file). Diameters uniform in [min, max] with the
    scene's seed (numpy's generator: not the solver's stream, so not the same packing)."""
    g = scene["grains"]
    n = int(g["count"])
    dmin, dmax = float(g["diameter_min"]), float(g["diameter_max"])
    rng = np.random.default_rng(int(g.get("seed", 1)))
    dia = rng.uniform(dmin, dmax, n)
    W = float(scene["silo"]["width"])
    t = float(scene["silo"]["thickness"])
    a = 1.05 * dmax
    xs = np.arange(-0.5 * W + 0.5 * a, 0.5 * W - 0.5 * a + 1e-9, a)
    obst = None
    if has_obstacle(scene):
        obst = (obstacle_centre_y(scene), 0.5 * float(scene["obstacle"]["diameter"]))
    pos = []
    row = 0
    while len(pos) < n:
        y = 0.5 * a + 0.02 + row * a
        shift = 0.25 * a if row % 2 else 0.0
        for x in xs:
            xx = min(x + shift, 0.5 * W - 0.5 * a)
            if obst is not None and math.hypot(xx, y - obst[0]) < obst[1] + 0.5 * a + 0.05:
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


def contact_params(scene):
    c = scene["contact"]
    kn, kt = float(c["k_n"]), float(c["k_t"])
    gn, gt = float(c["gamma_n"]), float(c["gamma_t"])
    return kn, kt, gn, gt, float(c["mu"])


def collision_time(kn, gamma_n, m_eff):
    w2 = kn / m_eff - 0.25 * gamma_n ** 2
    if w2 <= 0:
        raise ValueError("overdamped contact: gamma_n^2/4 >= k_n/m_e")
    return math.pi / math.sqrt(w2)


def restitution(kn, gamma_n, m_eff):
    return math.exp(-0.5 * gamma_n * collision_time(kn, gamma_n, m_eff))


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
        f"LAMMPS data file: scene {scene.get('name', '?')} (written by workflow/scripts/lammps_export.py)",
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


def _wall(fix_id, kn, kt, gn, gt, mu, wallstyle):
    """fix wall/gran with the same Silbert law as the pair (m_e = grain mass in LAMMPS' walls)."""
    return (f"fix {fix_id} mobile wall/gran hooke/history {_f(kn)} {_f(kt)} {_f(gn)} {_f(gt)} "
            f"{_f(mu)} 1 {wallstyle}")


def write_deck(path, scene, grains, opts: DeckOptions, n_obstacle: int, box=None):
    kn, kt, gn, gt, mu = contact_params(scene)
    W = float(scene["silo"]["width"])
    t = float(scene["silo"]["thickness"])
    D = float(scene["silo"]["aperture"])
    walls = scene["walls"]
    rc = scene["recirculation"]
    exit_y, top_y = float(rc["exit_y"]), float(rc["top_y"])
    L = top_y - exit_y
    dt = float(scene["integration"]["dt"])
    skin = float(scene["integration"].get("skin", 0.2))
    g = float(scene.get("gravity", 1.0))
    rho = float(scene["grains"].get("density", 1.0))
    ex = scene["sample"]["exit_region"]
    xr, yr = 0.5 * D + float(ex["margin"]), float(ex["half_height"])
    if has_obstacle(scene):
        mu_ob = float(scene["obstacle"].get("mu", mu))
        if abs(mu_ob - mu) > 1e-12:
            raise NotImplementedError(
                "obstacle.mu differs from contact.mu: pair_style gran/hooke/history has a single "
                "friction coefficient; use pair_style granular with per-type pair_coeff (not generated)")
    (bxlo, bxhi), (bylo, byhi), (bzlo, bzhi) = box if box is not None else box_bounds(scene, grains)
    m1 = rho * math.pi / 6.0
    L_ = []
    a = L_.append
    a(f"# LAMMPS input deck for silo scene '{scene.get('name', '?')}', mode {opts.mode}")
    a("# written by workflow/scripts/lammps_export.py; the translation is explained in docs/lammps.md")
    a(f"# derived (d = 1): t_c grain-grain = {collision_time(kn, gn, m1 / 2):.6g}, "
      f"e_n = {restitution(kn, gn, m1 / 2):.6f}; grain-wall/obstacle t_c = {collision_time(kn, gn, m1):.6g}, "
      f"e_n = {restitution(kn, gn, m1):.6f}")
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
    a("# Silbert law, Eqs (1)-(2): Kn Kt gamma_n gamma_t mu dampflag=1 (gamma_t explicit; LAMMPS' default is gamma_n/2)")
    a(f"pair_style gran/hooke/history {_f(kn)} {_f(kt)} {_f(gn)} {_f(gt)} {_f(mu)} 1")
    a("pair_coeff * *")
    a(f"timestep {_f(dt)}")
    a("")
    a("fix integrate mobile nve/sphere")
    a(f"fix gravity mobile gravity {_f(g)} vector 0 -1 0")
    if n_obstacle:
        a("# obstacle bumps: frozen, not integrated; the pair style then uses m_e = moving grain's mass")
        a("fix freeze obstacle freeze")
    a("# front z = 0, rear z = t, sides x = -W/2, +W/2 (m_e = grain mass)")
    if float(walls["front"]) == float(walls["rear"]):
        a(_wall("wall_front_rear", kn, kt, gn, gt, walls["front"], f"zplane {_f(0.0)} {_f(t)}"))
    else:
        a(_wall("wall_front", kn, kt, gn, gt, walls["front"], f"zplane {_f(0.0)} NULL"))
        a(_wall("wall_rear", kn, kt, gn, gt, walls["rear"], f"zplane NULL {_f(t)}"))
    a(_wall("wall_side", kn, kt, gn, gt, walls["side"], f"xplane {_f(-0.5 * W)} {_f(0.5 * W)}"))
    h = BASE_BLOCK_THICKNESS

    def base_open():
        a("# base y = 0 for |x| >= D/2: two thin blocks whose top faces are the base and whose inner top")
        a("# edges are the aperture edges; particles are outside them (side out -> exterior surface)")
        a(f"region base_left  block {_f(bxlo - 1)} {_f(-0.5 * D)} {_f(-h)} 0.0 {_f(bzlo)} {_f(bzhi)} side out units box")
        a(f"region base_right block {_f(0.5 * D)} {_f(bxhi + 1)} {_f(-h)} 0.0 {_f(bzlo)} {_f(bzhi)} side out units box")
        for side in ("left", "right"):
            a(f"fix base_{side} mobile wall/gran/region hooke/history {_f(kn)} {_f(kt)} {_f(gn)} {_f(gt)} "
              f"{_f(walls['base'])} 1 region base_{side}")

    if grains.outlet_open:
        base_open()
    else:
        a("# outlet closed (state before `silo equilibrate`): the base is one block over the whole width")
        a("# (fix wall/gran yplane is refused in a periodic dimension)")
        a(f"region base_closed block {_f(bxlo - 1)} {_f(bxhi + 1)} {_f(-h)} 0.0 {_f(bzlo)} {_f(bzhi)} side out units box")
        a(f"fix base_closed mobile wall/gran/region hooke/history {_f(kn)} {_f(kt)} {_f(gn)} {_f(gt)} "
          f"{_f(walls['base'])} 1 region base_closed")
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


def export(scene_path, out_dir, state_path=None, obstacle_from=None, opts=None):
    """Write DIR/in.silo, DIR/data.silo and DIR/meta.json. Returns the meta dict."""
    opts = opts or DeckOptions()
    scene, text = load_scene(scene_path)
    os.makedirs(out_dir, exist_ok=True)
    if state_path:
        grains = read_state(state_path)
        if opts.mode == "full":
            raise ValueError("mode full fills the silo itself: give no state")
    else:
        if opts.mode != "full":
            raise ValueError(f"mode {opts.mode} needs a state file (or use mode full)")
        grains = lattice_fill(scene)
    if obstacle_from:
        obs_pos, obs_dia = read_obstacle_from_set(obstacle_from)
        obstacle_source = f"set file {obstacle_from}"
    else:
        obs_pos, obs_dia = obstacle_grains(scene)
        obstacle_source = "rebuilt from the scene (lammps_deck.obstacle_grains)"
    box = box_bounds(scene, grains if opts.mode == "full" else None)
    np.savetxt(os.path.join(out_dir, "obstacle.txt"), np.column_stack([obs_pos, obs_dia]).reshape(-1, 4),
               header="x y z diameter (frozen obstacle grains, LAMMPS type 2)")
    order = write_data(os.path.join(out_dir, opts.data_file), scene, grains, obs_pos, obs_dia, box)
    write_deck(os.path.join(out_dir, "in.silo"), scene, grains, opts, len(obs_pos), box)
    kn, kt, gn, gt, mu = contact_params(scene)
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
        "pair": {"k_n": kn, "k_t": kt, "gamma_n": gn, "gamma_t": gt, "mu": mu},
    }
    with open(os.path.join(out_dir, "scene.yaml"), "w") as fh:
        fh.write(text)
    with open(os.path.join(out_dir, "meta.json"), "w") as fh:
        json.dump(meta, fh, indent=1)
    return meta

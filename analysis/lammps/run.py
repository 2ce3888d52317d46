"""Export a scene + state to LAMMPS, run it, and (mode sample) convert its output to sample sets.

  python3 -m analysis.lammps.run --scene S.yaml --state ST.h5 --work-dir DIR --solver build/bin/silo --mode sample \
                                 --frames F --frame-interval K --sets N --out 'OUT/set={}.h5' [--ranks P]
  python3 -m analysis.lammps.run --scene S.yaml --state ST.h5 --work-dir DIR --solver build/bin/silo --mode run --steps N [--ranks P]

Writes DIR/timing.json: LAMMPS' loop time (setup and file reading excluded), steps, moving grains,
ranks and ns per particle-step = loop_time / (steps * moving grains). One rank runs plain `lmp`;
more run `mpirun -np P lmp` (this Debian build has no OpenMP package, so MPI is LAMMPS' only
parallelism here).
"""
import argparse
import json
import os
import re
import shutil
import subprocess
import sys

from analysis.lammps import convert as lc
from analysis.lammps import deck as ld

LOOP = re.compile(r"Loop time of ([0-9.eE+-]+) on (\d+) procs for (\d+) steps with (\d+) atoms")


def lmp_command(ranks, lmp="lmp"):
    exe = shutil.which(lmp)
    if exe is None:
        raise FileNotFoundError(f"{lmp} (LAMMPS) is not on PATH")
    if ranks <= 1:
        return [exe]
    mpirun = shutil.which("mpirun")
    if mpirun is None:
        raise FileNotFoundError("mpirun not on PATH (needed for --ranks > 1)")
    cmd = [mpirun]
    if hasattr(os, "geteuid") and os.geteuid() == 0:
        cmd.append("--allow-run-as-root")
    return cmd + ["-np", str(ranks), exe]


def parse_loops(log_text):
    return [(float(m[0]), int(m[1]), int(m[2]), int(m[3])) for m in LOOP.findall(log_text)]


def run(scene, state, work_dir, mode, frames=None, interval=None, sets=1, steps=1000, ranks=1,
        out=None, obstacle_from=None, lmp="lmp", extra_vars=None, *, solver):
    sc, _ = ld.load_scene(scene)
    opts = ld.DeckOptions(mode=mode, frames=frames or int(sc["sample"]["frames"]),
                          frame_interval=interval or int(sc["sample"]["frame_interval"]), sets=sets,
                          steps=steps, thermo_every=max(1000, steps if mode == "run" else 10000))
    meta = ld.export(scene, work_dir, state, obstacle_from, opts, solver=solver)
    cmd = lmp_command(ranks, lmp) + ["-in", "in.silo", "-log", "log.lammps", "-screen", "none", "-nocite"]
    for k, v in (extra_vars or {}).items():
        cmd += ["-var", k, str(v)]
    r = subprocess.run(cmd, cwd=work_dir, capture_output=True, text=True)
    log_path = os.path.join(work_dir, "log.lammps")
    log_text = open(log_path).read() if os.path.exists(log_path) else ""
    if r.returncode != 0:
        tail = "\n".join((log_text or r.stdout + r.stderr).splitlines()[-30:])
        raise RuntimeError(f"LAMMPS failed (rc {r.returncode}) in {work_dir}:\n{tail}")
    loops = parse_loops(log_text)
    if not loops:
        raise RuntimeError(f"no 'Loop time' in {log_path}")
    loop_time, procs, nsteps, atoms = loops[-1]
    timing = {
        "engine": "lammps", "mode": mode, "loop_time_s": loop_time, "ranks": procs, "steps": nsteps,
        "atoms": atoms, "moving_grains": meta["grains"], "obstacle_grains": meta["obstacle_grains"],
        "ns_per_particle_step": loop_time * 1e9 / (nsteps * meta["grains"]),
        "lammps_version": (re.search(r"LAMMPS \(([^)]*)\)", log_text) or [None, "?"])[1],
    }
    with open(os.path.join(work_dir, "timing.json"), "w") as fh:
        json.dump(timing, fh, indent=1)
    written = []
    if mode == "sample" and out:
        written = lc.convert(work_dir, out)
    return timing, written


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--scene", required=True)
    p.add_argument("--state", required=True)
    p.add_argument("--work-dir", required=True)
    p.add_argument("--mode", choices=["sample", "run"], default="sample")
    p.add_argument("--frames", type=int)
    p.add_argument("--frame-interval", type=int)
    p.add_argument("--sets", type=int, default=1)
    p.add_argument("--steps", type=int, default=1000)
    p.add_argument("--ranks", type=int, default=1)
    p.add_argument("--out", help="mode sample: pattern of the set files, {} = set index")
    p.add_argument("--obstacle-from", help="a state or sample set whose obstacle bumps to use (default: the state's)")
    p.add_argument("--solver", required=True,
                   help="build/bin/silo: the deck's walls, laws and header's t_c, e_n (silo check --format json)")
    p.add_argument("--lmp", default="lmp")
    a = p.parse_args(argv)
    try:
        timing, written = run(a.scene, a.state, a.work_dir, a.mode, a.frames, a.frame_interval, a.sets,
                              a.steps, a.ranks, a.out, a.obstacle_from, a.lmp, solver=a.solver)
    except (FileNotFoundError, RuntimeError, ValueError, NotImplementedError) as e:
        print(f"lammps_run: {e}", file=sys.stderr)
        return 1
    for w in written:
        print(f"lammps_run: wrote {w}")
    print(f"lammps_run: {timing['steps']} steps, {timing['moving_grains']} grains, {timing['ranks']} rank(s): "
          f"loop {timing['loop_time_s']:.3f} s, {timing['ns_per_particle_step']:.1f} ns/particle-step")
    return 0


if __name__ == "__main__":
    sys.exit(main())

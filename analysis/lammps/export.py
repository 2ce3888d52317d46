"""Scene YAML [+ state HDF5] -> LAMMPS input deck (in.silo), data file (data.silo), meta.json.

  python3 -m analysis.lammps.export --scene S.yaml --state STATE.h5 --out-dir DIR --solver build/bin/silo [--mode sample|run]
                                    [--frames F --frame-interval K --sets S] [--steps N] [--obstacle-from FILE.h5]
  python3 -m analysis.lammps.export --scene S.yaml --mode full --out-dir DIR --solver build/bin/silo [--obstacle-from FILE.h5]
                                                                                   # LAMMPS fills and equilibrates itself

The walls (their planes, the base and its aperture) and every contact law are the solver's:
`silo check --format json` of the scene (--solver), which also puts t_c and e_n in the deck's header.
The obstacle's bumps are those the solver laid: the state's obstacle/position, or --obstacle-from (a
state or a sample set's particles/obstacle; needed in mode full where the scene has an obstacle).

Then:  cd DIR && lmp -in in.silo            (or: mpirun -np P lmp -in in.silo)
Convert the sample output with `python3 -m analysis.lammps.convert`. See docs/lammps.md.
"""
import argparse
import os
import sys

from analysis.lammps import deck as ld


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--scene", required=True)
    p.add_argument("--state")
    p.add_argument("--out-dir", required=True)
    p.add_argument("--mode", choices=["sample", "run", "full"], default="sample")
    p.add_argument("--frames", type=int, help="frames per set (default: scene sample.frames)")
    p.add_argument("--frame-interval", type=int, help="steps between frames (default: scene)")
    p.add_argument("--sets", type=int, default=1)
    p.add_argument("--steps", type=int, default=1000, help="mode run: plain steps")
    p.add_argument("--equilibrate-time", type=float, help="mode full: time after opening the outlet")
    p.add_argument("--obstacle-from", help="state (obstacle/position) or sample set (particles/obstacle) "
                                           "whose bumps to use (default: the state's)")
    p.add_argument("--solver", required=True,
                   help="build/bin/silo: the walls, the laws and the header's t_c, e_n (silo check --format json)")
    p.add_argument("--thermo-every", type=int, default=10000)
    a = p.parse_args(argv)
    scene, _ = ld.load_scene(a.scene)
    opts = ld.DeckOptions(
        mode=a.mode,
        frames=a.frames or int(scene["sample"]["frames"]),
        frame_interval=a.frame_interval or int(scene["sample"]["frame_interval"]),
        sets=a.sets,
        steps=a.steps,
        equilibrate_time=a.equilibrate_time,
        thermo_every=a.thermo_every,
    )
    try:
        meta = ld.export(a.scene, a.out_dir, a.state, a.obstacle_from, opts, solver=a.solver)
    except (ValueError, KeyError, NotImplementedError) as e:
        print(f"lammps_export: {e}", file=sys.stderr)
        return 2
    print(f"lammps_export: {meta['grains']} grains, {meta['obstacle_grains']} obstacle grains -> "
          f"{os.path.join(a.out_dir, 'in.silo')}")
    for n in meta["notes"]:
        print(f"lammps_export: note: {n}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

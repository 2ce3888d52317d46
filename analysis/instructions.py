"""What each pass of the step executes (issue 19, item 1): bench/instructions.sh's callgrind counts, read.

    /usr/bin/python3 -m analysis.instructions ANNOTATE --scene NAME --particle-steps N

ANNOTATE is `callgrind_annotate --inclusive=yes` of a `silo run` (each function's cost with what it
calls). Its "Events shown" line names the columns. Each pass is the sum of its functions' lines (not
their OpenMP bodies, which the inclusive line already holds), divided by the particle-steps run. One line
a pass: instructions, branch misses, L1 and L2 misses (valgrind's simulated caches and predictor).
"""
from __future__ import annotations

import argparse
import re
import sys

# A pass and the functions whose inclusive cost it is (solver/src/core/).
PASSES = (
    ("step", re.compile(r"Simulation::step\(long\)")),
    ("pairs", re.compile(r"Simulation::pair_pass<")),
    ("visit", re.compile(r"Simulation::grain_pass<")),
    ("integration", re.compile(r"Simulation::kick_drift<|Simulation::kick<")),
    ("rebuild", re.compile(r"Simulation::rebuild\(\)")),
)
# The events a line must have: instructions, the two kinds of branch misses, the L1 and last-level misses.
EVENTS = ("Ir", "Bcm", "Bim", "I1mr", "D1mr", "D1mw", "ILmr", "DLmr", "DLmw")
# A line's counts, each perhaps with its share ("1,234 (5.6%)"); a count of zero may print as ".".
_COUNT = re.compile(r"^\s*((?:[0-9,]+|\.)(?:\s+\(\s*[0-9.]+%\))?\s+)+")


def read(text: str, source: str = "annotate") -> dict[str, dict[str, int]]:
    """Per pass, the summed events of its functions' lines. Errors name the source and what is missing."""
    events = None
    sums: dict[str, dict[str, int]] = {}
    for line in text.splitlines():
        if line.startswith("Events shown:"):
            events = line.split()[2:]
            missing = [e for e in EVENTS if e not in events]
            if missing:
                raise ValueError(f"{source}: events {', '.join(missing)} not recorded "
                                 "(callgrind needs --cache-sim=yes --branch-sim=yes)")
            continue
        head = _COUNT.match(line)
        if events is None or head is None or "_omp_fn" in line:
            continue
        name = line[head.end():]
        for p, pattern in PASSES:
            if pattern.search(name):
                counts = re.sub(r"\(\s*[0-9.]+%\)", " ", head.group(0)).split()
                numbers = [0 if n == "." else int(n.replace(",", "")) for n in counts]
                if len(numbers) != len(events):
                    raise ValueError(f"{source}: a line has {len(numbers)} counts for {len(events)} events: {line.strip()}")
                total = sums.setdefault(p, dict.fromkeys(events, 0))
                for e, n in zip(events, numbers):
                    total[e] += n
                break
    if events is None:
        raise ValueError(f"{source}: no 'Events shown' line (not callgrind_annotate's output?)")
    if "step" not in sums:
        raise ValueError(f"{source}: no Simulation::step(long) line (was the run a silo run?)")
    return sums


def per_particle_step(sums: dict[str, dict[str, int]], particle_steps: int) -> dict[str, dict[str, float]]:
    """Instructions, branch misses and L1 and L2 misses of each pass per particle-step, passes in order."""
    if particle_steps <= 0:
        raise ValueError(f"particle-steps must be positive, got {particle_steps}")
    out = {}
    for p, _ in PASSES:
        if p in sums:
            s = sums[p]
            out[p] = {
                "instructions": s["Ir"] / particle_steps,
                "branch_misses": (s["Bcm"] + s["Bim"]) / particle_steps,
                "L1_misses": (s["I1mr"] + s["D1mr"] + s["D1mw"]) / particle_steps,
                "L2_misses": (s["ILmr"] + s["DLmr"] + s["DLmw"]) / particle_steps,
            }
    return out


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    parser = argparse.ArgumentParser(prog="analysis.instructions", description=__doc__.strip().splitlines()[0])
    parser.add_argument("annotate")
    parser.add_argument("--scene", required=True)
    parser.add_argument("--particle-steps", type=int, required=True)
    args = parser.parse_args(argv)
    try:
        with open(args.annotate) as f:
            rows = per_particle_step(read(f.read(), args.annotate), args.particle_steps)
    except (OSError, ValueError) as e:
        print(f"analysis.instructions: {e}", file=sys.stderr)
        return 2
    for p, r in rows.items():
        print(f"instructions: scene={args.scene} pass={p} per_particle_step={r['instructions']:.1f} "
              f"branch_misses={r['branch_misses']:.2f} L1_misses={r['L1_misses']:.2f} L2_misses={r['L2_misses']:.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

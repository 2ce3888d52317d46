#!/usr/bin/env bash
# Speed side by side (issue 4, part 3): our solver and LAMMPS, same scene, same steady-discharge
# state, same number of steps, same cores, in one run.
#
#   bench/vs-lammps.sh                 # paper-scale silo, h_o = 5 d, smooth then rough walls
#   STEPS=5000 SCENES="paper-smooth-ho5" bench/vs-lammps.sh
#
# For each scene: 1 thread each (both pinned to the same core), then 2 threads for ours against 2
# MPI ranks for LAMMPS (Debian's lmp has no OpenMP package, so MPI is its only parallelism here).
# ns per particle-step = time of the stepping loop / (steps * moving grains):
#   ours:   wall time of `silo run --steps STEPS` minus that of `silo run --steps WARM` (removes
#           reading the state, building the first neighbour list, writing the state), / (STEPS-WARM)
#   LAMMPS: its own "Loop time" (excludes reading the data file and setup), / STEPS
# The steady states are the ones bench/solver.sh caches (build/bench/<scene>.steady.h5); a missing
# one is made here the same way (silo fill + silo equilibrate on bench/scenes/<scene>.yaml).
# The last line is: speedup_vs_lammps=<ratio> ours_ns=<value> lammps_ns=<value> threads=1
# (first scene, one thread each).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
SILO="${SILO:-$ROOT/build/bin/silo}"
export SILO_FIXED_THREADS=1   # time the thread count asked for (no adaptive switch to one thread)
PY=/usr/bin/python3
STEPS="${STEPS:-2000}"
WARM="${WARM:-200}"
SCENES="${SCENES:-paper-smooth-ho5 paper-rough-ho5}"
THREADS_LIST="${THREADS_LIST:-1 2}"
WORK="${WORK:-$ROOT/build/bench/vs-lammps}"
SCENE_DIR="${SCENE_DIR:-bench/scenes}"     # <scene>.yaml
STATE_DIR="${STATE_DIR:-build/bench}"      # <scene>.steady.h5 (bench/solver.sh's cache)
mkdir -p "$WORK"

command -v lmp >/dev/null || { echo "vs-lammps: lmp (LAMMPS) not on PATH: nothing to compare" >&2; exit 2; }
[ -x "$SILO" ] || { echo "vs-lammps: $SILO missing: build the solver first (cmake --build build)" >&2; exit 2; }

pin() {  # pin a command to the first N cores, when taskset exists
  local n=$1; shift
  if command -v taskset >/dev/null; then taskset -c "0-$((n - 1))" "$@"; else "$@"; fi
}

now() { date +%s.%N; }

steady_state() {  # $1 scene name -> path of its cached steady state (made if missing)
  local name=$1 scene="$SCENE_DIR/$1.yaml" st="$STATE_DIR/$1.steady.h5"
  if [ ! -f "$st" ]; then
    [ -f "$scene" ] || { echo "vs-lammps: $scene missing" >&2; return 1; }
    echo "vs-lammps: $st missing: filling and equilibrating $scene (once; cached)" >&2
    mkdir -p "$STATE_DIR"
    "$SILO" fill --scene "$scene" --out "$WORK/$name.fill.h5" --threads 2 >&2
    "$SILO" equilibrate --scene "$scene" --state "$WORK/$name.fill.h5" --out "$st" --threads 2 >&2
  fi
  echo "$st"
}

ours_ns() {  # scene state threads -> ns per particle-step
  local scene=$1 st=$2 th=$3 t0 t1 t2 n
  n=$("$PY" -c "import h5py,sys; print(len(h5py.File(sys.argv[1],'r')['grains/id']))" "$st")
  t0=$(now); pin "$th" "$SILO" run --scene "$scene" --state "$st" --out "$WORK/ours.h5" --steps "$WARM" --threads "$th" >/dev/null 2>&1
  t1=$(now); pin "$th" "$SILO" run --scene "$scene" --state "$st" --out "$WORK/ours.h5" --steps "$STEPS" --threads "$th" >/dev/null 2>&1
  t2=$(now)
  "$PY" -c "import sys; a,b,c,n,s,w=map(float,sys.argv[1:]); print(f'{((c-b)-(b-a))*1e9/((s-w)*n):.2f}')" \
    "$t0" "$t1" "$t2" "$n" "$STEPS" "$WARM"
}

lammps_ns() {  # scene state ranks -> ns per particle-step (LAMMPS loop time)
  local scene=$1 st=$2 np=$3 dir="$WORK/lammps-$(basename "$scene" .yaml)-np$3"
  rm -rf "$dir"
  pin "$np" "$PY" -m analysis.lammps.run --scene "$scene" --state "$st" --work-dir "$dir" \
    --mode run --steps "$STEPS" --ranks "$np" --solver "$SILO" >&2
  "$PY" -c "import json,sys; print(f\"{json.load(open(sys.argv[1]))['ns_per_particle_step']:.2f}\")" "$dir/timing.json"
}

echo "vs-lammps: $(lmp -h | sed -n 's/.*Simulator - \(.*\)$/LAMMPS \1/p' | head -1); solver $("$SILO" --version 2>/dev/null || echo '?')"
echo "vs-lammps: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs); STEPS=$STEPS"
first=""
for name in $SCENES; do
  scene="$SCENE_DIR/$name.yaml"
  if [ ! -f "$scene" ]; then echo "vs-lammps: $scene missing: skipped" >&2; continue; fi
  st=$(steady_state "$name")
  for th in $THREADS_LIST; do
    o=$(ours_ns "$scene" "$st" "$th")
    l=$(lammps_ns "$scene" "$st" "$th")
    r=$("$PY" -c "import sys; print(f'{float(sys.argv[2])/float(sys.argv[1]):.2f}')" "$o" "$l")
    echo "scene=$name threads=$th ours_ns=$o lammps_ns=$l speedup=$r (lammps: $th MPI rank(s))"
    if [ -z "$first" ] && [ "$th" = 1 ]; then first="speedup_vs_lammps=$r ours_ns=$o lammps_ns=$l threads=1"; fi
  done
done
[ -n "$first" ] || { echo "vs-lammps: no scene was run" >&2; exit 1; }
echo "$first"

#!/usr/bin/env bash
# 1 and 2 threads on an idle machine and with a competing job on every core, for the OpenMP waits:
# libgomp's default (spin 300 000 times, then sleep), the solver's bounded spin (GOMP_SPINCOUNT=10000,
# what `silo` sets for itself) and passive waiting, each at a fixed thread count (SILO_FIXED_THREADS),
# and the solver's default: bounded spin with the thread governor (solver/src/base/thread_governor.hpp),
# which runs on one thread where that is faster. Uses bench/solver.sh's cached steady state.
#   bench/shared-machine.sh [--scene FILE] [--steps N] [--busy-steps N]
# Prints one line per case: ns_per_particle_step=<value> case=<...>
set -euo pipefail
cd "$(dirname "$0")/.."
scene=bench/scenes/paper-smooth-ho5.yaml
steps=1000
busy_steps=3000  # the governor needs a few blocks of 100 steps to find the faster count
spin_steps=100   # libgomp's default spin with a competing job: a step can cost ~100x more
while [ $# -gt 0 ]; do
  case "$1" in
    --scene) scene="$2"; shift 2 ;;
    --steps) steps="$2"; shift 2 ;;
    --busy-steps) busy_steps="$2"; shift 2 ;;
    -h|--help) sed -n '2,6p' "$0"; exit 0 ;;
    *) echo "bench/shared-machine.sh: unknown option $1" >&2; exit 2 ;;
  esac
done
name=$(basename "$scene" .yaml)
state=build/bench/$name.steady.h5
[ -f "$state" ] || bash bench/solver.sh --scene "$scene" --steps 10 >/dev/null
cores=$(nproc)

one() {  # label, steps, threads, environment assignments...
  local label=$1 n=$2 threads=$3
  shift 3
  local line
  line=$(env "$@" build/bin/silo run --scene "$scene" --state "$state" --steps "$n" --threads "$threads" 2>/dev/null | tail -n 1)
  echo "ns_per_particle_step=$(echo "$line" | sed -E 's/.*ns_per_particle_step=([0-9.]+).*/\1/') case=$label"
}

cases() {  # load label, steps
  one "$1,threads=1" "$2" 1 SILO_FIXED_THREADS=1
  one "$1,threads=2,fixed,libgomp-default-spin" "$3" 2 SILO_FIXED_THREADS=1 GOMP_SPINCOUNT=300000
  one "$1,threads=2,fixed,bounded-spin" "$2" 2 SILO_FIXED_THREADS=1
  one "$1,threads=2,fixed,passive" "$2" 2 SILO_FIXED_THREADS=1 OMP_WAIT_POLICY=passive
  one "$1,threads=2,silo-default(bounded-spin,adaptive)" "$2" 2 X=1
}

cases idle "$steps" "$steps"

# A competing job on every core: plain busy loops.
pids=()
stop() { kill "${pids[@]}" 2>/dev/null || true; wait 2>/dev/null || true; pids=(); }
trap stop EXIT
for _ in $(seq "$cores"); do (while :; do :; done) & pids+=($!); done
cases "busy($cores loops)" "$busy_steps" "$spin_steps"
stop

# The competing job is another 2-thread solver run with the same waits (two pipeline jobs at once).
solver_competitor() {  # env assignments...
  (while :; do env "$@" build/bin/silo run --scene "$scene" --state "$state" --steps 100000 --threads 2 >/dev/null 2>&1; done) &
  pids+=($!)
  sleep 2
}
solver_competitor SILO_FIXED_THREADS=1 GOMP_SPINCOUNT=300000
one "busy(2-thread solver),threads=2,fixed,libgomp-default-spin" "$spin_steps" 2 SILO_FIXED_THREADS=1 GOMP_SPINCOUNT=300000
stop
pkill -f "silo run --scene $scene --state $state --steps 100000" 2>/dev/null || true
solver_competitor X=1
one "busy(2-thread solver),threads=2,fixed,bounded-spin" "$busy_steps" 2 SILO_FIXED_THREADS=1
one "busy(2-thread solver),threads=2,silo-default(bounded-spin,adaptive)" "$busy_steps" 2 X=1
one "busy(2-thread solver),threads=1" "$busy_steps" 1 X=1
stop
pkill -f "silo run --scene $scene --state $state --steps 100000" 2>/dev/null || true

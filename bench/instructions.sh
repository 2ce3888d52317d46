#!/usr/bin/env bash
# What each pass of the step executes (issue 19, item 1): instructions per particle-step of the pair
# pass, the per-grain visit, the integration and the neighbour rebuild, counted by valgrind's callgrind
# (this VM gives perf no hardware counters), with its simulated branch mispredictions and cache misses
# (L1 32 KB and a last level of 1 MB, this core's L2) beside them.
#   bench/instructions.sh [SILO]        (default build/bin/silo)
#   SCENES="paper-smooth-ho5 paper-rough-ho5" STEPS=400 bench/instructions.sh
# Valgrind knows no AVX-512: the cloned passes (the law on lanes and the visit) run their avx2 copy
# under it. About a minute a scene for 400 steps (about 4 neighbour builds). One line a scene and pass:
#   instructions: scene=S pass=P per_particle_step=N branch_misses=N L1_misses=N L2_misses=N
# Read against the passes' times (silo run) and bench_machine's clock_GHz and
# peak_instructions_per_cycle: docs/performance.md, "Instructions".
set -euo pipefail
cd "$(dirname "$0")/.."
silo=${1:-build/bin/silo}
SCENES=${SCENES:-paper-smooth-ho5 paper-rough-ho5}
STEPS=${STEPS:-400}
command -v valgrind >/dev/null || { echo "bench/instructions.sh: valgrind not found (bash .ci/install-deps.sh installs it)" >&2; exit 2; }
[ -x "$silo" ] || { echo "bench/instructions.sh: $silo is not an executable (build it: cmake --build build)" >&2; exit 2; }
out=build/bench/instructions
mkdir -p "$out"
for sc in $SCENES; do
  [ -f "build/bench/$sc.steady.h5" ] || bench/solver.sh --scene "bench/scenes/$sc.yaml" --steps 10 >/dev/null
  # GOMP_SPINCOUNT set: silo starts itself again without it (main.cpp), which valgrind would not follow.
  GOMP_SPINCOUNT=10000 SILO_FIXED_THREADS=1 valgrind --tool=callgrind --cache-sim=yes --branch-sim=yes \
    --I1=32768,8,64 --D1=32768,8,64 --LL=1048576,8,64 --callgrind-out-file="$out/$sc.callgrind" \
    "$silo" run --scene "bench/scenes/$sc.yaml" --state "build/bench/$sc.steady.h5" --steps "$STEPS" --threads 1 \
    > "$out/$sc.log" 2>&1 || { echo "bench/instructions.sh: valgrind failed on $sc (log: $out/$sc.log)" >&2; exit 1; }
  grains=$(sed -n -E 's/.*seconds=.* grains=([0-9]+) .*/\1/p' "$out/$sc.log")
  [ -n "$grains" ] || { echo "bench/instructions.sh: no run summary in $out/$sc.log" >&2; exit 1; }
  # Inclusive costs: a pass with what it calls (the law on lanes, memset); analysis/instructions.py reads them.
  callgrind_annotate --inclusive=yes --threshold=100 "$out/$sc.callgrind" > "$out/$sc.annotate" 2>/dev/null
  /usr/bin/python3 -m analysis.instructions "$out/$sc.annotate" --scene "$sc" --particle-steps $((grains * STEPS))
done

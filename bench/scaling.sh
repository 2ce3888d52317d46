#!/usr/bin/env bash
# Cost as the work grows (issue 19, item 5): ns per particle-step and memory per grain from ~2 400 to
# ~1 000 000 grains, 1 and 2 threads, best of REPS, with build/bin/bench_scaling (bench/scaling.cpp:
# a steady state, copied side by side into a wider silo).
#   bench/scaling.sh [OUT_DIR]        (default build/bench/scaling: scaling.csv, scaling.png)
#   REPS=5 THREADS_LIST="1" SIZES="paper-smooth-ho5:1" bench/scaling.sh
# SIZES are "scene:copies": paper-smooth-ho5-short:1 (2 400 grains, a shorter box), paper-smooth-ho5:1
# (the paper's 18 860), :11 (~207 000), :53 (~1 000 000). Each scene's steady state is bench/solver.sh's
# cache (build/bench/<scene>.steady.h5, made there if missing).
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-build/bench/scaling}
REPS=${REPS:-3}
STEPS=${STEPS:-1000}
THREADS_LIST=${THREADS_LIST:-1 2}
SIZES=${SIZES:-paper-smooth-ho5-short:1 paper-smooth-ho5:1 paper-smooth-ho5:11 paper-smooth-ho5:53}
mkdir -p "$out"
[ -x build/bin/bench_scaling ] || cmake --build build --target bench_scaling -j2 >/dev/null
table="$out/scaling.csv.partial"   # renamed when every size is measured: no table that looks finished
echo "grains,threads,ns_per_particle_step,bytes_per_grain,rss_mb,scene,copies,rep" > "$table"
: > "$out/passes.log"
for size in $SIZES; do
  scene=${size%%:*} copies=${size#*:}
  [ -f "build/bench/$scene.steady.h5" ] || bench/solver.sh --scene "bench/scenes/$scene.yaml" --steps 10 >/dev/null
  for th in $THREADS_LIST; do
    for rep in $(seq "$REPS"); do
      line=$(OMP_PROC_BIND=true build/bin/bench_scaling --scene "bench/scenes/$scene.yaml" \
        --state "build/bench/$scene.steady.h5" --tiles "$copies" --steps "$STEPS" --threads "$th" 2>"$out/last.log" | tail -n 1)
      echo "scaling: $scene x$copies rep=$rep $line ($(sed -n 1p "$out/last.log" | cut -d: -f2 | xargs))" >&2
      eval "$(echo "$line" | tr ' ' '\n' | sed -n 's/^\(grains\|threads\|ns_per_particle_step\|rss_mb\|bytes_per_grain\)=/\1=/p')"
      echo "$grains,$threads,$ns_per_particle_step,$bytes_per_grain,$rss_mb,$scene,$copies,$rep" >> "$table"
      cat "$out/last.log" >> "$out/passes.log"
    done
  done
done
mv "$table" "$out/scaling.csv"
/usr/bin/python3 -m analysis.scaling "$out/scaling.csv" "$out/scaling.png"
echo "scaling: $out/scaling.csv, $out/scaling.png (where the time goes: $out/passes.log)"

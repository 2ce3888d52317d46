#!/usr/bin/env bash
# Two solver jobs sharing the two cores (issue 19, item 4; the pipeline's case: one thread a job). Each
# round runs the paper's smooth and rough bench states alone, one after the other on core 0, then both at
# once, smooth on core 0 and rough on core 1. Prints each run, then per scene each round's ratio of
# together to alone, and their range (a ratio from one round holds on a noisy machine; a time does not).
#   bench/two-jobs.sh [SILO]          (default build/bin/silo)
#   REPS=3 STEPS=2000 bench/two-jobs.sh /tmp/silo
# The states are bench/solver.sh's cache (build/bench/<scene>.steady.h5, made there if missing).
set -euo pipefail
cd "$(dirname "$0")/.."
silo=${1:-build/bin/silo}
[ -x "$silo" ] || { echo "two-jobs: $silo: not an executable silo binary" >&2; exit 2; }
[ "$(nproc)" -ge 2 ] || { echo "two-jobs: needs two cores, this machine has $(nproc)" >&2; exit 2; }
REPS=${REPS:-3}
STEPS=${STEPS:-2000}
scenes="paper-smooth-ho5 paper-rough-ho5"
for sc in $scenes; do
  [ -f "build/bench/$sc.steady.h5" ] || bench/solver.sh --scene "bench/scenes/$sc.yaml" --steps 10 >/dev/null
done
run() {  # scene core: ns per particle-step of one job on one thread, pinned to the core
  SILO_FIXED_THREADS=1 OMP_NUM_THREADS=1 taskset -c "$2" "$silo" run --scene "bench/scenes/$1.yaml" \
    --state "build/bench/$1.steady.h5" --steps "$STEPS" --threads 1 2>&1 |
    tail -n 1 | sed -E 's/.*ns_per_particle_step=([0-9.]+).*/\1/'
}
runs=$(mktemp)
trap 'rm -f "$runs" "$runs.s" "$runs.r"' EXIT
for r in $(seq "$REPS"); do
  a_smooth=$(run paper-smooth-ho5 0)
  a_rough=$(run paper-rough-ho5 0)
  run paper-smooth-ho5 0 >"$runs.s" & s=$!
  run paper-rough-ho5 1 >"$runs.r" & q=$!
  wait $s && wait $q
  t_smooth=$(cat "$runs.s") t_rough=$(cat "$runs.r")
  rm -f "$runs.s" "$runs.r"
  echo "round=$r smooth alone=$a_smooth together=$t_smooth rough alone=$a_rough together=$t_rough" | tee -a "$runs"
done
awk '{
  split($3, a, "="); split($4, b, "="); split($6, c, "="); split($7, d, "=")
  rs = b[2] / a[2]; rr = d[2] / c[2]
  if (NR == 1 || rs < ls) ls = rs; if (NR == 1 || rs > hs) hs = rs
  if (NR == 1 || rr < lr) lr = rr; if (NR == 1 || rr > hr) hr = rr
}
END { printf "together against alone, per job, lowest-highest of %d rounds: smooth %.3f-%.3f, rough %.3f-%.3f\n", NR, ls, hs, lr, hr }' "$runs"

#!/usr/bin/env bash
# Two (or more) solver binaries timed side by side on the same bench states, alternating run by run so
# that the machine's drift falls on both alike (a ratio holds on a noisy machine, an absolute time does not).
#   bench/side-by-side.sh NAME=SILO NAME=SILO [...]
#   SCENES="paper-smooth-ho5 paper-rough-ho5" THREADS=1 REPS=3 STEPS=2000 bench/side-by-side.sh old=/tmp/silo new=build/bin/silo
# One line a run: scene, threads, repeat, name, total ns per particle-step and the per-pass split that
# `silo run` prints (pairs, the per-grain visit, integration, neighbour rebuild), then each later pass
# over the pair pass of the same run. Where a change leaves the pair pass alone, that ratio cancels the
# machine's speed, which on a shared machine drifts by up to 2x from run to run (docs/performance.md).
# Last, a summary: per scene, threads and binary, the lowest and highest of each. The states are
# bench/solver.sh's cache (build/bench/<scene>.steady.h5, made there if missing).
set -euo pipefail
cd "$(dirname "$0")/.."
[ $# -ge 2 ] || { sed -n '2,11p' "$0" >&2; exit 2; }
SCENES=${SCENES:-paper-smooth-ho5 paper-rough-ho5}
THREADS=${THREADS:-1}
REPS=${REPS:-3}
STEPS=${STEPS:-2000}
for b in "$@"; do
  case "$b" in *=*) ;; *) echo "side-by-side: $b: expected NAME=PATH" >&2; exit 2 ;; esac
  [ -x "${b#*=}" ] || { echo "side-by-side: ${b#*=}: not an executable silo binary" >&2; exit 2; }
done
runs=$(mktemp)
trap 'rm -f "$runs"' EXIT
for sc in $SCENES; do
  [ -f "build/bench/$sc.steady.h5" ] || bench/solver.sh --scene "bench/scenes/$sc.yaml" --steps 10 >/dev/null
  for t in $THREADS; do
    for r in $(seq "$REPS"); do
      for b in "$@"; do
        out=$(SILO_FIXED_THREADS=1 OMP_NUM_THREADS=$t OMP_PROC_BIND=true "${b#*=}" run --scene "bench/scenes/$sc.yaml" \
          --state "build/bench/$sc.steady.h5" --steps "$STEPS" --threads "$t" 2>&1)
        total=$(echo "$out" | tail -n 1 | sed -E 's/.*ns_per_particle_step=([0-9.]+).*/\1/')
        parts=$(echo "$out" | sed -n -E 's/^ +([^:]+): ([0-9.]+) ns per particle-step$/\2/p' | tr '\n' ' ')
        ratios=$(echo "$parts" | awk '{for (k = 2; k <= NF; ++k) printf " %.3f", $k / $1}')
        echo "scene=$sc threads=$t rep=$r ${b%%=*} total=$total passes: $parts/ pairs:$ratios" | tee -a "$runs"
      done
    done
  done
done
awk '
  { key = $1 " " $2 " " $4; total = substr($5, 7) + 0; n = 0
    for (k = 1; k <= NF; ++k) if ($k == "pairs:") { for (q = k + 1; q <= NF; ++q) r[++n] = $q + 0; break }
    if (!(key in seen)) { seen[key] = 1; order[++keys] = key; lo[key] = hi[key] = total; for (q = 1; q <= n; ++q) rlo[key, q] = rhi[key, q] = r[q] }
    if (total < lo[key]) lo[key] = total; if (total > hi[key]) hi[key] = total
    for (q = 1; q <= n; ++q) { if (r[q] < rlo[key, q]) rlo[key, q] = r[q]; if (r[q] > rhi[key, q]) rhi[key, q] = r[q] }
    count[key] = n }
  END { print "summary, lowest-highest: total ns per particle-step; each later pass / pairs (visit, integration, rebuild)"
    for (i = 1; i <= keys; ++i) { key = order[i]; line = key " total=" lo[key] "-" hi[key] " / pairs:"
      for (q = 1; q <= count[key]; ++q) line = line " " rlo[key, q] "-" rhi[key, q]
      print line } }' "$runs"

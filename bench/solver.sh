#!/usr/bin/env bash
# Times build/bin/silo on the paper-scale silo (bench/scenes/paper-smooth-ho5.yaml: 18860 grains,
# obstacle at h_o = 5 d, smooth walls) in steady discharge.
#   bench/solver.sh [--threads N] [--steps N] [--scene FILE]
# The steady state is prepared once (fill, then equilibrate: about 10 minutes) and cached under
# build/bench/. Last line: ns_per_particle_step=<value> threads=<n> grains=<N>
set -euo pipefail
cd "$(dirname "$0")/.."
threads=1
steps=2000
scene=bench/scenes/paper-smooth-ho5.yaml
while [ $# -gt 0 ]; do
  case "$1" in
    --threads) threads="$2"; shift 2 ;;
    --steps) steps="$2"; shift 2 ;;
    --scene) scene="$2"; shift 2 ;;
    -h|--help) sed -n '2,7p' "$0"; exit 0 ;;
    *) echo "bench/solver.sh: unknown option $1" >&2; exit 2 ;;
  esac
done
[ -x build/bin/silo ] || { cmake -S . -B build -DCMAKE_BUILD_TYPE=Release >/dev/null && cmake --build build -j2 >/dev/null; }
name=$(basename "$scene" .yaml)
cache=build/bench
mkdir -p "$cache"
if [ ! -f "$cache/$name.steady.h5" ]; then
  echo "preparing the steady state of $name (cached in $cache/)" >&2
  [ -f "$cache/$name.fill.h5" ] || build/bin/silo fill --scene "$scene" --out "$cache/$name.fill.h5" --threads 2
  build/bin/silo equilibrate --scene "$scene" --state "$cache/$name.fill.h5" --out "$cache/$name.steady.h5" --threads 2
fi
grains=$(build/bin/silo info --state "$cache/$name.steady.h5" | sed -E 's/.*"grains": ?([0-9]+).*/\1/')
# Warm-up (first neighbour build, page faults), then the timed window; best of three.
best=""
for rep in 1 2 3; do
  line=$(SILO_FIXED_THREADS=1 OMP_NUM_THREADS=$threads OMP_PROC_BIND=true build/bin/silo run --scene "$scene" --state "$cache/$name.steady.h5" --steps "$steps" --threads "$threads" 2>/dev/null | tail -n 1)
  ns=$(echo "$line" | sed -E 's/.*ns_per_particle_step=([0-9.]+).*/\1/')
  echo "run $rep: $line" >&2
  if [ -z "$best" ] || awk -v a="$ns" -v b="$best" 'BEGIN{exit !(a<b)}'; then best=$ns; fi
done
echo "ns_per_particle_step=$best threads=$threads grains=$grains"

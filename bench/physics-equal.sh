#!/usr/bin/env bash
# Is a changed solver the same physics? (issue 19, item 3) SETS consecutive sample sets from one steady
# state with each of two binaries, both at once (one core each), then analysis.physics_equal: Q, v_c and
# phi_c of the new against the old, equal within claims.tolerance by the claims' calibrated rule.
#   bench/physics-equal.sh OLD_SILO NEW_SILO        (both paths to a silo binary)
#   SETS=10 FRAMES=80 FRAME_INTERVAL=500 SCENE=paper-rough-ho5 bench/physics-equal.sh old/silo build/bin/silo
# The steady state is bench/solver.sh's cache (build/bench/<scene>.steady.h5, made there if missing).
# Output in WORK (default build/bench/physics-equal/<scene>): the sets, table.csv; exit status that of
# analysis.physics_equal (0 equal, 1 different, 3 not resolved). With CONTINUE=1 the sets already in WORK
# are kept and each chain goes on from its last state to SETS sets (the same binaries: their versions
# are in WORK/binaries), so that a check too long for one sitting is made in several. FROM_OLD and
# FROM_NEW (state files) start the chains elsewhere than the bench state, each binary's own; a check
# whose number of sets was fixed after an earlier one starts from that one's last states, so that none
# of its sets has been looked at.
set -euo pipefail
cd "$(dirname "$0")/.."
[ $# -eq 2 ] || { sed -n '2,14p' "$0" >&2; exit 2; }
old=$1 new=$2
for b in "$old" "$new"; do [ -x "$b" ] || { echo "physics-equal: $b: not an executable silo binary" >&2; exit 2; }; done
SCENE=${SCENE:-paper-smooth-ho5}
SETS=${SETS:-10}
FRAMES=${FRAMES:-80}
FRAME_INTERVAL=${FRAME_INTERVAL:-500}
WORK=${WORK:-build/bench/physics-equal/$SCENE}
scene=bench/scenes/$SCENE.yaml
[ -f "build/bench/$SCENE.steady.h5" ] || bench/solver.sh --scene "$scene" --steps 10 >/dev/null
FROM_OLD=${FROM_OLD:-build/bench/$SCENE.steady.h5}
FROM_NEW=${FROM_NEW:-build/bench/$SCENE.steady.h5}
for f in "$FROM_OLD" "$FROM_NEW"; do [ -f "$f" ] || { echo "physics-equal: $f: no such state file" >&2; exit 2; }; done
versions="old $("$old" --version) from $FROM_OLD
new $("$new" --version) from $FROM_NEW"
if [ "${CONTINUE:-0}" = 1 ]; then
  [ -f "$WORK/binaries" ] || { echo "physics-equal: CONTINUE=1: no $WORK/binaries: no check there to continue" >&2; exit 2; }
  [ "$(cat "$WORK/binaries")" = "$versions" ] ||
    { echo "physics-equal: CONTINUE=1: $WORK/binaries names other binaries than these:" >&2; cat "$WORK/binaries" >&2; exit 2; }
else
  rm -rf "$WORK" && mkdir -p "$WORK/old" "$WORK/new"
  echo "$versions" >"$WORK/binaries"
fi
chain() {  # binary dir core start: consecutive sets from the start state, or from the last one kept, to SETS
  local bin=$1 dir=$2 core=$3 state=$4 first=0
  while [ -f "$dir/state_$(printf %02d $first).h5" ] && [ -f "$dir/set_$(printf %02d $first).h5" ]; do
    state="$dir/state_$(printf %02d $first).h5" first=$((first + 1))
  done
  for i in $(seq -f %02g "$first" $((SETS - 1))); do
    SILO_FIXED_THREADS=1 taskset -c "$core" "$bin" sample --scene "$scene" --state "$state" --out "$dir/state_$i.h5" \
      --frames-out "$dir/set_$i.h5" --frames "$FRAMES" --frame-interval "$FRAME_INTERVAL" --threads 1 >"$dir/sample_$i.log" 2>&1
    state="$dir/state_$i.h5"
  done
}
echo "physics-equal: $SETS sets of $FRAMES frames x $FRAME_INTERVAL steps from $SCENE, old $("$old" --version) and new $("$new" --version)" >&2
chain "$old" "$WORK/old" 0 "$FROM_OLD" & a=$!
chain "$new" "$WORK/new" 1 "$FROM_NEW" & b=$!
wait $a && wait $b
status=0
/usr/bin/python3 -m analysis.physics_equal --old "$WORK"/old/set_*.h5 --new "$WORK"/new/set_*.h5 --out "$WORK/table.csv" || status=$?
exit $status

#!/usr/bin/env bash
# bench/soak.sh [BUILD_DIR] - load test of the framework, bounded in count and
# time: 20 short coupled runs back to back, then 4 at once on one bus (one
# private namespace), each with its own run id. Prints completed runs,
# messages lost, resends, and the peak memory of every process. Never fails
# on time; exits non-zero only if a run did not complete.
set -uo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-$here/build}
bin=$build/bin
work=$(mktemp -d /tmp/bct-soak.XXXXXX)
trap 'rm -rf "$work"' EXIT
cd "$work"
cat > soak.ini <<'INI'
[run]
name = soak
max_steps = 40
[domain]
nx = 30
ny = 30
nz = 30
wound_radius_mm = 8
[mechanics]
plugin = prescribed
pattern = halfspace
[healing]
plugin = ca-hcp
INI

summarise() { # summarise LOG...: completed, lost, resends, peak memory
  local done=0 lost=0 asked=0 served=0
  for f in "$@"; do
    grep -q "run ended" "$f" && done=$((done + 1))
    read -r l a s < <(sed -n 's/.*bus: \([0-9]*\) messages lost and \([0-9]*\) resends asked, \([0-9]*\) served.*/\1 \2 \3/p' "$f")
    lost=$((lost + ${l:-0})); asked=$((asked + ${a:-0})); served=$((served + ${s:-0}))
  done
  echo "  completed $done/$#, messages lost $lost, resends asked $asked, served $served"
  echo "  peak memory per process (max over runs):"
  cat "$@" | sed -n 's/^bct: peak memory: //p' | tr ',' '\n' |
    awk '{ if ($2 > m[$1]) m[$1] = $2 } END { for (p in m) printf "    %-10s %6.1f MB\n", p, m[p] }' | sort
  return $((done == $# ? 0 : 1))
}

rc=0
echo "soak: 20 runs back to back (30^3 lattice, prescribed + ca-hcp + logger)"
t0=$(date +%s.%N)
for i in $(seq 1 20); do
  timeout 120 "$bin/bct" run soak.ini --run-id seq$i --set run.seed=$i > seq$i.log 2>&1
done
echo "  wall $(echo "$(date +%s.%N) - $t0" | bc) s"
summarise seq*.log || rc=1

echo "soak: 4 runs at once on one bus"
t0=$(date +%s.%N)
"$here/tests/framework/netns-run" bash -c '
  for i in 1 2 3 4; do timeout 300 "$0" run soak.ini --host-network --run-id par$i --set run.seed=$i > par$i.log 2>&1 & done; wait' "$bin/bct"
echo "  wall $(echo "$(date +%s.%N) - $t0" | bc) s"
summarise par*.log || rc=1
exit $rc

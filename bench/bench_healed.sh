#!/usr/bin/env bash
# bench/bench_healed.sh [ROUNDS] [--in-process] - the default coupled run
# (examples/default.ini, every component its own process on the bus, as
# `bash .ci/demo` runs it, or all in one process with --in-process) with
# the new physics of the healed-breast issue and under the old rule (tissue
# that comes back as if it had always been there, no seroma: the code before
# the issue, bit for bit), alternately, so both see the same machine load.
# Prints the wall time of each run, the closure step and the ratio of the
# means. Never fails on time.
set -uo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
bin=$here/build/bin rounds=${1:-2} mode=${2:-}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
old="--set mechanics.birth=reference --set mechanics.scar=no --set mechanics.contraction=0"
old="$old --set mechanics.strain_sampling=element --set mechanics.strain_normalisation=step --set domain.seroma_fill=0"
run() { # run NAME ARGS...: prints "seconds closure-text"
  local name=$1; shift
  local t0=$(date +%s.%N)
  "$bin/bct" run "$here/examples/default.ini" --output "$work" --run-id "$name" --force $mode "$@" > "$work/$name.txt" 2>&1 ||
    { echo "FAILED: $(tail -2 "$work/$name.txt")"; return; }
  local t1=$(date +%s.%N)
  printf "%.1f %s" "$(echo "$t1 - $t0" | bc -l)" "$(grep -o 'step [0-9]* ([0-9.]* days)' "$work/$name.txt")"
}
echo "default run ${mode:-on the bus}; load average before: $(cut -d' ' -f1-3 /proc/loadavg)"
sn=0 so=0
for r in $(seq "$rounds"); do
  a=$(run "old$r" $old) b=$(run "new$r")
  echo "round $r: old rule ${a%% *} s (${a#* }), new physics ${b%% *} s (${b#* })"
  so=$(echo "$so + ${a%% *}" | bc -l) sn=$(echo "$sn + ${b%% *}" | bc -l)
done
printf "mean: old rule %.1f s, new physics %.1f s, ratio %.2f (load average after: %s)\n" "$(echo "$so / $rounds" | bc -l)" \
  "$(echo "$sn / $rounds" | bc -l)" "$(echo "$sn / $so" | bc -l)" "$(cut -d' ' -f1-3 /proc/loadavg)"

#!/usr/bin/env bash
# bench/detect.sh - how fast a dead process stops a run: a 40^3 bus run
# (prescribed half space, tgf-implicit, ca-hcp, the HDF5 logger; `bct run`
# makes its own network namespace) has each of its processes SIGKILLed in
# turn, 1.5 s into the run; prints the seconds until bct run announces the
# abort, its exit code and the message. Never fails on time.
set -uo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
bin=$here/build/bin
export BCT_PLUGIN_PATH=${BCT_PLUGIN_PATH:-$here/build/lib/bct/plugins}
work=$(mktemp -d "${TMPDIR:-/tmp}/bct-detect.XXXXXX")
cd "$work" || exit 1
printf '[run]\nname = d\nmax_steps = 400\nheartbeat_timeout_s = 3\n[domain]\nnx = 40\nny = 40\nnz = 40\nwound_radius_mm = 12\n[mechanics]\nplugin = prescribed\npattern = halfspace\n[tgf]\nplugin = tgf-implicit\n[healing]\nplugin = ca-hcp\n[logger]\nhdf5 = yes\n' > d.ini
echo "role       detection (s)  exit  message"
for role in mechanics tgf healing logger scheduler; do
  id=det-$role
  "$bin/bct" run d.ini --run-id $id --force > $id.txt 2>&1 &
  lpid=$!
  for _ in $(seq 100); do [ -f $id.h5 ] && break; sleep 0.05; done
  sleep 1.5
  case $role in
    logger) pid=$(pgrep -f "bct-logger .*--run-id $id( |\$)") ;;
    scheduler) pid=$(pgrep -f "bct-scheduler .*--run-id $id( |\$)") ;;
    *) pid=$(pgrep -f "run-id $id --role $role") ;;
  esac
  t0=$(date +%s.%N)
  kill -9 "$pid"
  while kill -0 $lpid 2> /dev/null && ! grep -q aborting $id.txt; do sleep 0.01; done
  dd=$(echo "$(date +%s.%N) - $t0" | bc)
  wait $lpid
  rc=$?
  printf '%-10s %13.3f  %4d  %s\n' "$role" "$dd" "$rc" "$(grep -m1 -o 'bct: .*aborting the run' $id.txt)"
done
echo "work files: $work"

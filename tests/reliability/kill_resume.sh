#!/usr/bin/env bash
# kill_resume.sh BINDIR WORKDIR - a run on the bus SIGKILLed as a whole
# process group at 8 moments (while the launcher starts its processes, as
# the logger creates the record, as the first and the second role's step-0
# checkpoint is committed, 0.25 s in, after the progress lines of steps 0,
# 20 and 40), then `bct run --resume`:
# every resume must complete and end with the cavities of an uninterrupted
# run, bit for bit. examples/ca-halfspace.ini, seed 1: mechanics has
# every = 1000, so the only checkpoint is step 0, and a kill before it is
# committed leaves none (the resume then starts again from step 0 and says
# so). A 40^3 lattice and a 13 mm wound (closed at step 56) keep each run
# about a second. bct run makes its own network namespace.
set -uo pipefail
bin=$1 work=$2
config=$(cd "$(dirname "$0")/../../examples" && pwd)/ca-halfspace.ini
rm -rf "$work" && mkdir -p "$work" && cd "$work" || exit 1
fails=0 resumed=0
small="--set run.seed=1 --set domain.nx=40 --set domain.ny=40 --set domain.nz=40 --set domain.wound_radius_mm=13"
fail() { echo "FAIL: $*" >&2; fails=$((fails + 1)); }
dump() { h5dump -A 0 -d /cavity/ijk -d /cavity/offsets -d /series/volume_mm3 -d /series/step "$1" | tail -n +2 | md5sum; }

"$bin/bct" run "$config" --run-id ref --output . $small > ref.txt 2>&1 || { fail "reference run: $(tail -2 ref.txt)"; exit 1; }
ref=$(dump ref.h5)

# kill_at N WHEN: starts run kN, waits for WHEN (a delay in seconds after
# the launcher's first line, "step S" for a progress line, or "file F" for
# kN's file F to appear), SIGKILLs the process group.
kill_at() {
  local id=k$1 when=$2
  setsid "$bin/bct" run "$config" --run-id $id --output . $small > $id.txt 2>&1 &
  local pid=$!
  local test="grep -q ^bct:.run.$id $id.txt"
  case $when in
    step*) test="grep -q ^${when/ /.}/ $id.txt" ;;
    file*) test="test -e $id${when#file }" ;;
  esac
  for _ in $(seq 3000); do $test && break; kill -0 $pid 2> /dev/null || break; sleep 0.005; done
  case $when in step* | file*) ;; *) sleep "$when" ;; esac
  kill -9 -- -$pid 2> /dev/null
  wait $pid 2> /dev/null
  sleep 0.2
  local left; left=$(pgrep -f "run-id $id ")
  if [ -n "$left" ]; then fail "$id: processes survived the kill: $left"; kill -9 $left; fi
}

n=0
for when in 0 "file .h5" "file .ckpt/mechanics-000000.h5" "file .ckpt/healing-000000.h5" 0.25 \
            "step 0" "step 20" "step 40"; do
  n=$((n + 1))
  kill_at $n "$when"
  left=$(ls k$n.ckpt 2> /dev/null | tr '\n' ' ')
  t0=$(date +%s.%N)
  "$bin/bct" run --resume k$n.h5 > res$n.txt 2>&1; rc=$?
  secs=$(echo "$(date +%s.%N) - $t0" | bc)
  how=$(grep -o 'resuming .* from the checkpoint of step [0-9]*\|starting again from step 0' res$n.txt | head -1)
  echo "kill $n at '$when': left [$left] -> rc $rc in ${secs}s: ${how:-$(tail -1 res$n.txt)}"
  if [ $rc != 0 ]; then fail "kill $n at '$when': --resume failed (rc=$rc): $(grep -v '^step' res$n.txt | tail -3 | tr '\n' ' ')"; continue; fi
  [ -n "$how" ] || fail "kill $n: the resume does not say where it starts"
  [ "$(dump k$n.h5)" = "$ref" ] && resumed=$((resumed + 1)) || fail "kill $n at '$when': cavities differ from the uninterrupted run"
done
echo "resumed to the uninterrupted result: $resumed of $n kills"
[ $fails = 0 ] && echo PASS || { echo "$fails failure(s)"; exit 1; }

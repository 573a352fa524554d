#!/usr/bin/env bash
# malformed.sh BINDIR INJECT WORKDIR - runs inside a private network
# namespace (netns-run): a coupled run of the test plugins without and with
# injected malformed messages (inject.c). Asserts that both runs end with
# exit 0 and the same /series/volume_mm3, that every component logged the
# reason for each message it rejected, and that the heartbeats counted them.
set -uo pipefail
bin=$1 inject=$2 work=$3
export LSAN_OPTIONS=suppressions=$(cd "$(dirname "$0")" && pwd)/lsan.supp${LSAN_OPTIONS:+:$LSAN_OPTIONS}
rm -rf "$work" && mkdir -p "$work" && cd "$work"
fails=0
fail() { echo "FAIL [malformed]: $*" >&2; fails=$((fails + 1)); }
cat > run.ini <<'INI'
[run]
name = mal
max_steps = 40
heartbeat_timeout_s = 3
output = .
[domain]
nx = 12
ny = 12
nz = 12
wound_radius_mm = 2
[mechanics]
plugin = test-mech
[tgf]
plugin = test-tgf
[healing]
plugin = test-heal
sleep_ms = 150
INI
timeout 60 "$bin/bct" run run.ini --host-network --run-id ref-$$ --force > ref.txt 2>&1; rc=$?
[ $rc = 0 ] || fail "reference run: exit $rc: $(tail -3 ref.txt)"
timeout 60 "$bin/bct" run run.ini --host-network --run-id inj-$$ --force > run.txt 2>&1 &
pid=$!
timeout 30 "$inject" inj-$$ > inject.txt 2>&1; irc=$?
wait $pid; rc=$?
cat inject.txt
[ $rc = 0 ] || fail "run with injection: exit $rc: $(tail -3 run.txt)"
[ $irc = 0 ] || fail "heartbeats did not count the rejections: $(tail -1 inject.txt)"
vol() { h5dump -A 0 -d /series/volume_mm3 "$1" | sed -n '/DATA {/,/}/p' | tr -d ' \n'; }
ref=$(vol ref-$$.h5) got=$(vol inj-$$.h5)
[ -n "$ref" ] && [ "$ref" = "$got" ] || fail "volumes differ: '$got' vs '$ref'"
expect_log() { # expect_log WHO PATTERN
  grep -q "^$1: rejected .*$2" run.txt || fail "$1 did not log a rejection matching '$2'"
}
expect_log healing "BCT_STRAIN message: grid step [0-9]*: dims 4x4x4 do not match 10 values"
expect_log healing "BCT_TGF message: grid step [0-9]*: value 5 is not finite"
expect_log healing "BCT_STRAIN message: step 1000 is not a step of this run"
expect_log healing "BCT_STRAIN message: step 0 is from the past"
for who in mechanics tgf; do
  expect_log $who "BCT_CAVITY message: cavity step [0-9]*: site 3 (100,1,1) outside the lattice"
  expect_log $who "malformed message on BCT_CAVITY .*negative array count"
  expect_log $who "BCT_CAVITY message: step 0 is from the past"
  expect_log $who "BCT_CAVITY message: step [0-9]* is from the future"
done
grep "rejected" run.txt | sort | uniq -c | sed 's/^/  /'
[ $fails = 0 ] && echo "malformed: all rejected, counted and logged; same volumes ($ref)"
exit $((fails > 0))

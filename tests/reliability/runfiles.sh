#!/usr/bin/env bash
# runfiles.sh CASE BINDIR WORKDIR - the files of a run (issue "Reliability,
# round two", items 1 and 9). bct run makes its own network namespace; the
# outputs case runs in-process (no LCM).
#
# writers: one writer per record. A second `bct run` on a record that a run is
# still writing (--resume, or --force with the same --run-id and --output, in
# bus mode or --in-process) is refused naming the holder's pid, and the first
# run's record reads end to end (before: chunks of /cavity/ijk and tgf failed
# with "inflate() failed"). `bct replay` into its own input (or a symlink to
# it) is refused and leaves the input intact (before: HDF5 truncated it). A
# SIGKILLed run leaves no lock that blocks the resume.
#
# outputs: a symlink planted at NAME-ID.ini is never followed (before: its
# target was overwritten, even without --force); a run id outside
# [A-Za-z0-9._-], 1..100 characters, not starting with '.', is refused naming
# the id and the rule (before: --run-id ../x wrote outside --output, a newline
# went into file names, ids were cut to 159 characters so long ids collided);
# `bct replay` writes nothing beside its input (before: REC.h5.replay-PID.ini,
# which failed in a read-only directory).
set -uo pipefail
case_=$1 bin=$2 work=$3
rm -rf "$work" && mkdir -p "$work" && cd "$work"
fails=0
fail() { echo "FAIL [$case_]: $*" >&2; fails=$((fails + 1)); }
expect() { local what=$1; shift; "$@" || fail "$what"; }
# HDF5's own locking must not be what saves us.
export HDF5_USE_FILE_LOCKING=FALSE

cat > w.ini <<'INI'
[run]
name = w
max_steps = 30
checkpoint_every = 5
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
shrink = 3
sleep_ms = 80
INI

readable() { # every dataset of the record decodes
  h5dump "$1" > dump.txt 2>&1 && ! grep -q "inflate() failed" dump.txt
}
wait_for_file() {
  for _ in $(seq 300); do [ -e "$1" ] && return 0; sleep 0.1; done
  fail "timed out waiting for $1"
}
# A quick in-process run of w.ini into out/; sets rc, output in out.txt.
run() {
  "$bin/bct" run w.ini --in-process --set run.output=out --set run.max_steps=4 \
    --set healing.sleep_ms=0 "$@" > out.txt 2>&1
  rc=$?
}

case $case_ in
writers)
  # --resume while the run is still going.
  "$bin/bct" run w.ini --run-id one > one.txt 2>&1 &
  pid=$!
  wait_for_file one.ckpt/healing-000005.h5
  "$bin/bct" run --resume one.h5 > res.txt 2>&1; rc=$?
  expect "--resume of a running record is refused (rc=$rc): $(tail -n 1 res.txt)" test $rc = 2
  expect "the refusal names the holder's pid $pid" grep -q "pid $pid" res.txt
  wait $pid; rc=$?
  expect "the first run ends normally (rc=$rc)" test $rc = 0
  expect "the first run's record reads end to end" readable one.h5

  # Two --force runs, same --run-id and --output (the second on the bus, then in-process).
  for mode in bus in-process; do
    rm -rf two.*
    extra=; [ $mode = in-process ] && extra=--in-process
    "$bin/bct" run w.ini --run-id two --force > two.txt 2>&1 &
    pid=$!
    wait_for_file two.ckpt/healing-000005.h5
    "$bin/bct" run w.ini --run-id two --force $extra > two2.txt 2>&1; rc=$?
    expect "$mode: a second --force writer is refused (rc=$rc): $(tail -n 1 two2.txt)" test $rc = 2
    expect "$mode: the refusal names the lock and pid $pid" grep -q "two.lock.*pid $pid" two2.txt
    wait $pid; rc=$?
    expect "$mode: the first run ends normally (rc=$rc)" test $rc = 0
    expect "$mode: the first run's record reads end to end" readable two.h5
  done

  # A replay whose output is its own input, by name and through a symlink.
  size=$(stat -c %s one.h5)
  "$bin/bct" replay one.h5 --output . --run-id one --force > rp.txt 2>&1; rc=$?
  expect "replay into its own input is refused (rc=$rc): $(tail -n 1 rp.txt)" test $rc = 2
  expect "the input is untouched ($size bytes, now $(stat -c %s one.h5))" test "$(stat -c %s one.h5)" = "$size"
  expect "and still reads" readable one.h5
  mkdir -p sub && ln -sf ../one.h5 sub/alias.h5
  "$bin/bct" replay one.h5 --output sub --run-id alias --force > rp.txt 2>&1; rc=$?
  expect "replay into a symlink to its input is refused (rc=$rc): $(tail -n 1 rp.txt)" test $rc = 2
  expect "the input is still untouched" test "$(stat -c %s one.h5)" = "$size"

  # A SIGKILLed launcher leaves no lock behind that blocks a resume.
  "$bin/bct" run w.ini --run-id three > three.txt 2>&1 &
  pid=$!
  wait_for_file three.ckpt/healing-000005.h5
  kill -9 $pid; wait $pid 2> /dev/null
  for _ in $(seq 50); do pgrep -f "run-i[d] three" > /dev/null || break; sleep 0.1; done
  "$bin/bct" run --resume three.h5 > res3.txt 2>&1; rc=$?
  expect "resume after SIGKILL runs (rc=$rc): $(tail -n 1 res3.txt)" test $rc = 0
  expect "the resumed record reads" readable three.h5
  ;;
outputs)
  # A symlink at the config's name.
  mkdir -p out && echo precious > target.txt && ln -s ../target.txt out/sym.ini
  run --run-id sym
  expect "a planted symlink at the .ini is refused without --force (rc=$rc): $(tail -n 1 out.txt)" test $rc = 2
  expect "the refusal names the file" grep -q "out/sym.ini" out.txt
  run --run-id sym --force
  expect "with --force the run goes on (rc=$rc): $(tail -n 1 out.txt)" test $rc = 0
  expect "the symlink's target is never written" test "$(cat target.txt)" = precious
  expect "the .ini is a regular file of the run" \
    sh -c "test -f out/sym.ini && ! test -L out/sym.ini && grep -q '^name *= *w$' out/sym.ini"

  # Run ids: the rule, and nothing written outside --output.
  for id in ../escaped "$(printf 'a\nb')" .hidden "" "a/b" "$(printf 'x%.0s' $(seq 101))" \
            "$(printf 'z%.0s' $(seq 170))"; do
    run --run-id "$id"
    expect "run id '$id' is refused (rc=$rc): $(tail -n 1 out.txt)" test $rc = 2
    expect "the message gives the rule" grep -q "A-Za-z0-9._-" out.txt
  done
  expect "nothing was written outside out/" sh -c "! ls escaped* a 2> /dev/null | grep -q ."
  id100=$(printf 'y%.0s' $(seq 100))
  run --run-id "$id100"
  expect "a 100-character id runs (rc=$rc): $(tail -n 1 out.txt)" test $rc = 0
  expect "under its full name" test -f "out/$id100.h5"

  # Replay writes its config beside the new record, not beside its input.
  mkdir -p ro && cp out/sym.h5 ro/in.h5 && chmod a-w ro
  "$bin/bct" replay ro/in.h5 --in-process --run-id played --output pl > out.txt 2>&1; rc=$?
  expect "replay of a record in a read-only directory runs (rc=$rc): $(tail -n 1 out.txt)" test $rc = 0
  expect "nothing new beside the input: $(ls ro)" test "$(ls ro)" = in.h5
  expect "the replay's config is beside its record" test -f pl/played.ini
  expect "and no temporary or lock file is left there: $(ls pl)" sh -c "! ls pl | grep -Eqv '^played\.(h5|ini|xdmf|xdmf\.hdf5)$'"
  chmod u+w ro
  ;;
*)
  echo "unknown case $case_"; exit 2 ;;
esac

[ $fails = 0 ] && echo "$case_: ok"
exit $((fails > 0))

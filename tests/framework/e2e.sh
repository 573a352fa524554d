#!/usr/bin/env bash
# e2e.sh CASE BINDIR WORKDIR - end-to-end tests of `bct run` with the test
# plugins (tests/plugins): step order per scheme, multirate, how a run ends,
# failures, SIGKILLed components, Ctrl-C, orphans, bad configs, multi-host.
# `bct run` makes its own private network namespace; the multi-host case
# builds two namespaces joined by a veth pair. Nothing touches the host's
# interfaces.
set -uo pipefail
case_=$1 bin=$2 work=$3
rm -rf "$work" && mkdir -p "$work" && cd "$work"
fails=0
fail() { echo "FAIL [$case_]: $*" >&2; fails=$((fails + 1)); }
expect() { # expect DESCRIPTION COMMAND...
  local what=$1; shift
  "$@" || fail "$what"
}

cat > base.ini <<'INI'
[run]
name = e2e
max_steps = 40
heartbeat_timeout_s = 1.5
output = .
[domain]
nx = 12
ny = 12
nz = 12
wound_radius_mm = 2
[mechanics]
plugin = test-mech
trace = trace
[tgf]
plugin = test-tgf
trace = trace
[healing]
plugin = test-heal
trace = trace
INI

run() { # run ARGS... -> sets rc, output in out.txt
  "$bin/bct" run base.ini --run-id "e2e-$case_-$$" --force "$@" > out.txt 2>&1
  rc=$?
}

alive() { pgrep -f "e2e-$case_-$$" > /dev/null; }

wait_for_file() { # wait_for_file PATH: up to 60 s, so a loaded machine does not race the test
  for _ in $(seq 600); do [ -e "$1" ] && return 0; sleep 0.1; done
  fail "timed out waiting for $1"
}

no_orphans() {
  sleep 0.3
  if alive; then fail "processes of the run are still alive: $(pgrep -af "e2e-$case_-$$")"; pkill -9 -f "e2e-$case_-$$"; fi
}

start_bg() { # start_bg OUT RUNID ARGS...: bct run in the background (pid in lpid), 0.5 s into its run
  local o=$1 id=$2; shift 2
  "$bin/bct" run base.ini --run-id "$id" "$@" > "$o" 2>&1 &
  lpid=$!
  wait_for_file "$id.h5"
  sleep 0.5
}

# Seconds from t0 until bct run announces the abort ("aborting" in OUT), or
# until it exits: the detection time, without the orderly shutdown after it
# (which under the sanitizers' exit checks takes a second or two more).
abort_seen() { # abort_seen T0 OUT: sets dd
  while kill -0 $lpid 2> /dev/null && ! grep -q "aborting" "$2"; do sleep 0.02; done
  dd=$(echo "$(date +%s.%N) - $1" | bc)
}

kill_timed() { # kill_timed SIGNAL PID [OUT]: sends it, waits for bct run: rc, dd seconds to the abort, dt to the exit
  local t0
  t0=$(date +%s.%N)
  kill -"$1" "$2"
  abort_seen $t0 "${3:-out.txt}"
  wait $lpid; rc=$?
  dt=$(echo "$(date +%s.%N) - $t0" | bc)
}

case $case_ in
sequential)
  run
  expect "exit 0 (rc=$rc)" test $rc = 0
  # Gauss-Seidel: healing(n) uses strain(n), tgf(n); mechanics(n) cavity(n-1).
  expect "healing 3 uses strain 3 and tgf 3" grep -qx "healing 3 strain=3 tgf=3" trace
  expect "mechanics 3 sees cavity of step 2 (80 sites)" grep -qx "mechanics 3 cavity=80" trace
  expect "step 0: mechanics sees the initial cavity" grep -qx "mechanics 0 cavity=100" trace
  expect "healing 0 has no inputs" grep -qx "healing 0" trace
  n=$(grep -c '^healing' trace)
  expect "11 healing steps (0..10), got $n" test "$n" = 11
  ;;
parallel)
  run --set run.scheme=parallel
  expect "exit 0 (rc=$rc)" test $rc = 0
  # Jacobi: everyone uses step n-1.
  expect "healing 3 uses strain 2 and tgf 2" grep -qx "healing 3 strain=2 tgf=2" trace
  expect "mechanics 3 sees cavity of step 2" grep -qx "mechanics 3 cavity=80" trace
  ;;
multirate)
  run --set mechanics.every=3
  expect "exit 0 (rc=$rc)" test $rc = 0
  steps=$(grep '^mechanics' trace | awk '{print $2}' | tr '\n' ' ')
  expect "mechanics computes at 0 3 6 9 only (got: $steps)" test "$steps" = "0 3 6 9 "
  expect "healing 5 reuses the strain of step 3" grep -qx "healing 5 strain=3 tgf=5" trace
  expect "healing 6 uses the new strain" grep -qx "healing 6 strain=6 tgf=6" trace
  ;;
ends)
  run
  expect "closure ends the run (rc=$rc)" test $rc = 0
  expect "closure reported" grep -q "cavity closed at step 10" out.txt
  run --set healing.shrink=1 --set run.max_steps=5
  expect "max_steps ends the run (rc=$rc)" test $rc = 0
  expect "max_steps reported" grep -q "max_steps = 5 reached" out.txt
  run --set healing.shrink=1 --set run.max_days=2 --set domain.dt_days=0.5
  expect "max_days ends the run (rc=$rc)" test $rc = 0
  expect "max_days reported at step 4" grep -q "max_days = 2 reached at step 4" out.txt
  rec=$(ls e2e-ends-*.h5 | head -1)
  expect "the record holds 5 rows" sh -c "h5dump -d /series/step '$rec' | grep -q '( 5 )'"
  no_orphans
  ;;
fails)
  run --set healing.fail_at_step=3
  expect "a failing component aborts the run with exit 1 (rc=$rc)" test $rc = 1
  expect "the message names the component and step" grep -q "component 'healing' (pid [0-9]*) failed at step 3: test plugin healing: failing at step 3" out.txt
  no_orphans
  ;;
progress)
  # Without a terminal, bct run shows life from the first second (issue 17:
  # before, nothing for the 18 s of the first gravity solve).
  run --set mechanics.sleep_ms=2500 --set run.max_steps=1
  expect "the slow run ends (rc=$rc)" test $rc = 0
  expect "after 1 s it says who step 0 waits for" \
    grep -q "^step 0: waiting for mechanics (the first gravity solve).*, 1 s$" out.txt
  expect "the waiting line comes before step 0's progress line" \
    awk '/^step 0: waiting/ { w = NR } /^step 0\/1/ { p = NR } END { exit !(w && p > w) }' out.txt
  no_orphans
  ;;
badoutput)
  # The host checks every plugin output before use (issue 17): before, a
  # cavity with dims 0 and volume -1 ran in-process to exit 0, and on the bus
  # mechanics rejected it 20 times and the run died naming mechanics.
  for kind in dims:healing volume:healing site:healing closed:healing nan:healing nan:tgf dims:mechanics; do
    bad=${kind%%:*} role=${kind##*:}
    for mode in bus in-process; do
      extra=""
      [ $mode = in-process ] && extra=--in-process
      run $extra --set $role.bad_output=$bad --set $role.bad_at_step=3
      expect "[$mode $role $bad] a bad output stops the run with exit 1 (rc=$rc)" test $rc = 1
      expect "[$mode $role $bad] the message names the plugin, its role and the step" \
        grep -q "plugin 'test-$( [ $role = healing ] && echo heal || ([ $role = tgf ] && echo tgf || echo mech))' ($role) returned a bad .* at step 3" out.txt
    done
  done
  run --set healing.bad_output=site --set healing.bad_at_step=3
  expect "the reason is given" grep -q "site 0 (12,0,1) outside the lattice (12x12x12)" out.txt
  no_orphans
  ;;
killed)
  "$bin/bct" run base.ini --run-id "e2e-$case_-$$" --set healing.sleep_ms=200 --set healing.shrink=1 > out.txt 2>&1 &
  lpid=$!
  wait_for_file "e2e-$case_-$$.ckpt/healing-000000.h5"
  sleep 1
  hpid=$(pgrep -f "run-id e2e-$case_-$$ --role healing")
  kill_timed 9 $hpid
  expect "a SIGKILLed component aborts the run with exit 1 (rc=$rc)" test $rc = 1
  expect "detected at once, well within the heartbeat timeout of 1.5 s (abort after $dd s)" test "$(echo "$dd < 1.2" | bc)" = 1
  expect "the run has ended within the heartbeat timeout + 2 s (took $dt s)" test "$(echo "$dt < 3.5" | bc)" = 1
  expect "the message names the component" grep -q "component 'healing' (pid $hpid) died (signal 9)" out.txt
  no_orphans
  ;;
interrupted)
  "$bin/bct" run base.ini --run-id "e2e-$case_-$$" --set healing.sleep_ms=100 --set healing.shrink=1 > out.txt 2>&1 &
  lpid=$!
  wait_for_file "e2e-$case_-$$.h5"
  sleep 0.5
  kill -INT $lpid
  wait $lpid; rc=$?
  expect "Ctrl-C ends the run with exit 130 (rc=$rc)" test $rc = 130
  expect "orderly abort announced" grep -q "interrupted by signal during step" out.txt
  no_orphans
  ;;
schedstop)
  # The scheduler is watched like every other process. SIGSTOPped, it used
  # to hang bct run for as long as it stayed stopped (and, continued, it
  # blamed "mechanics silent"); SIGKILLed, bct run waited for the components'
  # own timeout and exited 137 without a word. Now bct run aborts the run in
  # order within the heartbeat timeout, names the scheduler, exits 3, and
  # the record stays readable.
  opts="--set healing.sleep_ms=100 --set healing.shrink=1 --set run.heartbeat_timeout_s=3"
  sched_pid() { pgrep -f "bct-scheduler --config base.ini.*--run-id $1( |\$)"; }
  start_bg out.txt "e2e-$case_-$$" $opts
  spid=$(sched_pid "e2e-$case_-$$")
  t0=$(date +%s.%N)
  kill -STOP $spid
  abort_seen $t0 out.txt
  for _ in $(seq 150); do kill -0 $lpid 2> /dev/null || break; sleep 0.1; done
  if kill -0 $lpid 2> /dev/null; then
    fail "bct run still waits 15 s after the scheduler stopped"
    kill -CONT $spid
  fi
  wait $lpid; rc=$?
  dt=$(echo "$(date +%s.%N) - $t0" | bc)
  expect "stopped scheduler: exit 3 (rc=$rc)" test $rc = 3
  expect "stopped scheduler: detected within the heartbeat timeout 3 s + 1.5 s (abort after $dd s)" test "$(echo "$dd < 4.5" | bc)" = 1
  expect "stopped scheduler: the run has ended within 3 s + 3 s (took $dt s)" test "$(echo "$dt < 6" | bc)" = 1
  expect "stopped scheduler: the message names it" grep -q "the scheduler (pid $spid) silent for" out.txt
  expect "stopped scheduler: no component is blamed" sh -c "! grep -q \"component '[a-z]*' (pid [0-9]*) silent\" out.txt"
  expect "stopped scheduler: the record is readable" sh -c "h5dump -d /series/step e2e-$case_-$$.h5 > /dev/null"
  no_orphans
  start_bg out-k.txt "e2e-$case_-$$-k" $opts
  spid=$(sched_pid "e2e-$case_-$$-k")
  kill_timed KILL $spid out-k.txt
  expect "killed scheduler: exit 3 (rc=$rc)" test $rc = 3
  expect "killed scheduler: the message names it" grep -q "the scheduler (pid $spid) died (signal 9); aborting the run" out-k.txt
  expect "killed scheduler: the run stops at once, not at the components' timeout of 3 s (abort after $dd s, ended after $dt s)" \
    test "$(echo "$dd < 1.5 && $dt < 3" | bc)" = 1
  expect "killed scheduler: the record is readable" sh -c "h5dump -d /series/step e2e-$case_-$$-k.h5 > /dev/null"
  no_orphans
  ;;
hangup)
  # SIGHUP (the terminal went away) is Ctrl-C: an orderly abort and exit
  # 130, not the launcher's default death (exit 129) that took every child
  # with it by PR_SET_PDEATHSIG.
  start_bg out.txt "e2e-$case_-$$" --set healing.sleep_ms=100 --set healing.shrink=1 --set run.heartbeat_timeout_s=5
  kill_timed HUP $lpid
  expect "SIGHUP ends the run with exit 130 (rc=$rc)" test $rc = 130
  expect "orderly abort announced" grep -q "interrupted by signal during step" out.txt
  expect "the logger closed the record" sh -c "! grep -q 'bct-logger.*no heartbeat' out.txt && h5dump -d /series/step e2e-$case_-$$.h5 > /dev/null"
  expect "aborted well within the heartbeat timeout of 5 s (abort after $dd s, ended after $dt s)" \
    test "$(echo "$dd < 1.5 && $dt < 5" | bc)" = 1
  no_orphans
  ;;
sigterm)
  # A component SIGTERMed (it leaves: exit 130) used to be noticed only at
  # the scheduler's heartbeat timeout; bct run sees the exit by its pid and
  # aborts the run at once, naming it.
  start_bg out.txt "e2e-$case_-$$" --set healing.sleep_ms=100 --set healing.shrink=1 --set run.heartbeat_timeout_s=5
  hpid=$(pgrep -f "run-id e2e-$case_-$$ --role healing")
  kill_timed TERM $hpid
  expect "a SIGTERMed component aborts the run with exit 1 (rc=$rc)" test $rc = 1
  expect "the launcher names it" grep -q "component 'healing' (pid $hpid) died (exit code 130); aborting the run" out.txt
  expect "the scheduler names it and the step" grep -q "bct-scheduler: aborting: component 'healing' (pid $hpid) died (exit code 130) during step [0-9]" out.txt
  expect "aborted well within the heartbeat timeout of 5 s (abort after $dd s, ended after $dt s)" \
    test "$(echo "$dd < 1.5 && $dt < 5" | bc)" = 1
  expect "the record is readable" sh -c "h5dump -d /series/step e2e-$case_-$$.h5 > /dev/null"
  no_orphans
  ;;
orphans)
  run
  no_orphans
  "$bin/bct" run base.ini --run-id "e2e-$case_-$$" --set healing.sleep_ms=100 --set healing.shrink=1 > out.txt 2>&1 &
  lpid=$!
  sleep 1.5
  kill -9 $lpid
  wait $lpid 2>/dev/null
  no_orphans
  ;;
badconfig)
  printf '[run]\nmax_stepz = 3\n[healing]\nplugin = test-heal\n' > bad.ini
  "$bin/bct" run bad.ini > out.txt 2>&1; rc=$?
  expect "unknown key: exit 2 (rc=$rc)" test $rc = 2
  expect "unknown key named with file and line" grep -q "bad.ini:2: \[run\] max_stepz: unknown key" out.txt
  run --set healing.plugin=no-such-model
  expect "missing plugin: exit 2 (rc=$rc)" test $rc = 2
  expect "missing plugin named" grep -q "plugin = no-such-model" out.txt
  run --set healing.plugin=test-mech
  expect "wrong role: exit 2 (rc=$rc)" test $rc = 2
  expect "wrong role named" grep -q "has role 'mechanics', expected 'healing'" out.txt
  run --set healing.shrink=lots
  expect "bad plugin parameter: exit 2 (rc=$rc)" test $rc = 2
  expect "bad plugin parameter named" grep -q "\[healing\] shrink (from --set): 'lots' is not an integer" out.txt
  run --set healing.colour=blue
  expect "unknown plugin key: exit 2 (rc=$rc)" test $rc = 2
  expect "unknown plugin key named" grep -q "\[healing\] colour (from --set): unknown key" out.txt
  # bct check refuses what bct run could not run, exit 2, naming file and line
  check() { timeout 20 "$bin/bct" check "$@" > out.txt 2>&1; rc=$?; }
  check base.ini --set run.max_steps=0
  expect "max_steps = 0: exit 2 (rc=$rc)" test $rc = 2
  expect "max_steps = 0 named" grep -q "base.ini:3: \[run\] max_steps = 0 is out of range \[1, 10000000\]" out.txt
  { cat base.ini; printf '[run]\nseed = 3\n'; } > dup.ini
  check dup.ini
  expect "duplicate section: exit 2 (rc=$rc)" test $rc = 2
  expect "duplicate section: both lines" grep -q "dup.ini:20: section \[run\] already begins at line 1" out.txt
  rm -f fifo.ini && mkfifo fifo.ini
  check fifo.ini
  expect "FIFO config: exit 2, no hang (rc=$rc)" test $rc = 2
  expect "FIFO config named" grep -q "fifo.ini: is a FIFO, not a regular file" out.txt
  check base.ini --set domain.nx=2048 --set domain.ny=2048 --set domain.nz=2048
  expect "2048^3: exit 2 (rc=$rc)" test $rc = 2
  expect "2048^3: the estimate against physical memory" \
    grep -q "base.ini:7: \[domain\] nx, ny, nz = 2048 x 2048 x 2048: about .* GiB .*physical memory" out.txt
  # bct check creates every plugin (issue 17): a value only create() judges
  # (a plugin's range) and a key nobody reads, both refused by check as by run.
  check base.ini --set healing.shrink=0
  expect "plugin range at check: exit 2 (rc=$rc)" test $rc = 2
  expect "plugin range at check: named" grep -q "\[healing\] shrink (from --set) = 0 is out of range \[1, " out.txt
  check base.ini --set healing.shrnk=3
  expect "plugin unknown key at check: exit 2 (rc=$rc)" test $rc = 2
  expect "plugin unknown key at check: named" grep -q "\[healing\] shrnk (from --set): unknown key" out.txt
  check base.ini
  expect "a good config passes check (rc=$rc)" test $rc = 0
  expect "check says it created the plugins" grep -q "each plugin created and destroyed" out.txt
  expect "no record for a run that never started" sh -c '! ls e2e-badconfig-*.h5 2>/dev/null | grep -q .'
  no_orphans
  ;;
multihost)
  # Reference: everything on one host.
  run --set run.seed=5
  expect "one-host run (rc=$rc)" test $rc = 0
  ref=$(h5dump -A 0 -d /series/volume_mm3 e2e-multihost-*.h5 | grep -A3 DATA | tr -d ' \n')
  # Two hosts: namespaces a and b joined by a veth pair, multicast routed.
  a=bcta$$ b=bctb$$
  cleanup() { ip netns del $a 2>/dev/null; ip netns del $b 2>/dev/null; }
  trap cleanup EXIT
  ip netns add $a && ip netns add $b || { fail "cannot create namespaces"; exit 1; }
  ip link add va$$ netns $a type veth peer name vb$$ netns $b
  for ns in $a $b; do ip -n $ns link set lo up; done
  ip -n $a addr add 10.77.0.1/24 dev va$$; ip -n $a link set va$$ up multicast on
  ip -n $b addr add 10.77.0.2/24 dev vb$$; ip -n $b link set vb$$ up multicast on
  ip -n $a route add 224.0.0.0/4 dev va$$
  ip -n $b route add 224.0.0.0/4 dev vb$$
  id=e2e-$case_-$$-mh
  cp base.ini mh.ini
  printf '[bus]\nurl = udpm://239.255.76.67:7667?ttl=1\n' >> mh.ini
  sed -i 's/^\[run\]/[run]\nseed = 5/' mh.ini
  ip netns exec $b "$bin/bct-component" --config mh.ini --role mechanics --run-id $id 2> b1.txt &
  ip netns exec $b "$bin/bct-component" --config mh.ini --role tgf --run-id $id 2> b2.txt &
  ip netns exec $b "$bin/bct-component" --config mh.ini --role healing --run-id $id 2> b3.txt &
  ip netns exec $a "$bin/bct-logger" --config mh.ini --run-id $id --out mh.h5 2> a1.txt &
  timeout 60 ip netns exec $a "$bin/bct-scheduler" --config mh.ini --run-id $id 2> a2.txt; rc=$?
  wait
  expect "two-host run ends (rc=$rc): $(tail -2 a2.txt)" test $rc = 0
  got=$(h5dump -A 0 -d /series/volume_mm3 mh.h5 | grep -A3 DATA | tr -d ' \n')
  expect "two hosts give the same volumes as one ($got vs $ref)" test "$got" = "$ref"
  ;;
inprocess)
  # The thesis CA driven by the chapter-4 half-space pattern, on the bus and
  # in one process: the same seed must give the same cavities bit for bit.
  printf '[run]\nname = ip\nmax_steps = 60\n[domain]\nnx = 30\nny = 30\nnz = 30\nwound_radius_mm = 8\n[mechanics]\nplugin = prescribed\npattern = halfspace\n[healing]\nplugin = ca-hcp\n' > ip.ini
  dump() { h5dump -A 0 -d /cavity/ijk -d /cavity/offsets -d /series/volume_mm3 -d /series/centroid_mm "$1" | tail -n +2 | md5sum; }
  for seed in 1 2; do
    "$bin/bct" run ip.ini --set run.seed=$seed --run-id bus$seed > out.txt 2>&1 || fail "bus run seed $seed: $(tail -3 out.txt)"
    "$bin/bct" run ip.ini --set run.seed=$seed --run-id solo$seed --in-process > out.txt 2>&1 || fail "in-process run seed $seed: $(tail -3 out.txt)"
    expect "seed $seed: bus and in-process cavities are identical" test "$(dump bus$seed.h5)" = "$(dump solo$seed.h5)"
  done
  expect "different seeds give different cavities" test "$(dump bus1.h5)" != "$(dump bus2.h5)"
  ;;
replay)
  printf '[run]\nname = rp\nmax_steps = 60\nseed = 4\n[domain]\nnx = 30\nny = 30\nnz = 30\nwound_radius_mm = 8\n[mechanics]\nplugin = prescribed\npattern = halfspace\n[healing]\nplugin = ca-hcp\n' > rp.ini
  dump() { h5dump -A 0 -d /cavity/ijk -d /cavity/offsets -d /series/volume_mm3 "$1" | tail -n +2 | md5sum; }
  "$bin/bct" run rp.ini --run-id orig > out.txt 2>&1 || fail "recorded run: $(tail -3 out.txt)"
  "$bin/bct" replay orig.h5 --swap healing=ca-hcp --run-id same > out.txt 2>&1 || fail "replay into ca-hcp: $(tail -3 out.txt)"
  expect "replay into the same healing plugin and seed reproduces the cavities bit for bit" test "$(dump orig.h5)" = "$(dump same.h5)"
  expect "the replay did not re-solve mechanics" sh -c "h5dump -a /plugin_mechanics same.h5 | grep -q recorded-mechanics"
  "$bin/bct" replay orig.h5 --run-id played > out.txt 2>&1 || fail "playback: $(tail -3 out.txt)"
  expect "a pure playback republishes the recorded cavities" test "$(dump orig.h5)" = "$(dump played.h5)"
  "$bin/bct" replay orig.h5 --swap healing=ca-hcp --set healing.alpha1=0 --run-id other > out.txt 2>&1 || fail "replay with other parameters: $(tail -3 out.txt)"
  expect "other healing parameters against the recorded mechanics give other cavities" test "$(dump orig.h5)" != "$(dump other.h5)"
  "$bin/bct" replay orig.h5 --swap mechanics=neohookean > out.txt 2>&1; rc=$?
  expect "only healing can be swapped (rc=$rc)" sh -c "test $rc = 2 && grep -q 'only healing=PLUGIN' out.txt"
  echo "not a record" > fake.h5
  "$bin/bct" replay fake.h5 > out.txt 2>&1; rc=$?
  expect "a file that is not a record is refused and named (rc=$rc)" sh -c "test $rc = 2 && grep -q 'fake.h5' out.txt"
  ;;
monitor)
  # bct run --monitor in a terminal (tmux), and bct monitor --netns joining a
  # running coupling from outside: both must show what runs, with numbers.
  command -v tmux > /dev/null || { echo "tmux missing"; exit 1; }
  sess=bctmon$$
  tmux new-session -d -s $sess -x 160 -y 40 "cd $PWD && '$bin/bct' run base.ini --run-id e2e-$case_-$$ --monitor --set healing.sleep_ms=150 --set healing.shrink=2; sleep 30"
  wait_for_file "e2e-$case_-$$.h5"
  for _ in $(seq 50); do # until every process has said hello to the monitor (every 2 s)
    tmux capture-pane -p -t $sess > screen1.txt
    [ "$(grep -cE ' test-(mech|tgf|heal) test-1 ' screen1.txt)" = 3 ] && grep -q "trend -" screen1.txt && break
    sleep 0.2
  done
  expect "the monitor shows the run id" grep -q "run e2e-$case_-$$" screen1.txt
  for p in scheduler mechanics tgf healing logger; do
    expect "the monitor lists process $p" grep -Eq "^$p +" screen1.txt
  done
  expect "the monitor shows the healing plugin and its version" grep -q "test-heal test-1" screen1.txt
  expect "the monitor shows step, days and cavity volume" grep -Eq "^step [0-9]+ +t = [0-9.]+ days +cavity [0-9.]+ mm\^3" screen1.txt
  expect "the monitor shows a closing trend" grep -Eq "trend -[0-9.]+ mm\^3/day" screen1.txt
  # From outside: join the launcher's namespace.
  lpid=$(pgrep -f "bct run base.ini --run-id e2e-$case_-$$" | head -1)
  "$bin/bct" monitor --netns "$lpid" --once > screen2.txt 2>&1
  expect "bct monitor --netns sees the healing process alive" grep -Eq "^healing +healing" screen2.txt
  expect "and its pid" grep -q "$(pgrep -f "run-id e2e-$case_-$$ --role healing")" screen2.txt
  sleep 8
  tmux capture-pane -p -t $sess > screen3.txt
  tmux kill-session -t $sess
  expect "the monitor reports the end of the run" grep -q "run ended: " screen3.txt
  expect "no loss counted on a clean loopback" sh -c "! grep -Eq ' [1-9][0-9]* +[0-9]+ +[0-9]+ *$' screen3.txt"
  no_orphans
  ;;
restart)
  # restart = yes: a component SIGKILLed mid-run is restarted from its last
  # checkpoint, every process rolls back to it, and the run ends with the
  # cavities of an uninterrupted run, bit for bit.
  dump() { h5dump -A 0 -d /cavity/ijk -d /cavity/offsets -d /series/volume_mm3 -d /series/step "$1" | tail -n +2 | md5sum; }
  opts="--set healing.shrink=3 --set run.max_steps=30 --set run.checkpoint_every=5 --set healing.sleep_ms=60"
  "$bin/bct" run base.ini --run-id ref $opts > out.txt 2>&1 || fail "reference run: $(tail -2 out.txt)"
  # The third case kills mechanics the moment its checkpoint of step 10 is on
  # disk: step 10 is then most often unfinished and unrecorded, so the run
  # must roll back to step 5, not to the checkpoint of the step in progress
  # (which once left step 10 out of the record).
  for victim in healing mechanics mechanics@10; do
    role=${victim%@*} id=kill-${victim/@/-at}
    if [ "$role" = "$victim" ]; then ck=000005 pause=0.3; else ck=000010 pause=0; fi
    "$bin/bct" run base.ini --run-id $id $opts --set run.restart=yes > out-$victim.txt 2>&1 &
    lpid=$!
    wait_for_file $id.ckpt/$role-$ck.h5
    sleep $pause
    vpid=$(pgrep -f "run-id $id --role $role")
    kill -9 $vpid
    wait $lpid; rc=$?
    expect "$victim killed, run with restart = yes completes (rc=$rc): $(tail -3 out-$victim.txt | tr '\n' ' ')" test $rc = 0
    expect "$victim: the launcher restarted it" grep -q "$role (pid $vpid) died (signal 9); restarting it" out-$victim.txt
    expect "$victim: every process rolled back" grep -q "every process rolled back to step" out-$victim.txt
    during=$(sed -n "s/.*was restarted .* during step \([0-9]*\)$/\1/p" out-$victim.txt)
    back=$(sed -n "s/.*every process rolled back to step \([0-9]*\);.*/\1/p" out-$victim.txt)
    expect "$victim: rolled back to a finished step ($back), before the one in progress ($during)" \
      test -n "$during" -a -n "$back" -a "${back:-0}" -lt "${during:-0}"
    expect "$victim: cavities bit-identical to the uninterrupted run" test "$(dump ref.h5)" = "$(dump $id.h5)"
  done
  "$bin/bct" run base.ini --run-id norestart $opts > out.txt 2>&1 &
  lpid=$!
  wait_for_file norestart.ckpt/tgf-000005.h5
  kill -9 $(pgrep -f "run-id norestart --role tgf")
  wait $lpid; rc=$?
  expect "restart = no: the run aborts with exit 1 (rc=$rc)" test $rc = 1
  expect "restart = no: the message names the component" grep -q "component 'tgf' (pid [0-9]*) died (signal 9)" out.txt
  no_orphans
  ;;
resume)
  # A run stopped three ways (launcher SIGKILLed, Ctrl-C, scheduler
  # SIGKILLed) and continued with bct run --resume ends with the cavities of
  # an uninterrupted run, bit for bit, in the same record.
  dump() { h5dump -A 0 -d /cavity/ijk -d /cavity/offsets -d /series/volume_mm3 -d /series/step "$1" | tail -n +2 | md5sum; }
  opts="--set healing.shrink=3 --set run.max_steps=30 --set run.checkpoint_every=5 --set healing.sleep_ms=60"
  "$bin/bct" run base.ini --run-id ref $opts > out.txt 2>&1 || fail "reference run: $(tail -2 out.txt)"
  for how in launcher-kill ctrl-c scheduler-kill; do
    "$bin/bct" run base.ini --run-id $how $opts > out-$how.txt 2>&1 &
    lpid=$!
    wait_for_file $how.ckpt/healing-000005.h5
    sleep 0.3
    case $how in
      launcher-kill) kill -9 $lpid ;;
      ctrl-c) kill -INT $lpid ;;
      scheduler-kill) kill -9 $(pgrep -f "bct-scheduler --config base.ini.*--run-id $how") ;;
    esac
    wait $lpid; rc=$?
    expect "$how: the first part stops with an error code (rc=$rc)" test $rc != 0
    if [ $how = scheduler-kill ]; then
      expect "$how: bct run names the dead scheduler and exits 3 (rc=$rc)" sh -c "test $rc = 3 && grep -q 'the scheduler (pid [0-9]*) died (signal 9); aborting the run' out-$how.txt"
    fi
    sleep 0.5
    expect "$how: nothing left running" sh -c "! pgrep -f 'run-i[d] $how' > /dev/null"
    "$bin/bct" run --resume $how.h5 > res-$how.txt 2>&1; rc=$?
    expect "$how: --resume completes the run (rc=$rc): $(tail -2 res-$how.txt | tr '\n' ' ')" test $rc = 0
    expect "$how: resumed from a checkpoint" grep -q "resuming .*$how.h5 from the checkpoint of step" res-$how.txt
    expect "$how: cavities bit-identical to the uninterrupted run" test "$(dump ref.h5)" = "$(dump $how.h5)"
  done
  # A run that had reached its last step (the newest checkpoint is it):
  # --resume ends at once (before: it began step max_steps + 1, which the
  # components refused as not a step of the run, 200 times, and failed).
  "$bin/bct" run base.ini --run-id fin --set run.max_steps=20 --set run.checkpoint_every=10 \
    --set healing.shrink=1 > out.txt 2>&1 || fail "run to max_steps: $(tail -2 out.txt)"
  "$bin/bct" run --resume fin.h5 > out.txt 2>&1; rc=$?
  expect "--resume of a run at max_steps exits 0 (rc=$rc): $(tail -3 out.txt | tr '\n' ' ')" test $rc = 0
  expect "--resume of a run at max_steps ends at the checkpoint" grep -q "run ended: max_steps = 20 reached .*at the checkpoint resumed from" out.txt
  expect "its record keeps steps 0 to 20" sh -c "h5dump -d /series/step fin.h5 | grep -q '( 21 )'"
  "$bin/bct" run --resume ref.h5 --set run.seed=3 > out.txt 2>&1; rc=$?
  expect "--resume refuses config changes (rc=$rc)" sh -c "test $rc = 2 && grep -q 'takes no CONFIG, --set' out.txt"
  no_orphans
  ;;
badckpt)
  # The newest checkpoint (step 30) bad on one role: a bit flipped in the
  # TGF's kept output or in the healing plugin's state, or the mechanics'
  # file cut in half. --resume names the file and why, falls back to the
  # newest intact checkpoint every role has (step 20) before the record is
  # cut, and ends with the cavities of an uninterrupted run. Before the
  # checksums the flips were restored silently and the truncated file made
  # every --resume fail after cutting the record.
  dump() { h5dump -A 0 -d /cavity/ijk -d /cavity/offsets -d /series/volume_mm3 -d /series/step "$1" | tail -n +2 | md5sum; }
  # 100 ms a step: the kill after step 30's checkpoints must land before
  # step 40 even on a loaded machine (with 40 ms the runs of a CI run under
  # load had ended, and so resumed from step 40, before the kill).
  opts="--set healing.shrink=2 --set run.max_steps=40 --set run.checkpoint_every=10 --set healing.sleep_ms=100"
  "$bin/bct" run base.ini --run-id ref $opts > out.txt 2>&1 || fail "reference run: $(tail -2 out.txt)"
  for how in flip-tgf flip-healing cut-mechanics; do
    setsid "$bin/bct" run base.ini --run-id $how $opts > out-$how.txt 2>&1 &
    lpid=$!
    for role in mechanics tgf healing; do wait_for_file $how.ckpt/$role-000030.h5; done
    sleep 0.15
    kill -9 -- -$lpid
    wait $lpid
    sleep 0.3
    case $how in
      flip-tgf) bad=tgf why="corrupt: .* /output/values"; "$bin/h5flip" $how.ckpt/tgf-000030.h5 /output/values > /dev/null || fail "h5flip" ;;
      flip-healing) bad=healing why="corrupt: .* /state/n"; "$bin/h5flip" $how.ckpt/healing-000030.h5 /state/n > /dev/null || fail "h5flip" ;;
      cut-mechanics) bad=mechanics why="unreadable (.* bytes; truncated"
        f=$how.ckpt/mechanics-000030.h5; truncate -s $(($(stat -c %s $f) / 2)) $f ;;
    esac
    "$bin/bct" run --resume $how.h5 > res-$how.txt 2>&1; rc=$?
    expect "$how: --resume completes the run (rc=$rc): $(grep -v '^step' res-$how.txt | tail -3 | tr '\n' ' ')" test $rc = 0
    expect "$how: names $bad-000030.h5 and why" grep -q "not using .*$how.ckpt/$bad-000030.h5: .*$why" res-$how.txt
    expect "$how: falls back to step 20" grep -q "resuming .*$how.h5 from the checkpoint of step 20" res-$how.txt
    expect "$how: cavities bit-identical to the uninterrupted run" test "$(dump ref.h5)" = "$(dump $how.h5)"
  done
  no_orphans
  ;;
loss)
  # Packet loss made by the kernel in a namespace of the test's own (nftables
  # drops 5% of the bus' UDP datagrams), and a subscription queue so small
  # that LCM drops messages: the run completes with the result of a clean
  # run, and the losses and resends are counted. At 85% loss the run stops
  # with a message instead of computing on missing data.
  command -v nft > /dev/null || { echo "nft missing (apt-get install nftables)"; exit 1; }
  printf '[run]\nname = ls\nmax_steps = 25\nheartbeat_timeout_s = 4\n[domain]\nnx = 40\nny = 40\nnz = 40\nwound_radius_mm = 10\n[mechanics]\nplugin = prescribed\npattern = halfspace\n[healing]\nplugin = ca-hcp\n' > ls.ini
  dump() { h5dump -A 0 -d /cavity/ijk -d /cavity/offsets -d /series/volume_mm3 "$1" | tail -n +2 | md5sum; }
  netns=$(dirname "$0")/netns-run
  t0=$(date +%s.%N)
  "$bin/bct" run ls.ini --run-id clean > out.txt 2>&1 || fail "clean run: $(tail -2 out.txt)"
  clean_s=$(echo "$(date +%s.%N) - $t0" | bc)
  drop() { # drop PERCENT ARGS...: a bct run in a namespace losing PERCENT% of its datagrams
    local pc=$1; shift
    "$netns" sh -c "nft add table inet t && nft add chain inet t o '{ type filter hook output priority 0; }' && nft add rule inet t o udp dport 7667 numgen random mod 100 '<' $pc drop && exec \"$bin/bct\" run ls.ini --host-network \"\$@\"" sh "$@"
  }
  # The clean time to compare with goes the same way (namespace, nftables,
  # --host-network), with a rule that drops nothing: that path alone adds
  # about 0.5-1 s to the run.
  t0=$(date +%s.%N)
  drop 0 --run-id zero > out-zero.txt 2>&1 || fail "0% loss run: $(tail -2 out-zero.txt)"
  zero_s=$(echo "$(date +%s.%N) - $t0" | bc)
  t0=$(date +%s.%N)
  drop 5 --run-id lossy > out-lossy.txt 2>&1; rc=$?
  lossy_s=$(echo "$(date +%s.%N) - $t0" | bc)
  # A lost input is asked for as soon as its producer's DONE shows it lost
  # (again every 30 ms), BEGIN is repeated every 50 ms (a lost BEGIN, or a
  # lost DONE, which the repeat brings again): 5% loss cost 8x the clean
  # run's time when every request waited 300 ms and a BEGIN 500 ms, and
  # 2.2-2.5x with 100 ms and 250 ms. The issue's goal: 1.5x (+0.5 s for a
  # single sample on a loaded machine).
  expect "5% loss: at most 1.5x the 0% run + 0.5 s (0% $zero_s s, 5% $lossy_s s)" test "$(echo "$lossy_s < 1.5 * $zero_s + 0.5" | bc)" = 1
  expect "5% loss: the run completes (rc=$rc): $(tail -2 out-lossy.txt | tr '\n' ' ')" test $rc = 0
  expect "5% loss: the same cavities as without loss" test "$(dump clean.h5)" = "$(dump lossy.h5)"
  lost=$(sed -n 's/.*bus: \([0-9]*\) messages lost and \([0-9]*\) resends asked.*/\1 \2/p' out-lossy.txt)
  expect "5% loss: losses and resends are counted (lost, asked: $lost)" sh -c "test \"\$(echo $lost | cut -d' ' -f1)\" -gt 0 && test \"\$(echo $lost | cut -d' ' -f2)\" -gt 0"
  # 30% loss: completes with the clean run's cavities, or stops with exit 1
  # naming what it lacked (the issue's "honestly naming loss").
  t0=$(date +%s.%N)
  drop 30 --run-id thirty > out-30.txt 2>&1; rc=$?
  thirty_s=$(echo "$(date +%s.%N) - $t0" | bc)
  wall() { sed -n 's/.*run ended: .*; \([0-9.]*\) s wall.*/\1/p' "$1" | tail -1; }
  if [ $rc = 0 ]; then
    expect "30% loss: completes in $thirty_s s with the same cavities as without loss" \
      test "$(dump clean.h5)" = "$(dump thirty.h5)"
    # the scheduler's own wall time (no process start-up): 0.54 s at 0%, 5.1 s at
    # 30% with 50 ms BEGIN repeats and 30 ms requests; 15 s with 0.25 s and 100 ms.
    # The losses' cost is added time, not a multiple: a CI run loaded by the
    # mechanics tests took 6.36 s against 0.27 s at 0% (+ 2 s failed it); the
    # 100 ms / 0.25 s code (14.65 s against 0.39 s) still fails + 4 s.
    expect "30% loss: scheduler wall $(wall out-30.txt) s within 15x the 0% run's $(wall out-zero.txt) s + 4 s" \
      test "$(echo "$(wall out-30.txt) < 15 * $(wall out-zero.txt) + 4" | bc)" = 1
  else
    expect "30% loss: stops with exit 1 naming the missing input (rc=$rc, $thirty_s s)" sh -c \
      "test $rc = 1 && grep -Eq 'still missing after [0-9]+ resend requests' out-30.txt"
  fi
  "$bin/bct" run ls.ini --run-id smallq --set bus.queue_capacity=2 > out-q.txt 2>&1; rc=$?
  expect "full subscription queue: the run completes (rc=$rc)" test $rc = 0
  expect "full subscription queue: the same cavities" test "$(dump clean.h5)" = "$(dump smallq.h5)"
  timeout 240 bash -c "$(declare -f drop); netns=$netns bin=$bin drop 85 --run-id hopeless" > out-h.txt 2>&1; rc=$?
  expect "85% loss: the run stops with exit 1 (rc=$rc)" test $rc = 1
  expect "85% loss: it says why" grep -Eq "still missing after [0-9]+ resend requests|silent for|exceeded the step timeout" out-h.txt
  ;;
twins)
  # Two runs on one bus at once, different run ids: neither disturbs the other.
  netns=$(dirname "$0")/netns-run
  printf '[run]\nname = tw\nmax_steps = 20\n[domain]\nnx = 30\nny = 30\nnz = 30\nwound_radius_mm = 8\n[mechanics]\nplugin = prescribed\npattern = halfspace\n[healing]\nplugin = ca-hcp\n' > tw.ini
  dump() { h5dump -A 0 -d /cavity/ijk -d /series/volume_mm3 "$1" | tail -n +2 | md5sum; }
  "$bin/bct" run tw.ini --run-id solo1 --set run.seed=1 > out.txt 2>&1 || fail "solo run 1"
  "$bin/bct" run tw.ini --run-id solo2 --set run.seed=2 > out.txt 2>&1 || fail "solo run 2"
  "$netns" sh -c "\"$bin/bct\" run tw.ini --host-network --run-id twin1 --set run.seed=1 > out1.txt 2>&1 & \"$bin/bct\" run tw.ini --host-network --run-id twin2 --set run.seed=2 > out2.txt 2>&1; wait"
  expect "run 1 beside run 2 gives its solo result" test "$(dump solo1.h5)" = "$(dump twin1.h5)"
  expect "run 2 beside run 1 gives its solo result" test "$(dump solo2.h5)" = "$(dump twin2.h5)"
  expect "each run dropped the other's traffic" grep -Eq "[1-9][0-9]* rejected" out1.txt
  ;;
diskfull)
  # The logger's disk fills up (a 1400 kB tmpfs): the run stops cleanly with a
  # message naming the record, and the file holds the steps that were written.
  # The record is 1.16 MB after step 0 (the field is stored raw) and 1.58 MB
  # once the cavity closes at step 53: 10 steps fit (900 kB fitted while the
  # field was deflated).
  [ "$(id -u)" = 0 ] || { echo "needs root for a tmpfs"; exit 0; }
  printf '[run]\nname = df\nmax_steps = 200\ncheckpoint_every = 0\n[domain]\nnx = 40\nny = 40\nnz = 40\nwound_radius_mm = 12\n[mechanics]\nplugin = prescribed\npattern = halfspace\n[healing]\nplugin = ca-hcp\n' > df.ini
  mkdir -p small
  unshare -m sh -c "mount -t tmpfs -o size=1400k tmpfs small && \"$bin/bct\" run df.ini --run-id full --output small > out.txt 2>&1; echo \$? > rc.txt; cp small/full.h5 . 2>/dev/null; true"
  rc=$(cat rc.txt)
  expect "disk full: the run stops with exit 1 (rc=$rc)" test "$rc" = 1
  expect "disk full: the message names the logger and the record" grep -q "component 'logger' (pid [0-9]*) failed at step [0-9]*: .*full.h5" out.txt
  expect "disk full: the record opens and holds the written steps" sh -c "'$bin/bct' info full.h5 | grep -Eq 'steps +: [1-9]'"
  no_orphans
  ;;
gravity)
  # Coupled direction (thesis 5.3, DESIGN 7.4): gravity strains the phantom's
  # tissue below the cavity most (the mechanics README's direction test:
  # inferior 0.36 vs superior 0.24), strain-driven mitosis (eq. 3.8) fills
  # that side first, so the cavity centroid moves up (+z), as in the thesis'
  # half-space check. Three seeds with neohookean against the same seeds
  # without stress; the shift at step 20 must exceed the no-stress one by
  # 0.3 mm on average (measured: 0.77, 0.96, 0.55 mm against 0.23, 0.35, 0.00).
  printf '[run]\nname = gr\nmax_steps = 20\n[domain]\nnx = 40\nny = 40\nnz = 40\nwound_radius_mm = 12\n[mechanics]\nplugin = neohookean\nevery = 5\nvoxel_mm = 8\ncavity_radius_mm = 12\n[healing]\nplugin = ca-hcp\nalpha1 = 0.3\n' > fe.ini
  printf '[run]\nname = gr\nmax_steps = 20\n[domain]\nnx = 40\nny = 40\nnz = 40\nwound_radius_mm = 12\n[mechanics]\nplugin = prescribed\npattern = none\n[healing]\nplugin = ca-hcp\nalpha1 = 0.3\n' > none.ini
  dz() { h5dump -d /series/centroid_mm "$1" | awk -F'[:,]' '/^ *\(0,0\)/ {z0 = $5} /^ *\(20,0\)/ {z = $5} END {printf "%.3f", z - z0}'; }
  sum_fe=0 sum_none=0
  for seed in 1 2 4; do
    "$bin/bct" run fe.ini --in-process --run-id fe$seed --set run.seed=$seed > out.txt 2>&1 || fail "neohookean run: $(tail -2 out.txt)"
    "$bin/bct" run none.ini --in-process --run-id none$seed --set run.seed=$seed > out.txt 2>&1 || fail "no-stress run"
    a=$(dz fe$seed.h5) b=$(dz none$seed.h5)
    echo "seed $seed: centroid dz at step 20: gravity $a mm, no stress $b mm"
    expect "seed $seed: the centroid moves up under gravity ($a mm)" test "$(echo "$a > 0" | bc)" = 1
    sum_fe=$(echo "$sum_fe + $a" | bc) sum_none=$(echo "$sum_none + $b" | bc)
  done
  diff=$(echo "($sum_fe - $sum_none) / 3" | bc -l)
  expect "the upward shift exceeds the no-stress drift by > 0.3 mm on average ($diff mm)" test "$(echo "$diff > 0.3" | bc)" = 1
  ;;
outcome)
  # The healed-breast outcome of a mechanics plugin, every other step, from
  # the plugin over the bus to the logger's record (and in one process, and
  # through a replay), then bct info and bct plot.
  sed '/plugin = test-mech/a outcome = yes\nevery = 2' base.ini | sed 's/^max_steps = 40/max_steps = 6/' > oc.ini
  outcome_of() { h5dump -A 0 -g /outcome "$1" | tail -n +2 | md5sum; }
  "$bin/bct" run oc.ini --run-id bus > out.txt 2>&1 || fail "bus run: $(tail -3 out.txt)"
  expect "outcome steps 0, 2, 4, 6" sh -c "h5dump -d /outcome/step bus.h5 | grep -q '0, 2, 4, 6'"
  expect "BRA of step 6 recorded (12.5 mm)" sh -c "h5dump -d /outcome/bra_mm bus.h5 | grep -q '11, 11.5, 12, 12.5'"
  "$bin/bct" info bus.h5 > info.txt 2>&1 || fail "bct info: $(tail -3 info.txt)"
  expect "bct info shows the last outcome" grep -q "healed breast (mechanics step 6, day 3)" info.txt
  expect "bct info: BRA 12.5 mm" grep -q "BRA 12.5 mm, pBRA 13.5, pLBC 14.5, pUNR 15.5" info.txt
  "$bin/bct" plot bus.h5 --out fig --what outcome > out.txt 2>&1 || fail "bct plot: $(tail -3 out.txt)"
  expect "bct plot: a PLY of the 3 skin nodes" grep -q "element vertex 3" fig/skin_healed.ply
  expect "bct plot: skin_distance.png" test -s fig/skin_distance.png
  "$bin/bct" run oc.ini --run-id solo --in-process > out.txt 2>&1 || fail "in-process run: $(tail -3 out.txt)"
  expect "the in-process record has the same outcome" test "$(outcome_of bus.h5)" = "$(outcome_of solo.h5)"
  "$bin/bct" replay bus.h5 --run-id played > out.txt 2>&1 || fail "replay: $(tail -3 out.txt)"
  expect "a replay records the recorded outcome" test "$(outcome_of bus.h5)" = "$(outcome_of played.h5)"
  # Mechanics SIGKILLed and restarted from its checkpoint (which keeps the
  # outcome of its last output): the record's outcome is the uninterrupted one's.
  opts="--set run.max_steps=20 --set run.checkpoint_every=4 --set healing.sleep_ms=60 --set healing.shrink=3"
  "$bin/bct" run oc.ini --run-id ref $opts > out.txt 2>&1 || fail "reference run: $(tail -3 out.txt)"
  "$bin/bct" run oc.ini --run-id kill $opts --set run.restart=yes > out-kill.txt 2>&1 &
  lpid=$!
  wait_for_file kill.ckpt/mechanics-000004.h5
  sleep 0.3
  kill -9 "$(pgrep -f "run-id kill --role mechanics")"
  wait $lpid; rc=$?
  expect "mechanics killed, the run completes (rc=$rc): $(tail -3 out-kill.txt | tr '\n' ' ')" test $rc = 0
  expect "mechanics was restarted" grep -q "restarting it" out-kill.txt
  expect "the outcome after a restart is the uninterrupted one" test "$(outcome_of ref.h5)" = "$(outcome_of kill.h5)"
  no_orphans
  ;;
*)
  echo "unknown case $case_" >&2; exit 2 ;;
esac
if [ $fails = 0 ]; then echo "e2e $case_: passed"; else echo "e2e $case_: $fails failed"; cat out.txt >&2; fi
exit $((fails > 0))

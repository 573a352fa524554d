#!/usr/bin/env bash
# monitor.sh BINDIR WORKDIR - what bct monitor shows over a whole run, frame
# by frame (run inside tests/framework/netns-run: the monitor listens from
# before step 0, the run uses this namespace with --host-network):
#  - every frame fits 80 columns (the table was 119 wide);
#  - the step shown is the cavity's own step: its volume is the record's
#    volume of that step (it showed step n-1's volume under step n);
#  - "% of initial" is against the record's step-0 volume;
#  - while the first gravity solve runs: "waiting for mechanics (gravity
#    solve)", never a 0.0 mm^3 cavity;
#  - after the normal end, the processes that stopped are "ended", none is
#    SILENT, and the run "ended".
set -uo pipefail
bin=$1 work=$2
rm -rf "$work" && mkdir -p "$work" && cd "$work" || exit 1
fails=0
fail() { echo "FAIL [monitor]: $*" >&2; fails=$((fails + 1)); }
cat > base.ini <<'INI'
[run]
name = mon
max_steps = 5
heartbeat_timeout_s = 3
output = .
[domain]
nx = 12
ny = 12
nz = 12
wound_radius_mm = 2
[mechanics]
plugin = test-mech
sleep_ms = 1500
[tgf]
plugin = test-tgf
[healing]
plugin = test-heal
INI
id=mon-$$
"$bin/bct-monitor" --run-id "$id" > frames.txt 2> monitor.err &
mpid=$!
sleep 0.5
"$bin/bct" run base.ini --host-network --run-id "$id" --force > run.txt 2>&1
rc=$?
[ $rc = 0 ] || fail "bct run exited $rc: $(tail -3 run.txt)"
sleep 4.5 # the processes have been silent for more than 3 s
kill -INT $mpid
wait $mpid
record=mon-$id.h5
[ -s "$record" ] || record=$(ls ./*.h5 | head -1)
# The record's volumes by step, one per line: "step volume".
values() { # values DATASET: one number a line (h5dump -o writes the data alone)
  h5dump -y -w 0 -o "$2" -d "$1" "$record" > /dev/null 2>&1 || fail "h5dump -d $1 $record"
  tr ',' '\n' < "$2" | tr -d ' ' | sed '/^$/d'
}
paste <(values /series/step step.txt) <(values /series/volume_mm3 vol.txt) > volumes.txt
[ "$(wc -l < volumes.txt)" -ge 5 ] || fail "the record has $(wc -l < volumes.txt) steps: $(cat volumes.txt)"
nframes=$(grep -c '^bct monitor' frames.txt)
[ "$nframes" -ge 10 ] || fail "only $nframes frames"

wide=$(awk 'length > 80 { n++ } END { print n + 0 }' frames.txt)
[ "$wide" = 0 ] || fail "$wide lines wider than 80 columns, e.g.: $(awk 'length > 80' frames.txt | head -1)"

# Each "step S   t = T days   cavity V mm^3 (P% of initial)" against the record.
awk 'NR == FNR { vol[$1] = $2; if ($1 == 0) v0 = $2; next }
     /^step [0-9]+ +t = .* cavity [0-9.]+ mm\^3/ {
       s = $2; v = $0; sub(/.*cavity /, "", v); sub(/ mm.*/, "", v)
       n++
       if (!(s in vol)) { print "step " s " is not in the record: " $0; bad++; next }
       if (v - vol[s] > 0.051 || vol[s] - v > 0.051) { print "step " s " shows " v " mm^3, the record has " vol[s]; bad++ }
       if (match($0, /\(([0-9.]+)% of initial\)/)) {
         p = substr($0, RSTART + 1, RLENGTH - 14) + 0
         want = 100 * vol[s] / v0
         if (p - want > 0.051 || want - p > 0.051) { print "step " s ": " p "% of initial, want " want "%"; bad++ }
       } else { print "no % of initial: " $0; bad++ }
     }
     END { if (n < 5) { print "only " n " cavity lines"; bad++ } exit bad > 0 }' volumes.txt frames.txt > steps.txt ||
  fail "frames disagree with the record: $(head -5 steps.txt | tr '\n' ';')"

grep -q "waiting for mechanics (gravity solve)" frames.txt ||
  fail "no frame says it waits for the gravity solve: $(grep -m3 '^step 0' frames.txt | tr '\n' ';')"
! grep -q "cavity 0.0 mm^3" frames.txt || fail "a frame shows a 0.0 mm^3 cavity"

last=$(awk '/^bct monitor/ { f = "" } { f = f $0 "\n" } END { printf "%s", f }' frames.txt)
grep -q "^run ended: max_steps" <<< "$last" || fail "the last frame does not say the run ended: $last"
! grep -q SILENT <<< "$last" || fail "the last frame flags processes SILENT after a normal end: $last"
[ "$(grep -cE '^(mechanics|healing|tgf|logger|scheduler) .* ended ' <<< "$last")" = 5 ] ||
  fail "the last frame does not show the five processes ended: $last"

echo "monitor: $fails failure(s), $nframes frames"
exit $((fails > 0))

#!/bin/sh
# levelset_swap.sh - plugin levelset swapped in by one line: (0) the plugin
# line of examples/ca-nostress.ini changed, and nothing else, runs the level
# set on the bus (in its own network namespace, set up by bct run); (1) the chapter-4
# half-space example run in process with --set healing.plugin=levelset runs
# to closure (exit 0) and records cavities; (2) a ca-hcp record replayed with
# --swap healing=levelset (bct replay: the recorded mechanics republished on
# the bus, inside the private network namespace bct sets up itself)
# completes, closes, and its record names levelset; (3) the same recorded
# mechanics + TGF stream replayed into ca-hcp (--swap healing=ca-hcp) and
# into levelset, and `bct compare` of the two: its table and summary print,
# both close, the three PNGs are written, and A against A differs by 0.
#   levelset_swap.sh BINDIR EXAMPLES_DIR WORKDIR   (BCT_PLUGIN_PATH set by ctest)
# WORKDIR is made afresh and kept for a look after a failure.
bin=$1 ex=$2 dir=$3
rm -rf "$dir" && mkdir -p "$dir" && cd "$dir" || exit 2
fails=0
expect() { # message, command...
  msg=$1; shift
  if "$@"; then echo "ok: $msg"; else echo "FAIL: $msg"; fails=$((fails + 1)); fi
}

timeout -s INT 60 "$bin/bct" run "$ex/ca-halfspace.ini" --in-process --set healing.plugin=levelset \
  --run-id ls --output "$dir" > run.txt 2>&1
rc=$?
expect "in-process run with healing.plugin=levelset exits 0 (rc=$rc)" test $rc = 0
expect "it runs to closure: $(grep 'run ended' run.txt)" grep -q "run ended: cavity closed" run.txt
# one line: examples/ca-nostress.ini holds both models' keys ([healing.ca-hcp],
# [healing.levelset]); its plugin line changed, and nothing else, runs the level set on the bus
sed 's/^plugin = ca-hcp$/plugin = levelset/' "$ex/ca-nostress.ini" > ls-nostress.ini
expect "ls-nostress.ini differs from ca-nostress.ini in one line" \
  test "$(diff "$ex/ca-nostress.ini" ls-nostress.ini | grep -c '^>')" = 1
timeout -s INT 90 "$bin/bct" run ls-nostress.ini --run-id lsbus --output "$dir" > bus.txt 2>&1
rc=$?
expect "the one-line swap runs on the bus (rc=$rc): $(grep 'run ended' bus.txt)" \
  sh -c "test $rc = 0 && grep -q 'run ended: cavity closed' bus.txt"
nrec() { h5dump -H -d /cavity/counts "$1" 2>/dev/null | sed -n 's/.*SIMPLE { ( \([0-9]*\) ).*/\1/p' | head -1; }
n=$(nrec ls.h5)
expect "its record has a cavity per step ($n entries)" test "${n:-0}" -gt 10
expect "its record names plugin levelset" sh -c "h5dump -a /plugin_healing ls.h5 | grep -q '\"levelset\"'"

printf '[run]\nname = rp\nmax_steps = 60\nseed = 4\n[domain]\nnx = 30\nny = 30\nnz = 30\nwound_radius_mm = 8\n[mechanics]\nplugin = prescribed\npattern = halfspace\n[tgf]\nplugin = tgf-implicit\n[healing]\nplugin = ca-hcp\n' > rp.ini
timeout -s INT 60 "$bin/bct" run rp.ini --in-process --run-id orig > orig.txt 2>&1
rc=$?
expect "ca-hcp record made (rc=$rc)" test $rc = 0
timeout -s INT 90 "$bin/bct" replay orig.h5 --swap healing=levelset --run-id swapped > replay.txt 2>&1
rc=$?
expect "bct replay --swap healing=levelset exits 0 (rc=$rc): $(tail -2 replay.txt | tr '\n' ' ')" test $rc = 0
expect "the replay closes: $(grep 'run ended' replay.txt)" grep -q "run ended: cavity closed" replay.txt
expect "the replay's record names plugin levelset" sh -c "h5dump -a /plugin_healing swapped.h5 | grep -q '\"levelset\"'"
expect "the replay did not re-solve mechanics" sh -c "h5dump -a /plugin_mechanics swapped.h5 | grep -q recorded-mechanics"
expect "the replayed cavities differ from ca-hcp's" sh -c \
  "test \"\$(h5dump -A 0 -d /series/volume_mm3 orig.h5 | md5sum)\" != \"\$(h5dump -A 0 -d /series/volume_mm3 swapped.h5 | md5sum)\""

# (3) one recorded stream, two healing models, one comparison
timeout -s INT 90 "$bin/bct" replay orig.h5 --swap healing=ca-hcp --run-id ca > replay_ca.txt 2>&1
rc=$?
expect "bct replay --swap healing=ca-hcp exits 0 (rc=$rc)" test $rc = 0
expect "the ca-hcp replay closes" grep -q "run ended: cavity closed" replay_ca.txt
expect "the replays did not re-solve TGF" sh -c "h5dump -a /plugin_tgf ca.h5 | grep -q recorded-tgf && h5dump -a /plugin_tgf swapped.h5 | grep -q recorded-tgf"
"$bin/bct" compare ca.h5 swapped.h5 --out cmp --json cmp.json > compare.txt 2>&1
rc=$?
expect "bct compare ca.h5 swapped.h5 exits 0 (rc=$rc)" test $rc = 0
expect "it names both models" sh -c "grep -q ca-hcp compare.txt && grep -q levelset compare.txt"
expect "it prints the summary: $(grep 'max |dV|' compare.txt)" grep -q "max |dV|" compare.txt
expect "both close: $(grep 'closure day' compare.txt | tail -1)" sh -c "grep 'closure day' compare.txt | tail -1 | grep -q 'B - A ='"
for f in compare_volume compare_diameters compare_centroid; do
  expect "$f.png written" sh -c "test -s cmp/$f.png && head -c 8 cmp/$f.png | od -c | grep -q 'P   N   G'"
done
"$bin/bct" compare ca.h5 ca.h5 --json self.json > self.txt 2>&1
expect "a record against itself: max |dV| 0 ($(grep 'max |dV|' self.txt))" sh -c "grep 'max |dV|' self.txt | grep -Eq ' 0 cm\^3'"

echo "levelset swap: $fails failure(s)"
[ $fails = 0 ] || echo "work files in $dir"
exit $((fails > 0))

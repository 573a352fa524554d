#!/usr/bin/env bash
# cli.sh BINDIR WORKDIR - `bct surface compare` as a user runs it: a binary
# PLY scan (1 mm noise, 12 deg / 25 mm off) against an XYZ model: exit 0,
# the transform (12 deg; translation 12 -8 20 mm), the residual and the RMS
# distance ~1 mm (the noise), the figure and the coloured PLY; and the refusals: an unreadable scan (exit 2, naming the
# file and line), a scan too far away without a start (exit 1), an unknown
# option (exit 2); synth and diagnose: --help, and bad input (exit 2).
set -uo pipefail
bin=$1 work=$2 cfg=$(cd "$(dirname "$0")" && pwd)/small.ini
rm -rf "$work" && mkdir -p "$work" && cd "$work"
fails=0
fail() { echo "FAIL: $*" >&2; fails=$((fails + 1)); }
"$bin/test_surface" --write . || { echo "cannot write the test files"; exit 1; }

"$bin/bct" surface compare model.xyz scan.ply --out fig > out.txt 2> err.txt
rc=$?
cat out.txt
[ $rc = 0 ] || fail "compare exited $rc: $(cat err.txt)"
grep -Eq 'rotation 1[12]\.[0-9]+ deg' out.txt || fail "no 12 degree rotation reported"
grep -Eq 'translation \(1[12]\.[0-9]+, -[78]\.[0-9]+, (19|20)\.[0-9]+\) mm' out.txt || fail "translation not ~(12, -8, 20) mm"
res=$(sed -n 's/.*residual \([0-9.]*\) mm.*/\1/p' out.txt)
[ -n "$res" ] && [ "$(echo "$res > 0.7 && $res < 1.1" | bc)" = 1 ] || fail "residual '$res' mm, expected 0.7-1.1 mm (1 mm noise; the pairs kept lie within 2 scales)"
rms=$(sed -n 's/.*RMS \([0-9.]*\) mm, max.*/\1/p' out.txt)
[ -n "$rms" ] && [ "$(echo "$rms > 0.9 && $rms < 1.1" | bc)" = 1 ] || fail "RMS distance '$rms' mm, expected ~1 mm"
[ -s fig/surface_distance.png ] || fail "no figure"
head -c 8 fig/surface_distance.png | od -c | grep -q 'P   N   G' || fail "the figure is not a PNG"
grep -q 'property float signed_distance_mm' fig/scan_registered.ply || fail "the PLY lacks the distance"
[ "$(sed -n 's/element vertex //p' fig/scan_registered.ply)" = 30000 ] || fail "the PLY does not hold the 30000 points"

"$bin/bct" surface compare model.xyz scan.ply --out fig > /dev/null 2> err.txt
[ $? != 0 ] && grep -q 'exists' err.txt || fail "an existing figure was overwritten without --force"

printf '1 2 3\n4 5\n' > short.xyz
"$bin/bct" surface compare model.xyz short.xyz > /dev/null 2> err.txt
rc=$?
[ $rc = 2 ] || fail "an unreadable scan exited $rc, expected 2"
grep -q 'short.xyz:2: expected x y z (mm), column 3' err.txt || fail "the bad line is not named: $(cat err.txt)"

"$bin/bct" surface compare model.xyz far.xyz --init none --out far > /dev/null 2> err.txt
rc=$?
[ $rc = 1 ] || fail "a scan 500 mm away exited $rc, expected 1"
grep -q 'too far apart to register' err.txt || fail "too far apart not said: $(cat err.txt)"

"$bin/bct" surface compare model.xyz scan.ply --bogus > /dev/null 2> err.txt
[ $? = 2 ] && grep -q 'bogus' err.txt || fail "an unknown option is not refused by name: $(cat err.txt)"

# synth and diagnose: help, and bad input refused with exit 2 before any FE run.
"$bin/bct" surface diagnose --help > help.txt 2>&1
[ $? = 0 ] && grep -q 'held-out' help.txt || fail "diagnose --help"
"$bin/bct" surface synth --help > help.txt 2>&1
[ $? = 0 ] && grep -q 'hidden cause' help.txt || fail "synth --help"
"$bin/bct" surface diagnose short.xyz --config "$cfg" > /dev/null 2> err.txt
[ $? = 2 ] && grep -q 'short.xyz:2' err.txt || fail "diagnose: a bad scan is not refused with 2: $(cat err.txt)"
"$bin/bct" surface diagnose scan.ply --config nosuch.ini > /dev/null 2> err.txt
[ $? = 2 ] && grep -q 'nosuch.ini' err.txt || fail "diagnose: a missing config is not refused with 2: $(cat err.txt)"
"$bin/bct" surface diagnose scan.ply --config "$cfg" --candidates stiffness,bogus > /dev/null 2> err.txt
[ $? = 2 ] && grep -q 'bogus' err.txt || fail "diagnose: an unknown candidate is not refused: $(cat err.txt)"
"$bin/bct" surface synth s.ply --config "$cfg" --cause bogus > /dev/null 2> err.txt
[ $? = 2 ] && grep -q 'bogus' err.txt || fail "synth: an unknown cause is not refused: $(cat err.txt)"
exit $((fails > 0))

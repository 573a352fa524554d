#!/usr/bin/env bash
# cli.sh CASE BINDIR WORKDIR VERSION COMMIT DIAGNOSE_INI - the command line
# of every bct command (issue 17), one case a finding:
#   options  --opt=value and short options accepted, repeated --set kept
#   unknown  an unknown option named as such, exit code 2 and the usage
#   version  --version: CMake's project version and the build's commit
#   record   the record's bct_version and bct_commit, printed by bct info
#   help     bct --help lists every command; bct help CMD and CMD -h print
#            CMD's own usage (bct check -h printed run's)
#   format   bct plot / bct compare --format pdf|svg
# Runs everything in-process (no LCM). Every case failed before issue 17:
# options were parsed by hand ("--bogus needs a value"), no --version, ...
set -uo pipefail
case_=$1 bin=$2 work=$3 version=$4 commit=$5 diag_ini=$6
rm -rf "$work" && mkdir -p "$work" && cd "$work" || exit 1
fails=0
fail() { echo "FAIL: $*" >&2; fails=$((fails + 1)); }
# run_bct ARGS...: runs bct, its exit code in rc, stdout in out.txt, stderr in err.txt
run_bct() { timeout 300 "$bin/bct" "$@" > out.txt 2> err.txt; rc=$?; }
# expect_rc WANT WHAT: fails unless the last run_bct exited with WANT
expect_rc() { [ "$rc" = "$1" ] || fail "$2: exit code $rc, want $1 ($(tail -q -n 3 out.txt err.txt | tr '\n' ' '))"; }
# expect_in FILE TEXT WHAT: fails unless FILE contains TEXT
expect_in() { grep -qF -- "$2" "$1" || fail "$3: $1 lacks '$2': $(head -c 600 "$1")"; }

# Two small records, a and b, made in-process (no --opt=value here: the
# options case checks those).
records() {
  run_bct run cli.ini --in-process --run-id a --output out --set run.seed=3
  run_bct run cli.ini --in-process --run-id b --output out
  [ -f out/a.h5 ] && [ -f out/b.h5 ] || { echo "cannot make the records: $(cat err.txt)" >&2; exit 1; }
}

printf '[run]\nname = cli\nmax_steps = 6\n[domain]\nnx = 16\nny = 16\nnz = 16\nwound_radius_mm = 5\n[mechanics]\nplugin = prescribed\npattern = halfspace\n[healing]\nplugin = ca-hcp\n' > cli.ini
printf 'day,volume_cm3\n0,60\n' > one.csv

case_options() { # each option leaves a trace that only the option makes
  run_bct run cli.ini --in-process --run-id=a --output=out --set=run.max_steps=4 -s run.seed=3
  expect_rc 0 "bct run --run-id=a --output=out --set=... -s ..."
  [ -f out/a.h5 ] || fail "bct run --run-id=a --output=out: no out/a.h5"
  run_bct info out/a.h5
  expect_in out.txt "steps      : 5 (step 0 to 4)" "bct run --set=run.max_steps=4"
  expect_in out.txt "seed       : 3" "bct run -s run.seed=3"
  run_bct run cli.ini --in-process --run-id b -o out
  expect_rc 0 "bct run --run-id b -o out"
  [ -f out/b.h5 ] || fail "bct run -o out: no out/b.h5"
  run_bct check cli.ini --set run.seed=2 --set=run.max_stepz=1
  expect_rc 2 "bct check, the second of two --set naming an unknown key"
  expect_in err.txt "[run] max_stepz (from --set): unknown key" "bct check --set a --set=b keeps both"
  run_bct replay out/a.h5 --swap=healing=ca-hcp --speed=0 --in-process --run-id=r --output=out
  expect_rc 0 "bct replay --swap=... --speed=0 --run-id=r --output=out"
  [ -f out/r.h5 ] || fail "bct replay --run-id=r --output=out: no out/r.h5"
  run_bct plot out/a.h5 --out=fig --what=series --steps=0
  expect_rc 0 "bct plot --out=fig --what=series --steps=0"
  [ -f fig/volume.png ] || fail "bct plot --out=fig: no fig/volume.png (PNG stays the default)"
  run_bct plot out/a.h5 -o fig --what series -f
  expect_rc 0 "bct plot -o fig -f over the existing figures"
  run_bct compare out/a.h5 out/b.h5 --every=2 -o cmp
  expect_rc 0 "bct compare --every=2 -o cmp"
  [ -f cmp/compare_volume.png ] || fail "bct compare -o cmp: no cmp/compare_volume.png"
  run_bct monitor --record=out/a.h5 --once
  expect_rc 0 "bct monitor --record=out/a.h5 --once"
  expect_in out.txt "run a (record out/a.h5)" "bct monitor --record=out/a.h5"
  run_bct synth --config="$diag_ini" --effect=lag --days=0,7 --lattice=10 -o s.csv
  expect_rc 0 "bct synth --config=... --effect=lag --days=0,7 --lattice=10 -o s.csv"
  [ -f s.csv ] || fail "bct synth -o s.csv: no s.csv"
  for tool in fit diagnose; do
    run_bct $tool --config="$diag_ini" --data=one.csv --seeds=1
    expect_rc 1 "bct $tool --data=one.csv (one visit: refused after reading it)"
    expect_in err.txt "bct-$tool: one.csv: 1 visit" "bct $tool --config=... --data=one.csv"
    run_bct $tool -c "$diag_ini" -d one.csv -s healing.p_edg=0.2 --seeds 1
    expect_in err.txt "bct-$tool: one.csv: 1 visit" "bct $tool -c ... -d one.csv -s ..."
  done
}

case_unknown() { # named as such, exit code 2, the usage; even last, where it "needed a value"
  records
  for tool in run replay check monitor plot info compare fit diagnose synth surface; do
    run_bct $tool --bogus
    expect_rc 2 "bct $tool --bogus"
    expect_in err.txt "unknown option --bogus" "bct $tool --bogus"
    expect_in err.txt "usage" "bct $tool --bogus"
    if grep -q "needs a value" err.txt; then fail "bct $tool --bogus: 'needs a value': $(cat err.txt)"; fi
  done
  for proc in bct-component bct-scheduler bct-logger; do
    timeout 60 "$bin/$proc" --config cli.ini --run-id x --bogus=1 > out.txt 2> err.txt; rc=$?
    expect_rc 2 "$proc --bogus=1"
    expect_in err.txt "$proc: unknown option --bogus" "$proc --bogus=1"
  done
  run_bct --bogus
  expect_rc 2 "bct --bogus"
  expect_in err.txt "bct: unknown option --bogus" "bct --bogus"
  run_bct plot out/a.h5 --out fig --format tiff
  expect_rc 2 "bct plot --format tiff"
  expect_in err.txt "--format tiff: png, pdf or svg" "bct plot --format tiff"
  run_bct compare out/a.h5 out/b.h5 third.h5
  expect_rc 2 "bct compare A B third.h5"
  expect_in err.txt "unexpected argument 'third.h5'" "bct compare A B third.h5"

}

case_version() { # the version of CMake's project() and the commit of the build
  run_bct --version
  expect_rc 0 "bct --version"
  expect_in out.txt "bct $version (commit $commit)" "bct --version"
  for tool in run replay check monitor plot info compare fit diagnose synth surface; do
    run_bct $tool --version
    expect_rc 0 "bct $tool --version"
    expect_in out.txt "$version (commit $commit)" "bct $tool --version"
  done
  for proc in bct-component bct-scheduler bct-logger; do
    "$bin/$proc" --version > out.txt 2> err.txt; rc=$?
    expect_rc 0 "$proc --version"
    expect_in out.txt "$proc $version (commit $commit)" "$proc --version"
  done
}

case_record() { # the record says which build wrote it
  records
  h5dump -a /bct_version -a /bct_commit out/a.h5 > attrs.txt 2>&1 || fail "h5dump of the root attributes: $(cat attrs.txt)"
  expect_in attrs.txt "\"$version\"" "the record's bct_version attribute"
  expect_in attrs.txt "\"$commit\"" "the record's bct_commit attribute"
  run_bct info out/a.h5
  expect_in out.txt "written by : bct $version (commit $commit)" "bct info prints the writer"

}

case_help() { # every command listed; each command's own usage from help CMD and -h
  run_bct --help
  expect_rc 0 "bct --help"
  for cmd in run replay check monitor info plot compare synth fit diagnose surface help; do
    grep -qE "^  $cmd( |$)" out.txt || fail "bct --help does not list $cmd: $(cat out.txt)"
  done
  for pair in "run:usage: bct run CONFIG" "replay:usage: bct replay RECORD" "check:usage: bct check CONFIG" \
              "monitor:usage: bct monitor" "plot:usage: bct-plot RECORD" "info:usage: bct-info" \
              "compare:usage: bct-compare A.h5 B.h5" "fit:usage: bct fit" "diagnose:usage: bct diagnose" \
              "synth:usage: bct synth" "surface:usage: bct surface compare MODEL SCAN"; do
    cmd=${pair%%:*} want=${pair#*:}
    run_bct help $cmd
    expect_rc 0 "bct help $cmd"
    expect_in out.txt "$want" "bct help $cmd"
    run_bct $cmd -h
    expect_rc 0 "bct $cmd -h"
    expect_in out.txt "$want" "bct $cmd -h"
    expect_in out.txt "example" "bct $cmd -h"
  done
  run_bct check -h
  if grep -qF "usage: bct run" out.txt; then fail "bct check -h prints run's usage: $(head -3 out.txt)"; fi

}

case_format() { # vector files named for their format
  records
  run_bct plot out/a.h5 --out pdf --format pdf --steps 0
  expect_rc 0 "bct plot --format pdf"
  for f in volume diameters centroid sections_step0000 strain_energy_step0000; do
    [ "$(head -c 4 pdf/$f.pdf 2>/dev/null)" = "%PDF" ] || fail "bct plot --format pdf: pdf/$f.pdf is not a PDF"
  done
  ls pdf/*.png > /dev/null 2>&1 && fail "bct plot --format pdf wrote PNG files: $(ls pdf)"
  run_bct plot out/a.h5 --out=svg --format=svg --what=series,sections --steps=0
  expect_rc 0 "bct plot --format=svg"
  run_bct compare out/a.h5 out/b.h5 --out svg --format svg
  expect_rc 0 "bct compare --format svg"
  for f in volume diameters centroid sections_step0000 compare_volume compare_diameters compare_centroid; do
    svg=svg/$f.svg
    if command -v xmllint > /dev/null; then
      [ "$(xmllint --xpath 'name(/*)' "$svg" 2>&1)" = "svg" ] || fail "$svg: not XML with an <svg> root"
    else
      head -c 300 "$svg" 2>/dev/null | tr '\n' ' ' | grep -q '^<?xml .*<svg ' || fail "$svg: no XML header and <svg>"
    fi
  done
}

case $case_ in
options | unknown | version | record | help | format) case_$case_ ;;
*) echo "unknown case $case_" >&2; exit 2 ;;
esac
[ $fails = 0 ] && echo "cli $case_: all checks passed"
exit $((fails > 0))

#!/usr/bin/env bash
# cohort.sh BINDIR CONFIG WORKDIR [serial|mpi] - bct diagnose --cohort (issue
# 16): three synthetic patients (nothing hidden, a lag, a seroma in HDF5;
# bct synth, 30^3) and one bad series diagnosed serially and, with `mpi`, on
# 2 MPI ranks (--ranks 2: bct-mpi-local, a private network namespace with
# loopback only).
# Asserts each patient's verdict, the bad file named on stderr and in
# cohort.json with the others' results written (exit code 3), and every
# output byte-identical between the serial and the 2-rank run (timing.tsv
# excepted: it holds the wall times). Test-sized search: 20^3, 2 seeds.
set -uo pipefail
bin=$1 config=$2 work=$3 mode=${4:-mpi}
rm -rf "$work" && mkdir -p "$work/coh" && cd "$work" || exit 1
fails=0
fail() { echo "FAIL: $*" >&2; fails=$((fails + 1)); }
for e in none:csv lag:csv seroma:h5; do # a cohort may mix CSV and HDF5
  "$bin/bct" synth --config "$config" --effect ${e%:*} --days 0,7,14,28,42,56 --noise volume=0.03 \
    --noise diam=0.5 --noise centroid=0.3 --seed 11 --lattice 30 --out coh/p_${e%:*}.${e#*:} > /dev/null ||
    fail "bct synth --effect $e"
done
printf 'day,volume_cm3\n0,60\n7,nan\n14,30\n' > coh/bad.csv
echo "not a series: ignored" > coh/notes.txt
args=(--config "$config" --cohort coh --out out --lattice 20 --seeds 2 --grid 5 --refine 4
      --validate-seeds 4 --only lag,seroma)
bad_msg='bct-diagnose: coh/bad.csv:3: volume_cm3 = `nan` is not a finite number'

# run NAME [ARGS...]: the cohort into NAME/out (same relative paths in both runs)
run() {
  local name=$1; shift
  mkdir -p "$name" && ln -s ../coh "$name/coh"
  (cd "$name" && timeout 300 "$bin/bct" diagnose "${args[@]}" "$@" > stdout.txt 2> stderr.txt)
  local rc=$?
  [ $rc = 3 ] || fail "$name: exit code $rc, want 3 (one bad series): $(tail -n 5 "$name/stderr.txt")"
  grep -qF -- "$bad_msg" "$name/stderr.txt" || fail "$name: stderr lacks '$bad_msg'"
}
verdict() { awk -F'\t' -v p="$2" '$1 == p { print $3 }' "$1/out/cohort.tsv"; }
check() {
  local name=$1
  for want in none:p_none lag:p_lag seroma:p_seroma ERROR:bad; do
    local v; v=$(verdict "$name" "${want#*:}")
    [ "$v" = "${want%%:*}" ] || fail "$name: ${want#*:} named '$v', want ${want%%:*}"
  done
  for p in p_none p_lag p_seroma; do
    for f in $p.json $p.png $p-extended.ini; do [ -s "$name/out/$f" ] || fail "$name: no $f"; done
    grep -q '"seconds" : null' "$name/out/$p.json" || fail "$name: $p.json has a run time (not a result)"
  done
  [ ! -e "$name/out/bad.json" ] && [ ! -e "$name/out/notes.json" ] || fail "$name: a result for bad.csv or notes.txt"
  grep -q '"failed" : 1' "$name/out/cohort.json" && grep -q '"diagnosed" : 3' "$name/out/cohort.json" ||
    fail "$name: cohort.json does not count 3 diagnosed, 1 failed"
  grep -qF 'coh/bad.csv:3: volume_cm3' "$name/out/cohort.json" || fail "$name: cohort.json lacks bad.csv's error"
}

run serial
check serial
grep -q 'on 1 rank(s)' serial/out/timing.tsv || fail "serial: timing.tsv does not say 1 rank"
if [ "$mode" = mpi ]; then
  run mpi2 --ranks 2
  check mpi2
  grep -q 'on 2 rank(s)' mpi2/out/timing.tsv || fail "mpi2: timing.tsv does not say 2 ranks"
  awk -F'\t' '$2 == 1' mpi2/out/timing.tsv | grep -q . || fail "mpi2: rank 1 diagnosed no patient"
  # bit-identical: every file but timing.tsv, byte for byte
  n=0
  for f in serial/out/*; do
    b=$(basename "$f")
    [ "$b" = timing.tsv ] && continue
    cmp -s "$f" "mpi2/out/$b" || fail "$b differs between the serial and the 2-rank run"
    n=$((n + 1))
  done
  [ "$(ls mpi2/out | wc -l)" = "$(ls serial/out | wc -l)" ] || fail "the 2-rank run wrote other files"
  echo "cohort: $n files byte-identical, serial and 2 ranks"
fi
cat serial/stdout.txt
[ $fails = 0 ] && echo "cohort: all checks passed"
exit $((fails > 0))

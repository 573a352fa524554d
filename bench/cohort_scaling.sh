#!/usr/bin/env bash
# bench/cohort_scaling.sh [BUILD] [PATIENTS] [-- DIAGNOSE-ARGS...] - the
# scaling of `bct diagnose --cohort` from 1 to 2 MPI ranks (issue 16), for
# plugins/io/fit/README.md. Makes PATIENTS (default 6) synthetic series with
# bct synth (effects none, lag, seroma, decay, contraction, us_bias in turn;
# seed 11 + patient; 30^3, low noise), diagnoses the cohort serially and
# with --ranks 2 (bct-mpi-local: a private network namespace, shared
# memory), prints the wall and CPU time of each, the speed-up, the load
# average (the machine is shared: say so with the figures), and checks that
# the two runs wrote the same bytes (printed, never fails on time).
# Default search: 30^3, 2 seeds, grid 5 + 5, 8 validation seeds, every cause
# (DIAGNOSE-ARGS after -- replace it; the tool's defaults: `--`).
set -uo pipefail
case " $* " in *" --help "*|*" -h "*) sed -n '2,12p' "$0"; exit 0;; esac
here=$(cd "$(dirname "$0")/.." && pwd)
build=$(cd "${1:-$here/build}" && pwd)
patients=${2:-6}
search=(--lattice 30 --seeds 2 --grid 5 --refine 5 --validate-seeds 8)
for ((i = 1; i <= $#; i++)); do
  if [ "${!i}" = -- ]; then search=("${@:i+1}"); break; fi
done
bin=$build/bin cfg=$here/examples/diagnose.ini
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
mkdir -p "$work/coh"
effects=(none lag seroma decay contraction us_bias)
for ((p = 0; p < patients; p++)); do
  e=${effects[p % ${#effects[@]}]}
  "$bin/bct" synth --config "$cfg" --effect "$e" --days 0,7,14,28,42,56 --noise volume=0.03 \
    --noise diam=0.5 --noise centroid=0.3 --seed $((11 + p)) --lattice 30 \
    --out "$(printf '%s/coh/p%02d_%s.csv' "$work" "$p" "$e")" > /dev/null || echo "synth $e failed"
done
echo "cohort: $patients patients, search: ${search[*]}"
echo "load average before: $(cut -d' ' -f1-3 /proc/loadavg) ($(nproc) cores)"
declare -A wall
for ranks in 1 2; do
  mkdir -p "$work/r$ranks" && ln -s ../coh "$work/r$ranks/coh"
  extra=()
  [ $ranks -gt 1 ] && extra=(--ranks $ranks)
  (cd "$work/r$ranks" && /usr/bin/time -o time.txt -f '%e %U %S' "$bin/bct" diagnose --config "$cfg" \
     --cohort coh --out out "${search[@]}" "${extra[@]}" > stdout.txt 2> stderr.txt)
  [ -s "$work/r$ranks/out/timing.tsv" ] || { echo "$ranks rank(s) failed:"; tail -n 5 "$work/r$ranks/stderr.txt"; exit 0; }
  read -r w u s < "$work/r$ranks/time.txt"
  wall[$ranks]=$w
  printf '%d rank(s): %6.1f s wall, %6.1f s CPU (user %.1f + sys %.1f), load average after %s\n' \
    $ranks "$w" "$(echo "$u + $s" | bc)" "$u" "$s" "$(cut -d' ' -f1-3 /proc/loadavg)"
  awk -F'\t' 'NR > 2 && !/^#/ { n[$2]++; t[$2] += $3 } END { for (r in n) printf "    rank %s: %d patients, %.1f s\n", r, n[r], t[r] }' \
    "$work/r$ranks/out/timing.tsv"
done
printf 'speed-up 1 -> 2 ranks: %.2f (wall %s s -> %s s)\n' "$(echo "${wall[1]} / ${wall[2]}" | bc -l)" "${wall[1]}" "${wall[2]}"
same=yes
for f in "$work/r1/out"/*; do
  b=$(basename "$f"); [ "$b" = timing.tsv ] && continue
  cmp -s "$f" "$work/r2/out/$b" || { same=no; echo "differs: $b"; }
done
echo "outputs byte-identical (timing.tsv excepted): $same"
awk -F'\t' 'NR > 1 { print "    " $1 ": " $3 }' "$work/r1/out/cohort.tsv"

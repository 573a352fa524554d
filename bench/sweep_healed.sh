#!/usr/bin/env bash
# bench/sweep_healed.sh [BINDIR] - which factors make the healed breast worse:
# cavity size (3 radii, as a fraction of the breast volume) x position
# (lower-inner, upper-outer quadrant of the right breast) x contraction on/off,
# each a default coupled run (examples/default.ini) in one process. Prints one
# table row per run: the outcome at the last mechanics step (bct info's
# "healed breast"), the closure day and the wall time. Never fails on numbers.
# About 12 x 40 s on 2 cores.
set -uo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
bin=${1:-$here/build/bin}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cd "$work"
breast_cm3=$(awk 'BEGIN { printf "%.0f", 2 / 3 * 3.14159265 * 100 * 90 * 95 / 1000 }') # phantom half-ellipsoid
last() { h5dump -A 0 -y -w 0 -d "/outcome/$1" "$2" 2>/dev/null |
         awk '/DATA \{/ { on = 1; next } on && /\}/ { on = 0 } on { gsub(/,/, " "); for (i = 1; i <= NF; i++) x = $i } END { print x }'; }
printf "%-11s %6s %7s %5s %9s %9s %10s %8s %8s %6s %6s\n" position "r mm" "cm^3" "%" contraction "dent mm" "deficit cm3" "BRA mm" "pBRA" "day" "wall s"
for pos in lower-inner upper-outer; do
  [ $pos = lower-inner ] && tz=-25 tx=25 || tz=25 tx=-25
  for r in 12 16 20; do
    for c in 0.1 0; do
      id=$pos-$r-$c
      t0=$(date +%s.%N)
      "$bin/bct" run "$here/examples/default.ini" --in-process --run-id "$id" --output . --set domain.wound_radius_mm=$r \
        --set mechanics.tumour_center_mm_x=$tx --set mechanics.tumour_center_mm_z=$tz --set mechanics.contraction=$c \
        > "$id.txt" 2>&1 || { echo "$id: run failed: $(tail -2 "$id.txt")"; continue; }
      t1=$(date +%s.%N)
      day=$(grep -o 'step [0-9]* ([0-9.]* days)' "$id.txt" | grep -o '([0-9.]*' | tr -d '(')
      v=$(awk -v r=$r 'BEGIN { printf "%.1f", 4 / 3 * 3.14159265 * r^3 / 1000 }')
      printf "%-11s %6s %7s %5.2f %9s %9.2f %10.2f %8.2f %8.4f %6s %6.0f\n" $pos $r $v "$(echo "100 * $v / $breast_cm3" | bc -l)" \
        $c "$(last dent_depth_mm "$id.h5")" "$(last volume_deficit_cm3 "$id.h5")" "$(last bra_mm "$id.h5")" \
        "$(last pbra "$id.h5")" "${day:--}" "$(echo "$t1 - $t0" | bc -l)"
    done
  done
done

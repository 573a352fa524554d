#!/usr/bin/env bash
# fig45.sh [OUT] - the pre-operative comparison of thesis fig. 4.5 on the
# shipped breast, one factor switched at a time (examples/breast/README.md).
# The truth: the standing shape with "patient" moduli (half the average ones)
# under standing gravity, scanned from the front (the breast and the torso
# skin around it, not the chest wall behind; hidden points dropped), rigidly misplaced (8 deg, 20 mm,
# GSL seed $SEED), with 1.5 mm noise. The models: the average moduli and/or
# the prone-coil shape (what the MRI shows) as the reference. Prints one row
# per case: RMS after ICP (noisy, noise-free scan), RMS without registration
# (the scan in the true frame), and ICP's error against the misplacement.
# Run from the repository root after the build; about 2 minutes.
# Environment: SEED (GSL seed of the scan, 1), FRONT_MM (the scan keeps y above it, 5),
# BCT (the bct binary, build/bin/bct), RERUN (set: solve again even if a record exists).
set -euo pipefail
case ${1:-} in -h|--help) sed -n '2,/^set -euo/p' "$0" | sed '$d; s/^# \{0,1\}//'; exit 0 ;; -*) echo "fig45.sh: unknown option $1 (--help)" >&2; exit 2 ;; esac
out=${1:-out/breast-fig45}
bct=${BCT:-build/bin/bct}
py=examples/breast/breast.py
seed=${SEED:-1}
front=${FRONT_MM:-5}
mkdir -p "$out"
$py labels --voxel-mm 5 --posture prone-coil --out "$out/prone_5mm.h5" --force > /dev/null
patient="--set mechanics.mu_fat_kPa=0.5 --set mechanics.mu_gland_kPa=0.75 --set mechanics.mu_skin_kPa=6"
run() { # run ID LABELS [--set ...]: one gravity solve (step 0) and its pre-op skin
    local id=$1 labels=$2; shift 2
    [ -s "$out/$id.h5" ] && [ -z "${RERUN:-}" ] && return
    echo "== $id: labels $labels $*" >&2
    $bct run examples/breast/breast.ini --in-process --force --output "$out" --run-id "$id" \
        --set run.max_steps=1 --set mechanics.labels_file="$labels" "$@" 2>&1 | grep -E "DOFs|run ended" >&2
}
run truth examples/breast/breast_5mm.h5 $patient
run thesis "$out/prone_5mm.h5"
run stiffness examples/breast/breast_5mm.h5
run reference "$out/prone_5mm.h5" $patient
$py scan "$out/truth.h5" --front-mm "$front" --seed "$seed" --noise-mm 1.5 --out "$out/scan.ply" --force >&2
$py scan "$out/truth.h5" --front-mm "$front" --seed "$seed" --noise-mm 0 --out "$out/scan_clean.ply" --force > /dev/null
$py scan "$out/truth.h5" --front-mm "$front" --rot-deg 0 --shift-mm 0 --noise-mm 0 --out "$out/scan_frame.ply" --force > /dev/null
cmp() { # cmp MODEL SCAN NAME [options]: prints the RMS distance in mm
    local m=$1 s=$2 n=$3; shift 3
    $bct surface compare "$out/$m.h5" "$out/$s.ply" --state preop --out "$out/$n" --force "$@" > "$out/$n.txt" 2> /dev/null
    sed -n 's/.*RMS \([0-9.]*\) mm, max |d| \([0-9.]*\) mm.*/\1 \2/p' "$out/$n.txt"
}
printf '%-10s %-26s %-26s %-26s %s\n' case "ICP, 1.5 mm noise: RMS max" "ICP, no noise: RMS max" "no ICP, true frame: RMS max" "ICP error (no noise)"
for m in thesis stiffness reference truth; do
    a=$(cmp $m scan $m-noisy); b=$(cmp $m scan_clean $m-clean); c=$(cmp $m scan_frame $m-frame --no-icp)
    e=$($py regerr "$out/scan_clean.json" "$out/$m-clean.txt" | sed 's/registration error: //')
    printf '%-10s %-26s %-26s %-26s %s\n' $m "$a mm" "$b mm" "$c mm" "$e"
done

#!/usr/bin/env bash
# breast.sh BINDIR WORKDIR SRCDIR - the shipped parametric breast
# (examples/breast): the generator is deterministic and the shipped 5 mm
# label file is exactly its output; the file's anthropometry is what
# examples/breast/README.md says (within tolerances that cover the 5 mm
# staircase); a 10 mm volume from the generator loads and converges under
# standing gravity in about 2 s, its front sagging down; the example config
# runs with `bct run --in-process` (one step: the gravity solve, 5 mm); the
# synthetic scan is reproducible from its GSL seed and ICP recovers its
# misplacement on the noise-free scan; bad input is refused.
set -uo pipefail
bin=$1 work=$2 src=$3
py=/usr/bin/python3
gen="$py $src/examples/breast/breast.py"
rm -rf "$work" && mkdir -p "$work"
fails=0
fail() { echo "FAIL: $*" >&2; fails=$((fails + 1)); }
$py -c 'import h5py, numpy' 2> /dev/null || { echo "python3-h5py and python3-numpy are needed"; exit 1; }
export OPENBLAS_NUM_THREADS=1

# determinism: twice the same bytes, and the shipped file is the generator's
$gen labels --voxel-mm 5 --out "$work/a.h5" > "$work/gen.txt" || fail "generator exited $?"
$gen labels --voxel-mm 5 --out "$work/b.h5" > /dev/null
cmp -s "$work/a.h5" "$work/b.h5" || fail "two runs of the generator differ"
cmp -s "$work/a.h5" "$src/examples/breast/breast_5mm.h5" || fail "the shipped breast_5mm.h5 is not the generator's output"
grep -q 'fat [0-9]*, gland [0-9]*, skin [0-9]*, muscle [0-9]* voxels' "$work/gen.txt" || fail "labels missing: $(cat "$work/gen.txt")"

# anthropometry (README table: 5 mm column, the tolerance covers one voxel or more)
check() { # check FILE KEY LO HI
    local v
    v=$($py -c "import json,sys; print(json.load(open(sys.argv[1]))[sys.argv[2]])" "$1" "$2")
    echo "$2 = $v (expected $3 to $4)"
    [ "$($py -c "print(int($3 <= $v <= $4))")" = 1 ] || fail "$2 = $v, expected $3 to $4"
}
$gen measure "$src/examples/breast/breast_5mm.h5" --json > "$work/m5.json" || fail "measure exited $?"
check "$work/m5.json" sternal_notch_nipple_mm 190 206
check "$work/m5.json" nipple_midline_mm 96 108
check "$work/m5.json" nipple_fold_skin_mm 65 92   # the staircase lengthens it: 73.3 mm at 1 mm voxels, 86.7 at 5
check "$work/m5.json" ptosis_nipple_below_fold_mm 0 15
check "$work/m5.json" lower_pole_below_fold_mm 10 30
check "$work/m5.json" base_width_mm 128 145
check "$work/m5.json" projection_mm 54 64
check "$work/m5.json" mound_volume_ml 385 435
$gen labels --voxel-mm 2 --out "$work/b2.h5" > /dev/null && $gen measure "$work/b2.h5" --json > "$work/m2.json"
check "$work/m2.json" sternal_notch_nipple_mm 194 202
check "$work/m2.json" nipple_fold_skin_mm 70 80
check "$work/m2.json" mound_volume_ml 395 425
# 4 mm: voxel centres on the top of the subcutaneous layer (y = 10 mm) once left an air
# gap under the mound, which then floated free of the chest
$gen labels --voxel-mm 4 --out "$work/b4.h5" > /dev/null && $gen measure "$work/b4.h5" --json > "$work/m4.json"
check "$work/m4.json" mound_volume_ml 370 430
check "$work/m4.json" gland_volume_ml 70 100
$gen labels --voxel-mm 5 --posture prone-coil --out "$work/prone.h5" > /dev/null && $gen measure "$work/prone.h5" --json > "$work/mp.json"
check "$work/mp.json" ptosis_nipple_below_fold_mm -70 -50
check "$work/mp.json" mound_volume_ml 385 435

# a coarse gravity solve: 10 mm, the skin modulus for a 10 mm layer (30 kPa x 2 / 10)
$gen labels --voxel-mm 10 --out "$work/b10.h5" > /dev/null
mkdir -p "$work/vtu"
(cd "$src" && "$bin/bct" run examples/breast/breast.ini --in-process --set run.max_steps=1 \
    --set mechanics.labels_file="$work/b10.h5" --set mechanics.mu_skin_kPa=6 \
    --set mechanics.output_dir="$work/vtu" --output "$work" --run-id coarse) > "$work/coarse.txt" 2>&1
rc=$?
[ $rc = 0 ] || fail "the 10 mm run exited $rc: $(tail -3 "$work/coarse.txt")"
$py - "$work/vtu/mesh_step0000.vtu" > "$work/sag.txt" << 'PY' || fail "the 10 mm front does not sag: $(cat "$work/sag.txt")"
import re, sys, numpy as np
s = open(sys.argv[1]).read()
get = lambda pat: np.array(re.search(pat, s, re.S).group(1).split(), float).reshape(-1, 3)
u = get(r'Name="displacement_mm"[^>]*>(.*?)</DataArray>')
x = get(r'<Points>.*?<DataArray[^>]*>(.*?)</DataArray>')
i = np.argmax(x[:, 1])
print(f"front node u = ({u[i,0]:.2f}, {u[i,1]:.2f}, {u[i,2]:.2f}) mm, largest |u| {np.linalg.norm(u, axis=1).max():.2f} mm")
sys.exit(0 if u[i, 2] < -1 and abs(u[i, 2]) > max(abs(u[i, 0]), abs(u[i, 1])) and np.linalg.norm(u, axis=1).max() < 40 else 1)
PY
cat "$work/sag.txt"

# the example config as README gives it, in one process (one step: the 5 mm gravity solve)
(cd "$src" && "$bin/bct" run examples/breast/breast.ini --in-process --set run.max_steps=1 \
    --output "$work" --run-id example) > "$work/example.txt" 2>&1
rc=$?
[ $rc = 0 ] || fail "bct run --in-process examples/breast/breast.ini exited $rc: $(tail -3 "$work/example.txt")"
grep -q 'mechanics: 30213 DOFs' "$work/example.txt" || fail "not the 5 mm mesh: $(grep DOFs "$work/example.txt")"
"$bin/bct" info "$work/example.h5" > "$work/info.txt" 2>&1 || fail "bct info exited $?"
grep -q 'nipple displacement' "$work/info.txt" || fail "no outcome in the record"

# the synthetic scan: reproducible from its seed; ICP recovers its misplacement
# (no occlusion: on a staircase skin without its risers ICP can settle one voxel off, README)
$gen scan "$work/coarse.h5" --seed 3 --noise-mm 0 --edge-mm 5 --occlude-mm 0 --out "$work/s1.ply" > /dev/null || fail "scan exited $?"
$gen scan "$work/coarse.h5" --seed 3 --noise-mm 0 --edge-mm 5 --occlude-mm 0 --out "$work/s2.ply" > /dev/null
$gen scan "$work/coarse.h5" --seed 4 --noise-mm 0 --edge-mm 5 --occlude-mm 0 --out "$work/s3.ply" > /dev/null
cmp -s "$work/s1.ply" "$work/s2.ply" || fail "the same seed gave two scans"
cmp -s "$work/s1.ply" "$work/s3.ply" && fail "seeds 3 and 4 gave the same scan"
# occlusion: a front camera does not see a point with another one 3 mm nearer on its line of sight
$gen scan "$work/coarse.h5" --seed 3 --noise-mm 0 --rot-deg 0 --shift-mm 0 --out "$work/occ.ply" > /dev/null
$py - "$work/occ.ply" "$work/s1.ply" << 'PY' || fail "occlusion: a hidden point was kept, or none was hidden"
import sys, numpy as np
lines = open(sys.argv[1]).read().splitlines()
a = np.loadtxt(lines[lines.index("end_header") + 1:])
n1 = int([l for l in open(sys.argv[2]) if l.startswith("element vertex")][0].split()[2])
d2 = ((a[:, None, [0, 2]] - a[None, :, [0, 2]]) ** 2).sum(-1)
hidden = ((d2 < 9) & (a[None, :, 1] > a[:, None, 1] + 3)).any(axis=1).sum()
print(f"occluded scan {len(a)} points of {n1}, hidden kept {hidden}")
sys.exit(0 if hidden == 0 and len(a) < n1 else 1)
PY
"$bin/bct" surface compare "$work/coarse.h5" "$work/s1.ply" --state preop --out "$work/cmp" > "$work/cmp.txt" 2> /dev/null ||
    fail "bct surface compare exited $?"
err=$($gen regerr "$work/s1.json" "$work/cmp.txt")
echo "$err"
echo "$err" | $py -c "import re,sys; a,b = map(float, re.findall(r'([0-9.]+) (?:deg|mm)', sys.stdin.read())); sys.exit(0 if a < 0.5 and b < 0.5 else 1)" ||
    fail "ICP did not recover the misplacement: $err"

# bad input
$gen measure "$work/missing.h5" > /dev/null 2> "$work/err.txt"
[ $? != 0 ] && grep -q 'missing.h5: no such file' "$work/err.txt" || fail "a missing file is not named: $(cat "$work/err.txt")"
$gen labels --voxel-mm 0.1 --out "$work/x.h5" > /dev/null 2> "$work/err.txt"
[ $? = 2 ] && grep -q 'voxel-mm' "$work/err.txt" || fail "--voxel-mm 0.1 is not a usage error (exit 2)"
$gen labels --voxel-mm 5 --out "$work/a.h5" > /dev/null 2> "$work/err.txt"
[ $? != 0 ] && grep -q 'exists' "$work/err.txt" || fail "an existing file was overwritten without --force"
exit $((fails > 0))

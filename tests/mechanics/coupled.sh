#!/usr/bin/env bash
# coupled.sh CASE BINDIR WORKDIR EXAMPLES - the mechanics plugin in the coupled
# run (in one process: no bus needed):
#   oldrule  birth = reference with the other new physics off reproduces the
#            record of the code before the healed-breast issue bit for bit
#            (md5 of its strain fields, cavities and volumes, measured with
#            commit 67d1086 on this configuration);
#   alpha1   over 5 seeds, strain-driven mitosis (alpha1 = 0.05, eq. 3.8)
#            moves the cavity centroid medially (+x: the FE strain energy is
#            larger on the lateral side, mechanics README) by more than the
#            seed spread (largest standard deviation of the two groups), with
#            a Welch t above 3, against alpha1 = 0. Measured: +0.64 mm,
#            spread 0.35 mm, t 3.7 (all five alpha1 runs beyond all five
#            without).
#   default  the default run ends with a dent and a volume deficit well above
#            those of the same run under the old rule (the mesh's noise);
#   resume   the new physics, killed after a checkpoint and resumed, gives the
#            cavities of an uninterrupted run bit for bit and its fields and
#            outcome to the solver's tolerance (bus, in bct run's namespace).
set -uo pipefail
case_=$1 bin=$2 work=$3 examples=$4
rm -rf "$work" && mkdir -p "$work" && cd "$work"
fails=0
fail() { echo "FAIL [$case_]: $*" >&2; fails=$((fails + 1)); }
# CHOLMOD's BLAS: one thread and one kernel set (Haswell: any AVX2 CPU), so the bits do
# not depend on the CPU; the md5 below was measured so.
export OPENBLAS_NUM_THREADS=1
grep -qw avx2 /proc/cpuinfo && export OPENBLAS_CORETYPE=Haswell

case $case_ in
oldrule)
  old="--set mechanics.birth=reference --set mechanics.scar=no --set mechanics.contraction=0"
  old="$old --set mechanics.strain_sampling=element --set mechanics.strain_normalisation=step"
  # CHOLMOD, as when the md5 was measured (auto takes the multigrid from 4000 DOFs now).
  "$bin/bct" run "$examples/default.ini" --in-process --set domain.seroma_fill=0 --set mechanics.voxel_mm=8 \
    --set mechanics.solver=direct --set run.max_steps=25 $old --run-id old --output . > out.txt 2>&1 ||
    fail "run: $(tail -3 out.txt)"
  # The data only (-A 0): the record's attributes now hold CF units and
  # dimension scales (file addresses). f11a2512... is the data of the record
  # whose whole dump was 139b22ff..., the md5 of commit 67d1086's record.
  sum=$(h5dump -A 0 -d /fields/strain_energy -d /fields/strain_energy_max -d /cavity/ijk -d /series/volume_mm3 old.h5 |
        tail -n +2 | md5sum | cut -d' ' -f1)
  echo "oldrule: md5 of the data $sum (before the healed-breast issue: f11a2512487b176d58c5cae28790fead)"
  [ "$sum" = f11a2512487b176d58c5cae28790fead ] || fail "the old rule no longer gives the old record"
  ;;
alpha1)
  # centroid x (mm) at step 40 of a coarse coupled run
  cx() {
    "$bin/bct" run "$examples/default.ini" --in-process --set domain.seroma_fill=0 --set mechanics.voxel_mm=6 \
      --set mechanics.every=5 --set run.max_steps=40 --set run.seed="$1" --set healing.alpha1="$2" \
      --run-id "a$1-$2" --output . > "out-$1-$2.txt" 2>&1 || { fail "run seed $1 alpha1 $2: $(tail -2 "out-$1-$2.txt")"; return; }
    h5dump -d /series/centroid_mm -s "40,0" -c "1,1" "a$1-$2.h5" | awk '/\(40,0\)/ {print $2}'
  }
  on="" off=""
  for seed in 1 2 3 4 5; do
    on="$on $(cx $seed 0.05)" off="$off $(cx $seed 0)"
  done
  echo "alpha1: centroid x at step 40 (mm), alpha1 = 0.05:$on; alpha1 = 0:$off"
  verdict=$(echo "$on | $off" | awk '{
      n = 0; for (i = 1; $i != "|"; i++) { a[n++] = $i }; m = 0; for (i++; i <= NF; i++) b[m++] = $i
      for (i = 0; i < n; i++) sa += a[i]; for (i = 0; i < m; i++) sb += b[i]; ma = sa / n; mb = sb / m
      for (i = 0; i < n; i++) va += (a[i] - ma)^2; for (i = 0; i < m; i++) vb += (b[i] - mb)^2
      sd = sqrt(va / (n - 1)); if (sqrt(vb / (m - 1)) > sd) sd = sqrt(vb / (m - 1))
      t = (ma - mb) / sqrt(va / (n - 1) / n + vb / (m - 1) / m)
      printf "%.3f %.3f %.2f", ma - mb, sd, t }')
  set -- $verdict
  echo "alpha1: mean shift +x $1 mm, largest seed spread (sd over 5 seeds) $2 mm, Welch t $3"
  # more than the seed spread, and not by chance (t > 3: p < 0.01 at ~6 degrees of freedom)
  awk -v d="$1" -v s="$2" -v t="$3" 'BEGIN { exit !(d > 0 && d > s && t > 3) }' ||
    fail "alpha1 > 0 moved the centroid by $1 mm in +x: not more than the seed spread $2 mm with t > 3 (t = $3)"
  ;;
default)
  # The default coupled run (examples/default.ini, 5 mm voxels) against the
  # same run under the old rule: the healed breast must keep a deformity
  # well above the old rule's, which is the mesh's own noise.
  last() { h5dump -A 0 -y -w 0 -d "/outcome/$1" "$2" 2>/dev/null |
           awk '/DATA \{/ { on = 1; next } on && /\}/ { on = 0 } on { gsub(/,/, " "); for (i = 1; i <= NF; i++) x = $i } END { print x }'; }
  old="--set mechanics.birth=reference --set mechanics.scar=no --set mechanics.contraction=0"
  old="$old --set mechanics.strain_sampling=element --set mechanics.strain_normalisation=step --set domain.seroma_fill=0"
  "$bin/bct" run "$examples/default.ini" --in-process --run-id new --output . > new.txt 2>&1 || fail "default run: $(tail -3 new.txt)"
  "$bin/bct" run "$examples/default.ini" --in-process $old --run-id old --output . > old.txt 2>&1 || fail "old rule: $(tail -3 old.txt)"
  dn=$(last dent_depth_mm new.h5) do=$(last dent_depth_mm old.h5)
  vn=$(last volume_deficit_cm3 new.h5) vo=$(last volume_deficit_cm3 old.h5)
  echo "default: final dent $dn mm, volume deficit $vn cm^3; old rule (the mesh's noise): dent $do mm, deficit $vo cm^3"
  awk -v a="$dn" -v b="$do" 'BEGIN { exit !(a > 0.5 && a > 5 * b) }' || fail "dent $dn mm is not well above the noise $do mm"
  awk -v a="$vn" -v b="$vo" 'BEGIN { exit !(a > 3 && a > 5 * (b < 0 ? -b : b)) }' || fail "deficit $vn cm^3 is not well above $vo cm^3"
  ;;
resume)
  # The new physics on the bus, SIGKILLed after a checkpoint and continued
  # with bct run --resume (the healed state, natural shapes and seroma
  # multiplier are in the mechanics checkpoint): the cavities are those of
  # the uninterrupted run bit for bit, the strain fields and the outcome
  # agree to the solver's tolerance. Not bit for bit: a re-solve is an
  # inexact Newton preconditioned by the last factor, which is the
  # process's history (the old rule resumes the same way).
  printf '[run]\nname = rs\nmax_steps = 30\ncheckpoint_every = 10\nseed = 2\n[domain]\nnx = 40\nny = 40\nnz = 40\nwound_radius_mm = 12\nseroma_fill = 1\nseroma_tau_days = 6\n[mechanics]\nplugin = neohookean\nevery = 5\nvoxel_mm = 8\n[tgf]\nplugin = tgf-implicit\n[healing]\nplugin = ca-hcp\nactive_layer = tgf\n' > rs.ini
  values() { h5dump -A 0 -y -w 0 -d "$1" "$2" | awk '/DATA \{/ { on = 1; next } on && /\}/ { on = 0 } on { gsub(/,/, " "); for (i = 1; i <= NF; i++) print $i }'; }
  maxdiff() { paste <(values "$1" ref.h5) <(values "$1" cut.h5) | awk '{ d = $1 - $2; if (d < 0) d = -d; if (d > m) m = d; n++ } END { printf "%.3g %d", m, n }'; }
  "$bin/bct" run rs.ini --run-id ref > ref.txt 2>&1 || fail "reference run: $(tail -2 ref.txt)"
  "$bin/bct" run rs.ini --run-id cut > cut.txt 2>&1 &
  lpid=$!
  for i in $(seq 600); do [ -f cut.ckpt/mechanics-000010.h5 ] && break; sleep 0.1; done
  sleep 0.5
  kill -9 $lpid; wait $lpid 2> /dev/null
  sleep 1
  "$bin/bct" run --resume cut.h5 > res.txt 2>&1 || fail "--resume: $(tail -2 res.txt)"
  grep -q "from the checkpoint of step" res.txt || fail "did not resume from a checkpoint: $(tail -2 res.txt)"
  cav() { h5dump -A 0 -d /cavity/ijk -d /cavity/offsets "$1" | tail -n +2 | md5sum; }
  [ "$(cav ref.h5)" = "$(cav cut.h5)" ] || fail "the resumed cavities differ from the uninterrupted ones"
  set -- $(maxdiff /fields/strain_energy) $(maxdiff /outcome/dent_depth_mm) $(maxdiff /outcome/volume_deficit_cm3) \
         $(maxdiff /outcome/seroma_pressure_Pa)
  echo "resume: cavities identical; largest difference to the uninterrupted run: normalised E $1 ($2 values), dent $3 mm," \
       "deficit $5 cm^3, seroma pressure $7 Pa ($8 mechanics steps)"
  [ "$2" -gt 0 ] && [ "$8" -gt 0 ] || fail "nothing to compare ($2 field values, $8 outcome rows)"
  awk -v e="$1" -v d="$3" -v v="$5" -v p="$7" 'BEGIN { exit !(e < 1e-4 && d < 1e-4 && v < 1e-3 && p < 1e-2) }' ||
    fail "the resumed run is further from the uninterrupted one than the solver's tolerance"
  ;;
*) echo "unknown case $case_" >&2; exit 2 ;;
esac
[ $fails = 0 ] && echo "$case_: ok" || echo "$case_: $fails failure(s)"
exit $((fails > 0))

#!/usr/bin/env bash
# examples/published/fit.sh [OUTDIR] - bct diagnose on the two published
# series (README.md here): both start weeks after surgery, so the initial
# volume is fitted (--from-surgery), and the measurement error is the
# published one for contoured seroma volumes (12%, Yang et al. 2010,
# --volume-error 0.12) rather than an estimate from 3-4 residuals.
# Radiotherapy windows: Kader's CTs plan radiotherapy that has not begun
# (no window); Jeon's MRIs are taken at the 1st (day 31.6) and 10th (day
# 44.7) fraction, so the window is [31.6, 44.7] days. About 3-5 min of CPU.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
out=${1:-out/published}
bct=${BCT:-$root/build/bin/bct}
mkdir -p "$out"
common=(--config "$root/examples/diagnose.ini" --from-surgery --volume-error 0.12)
"$bct" diagnose "${common[@]}" --data "$here/kader2008_ct_cohort.csv" \
  --set healing.rt_start_days=0 --set healing.rt_end_days=0 --json "$out/kader2008.json" | tee "$out/kader2008.txt"
"$bct" diagnose "${common[@]}" --data "$here/jeon2017_mri_relative.csv" \
  --set healing.rt_start_days=31.6 --set healing.rt_end_days=44.7 --json "$out/jeon2017.json" | tee "$out/jeon2017.txt"

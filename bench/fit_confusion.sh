#!/usr/bin/env bash
# bench/fit_confusion.sh [BUILD] [PART...] - the diagnosis' confusion tables
# for plugins/io/fit/README.md, printed (never fails; a case that misses is
# a row of the table). They were ctest entries and cost 13 min of CI's CPU;
# CI keeps fit_hidden and fit_outside, which assert the key numbers.
# PARTs (default all):
#   infamily  every effect hidden by the CA itself, 2 seeds at low,
#             moderate and clinic noise, 6 visits x 7 columns (15 min CPU)
#   cross     level set -> CA and CA -> level set, low noise (~2.5 min CPU)
#   outside   an analytic law and the level set, 3-4 visits, volume or
#             diameters only, log-normal noise and an outlier (7 min CPU)
#   analytic  the analytic law's part of `outside` only (3.7 min CPU)
# Progress: one table row per case as it finishes, with its seconds.
set -uo pipefail
case " $* " in *" --help "*|*" -h "*) sed -n '2,13p' "$0"; exit 0;; esac
here=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-$here/build}
[ $# -gt 0 ] && shift
parts=${*:-infamily cross outside}
bin=$build/bin ex=$here/examples
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
echo "load average before: $(cut -d' ' -f1-3 /proc/loadavg)"
for part in $parts; do
  t0=$(date +%s)
  case $part in
    infamily) "$bin/test_fit_hidden" "$ex/diagnose.ini" "$work" confusion low moderate clinic ;;
    cross)
      "$bin/test_fit_hidden" "$ex/diagnose.ini" "$work" cross "$ex/diagnose-levelset.ini" none lag contraction seroma
      "$bin/test_fit_hidden" "$ex/diagnose-levelset.ini" "$work" cross "$ex/diagnose.ini" none lag contraction seroma ;;
    outside) "$bin/test_fit_outside" "$ex/diagnose.ini" "$ex/diagnose-levelset.ini" "$work" table ;;
    analytic) "$bin/test_fit_outside" "$ex/diagnose.ini" "$ex/diagnose-levelset.ini" "$work" table analytic ;;
    *) echo "fit_confusion.sh: unknown part $part (infamily, cross, outside, analytic)"; exit 2 ;;
  esac
  echo "$part: $(( $(date +%s) - t0 )) s wall"
done

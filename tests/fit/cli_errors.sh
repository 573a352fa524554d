#!/usr/bin/env bash
# cli_errors.sh BINDIR CONFIG WORKDIR - bct fit and bct diagnose refuse data
# they cannot fit with exit code 1 and a message naming the file: one visit
# (it printed "dt_days = 0.01 +- inf" and exited 0; diagnose said "day nan"),
# no visit by --until, a day of 1e9 (a segfault: the step index overflowed).
set -uo pipefail
bin=$1 config=$2 work=$3
rm -rf "$work" && mkdir -p "$work" && cd "$work" || exit 1
fails=0
fail() { echo "FAIL: $*" >&2; fails=$((fails + 1)); }
# expect_refusal TOOL DATA MESSAGE [ARGS...]: exit code 1 and MESSAGE on stderr
expect_refusal() {
  local tool=$1 data=$2 want=$3; shift 3
  timeout 300 "$bin/bct" "$tool" --config "$config" --data "$data" --seeds 1 "$@" > out.txt 2> err.txt
  local rc=$?
  [ $rc = 1 ] || fail "bct $tool $data $*: exit code $rc, want 1 ($(tail -q -n 2 out.txt err.txt | tr '\n' ' '))"
  grep -qF -- "$want" err.txt || fail "bct $tool $data $*: stderr lacks '$want': $(cat err.txt)"
}
printf 'day,volume_cm3\n0,60\n' > one.csv
printf 'day,volume_cm3\n0,60\n13,34.5\n' > two.csv
printf 'day,volume_cm3\n0,60\n1e9,30\n' > big.csv
for tool in fit diagnose; do
  expect_refusal $tool one.csv "bct-$tool: one.csv: 1 visit: a fit needs at least two"
  expect_refusal $tool two.csv "bct-$tool: two.csv: no visit after the first (day 0) on or before --until 5 to fit" --until 5
  expect_refusal $tool big.csv "bct-$tool: big.csv:3: day = 1e+09 is beyond 3650"
done
[ $fails = 0 ] && echo "fit cli errors: all checks passed"
exit $((fails > 0))

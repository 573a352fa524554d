#!/usr/bin/env bash
# run.sh [--short | --time S | --merge | --build-only] BUILD_DIR
#
# Builds the libFuzzer targets of bench/fuzz with clang straight from the
# sources (the CMake build may use gcc; nothing here touches it) and the
# message code lcm-gen made in BUILD_DIR/msgtypes/gen, then fuzzes each
# target from its committed seed corpus (bench/fuzz/corpus/<target>).
#   --short      20 s per target (ctest reliability.fuzz_short: 18 s, 5 s under ASan),
#                seed 1, so that CI explores the same inputs on every run
#                (BCT_FUZZ_SEED overrides; 0 = random, as --time uses)
#   --time S     S seconds per target (default 60)
#   --merge      minimise the committed corpus with what the work corpus found
#   --build-only compile, do not run
#   --seeds      rewrite the committed seed corpus with mkseeds.c
# New inputs go to BUILD_DIR/fuzz/work/<target>, crashes to
# BUILD_DIR/fuzz/crash-<target>-*; any crash fails the run (exit 1).
# Exit 77 (ctest SKIP_RETURN_CODE) when clang or libFuzzer is missing.
set -uo pipefail
mode=time secs=60 seed=0
case ${1:-} in
--short) mode=time secs=${BCT_FUZZ_SECONDS:-20} seed=${BCT_FUZZ_SEED:-1}; shift ;;
--time) secs=$2; shift 2 ;;
--merge) mode=merge; shift ;;
--build-only) mode=build; shift ;;
--seeds) mode=seeds; shift ;;
esac
[ $# = 1 ] || { sed -n '2,16p' "$0" | sed 's/^# \{0,1\}//'; exit 2; }
build=$(cd "$1" && pwd)
here=$(cd "$(dirname "$0")" && pwd)
src=$(cd "$here/../.." && pwd)
gen=$build/msgtypes/gen
out=$build/fuzz
CC=${FUZZ_CC:-clang}

if ! command -v "$CC" > /dev/null; then
  echo "SKIP: $CC not found; install clang and libclang-rt-14-dev to fuzz" >&2
  exit 77
fi
mkdir -p "$out/work"
if ! echo 'int LLVMFuzzerTestOneInput(const char *d, long n) { return 0; }' |
     "$CC" -fsanitize=fuzzer -x c - -o "$out/probe" 2> "$out/probe.log"; then
  echo "SKIP: $CC cannot link -fsanitize=fuzzer (libclang-rt-14-dev missing?): $(head -1 "$out/probe.log")" >&2
  exit 77
fi
if ! ls "$gen"/bct_*_t.c > /dev/null 2>&1; then
  echo "run.sh: no generated message code in $gen; build the bctmsg target first" >&2
  exit 2
fi

flags="-g -O1 -std=c11 -D_GNU_SOURCE -fno-omit-frame-pointer -fsanitize=fuzzer,address,undefined
       -fno-sanitize-recover=undefined -I$src/bus -I$src/bus/core -I$gen -I$build/generated -I$src/plugins/io -I$src/plugins/common -I$src/plugins/io/fit
       $(pkg-config --cflags lcm glib-2.0 hdf5)"
libs_bus="$(pkg-config --libs lcm glib-2.0) -lpthread"
libs_h5="$(pkg-config --libs hdf5) -lm"
# digest.c: the FNV-1a digests, split out of bus.c/msgconv.c by the framework.
# outcome.c: the outcome names msgconv.c's checks quote (ABI 3).
bus_src="$src/bus/msgconv.c $src/bus/core/output_check.c $src/bus/core/params.c $src/bus/core/outcome.c $(ls "$src/bus/core/digest.c" 2> /dev/null) $gen/bct_*_t.c"
data_src="$src/plugins/io/fit/data.c $src/bus/core/params.c"
rec_src="$src/plugins/io/record.c $src/plugins/io/record_read.c $src/plugins/io/record_h5.c
         $src/plugins/io/record_xdmf.c $src/plugins/io/record_snapshot.c $src/plugins/common/hcp.c $src/plugins/common/cavity.c
         $src/plugins/common/sample.c $src/bus/core/params.c $src/bus/core/outcome.c $src/bus/core/digest.c
         $src/plugins/io/h5check.c"

# Each source is compiled once into $out/obj (the bus targets share the
# message code), and only again when a source or header is newer.
objflags=${flags/-fsanitize=fuzzer,/-fsanitize=fuzzer-no-link,}
obj_of() { local b=${1##*/}; echo "$out/obj/${b%.c}.o"; }
compile() { # compile SOURCE
  local o; o=$(obj_of "$1")
  if [ "$o" -nt "$1" ] && [ -z "$(find "$src/bus" "$src/plugins/io" "$src/plugins/common" "$src/plugins/io/fit" "$here" "$gen" \
       \( -name '*.h' -o -name bus.c \) -newer "$o" -print -quit)" ]; then return 0; fi
  # shellcheck disable=SC2086
  "$CC" $objflags -w -c -o "$o" "$1" 2> "$o.log" || { echo "run.sh: compiling $1 failed:" >&2; cat "$o.log" >&2; rm -f "$o"; }
}
link() { # link TARGET SOURCES... -- LIBS...
  local t=$1 objs=() ; shift
  while [ "$1" != -- ]; do objs+=("$(obj_of "$1")"); shift; done; shift
  # shellcheck disable=SC2086
  "$CC" $flags -o "$out/$t" "${objs[@]}" "$@" 2> "$out/$t.build.log" ||
    { echo "run.sh: linking $t failed:" >&2; cat "$out/$t.build.log" >&2; return 1; }
}
targets="fuzz_msg fuzz_chunk fuzz_config fuzz_record fuzz_data"
if [ $mode = seeds ]; then
  # shellcheck disable=SC2086
  "$CC" ${flags/-fsanitize=fuzzer,/-fsanitize=} -w -o "$out/mkseeds" "$here/mkseeds.c" \
    $gen/bct_*_t.c $rec_src $libs_h5 $(pkg-config --libs lcm) || exit 1
  rm -rf "$here/corpus/fuzz_msg" "$here/corpus/fuzz_chunk" "$here/corpus/fuzz_record"
  "$out/mkseeds" "$here/corpus" && rm -f "$here/corpus/fuzz_record/"*.xdmf "$here/corpus/fuzz_record/"*.h5
  du -sk "$here/corpus"/*
  exit
fi
mkdir -p "$out/obj"
# shellcheck disable=SC2086
all_src=$(printf '%s\n' $here/fuzz_*.c $bus_src $src/bus/core/config.c $rec_src $data_src | sort -u)
running=0
for s in $all_src; do
  compile "$s" &
  running=$((running + 1))
  if [ $running -ge 2 ]; then wait -n; running=$((running - 1)); fi
done
wait
# shellcheck disable=SC2086
{
  link fuzz_msg "$here/fuzz_msg.c" $bus_src -- $libs_bus
  link fuzz_chunk "$here/fuzz_chunk.c" $bus_src -- $libs_bus
  link fuzz_config "$here/fuzz_config.c" "$src/bus/core/config.c" "$src/bus/core/params.c" -- $libs_bus
  link fuzz_record "$here/fuzz_record.c" $rec_src -- $libs_h5 -lhdf5_hl
  link fuzz_data "$here/fuzz_data.c" $data_src -- $libs_h5 -lhdf5_hl
} || exit 1
for t in $targets; do [ -x "$out/$t" ] || exit 1; done
[ $mode = build ] && { echo "fuzz targets in $out"; exit 0; }

# libhdf5 1.10 leaks on some error paths of corrupt files (the stacks end in
# libhdf5_serial.so with no caller of ours); leak checks there would report
# HDF5, not us.
opts_of() { case $1 in fuzz_record) echo -detect_leaks=0 ;; esac; }
asan_of() { case $1 in fuzz_record) echo detect_leaks=0 ;; *) echo detect_leaks=1 ;; esac; }
fails=0
for t in $targets; do
  seeds=$here/corpus/$t work=$out/work/$t
  mkdir -p "$work"
  if [ $mode = merge ]; then
    mkdir -p "$out/merged-$t"
    "$out/$t" -merge=1 $(opts_of $t) "$out/merged-$t" "$seeds" "$work" > /dev/null 2>&1
    rm -f "$seeds"/* && cp "$out/merged-$t"/* "$seeds"/ && rm -rf "$out/merged-$t"
    echo "$t: corpus $(ls "$seeds" | wc -l) files, $(du -sk "$seeds" | cut -f1) KB"
    continue
  fi
  log=$out/$t.log
  # One job, no forking: the machine's two cores are shared.
  ASAN_OPTIONS=$(asan_of $t) "$out/$t" -max_total_time="$secs" -timeout=10 -rss_limit_mb=1024 -malloc_limit_mb=512 \
    -print_final_stats=1 -seed="$seed" $(opts_of $t) -artifact_prefix="$out/crash-$t-" "$work" "$seeds" > "$log" 2>&1
  rc=$?
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  rate=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log" | tail -1)
  cov=$(grep -o 'cov: [0-9]*' "$log" | tail -1)
  used=$(sed -n 's/^INFO: Seed: *//p' "$log" | head -1)
  printf '%-12s %3ss  %8s execs  %6s exec/s  %s  corpus %s (+%s new)  seed %s\n' "$t" "$secs" "${execs:-?}" \
    "${rate:-?}" "${cov:-cov: ?}" "$(ls "$seeds" | wc -l)" "$(ls "$work" | wc -l)" "${used:-?}"
  if [ $rc != 0 ]; then
    echo "FAIL: $t crashed (rc=$rc); input and log:" >&2
    ls "$out"/crash-$t-* >&2 2>/dev/null
    grep -m1 -A12 'ERROR:\|runtime error\|==ERROR' "$log" >&2
    fails=$((fails + 1))
  fi
done
exit $((fails > 0))

#!/usr/bin/env bash
# hostile.sh BIN WORKDIR SANITIZE - runs test_hostile so that an unbounded
# allocation is a failure, not a slow success: in the normal build under a
# 1 GB address-space limit (ulimit -v), under ASan with allocations above
# 512 MB fatal (ASan reserves terabytes of shadow address space, so it
# cannot run under ulimit -v; max_allocation_size_mb is its equivalent).
set -uo pipefail
bin=$1 work=$2 sanitize=$3
export LSAN_OPTIONS=suppressions=$(cd "$(dirname "$0")" && pwd)/lsan.supp${LSAN_OPTIONS:+:$LSAN_OPTIONS}
rm -rf "$work" && mkdir -p "$work"
if [ "$sanitize" = ON ]; then
  export ASAN_OPTIONS=allocator_may_return_null=0:max_allocation_size_mb=512:detect_leaks=1
  exec "$bin" "$work"
fi
export ASAN_OPTIONS=allocator_may_return_null=0
ulimit -v 1048576
exec "$bin" "$work"

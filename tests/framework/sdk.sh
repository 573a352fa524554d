#!/usr/bin/env bash
# sdk.sh BUILD_DIR SOURCE_DIR WORKDIR - the plugin SDK as a user outside the
# tree meets it (issue 17, "A plugin SDK"): `cmake --install` into a temporary
# prefix; examples/plugin built against the *installed* package
# (find_package(bct)) and, the same source, against bct.pc; both export only
# bct_plugin_entry; the installed bct checks it and runs it on the bus (bct
# run makes its own network namespace) to closure. A plugin with an undefined
# symbol is refused by `bct check`, naming the symbol (before: "OK", then
# exit 127 at run time); a component that dies in create() is reported at
# once with its exit status.
set -uo pipefail
build=$1 src=$2 work=$3
rm -rf "$work" && mkdir -p "$work" && cd "$work"
fails=0
fail() { echo "FAIL: $*" >&2; fails=$((fails + 1)); }
pfx=$work/prefix

cmake --install "$build" --prefix "$pfx" > install.log 2>&1 || { cat install.log; exit 1; }
for f in include/bct/bct_plugin.h lib/pkgconfig/bct.pc lib/cmake/bct/bctConfig.cmake bin/bct \
         lib/bct/plugins/ca-hcp.so; do
  [ -e "$pfx/$f" ] || fail "not installed: $f"
done
ls "$pfx"/lib/bct/plugins | grep -q '^test-' && fail "test plugins were installed"
ls "$pfx"/lib/libbct.so* > /dev/null 2>&1 || fail "libbct.so not installed"
# Every installed plugin exports bct_plugin_entry and nothing else (before:
# all of libbctplugin's bct_* and the model's own functions), and is bound
# at load (-z now).
for so in "$pfx"/lib/bct/plugins/*.so; do
  ex=$(nm -D --defined-only "$so" | awk '$3 !~ /^_/ {print $3}' | tr '\n' ' ')
  [ "$ex" = "bct_plugin_entry " ] || fail "$(basename "$so") exports '$ex'"
  readelf -d "$so" | grep -q 'BIND_NOW' || fail "$(basename "$so") is not bound at load (-z now)"
done

# 1. find_package(bct) against the installed prefix only.
cmake -S "$src/examples/plugin" -B cm -DCMAKE_PREFIX_PATH="$pfx" > cm.log 2>&1 &&
  cmake --build cm >> cm.log 2>&1 || { cat cm.log; fail "examples/plugin does not build with find_package(bct)"; }
exports=$(nm -D --defined-only cm/shrink.so 2> /dev/null | awk '$3 !~ /^_/ {print $3}' | tr '\n' ' ')
[ "$exports" = "bct_plugin_entry " ] || fail "shrink.so exports '$exports', expected bct_plugin_entry only"

# 2. pkg-config, the same source.
mkdir -p pc
PKG_CONFIG_PATH=$pfx/lib/pkgconfig
export PKG_CONFIG_PATH
cc -shared -fPIC -fvisibility=hidden -Wl,-z,defs -o pc/shrink.so "$src/examples/plugin/shrink.c" \
   $(pkg-config --cflags --libs bct) -lm || fail "shrink.c does not build with pkg-config bct"

# 3. The installed bct runs the out-of-tree plugin to closure (8 mm at 0.5 mm/day).
for dir in cm pc; do
  out=$(BCT_PLUGIN_PATH=$work/$dir "$pfx/bin/bct" check "$src/examples/plugin/shrink.ini" 2>&1) ||
    fail "[$dir] bct check: $out"
  mkdir -p run-$dir
  out=$(cd run-$dir && BCT_PLUGIN_PATH=$work/$dir timeout 120 "$pfx/bin/bct" run \
        "$src/examples/plugin/shrink.ini" 2>&1)
  rc=$?
  [ $rc = 0 ] || fail "[$dir] bct run exited $rc: $out"
  echo "$out" | grep -q 'cavity closed at step 30 (15.0 days)' || fail "[$dir] no closure at day 15: $out"
done

# 4. An undefined symbol is refused at check time with its name.
cat > undef.c <<'C'
#include <bct_plugin.h>
int bct_no_such_symbol(void);
static int create(const bct_domain *d, bct_params *p, void **self, bct_error *err) { return bct_no_such_symbol(); }
static int step(void *self, const bct_inputs *in, bct_outputs *out, bct_error *err) { return 0; }
static void destroy(void *self) {}
static const bct_plugin ops = {.abi = BCT_PLUGIN_ABI, .name = "undef", .role = "healing",
                               .version = "1", .create = create, .step = step, .destroy = destroy};
const bct_plugin *bct_plugin_entry(void) { return &ops; }
C
sed 's/return bct_no_such_symbol();/_exit(7);/; s/"undef"/"die"/; s/#include <bct_plugin.h>/#include <bct_plugin.h>\n#include <unistd.h>/' undef.c > die.c
cc -shared -fPIC -o undef.so undef.c $(pkg-config --cflags bct) || fail "undef.so did not build"
cc -shared -fPIC -o die.so die.c $(pkg-config --cflags --libs bct) || fail "die.so did not build"
for m in undef die; do
  sed "s/^plugin = shrink/plugin = $m/; /^closure_mm_per_day/d" "$src/examples/plugin/shrink.ini" > $m.ini
done
out=$(BCT_PLUGIN_PATH=$work "$pfx/bin/bct" check undef.ini 2>&1)
rc=$?
[ $rc = 2 ] || fail "bct check of a plugin with an undefined symbol exited $rc, expected 2"
echo "$out" | grep -q 'undef.so: cannot be loaded: .*undefined symbol: bct_no_such_symbol' ||
  fail "bct check does not name the undefined symbol: $out"

# 5. A component that dies in create(): reported at once, with its status.
t0=$(date +%s.%N)
out=$(BCT_PLUGIN_PATH=$work timeout 60 "$pfx/bin/bct" run die.ini 2>&1)
rc=$?
dt=$(echo "$(date +%s.%N) - $t0" | bc)
[ $rc != 0 ] || fail "a run whose healing component exits 7 exited 0"
echo "$out" | grep -q "component 'healing' (pid [0-9]*) died (exit code 7)" ||
  fail "the component's death and exit status are not reported: $out"
[ "$(echo "$dt < 10" | bc)" = 1 ] || fail "the death was reported after $dt s (startup timeout is 60 s)"
echo "sdk: installed to $pfx; examples/plugin built with find_package and pkg-config, ran to closure;" \
     "undefined symbol refused; start-up death reported in $dt s"
exit $((fails > 0))

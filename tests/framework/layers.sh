#!/usr/bin/env bash
# layers.sh - the directory graph has no cycle: no file includes a header of
# a layer above its own. Layers, lowest first (README "Layout"):
#   0 bus/core   1 plugins/common   2 plugins/{mechanics,healing,tgf,io}   3 bus
# A model plugin includes no other model plugin's headers, and nothing under
# plugins/ includes an LCM header (lcm/lcm.h or the generated bct_*_t.h).
# usage: layers.sh SOURCE_DIR
set -u
src=${1:?usage: layers.sh SOURCE_DIR}
cd "$src" || exit 2

rank_of() { # DIR -> layer rank
  case $1 in
    bus/core*) echo 0 ;;
    plugins/common*) echo 1 ;;
    plugins/*) echo 2 ;;
    bus*) echo 3 ;;
    *) echo 9 ;;
  esac
}
group_of() { # DIR -> the directory a layer-2 file belongs to
  case $1 in plugins/io*) echo plugins/io ;; *) echo "$1" ;; esac
}

# Where each project header lives (header names are unique in the tree).
declare -A home
while read -r h; do
  base=${h##*/}
  [ -n "${home[$base]:-}" ] && { echo "layers: header $base is in both ${home[$base]} and $h"; exit 1; }
  home[$base]=$(dirname "$h")
done < <(find bus plugins -name '*.h' | sort)

bad=0
while read -r f; do
  dir=$(dirname "$f")
  r=$(rank_of "$dir")
  while IFS= read -r line; do
    inc=${line#*\"}; inc=${inc%%\"*}
    hdir=${home[${inc##*/}]:-}
    [ -z "$hdir" ] && continue
    hr=$(rank_of "$hdir")
    if [ "$hr" -gt "$r" ]; then
      echo "layers: $f (layer $r) includes $inc from $hdir (layer $hr)"; bad=1
    elif [ "$r" = 2 ] && [ "$hr" = 2 ] && [ "$(group_of "$dir")" != "$(group_of "$hdir")" ]; then
      echo "layers: $f includes $inc from another plugin directory, $hdir"; bad=1
    fi
  done < <(grep -E '^[[:space:]]*#[[:space:]]*include[[:space:]]*"' "$f")
  case $dir in plugins*)
    if grep -qE '#[[:space:]]*include[[:space:]]*[<"](lcm/lcm\.h|bct_[a-z0-9_]*_t\.h)' "$f"; then
      echo "layers: $f (under plugins/) includes an LCM header"; bad=1
    fi ;;
  esac
done < <(find bus plugins -name '*.[ch]' | sort)

if [ "$bad" = 0 ]; then
  echo "layers: $(find bus plugins -name '*.[ch]' | wc -l) files, no include goes up a layer"
fi
exit $bad

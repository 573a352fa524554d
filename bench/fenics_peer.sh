#!/usr/bin/env bash
# bench/fenics_peer.sh - bct against FEniCS on the same block and mesh (issue
# 15), one after the other: bench_fe block V (multigrid and CHOLMOD), then
# bench/fenics_block.py V against both answers. Optional: skips FEniCS
# with a message when python3-dolfin is absent. Prints; never fails on time.
# Usage: bench/fenics_peer.sh [BUILD_DIR (build)] [VOXEL_MM (5 2.5)...]
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
shift || true
voxels=${*:-"5 2.5"}
py=${PYTHON:-/usr/bin/python3} # Debian's, which has python3-dolfin (not a pyenv one)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
for v in $voxels; do
  "$build/bin/bench_fe" block "$v" mg "$tmp/mg_$v.txt"
  "$build/bin/bench_fe" block "$v" direct "$tmp/direct_$v.txt"
  "$py" bench/fenics_block.py "$v" "$tmp/direct_$v.txt" "$tmp/mg_$v.txt"
done

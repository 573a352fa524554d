#!/usr/bin/env bash
# bench/diagnose_coupled.sh - the reduced model's verdicts (examples/diagnose.ini:
# prescribed half-space strain, alpha1 = 0) against the coupled model's
# (examples/default.ini: FE + TGF + CA, on the fitting lattice with the
# 10 mm mesh) on the same data: the thesis' table 4.1 and three `bct synth`
# series (6 visits, days 0 7 14 28 42 56, volume + diameters, 5% / 1 mm
# noise, seed 1): a null and a hidden 7-day lag from the reduced model, a
# null from the coupled model (30^3, its own 5 mm mesh). Prints a markdown
# table (plugins/io/fit/README.md, "The coupled model") and each run's cost.
# A diagnosis whose JSON is already in OUT is not re-run (delete it to redo).
# SEEDS (default 4) and VOXEL (the coupled model's --mech-voxel-mm, default
# 10) set the ensemble and the mesh; DATA a subset of the series (several
# instances with disjoint DATA may run at once; TABLE_ONLY=1 prints what OUT
# holds and runs nothing).
# Never fails on time; exits 1 when a tool fails.
#   bench/diagnose_coupled.sh [BUILD [OUT]]     (default build, /tmp/diagnose_coupled)
#   SEEDS=2 VOXEL=15 bench/diagnose_coupled.sh build /tmp/dc   (the README's table)
set -euo pipefail
cd "$(dirname "$0")/.."
B=${1:-build}/bin
OUT=${2:-/tmp/diagnose_coupled}
mkdir -p "$OUT"
design=(--days 0,7,14,28,42,56 --columns volume,diam --noise volume=0.05 --noise diam=1 --seed 1)

synth() { # NAME CONFIG EFFECT [args]
  local name=$1 cfg=$2 eff=$3; shift 3
  [ -s "$OUT/$name.csv" ] || nice "$B/bct-synth" --config "$cfg" --effect "$eff" "${design[@]}" "$@" \
    --out "$OUT/$name.csv" >&2
}
[ -n "${TABLE_ONLY:-}" ] || {
synth reduced_none examples/diagnose.ini none
synth reduced_lag examples/diagnose.ini lag
synth coupled_none examples/default.ini none --lattice 30
cp examples/thesis_table_4_1.csv "$OUT/thesis.csv"
}

diagnose() { # MODEL CONFIG DATA
  local j="$OUT/$1_$3.json"
  [ -s "$j" ] && return 0
  echo "diagnose $1 on $3 ..." >&2
  rm -f "$j"
  /usr/bin/time -f "%e s wall, %U s user, %S s sys" -o "$OUT/$1_$3.time" \
    nice "$B/bct-diagnose" --config "$2" --data "$OUT/$3.csv" --json "$j" --seeds "${SEEDS:-4}" \
    --mech-voxel-mm "${VOXEL:-10}" > "$OUT/$1_$3.out" 2> "$OUT/$1_$3.err"
}
for d in ${DATA:-thesis reduced_none reduced_lag coupled_none}; do
  [ -n "${TABLE_ONLY:-}" ] && break # print what is in OUT, run nothing
  diagnose reduced examples/diagnose.ini "$d"
  diagnose coupled examples/default.ini "$d"
done

python3 - "$OUT" ${DATA:-thesis reduced_none reduced_lag coupled_none} <<'PY'
import json, os, sys
out, names = sys.argv[1], sys.argv[2:]
def fmt(x, f="%.3g"):
    return "-" if x is None else f % x
print("| data | model | named | refused (why) | AICc margin | held-out RMSE baseline -> named | failed (left out) | runs | CPU s | wall s |")
print("|---|---|---|---|---|---|---|---|---|---|")
for d in names:
    for m in ("reduced", "coupled"):
        p = os.path.join(out, "%s_%s.json" % (m, d))
        if not os.path.exists(p):
            print("| %s | %s | (not run) | | | | | | | |" % (d, m)); continue
        j = json.load(open(p))
        cands = j["candidates"]
        failed = j.get("failed", [])
        costs = [j["baseline"]["cost"]] + [c["cost"] for c in cands] + [f["cost"] for f in failed]
        runs = sum(c["model_runs"] for c in costs)
        cpu = sum(c["cpu_s"] for c in costs)
        why = j["not_named"] or j["not_named_weakest"]
        if j["not_named"]:
            why += " (" + j["not_named_because"].split(":")[0].replace("its ", "") + ")"
        elif j["not_named_weakest"]:
            why += " (weakest tried)"
        g = j["gain"]
        unit = g["unit"]
        print("| %s | %s | %s | %s | %s | %s -> %s %s | %s | %d | %.0f | %.0f |" % (
            d, m, j["selected"], why or "-", fmt(j["ic_delta"], "%+.1f"), fmt(g["heldout_rmse_baseline"]),
            fmt(g["heldout_rmse_extended"]), unit, ", ".join(f["cause"] for f in failed) or "-", runs, cpu,
            j["seconds"]))
PY

#!/usr/bin/env bash
# One peer lever: the peer tier's scenario with one setting changed, on one thread, then analysed by
# the peer tier (`validate --tier peer --reuse`). Outputs in OUT/NAME/ (OUT: $HOME/grainspread-runs/peer-levers).
# Usage: scripts/peer-lever.sh NAME FIELD=VALUE      e.g. scripts/peer-lever.sh plate_only solver.hook_pairs=Plate
# GS: the binary (default target/release/grainspread). Report: OUT/NAME/validation-peer/validation.md.
set -eu
[[ $# -eq 2 ]] || { echo "usage: $0 NAME FIELD=VALUE" >&2; exit 2; }
top=$(cd "$(dirname "$0")/.." && pwd)
gs=${GS:-$top/target/release/grainspread}
out=${OUT:-$HOME/grainspread-runs/peer-levers}/$1
mkdir -p "$out/validation-peer"
cd "$top"
start=$(date +%s)
RAYON_NUM_THREADS=1 "$gs" run validation/peer/quarter_gamma_1.10.ron --set "$2" --out "$out/validation-peer"
echo "run wall s: $(( $(date +%s) - start ))"
"$gs" --out "$out" validate --tier peer --reuse --only gamma1.10-s1

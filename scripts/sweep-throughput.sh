#!/usr/bin/env bash
# Sweep throughput at 47,000 grains on this machine: two one-thread runs at once (A, as
# `sweep --jobs 2` runs its points) against two two-thread runs one after the other (B, as
# `sweep --jobs 1`), one period each from bench-scale's cached heap; A, B, A, so that A's repeat
# measures the noise. Writes OUT_DIR/sweep_throughput.md.
# Usage: scripts/sweep-throughput.sh OUT_DIR [GRAINSPREAD]
set -euo pipefail
o=${1:?usage: scripts/sweep-throughput.sh OUT_DIR [GRAINSPREAD]}
b=${2:-grainspread}
mkdir -p "$o"
run() { "$b" --quiet bench-scale --grains 47000 --periods 1 --threads "$1" --table "$o/$2.md" > "$o/$2.log" 2>&1; }
now() { date +%s.%N; }
t0=$(now); run 1 a1_x & run 1 a1_y & wait; t1=$(now)
run 2 b1_x; run 2 b1_y; t2=$(now)
run 1 a2_x & run 1 a2_y & wait; t3=$(now)
python3 - "$o" "$t0" "$t1" "$t2" "$t3" <<'PY'
import json, sys
o, t = sys.argv[1], [float(v) for v in sys.argv[2:]]
def row(name):
    r = json.load(open(f"{o}/{name}.json"))["rows"][0]
    return r["wall_s"], r["us_per_grain_step_wall"], r["threads"]
lines = [
    "# Sweep throughput at 47,000 grains: one-thread runs side by side or two-thread runs in turn",
    "",
    "Made by `scripts/sweep-throughput.sh`: two `grainspread bench-scale --grains 47000 --periods 1 "
    "--threads 1` at once (A, as `sweep --jobs 2` runs its points), then two with `--threads 2` one "
    "after the other (B, as `sweep --jobs 1`), then A again; one period (600 steps) each from the "
    "same cached heap, with the run's observers. Wall: the pair's whole time (heap reads included); "
    "driven: each run's driven loop.",
    "",
    "| pair | threads per run | runs at once | wall of the pair (s) | driven loop of each run (s) | us per grain-step of each run | grain-steps per s of the pair |",
    "|---|---|---|---|---|---|---|",
]
for label, (x, y), (a, b), at_once in [
    ("A1", ("a1_x", "a1_y"), (t[0], t[1]), 2),
    ("B1", ("b1_x", "b1_y"), (t[1], t[2]), 1),
    ("A2", ("a2_x", "a2_y"), (t[2], t[3]), 2),
]:
    rx, ry = row(x), row(y)
    wall = b - a
    rate = 2 * 600 * 47000 / wall
    lines.append(
        f"| {label} | {rx[2]} | {at_once} | {wall:.0f} | {rx[0]:.0f}, {ry[0]:.0f} | "
        f"{rx[1]:.2f}, {ry[1]:.2f} | {rate / 1e3:.0f} k |"
    )
text = "\n".join(lines) + "\n"
open(f"{o}/sweep_throughput.md", "w").write(text)
print(text)
PY

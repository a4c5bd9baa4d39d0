#!/usr/bin/env python3
"""The preparation's stages after the pour at a larger step, against the pour's step, over seeds.

Usage: scripts/after-pour-dt.py [--out DIR] [--table OUT.md] [--grains N] [--seeds S]
                                [--dts DT1,DT2,...] [--scenario RON] [--set KEY=VALUE ...]

`grainspread prepare` of the scenario (default scenarios/quick.ron, its reduced preset, in a box
100 x 4 d with 6 shake periods) with N grains (default 400), for seeds 1..S (default 3), once at
the pour's step throughout (`preparation.after_pour_dt` unset) and once per DT (default
0.015,0.02,0.024: `--set preparation.after_pour_dt=DT`). Each heap is skipped when it is there
(run again to go on). One thread each (RAYON_NUM_THREADS=1). The binary is $GS, default
target/release/grainspread of this checkout.

The table (OUT.md, default DIR/after_pour_dt.md): per heap its W, H, core packing, slopes,
bottom-layer coverage, steps and wall time; per step the seeds' mean of W, H and phi, its
difference from the pour's step, and that difference over the seeds' standard deviation at the
pour's step (the noise): a step whose |difference| exceeds two standard deviations moves the heap.
"""
import argparse
import json
import os
import pathlib
import statistics
import subprocess
import sys
import time

REPO = pathlib.Path(__file__).resolve().parent.parent


def fail(msg):
    print(f"error: {msg}", file=sys.stderr)
    sys.exit(2)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", default=os.path.expanduser("~/grainspread-runs/after-pour-dt"))
    ap.add_argument("--table")
    ap.add_argument("--grains", type=int, default=400)
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--dts", default="0.015,0.02,0.024")
    ap.add_argument("--scenario", default=str(REPO / "scenarios/quick.ron"))
    ap.add_argument("--set", action="append", default=[], dest="sets")
    a = ap.parse_args()
    try:
        dts = [float(x) for x in a.dts.split(",")]
    except ValueError:
        fail(f"--dts: '{a.dts}' is not a comma-separated list of numbers")
    if a.grains < 1 or a.seeds < 2 or any(d <= 0 for d in dts):
        fail("--grains and every dt must be positive, --seeds at least 2 (the noise)")
    if not pathlib.Path(a.scenario).is_file():
        fail(f"--scenario: {a.scenario} is not a file")
    gs = os.environ.get("GS", str(REPO / "target/release/grainspread"))
    if not os.access(gs, os.X_OK):
        fail(f"no grainspread binary at {gs} (cargo build --release, or set GS)")
    out = pathlib.Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    env = dict(os.environ, RAYON_NUM_THREADS="1")
    base = [f"grains.heap=Count({a.grains})", "box.lx=100.0", "box.ly=4.0", "box.lz=30.0",
            "preparation.shake_periods=6.0", *a.sets]
    steps = [None, *dts]
    heaps = {}
    for dt in steps:
        for seed in range(1, a.seeds + 1):
            tag = f"s{seed}_{'pour' if dt is None else dt}"
            heap = out / f"{tag}.heap.json"
            sets = [*base, f"seed={seed}"] + ([] if dt is None else [f"preparation.after_pour_dt={dt}"])
            if not heap.is_file():
                args = ["prepare", a.scenario, "--quiet", "--out", str(heap)]
                for s in sets:
                    args += ["--set", s]
                t0 = time.time()
                with open(out / f"{tag}.log", "w") as f:
                    rc = subprocess.run([gs, *args], stdout=f, stderr=subprocess.STDOUT, env=env).returncode
                if rc != 0:
                    print(f"error: grainspread {' '.join(args)} exited {rc}; see {out / tag}.log",
                          file=sys.stderr)
                    sys.exit(rc)
                print(f"after-pour-dt: {tag}: {time.time() - t0:.0f} s", flush=True)
            heaps[(dt, seed)] = json.load(open(heap))["report"]

    label = lambda dt: "the pour's (unset)" if dt is None else f"{dt}"
    md = [
        "# The preparation after its pour at a larger step",
        "",
        f"Made by `scripts/after-pour-dt.py --grains {a.grains} --seeds {a.seeds} --dts {a.dts}`"
        + "".join(f" --set {s}" for s in a.sets)
        + f" on `{pathlib.Path(a.scenario).name}` (box 100 x 4 d, 6 shake periods, one thread a heap).",
        "`preparation.after_pour_dt` is the step of the shake, relax, open and final stages; the pour",
        "keeps the settling step. Wall times were taken beside other work and are indicative only.",
        "",
        "| after_pour_dt | seed | W (d) | H (d) | phi | slopes (deg) | coverage | steps after the pour | wall (s) |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for dt in steps:
        for seed in range(1, a.seeds + 1):
            r = heaps[(dt, seed)]
            after = sum(st["steps"] for st in r["stages"][1:])
            wall = sum(st["wall_s"] for st in r["stages"])
            md.append(
                f"| {label(dt)} | {seed} | {r['width']:.1f} | {r['height']:.3f} | {r['packing_fraction']:.4f} "
                f"| {r['slope_left_deg']:.1f} / {r['slope_right_deg']:.1f} | {r['bottom_layer_coverage']:.3f} "
                f"| {after} | {wall:.1f} |"
            )
    md += [
        "",
        "Seeds' mean, its difference from the pour's step, and that difference in units of the",
        "seeds' standard deviation at the pour's step (|.| > 2: the step moves the heap):",
        "",
        "| after_pour_dt | W mean | dW (sd) | H mean | dH (sd) | phi mean | dphi (sd) | steps after the pour (seed 1) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    q = {"W": "width", "H": "height", "phi": "packing_fraction"}
    ref = {k: [heaps[(None, s)][v] for s in range(1, a.seeds + 1)] for k, v in q.items()}
    sd = {k: statistics.stdev(v) for k, v in ref.items()}
    verdicts = []
    for dt in steps:
        row = [label(dt)]
        for k, v in q.items():
            vals = [heaps[(dt, s)][v] for s in range(1, a.seeds + 1)]
            mean, d = statistics.mean(vals), statistics.mean(vals) - statistics.mean(ref[k])
            z = d / sd[k] if sd[k] > 0 else float("nan")
            digits = 4 if k == "phi" else 3
            row += [f"{mean:.{digits}f}", f"{d:+.{digits}f} ({z:+.1f})"]
            if dt is not None and abs(z) > 2:
                verdicts.append(f"{k} at {dt}")
        row.append(str(sum(st["steps"] for st in heaps[(dt, 1)]["stages"][1:])))
        md.append("| " + " | ".join(row) + " |")
    md += ["", "Moved beyond two standard deviations: " + (", ".join(verdicts) if verdicts else "none") + "."]
    table = pathlib.Path(a.table) if a.table else out / "after_pour_dt.md"
    table.write_text("\n".join(md) + "\n")
    print("\n".join(md))
    print(f"after-pour-dt: wrote {table}")


if __name__ == "__main__":
    main()

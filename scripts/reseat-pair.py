#!/usr/bin/env python3
"""A heap reseated onto another plate against heaps prepared from scratch on it.

Usage: scripts/reseat-pair.py [--out DIR] [--table OUT.md] [--grains N] [--periods P]
                              [--lambdas L1,L2] [--scenario RON]

On the scenario (default scenarios/quick.ron, its reduced preset) with N grains (default 1000):
the heap prepared on the lambda 1 plate (seeds 1 and 2), then for each lambda (default 0.5,0.25)
two heaps prepared from scratch on that plate (seeds 1 and 2) and the lambda 1 seed-1 heap
reseated onto it (`grainspread prepare --reseat-from`). Then each of the three heaps on that
plate driven P periods (default 20) at Gamma 1.10, and `grainspread compare` of the reseated
run against the seed-1 run, with the seed-2 run as the noise. Every step is skipped when its
output is there (run again to go on). One thread each (RAYON_NUM_THREADS=1). The binary is
$GS, default target/release/grainspread of this checkout.

The table (OUT.md, default DIR/reseat_pair.md): per plate the heaps' W, H, core packing,
bottom-layer coverage, slopes and wall time, the differences of the reseated heap and of the
seed-2 heap from the seed-1 heap, and the driven comparison's verdicts.
"""
import argparse
import json
import os
import pathlib
import sys
import time

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent / "lib"))
import grainspread_call  # noqa: E402

REPO = grainspread_call.REPO


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", default=os.path.expanduser("~/grainspread-runs/reseat-pair"))
    ap.add_argument("--table")
    ap.add_argument("--grains", type=int, default=1000)
    ap.add_argument("--periods", type=float, default=20.0)
    ap.add_argument("--lambdas", default="0.5,0.25")
    ap.add_argument("--scenario", default=str(REPO / "scenarios/quick.ron"))
    a = ap.parse_args()
    try:
        lambdas = [float(x) for x in a.lambdas.split(",")]
    except ValueError:
        sys.exit(f"error: --lambdas: '{a.lambdas}' is not a comma-separated list of numbers")
    if a.grains < 1 or a.periods <= 0 or any(l <= 0 for l in lambdas):
        sys.exit("error: --grains, --periods and every lambda must be positive")
    gs = grainspread_call.binary()
    out = pathlib.Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    count = f"grains.heap=Count({a.grains})"

    def call(args, log):
        """Runs grainspread with args, its output into log; returns its wall seconds."""
        t0 = time.time()
        grainspread_call.call_or_exit(gs, args, out / log)
        return time.time() - t0

    def plate(l):
        return "Bumpy(lambda: 1.0)" if l == 1.0 else f"Bumpy(lambda: {l})"

    def heap(name, l, seed, reseat=None):
        path = out / f"{name}.heap.json"
        if not path.exists():
            args = ["prepare", a.scenario, "--set", count, "--set", f"plate={plate(l)}",
                    "--set", f"seed={seed}", "--out", str(path)]
            if reseat:
                args += ["--reseat-from", str(reseat)]
            print(f"reseat-pair: {name}", flush=True)
            call(args, f"{name}.log")
        return path

    def drive(h, l, seed):
        name = f"drv-{h.name.removesuffix('.heap.json')}"
        if not (out / "drv" / f"{name}.analysis" / "analysis.json").exists():
            print(f"reseat-pair: {name}", flush=True)
            call(["run", a.scenario, "--set", count, "--set", f"plate={plate(l)}",
                  "--set", f"seed={seed}", "--set", f'start=HeapFile("{h}")',
                  "--set", "drive.gamma=1.10", "--set", f"duration_periods={a.periods}",
                  "--set", f'name="{name}"', "--out", str(out / "drv")], f"{name}.log")
        return out / "drv" / f"{name}.analysis"

    base = heap("l1-s1", 1.0, 1)
    heap("l1-s2", 1.0, 2)
    rows, comparisons = [], []
    for l in lambdas:
        k = str(l).replace(".", "p")
        s1, s2 = heap(f"l{k}-s1", l, 1), heap(f"l{k}-s2", l, 2)
        r = heap(f"r{k}-s1", l, 1, reseat=base)
        rows.append((l, [("from scratch, seed 1", s1), ("from scratch, seed 2", s2),
                         ("reseated from lambda 1, seed 1", r)]))
        d1, d2, dr = drive(s1, l, 1), drive(s2, l, 2), drive(r, l, 1)
        name = f"reseat-l{k}"
        if not (out / "cmp" / name / "comparison.json").exists():
            call(["--out", str(out / "cmp"), "compare", "--name", name, "--reference", str(d1),
                  "--candidate", str(dr), "--noise", str(d2)], f"{name}.log")
        comparisons.append((l, json.loads((out / "cmp" / name / "comparison.json").read_text())))
    table = a.table or str(out / "reseat_pair.md")
    write_table(table, a, rows, comparisons, [("prepared on lambda 1, seed 1", base),
                                               ("prepared on lambda 1, seed 2", out / "l1-s2.heap.json")])
    print(f"reseat-pair: wrote {table}")


def report(path):
    return json.loads(pathlib.Path(path).read_text())["report"]


def fmt(v, spec):
    return "-" if v is None or v != v else format(v, spec)


def write_table(path, a, rows, comparisons, base):
    cols = [("width", "W (d)", ".1f"), ("height", "H (d)", ".2f"), ("packing_fraction", "phi core", ".3f"),
            ("bottom_layer_coverage", "bottom layer coverage", ".3f")]
    lines = [
        "# A heap reseated onto another plate against heaps prepared from scratch on it",
        "",
        f"Made by `scripts/reseat-pair.py --grains {a.grains} --periods {a.periods:g} --lambdas {a.lambdas}` "
        f"on `{pathlib.Path(a.scenario).name}` (its preparation preset), one thread per step. The reseated heap is "
        "the lambda 1 seed-1 heap put onto the plate by `grainspread prepare --reseat-from` (grains shifted as one "
        "in z to rest on the plate, then the final relaxation). \"wall\" is the whole preparation's wall time, the "
        "reseat's its final relaxation only. Differences are against the seed-1 heap from scratch on the same plate; "
        "the seed-2 heap's difference is the noise.",
        "",
        "| plate | heap | " + " | ".join(c[1] for c in cols) + " | slopes (deg) | wall (s) |",
        "|---|---|" + "---|" * (len(cols) + 2),
    ]

    def line(l, label, r):
        vals = " | ".join(fmt(r.get(k), s) for k, _, s in cols)
        wall = r["stages"][4]["wall_s"] if r["protocol"].startswith("reseated") else r["wall_s"]
        return (f"| {l:g} | {label} | {vals} | {fmt(r.get('slope_left_deg'), '.1f')} / "
                f"{fmt(r.get('slope_right_deg'), '.1f')} | {wall:.1f} |")

    for label, p in base:
        lines.append(line(1.0, label, report(p)))
    for l, heaps in rows:
        rs = [report(p) for _, p in heaps]
        for (label, _), r in zip(heaps, rs):
            lines.append(line(l, label, r))
        for who, r in (("seed 2 - seed 1 (noise)", rs[1]), ("reseated - seed 1", rs[2])):
            diffs = " | ".join(fmt(None if r[k] is None or rs[0][k] is None else r[k] - rs[0][k], "+" + s)
                               for k, _, s in cols)
            lines.append(f"| {l:g} | {who} | {diffs} | | |")
    lines += ["", f"Driven {a.periods:g} periods at Gamma 1.10 from each heap (`grainspread compare`: the reseated "
              "run against the seed-1 run, the seed-2 run the noise; period means):", "",
              "| plate | quantity | reseated: mean / max rel. difference | noise: mean / max | verdict |",
              "|---|---|---|---|---|"]
    for l, c in comparisons:
        for q in c["quantities"]:
            verdict = "within the noise" if q["within_noise"] else "OUTSIDE the noise"
            lines.append(f"| {l:g} | {q['name']} | {100 * q['candidate_mean_abs_rel']:.2f} % / "
                         f"{100 * q['candidate_max_abs_rel']:.2f} % | {100 * q['noise_mean_abs_rel']:.2f} % / "
                         f"{100 * max(q['noise_runs_max_abs_rel']):.2f} % | {verdict} |")
        for e in c["exponents"]:
            if e["reference"] is None:
                continue
            cand, noise = e["candidate"], (e["noise"] or [None])[0]
            verdict = ("within the noise" if e["within_noise"] else
                       "OUTSIDE the noise" if e["within_noise"] is not None else "-")
            lines.append(f"| {l:g} | {e['name']} (seed 1: {e['reference']['value']:.3f}) | "
                         f"{fmt(cand and cand['value'], '.3f')} | {fmt(noise and noise['value'], '.3f')} | {verdict} |")
    pathlib.Path(path).write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""Whether a heap stands on the smooth plate (lambda 0), and what it takes.

Usage: scripts/smooth-heap.py [--out DIR] [--table OUT.md] [--grains N] [--periods P] [--scenario RON]

On the scenario (default scenarios/quick.ron, its reduced preset) with N grains (default 1000):
the heap prepared on the lambda 1 plate (seed 1), then that heap reseated onto the smooth plate
(`grainspread prepare --reseat-from`) with the study's contact model and with each variant of
the grain/plate contact below (one `--set` each), and heaps prepared from scratch on the smooth
plate with rolling resistance at the plate. Then the heap from scratch with mu_r 0.1 at the plate
driven P periods (default 20) at Gamma 1.10 with and without that rolling resistance, beside
the lambda 1 heap driven on its plate. Every step is skipped when its heap is there (run
again to go on). One thread each (RAYON_NUM_THREADS=1). The binary is $GS, default
target/release/grainspread of this checkout.

The table (OUT.md, default DIR/smooth_heap.md): per heap its final relaxation (converged or
not, its length, the kinetic energy per grain at its end) and its W, H, slopes and bottom-layer
coverage, its W over the lambda 1 heap's, beside the lambda 1 heap it came from; per driven run W at t = 0, t0 = 5 T and the end, the grain-centre
width at the end (the peer's rule: a one-grain-thick layer or lone grains rolled out from the
droplet widen the floor rule's W, not this)
and m over the first regime. A heap
"stands" when its final relaxation converged (the scenario's ke_threshold held for steady_time:
the protocol's own criterion, the study's "small and steady"); one that did not is still
spreading at relax_max_time.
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

# (name, what it is, the --set that makes it; None: the study's model as the scenario has it).
RESEATS = [
    ("r-study", "the study's model (hook_mode Full, no rolling resistance)", None),
    ("r-restitution", "hook_mode Restitution (rapier's Coulomb friction, no e_t)", "solver.hook_mode=Restitution"),
    ("r-impact", "impact_speed 0.1 (slow new contacts keep mu_p)", "solver.impact_speed=0.1"),
    ("r-plate-impact", "plate_impact_speed 0.1", "solver.plate_impact_speed=0.1"),
    ("r-roll-gg-0.1", "rolling resistance grain/grain mu_r 0.1", "contacts.rolling.grain_grain=0.1"),
    ("r-roll-gp-0.02", "rolling resistance grain/plate mu_r 0.02", "contacts.rolling.grain_plate=0.02"),
    ("r-roll-gp-0.05", "rolling resistance grain/plate mu_r 0.05", "contacts.rolling.grain_plate=0.05"),
    ("r-roll-gp-0.1", "rolling resistance grain/plate mu_r 0.1", "contacts.rolling.grain_plate=0.1"),
]
SCRATCH = [
    ("s-study", "from scratch, the study's model", None),
    ("s-roll-gp-0.05", "from scratch, rolling resistance grain/plate mu_r 0.05", "contacts.rolling.grain_plate=0.05"),
    ("s-roll-gp-0.1", "from scratch, rolling resistance grain/plate mu_r 0.1", "contacts.rolling.grain_plate=0.1"),
]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", default=os.path.expanduser("~/grainspread-runs/smooth-heap"))
    ap.add_argument("--table")
    ap.add_argument("--grains", type=int, default=1000)
    ap.add_argument("--periods", type=float, default=20.0)
    ap.add_argument("--scenario", default=str(REPO / "scenarios/quick.ron"))
    a = ap.parse_args()
    if a.grains < 1 or a.periods <= 0:
        sys.exit("error: --grains and --periods must be positive")
    gs = grainspread_call.binary()
    out = pathlib.Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    count = f"grains.heap=Count({a.grains})"

    def heap(name, plate, sets, reseat=None):
        """The heap's report, or the preparation's error line (kept in NAME.error) when it failed."""
        path, failed = out / f"{name}.heap.json", out / f"{name}.error"
        if failed.exists():
            return failed.read_text().strip()
        if not path.exists():
            args = ["prepare", a.scenario, "--set", count, "--set", f"plate={plate}",
                    "--set", "seed=1", "--out", str(path)]
            for s in sets:
                args += ["--set", s]
            if reseat:
                args += ["--reseat-from", str(reseat)]
            print(f"smooth-heap: {name}", flush=True)
            t0 = time.time()
            rc = grainspread_call.call(gs, args, out / f"{name}.log")
            if rc == 1:
                lines = (out / f"{name}.log").read_text().splitlines()
                error = next((l.strip() for l in lines if l.startswith("error")), f"exit {rc}")
                failed.write_text(error + "\n")
                return error
            if rc != 0:
                sys.exit(f"error: grainspread {' '.join(args)} exited {rc}; see {out / name}.log")
            print(f"smooth-heap: {name} in {time.time() - t0:.0f} s", flush=True)
        return json.loads(path.read_text())["report"]

    base = heap("l1", "Bumpy(lambda: 1.0)", [])
    rows = [("prepared on lambda 1 (the reseats' origin)", base)]
    for name, what, s in RESEATS:
        rows.append((f"reseated: {what}", heap(name, "Smooth", [s] if s else [], reseat=out / "l1.heap.json")))
    for name, what, s in SCRATCH:
        rows.append((what, heap(name, "Smooth", [s] if s else [])))
    drives = []
    if isinstance(rows[-1][1], dict):
        roll = "contacts.rolling.grain_plate=0.1"
        for name, what, plate, h, sets in [
            ("d-smooth-study", "smooth, driven with the study's model (no rolling resistance)", "Smooth", "s-roll-gp-0.1", []),
            ("d-smooth-roll-gp-0.1", "smooth, driven with mu_r 0.1 at the plate", "Smooth", "s-roll-gp-0.1", [roll]),
            ("d-l1", "lambda 1, the study's model", "Bumpy(lambda: 1.0)", "l1", []),
        ]:
            drives.append((what, drive(a, gs, out, count, name, plate, out / f"{h}.heap.json", sets)))
    table = pathlib.Path(a.table or out / "smooth_heap.md")
    write_table(table, a, base, rows, drives)
    print(f"smooth-heap: wrote {table}")


def drive(a, gs, out, count, name, plate, heap, sets):
    """The analysis of `heap` driven a.periods periods at Gamma 1.10 (run when not there)."""
    path = out / "drv" / f"{name}.analysis" / "analysis.json"
    if not path.exists():
        args = ["run", a.scenario, "--set", count, "--set", f"plate={plate}", "--set", "seed=1",
                "--set", f'start=HeapFile("{heap}")', "--set", "drive.gamma=1.10",
                "--set", f"duration_periods={a.periods}", "--set", f'name="{name}"', "--out", str(out / "drv")]
        for s in sets:
            args += ["--set", s]
        print(f"smooth-heap: {name}", flush=True)
        grainspread_call.call_or_exit(gs, args, out / f"{name}.log")
    return json.loads(path.read_text())


def fmt(v, spec):
    return "-" if v is None or v != v else format(v, spec)


def write_table(path, a, base, rows, drives):
    lines = [
        "# Whether a heap stands on the smooth plate",
        "",
        f"Made by `scripts/smooth-heap.py --grains {a.grains}` on `{pathlib.Path(a.scenario).name}` (its "
        "preparation preset: the final relaxation ends when the kinetic energy per grain stays below its "
        "ke_threshold for steady_time, else at relax_max_time), one thread each. The reseats put the lambda 1 "
        "heap onto the smooth plate and relax it there; the heaps from scratch go through the whole protocol "
        "on it. A heap **stands** when its final relaxation converged (the protocol's own criterion); one "
        "that did not is still spreading when relax_max_time ends it.",
        "",
        "| heap | final relaxation | KE/grain at its end | W (d) | W / W(lambda 1) | H (d) | slopes (deg) | bottom layer coverage | stands |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for label, r in rows:
        if isinstance(r, str):
            lines.append(f"| {label} | failed: {r.replace('|', '/')} | | | | | | | no |")
            continue
        final = r["stages"][-1]
        conv = "converged" if final.get("converged") else "NOT converged"
        stands = "(origin)" if r is base else ("yes" if final.get("converged") else "no")
        lines.append(
            f"| {label} | {conv}, {final['time']:.1f} time units | {final['ke_end']:.2e} | {fmt(r['width'], '.1f')} "
            f"| {fmt(r['width'] / base['width'], '.2f')} "
            f"| {fmt(r['height'], '.2f')} | {fmt(r.get('slope_left_deg'), '.1f')} / {fmt(r.get('slope_right_deg'), '.1f')} "
            f"| {fmt(r.get('bottom_layer_coverage'), '.3f')} | {stands} |")
    if drives:
        lines += [
            "",
            f"Driven {a.periods:g} periods at Gamma 1.10 (the floor rule's W; the grain-centre width at the end; m of "
            "W - W(t0) over the first regime):",
            "",
            "| run | W(0) (d) | W(5 T) (d) | W at the end (d) | its gain (d) | grain-centre width at the end (d) | H at the end (d) | m |",
            "|---|---|---|---|---|---|---|---|",
        ]
        for what, an in drives:
            sp, f, l = an["spreading"], an["first"], an["last"]
            m = (sp.get("first") or {}).get("exponent")
            lines.append(
                f"| {what} | {f['width']:.1f} | {fmt(sp.get('w0'), '.1f')} | {l['width']:.1f} | {l['width'] - f['width']:+.1f} "
                f"| {fmt(l.get('width_centre'), '.1f')} | {l['height']:.2f} | {fmt(m, '.3f')} |")
    path.write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()

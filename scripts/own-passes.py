#!/usr/bin/env python3
"""Our own passes of the driven step, build against build, at one size.

Usage: scripts/own-passes.py OUT.md BUILD=SCALE.json [BUILD=SCALE.json ...]
Each SCALE.json is the JSON `grainspread bench-scale --grains N --periods P --table X.md` writes
beside X.md, run by one build of grainspread on the same cached heap; a BUILD named more than once
is a repeat. Per stage: us per grain-step of every repeat and their mean per build, and the change
of each build's mean against the first build's. The hooks are thread time summed over the threads
that ran them (as bench-scale reports them); the rest is wall time.
"""
import json
import sys

STAGES = [
    ("hooks", "ours: hooks (thread time, inside narrow phase)"),
    ("periodic", "ours: periodic images"),
    ("watchdog", "ours: watchdog"),
    ("basal", "ours: basal force"),
    ("narrow_phase", "rapier: narrow phase (incl. hooks)"),
    ("solver", "rapier: solver"),
    ("rapier_step", "rapier: whole step"),
]


def main():
    if len(sys.argv) < 3:
        print(__doc__, file=sys.stderr)
        sys.exit(2)
    out, pairs = sys.argv[1], sys.argv[2:]
    builds = {}
    for p in pairs:
        name, _, path = p.partition("=")
        with open(path) as f:
            builds.setdefault(name, []).append(json.load(f)["rows"][0])
    names = list(builds)
    grains = {r["grains"] for rs in builds.values() for r in rs}
    if len(grains) != 1:
        print(f"error: the tables are of different sizes: {sorted(grains)}", file=sys.stderr)
        sys.exit(2)
    n = grains.pop()

    def per(r, key):
        return 1e6 * r["times"][key] / (r["times"]["steps"] * r["grains"])

    rows = [(label, lambda r, k=key: per(r, k)) for key, label in STAGES]
    rows.append(("whole driven loop (wall)", lambda r: r["us_per_grain_step_wall"]))
    lines = [
        f"# Our own passes at {n} grains, build against build",
        "",
        "Made by `scripts/own-passes.py " + " ".join(sys.argv[1:]) + "` from `grainspread "
        "bench-scale` runs of each build on the same cached heap, one after another (repeats "
        "interleaved). Cells: us per grain-step, each repeat and (in bold) their mean; the last "
        f"columns the change of each build's mean against `{names[0]}`. The hooks are thread time "
        "summed over both threads; every other row is wall time.",
        "",
        "| stage | " + " | ".join(f"{b} ({len(builds[b])} runs)" for b in names)
        + "".join(f" | {b} against {names[0]}" for b in names[1:]) + " |",
        "|---|" + "---|" * (2 * len(names) - 1),
    ]
    for label, f in rows:
        means = {b: sum(f(r) for r in builds[b]) / len(builds[b]) for b in names}
        cells = [
            ", ".join(f"{f(r):.3f}" for r in builds[b]) + f" (**{means[b]:.3f}**)" for b in names
        ]
        change = [f"{100 * (means[b] / means[names[0]] - 1):+.1f} %" for b in names[1:]]
        lines.append(f"| {label} | " + " | ".join(cells + change) + " |")
    text = "\n".join(lines) + "\n"
    with open(out, "w") as fh:
        fh.write(text)
    print(text)


if __name__ == "__main__":
    main()

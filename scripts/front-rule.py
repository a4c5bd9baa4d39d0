#!/usr/bin/env python3
"""How the W gain of the peer tier depends on where the width rule puts the droplet's edge.

Usage: scripts/front-rule.py OUT.md --omega W SIDE:SEED:DT:DIR [SIDE:SEED:DT:DIR ...]
Each DIR holds one run's LAMMPS text dumps (`grainspread export X.mcap --out DIR` for ours; the
peer's `dump.vib.<step>` of `validate --tier peer --lammps`, with its `start.data` beside them or
in DIR/..); W is the drive's angular frequency (period 2 pi / W, as the tier's t/T; the peer's
heap at Gamma 1.10 is driven at 1.05); DT is the run's time step (t = TIMESTEP x DT). Grains are type 1 where the dump has
types (the others are plate spheres, whose mean z is z0), else every atom (z0 from start.data's
type-2 atoms). DIR may instead be a profiles file (`t,x,z` rows, gzipped: the peer's own
`validation/peer/quarter/gamma1.10-profiles.csv.gz`, its centre-rule bins every 0.5 time units;
DT is then ignored). The profile is the peer's centre rule (src/analysis/centre_rule.rs: bins of 2.4 r_max
= 1.2 d from the leftmost centre, each bin's highest centre above z0). The edge rules:
  floor F: the peer's rule with floor bins z <= F x min z (F = 1.2 is the tier's W);
  depth Z: the innermost bins, from the centroid out, whose highest centre is at most Z d above z0
           (the droplet's edge where it thins below a height, whatever its thinnest bin).
Per rule: the W gain from period 5 to period 18 (period means, as the tier), each run and each
side's mean over its seeds, and ours / the peer's - 1.
"""
import glob
import math
import os
import sys

CELL = 1.2
FLOORS = [1.2, 1.5, 2.0]
DEPTHS = [1.5, 2.0, 3.0, 4.0]
GAIN_FROM, GAIN_TO = 5, 18


def read_dump(path):
    with open(path) as f:
        lines = f.read().split("\n")
    step = int(lines[1])
    i = lines.index(next(l for l in lines if l.startswith("ITEM: ATOMS")))
    cols = lines[i].split()[2:]
    ix, iz = cols.index("x"), cols.index("z")
    it = cols.index("type") if "type" in cols else None
    grains, plate = [], []
    for l in lines[i + 1:]:
        v = l.split()
        if not v:
            continue
        p = (float(v[ix]), float(v[iz]))
        if it is not None and v[it] != "1":
            plate.append(p[1])
        else:
            grains.append(p)
    return step, grains, plate


def data_z0(d):
    for p in (os.path.join(d, "start.data"), os.path.join(d, "..", "start.data")):
        if os.path.isfile(p):
            with open(p) as f:
                lines = f.read().split("\n")
            i = next(k for k, l in enumerate(lines) if l.startswith("Atoms"))
            z = []
            for l in lines[i + 2:]:
                v = l.split()
                if v and not v[0][0].isdigit():
                    break  # the next section (Velocities)
                if len(v) >= 7 and v[1] == "2":
                    z.append(float(v[6]))
            return sum(z) / len(z)
    sys.exit(f"error: {d}: no start.data beside the dumps (the peer's plate height)")


def profile(grains, z0):
    x_min = min(x for x, _ in grains)
    top = {}
    for x, z in grains:
        k = int((x - x_min) // CELL)
        top[k] = max(top.get(k, -math.inf), z - z0)
    return [(x_min + (k + 0.5) * CELL, top[k]) for k in sorted(top)]


def centroid(bins, z_min):
    w = sum(z - z_min for _, z in bins)
    return sum(x * (z - z_min) for x, z in bins) / w if w > 0 else sum(x for x, _ in bins) / len(bins)


def width(bins, edge):
    """W between the innermost bins on either side of the centroid for which edge(z) holds."""
    z_min = min(z for _, z in bins)
    xc = centroid(bins, z_min)
    lo = max((k for k, b in enumerate(bins) if b[0] < xc and edge(b[1], z_min)), default=0)
    hi = min((k for k, b in enumerate(bins) if b[0] > xc and edge(b[1], z_min)), default=len(bins) - 1)
    return bins[hi][0] - bins[lo][0]


RULES = [(f"floor {f}", (lambda f: lambda z, m: z <= f * m)(f)) for f in FLOORS] + [
    (f"depth {z} d", (lambda h: lambda z, m: z <= h)(z)) for z in DEPTHS
]


def profiles_file(path):
    """(t, bins) of a `t,x,z` profiles file, in the order of its rows."""
    import gzip

    frames = {}
    with gzip.open(path, "rt") as f:
        next(f)
        for line in f:
            t, x, z = (float(v) for v in line.split(","))
            frames.setdefault(t, []).append((x, z))
    return sorted(frames.items())


def frames_of(d, dt):
    """(t, centre profile) of every frame of a run."""
    if os.path.isfile(d):
        yield from profiles_file(d)
        return
    files = sorted(glob.glob(os.path.join(d, "*.dump")) + glob.glob(os.path.join(d, "dump.vib.*")))
    if not files:
        sys.exit(f"error: {d}: no dumps")
    z0_data = None
    for path in files:
        step, grains, plate = read_dump(path)
        if plate:
            z0 = sum(plate) / len(plate)
        else:
            z0_data = z0_data if z0_data is not None else data_z0(d)
            z0 = z0_data
        yield step * dt, profile(grains, z0)


def run_gains(d, dt, period):
    sums = {name: {} for name, _ in RULES}
    frames = 0
    for t, bins in frames_of(d, dt):
        frames += 1
        k = int(t / period + 1e-9)
        for name, edge in RULES:
            s = sums[name].setdefault(k, [0.0, 0])
            s[0] += width(bins, edge)
            s[1] += 1
    out = {}
    for name, _ in RULES:
        m = {k: s / n for k, (s, n) in sums[name].items()}
        out[name] = (m[GAIN_TO] - m[GAIN_FROM]) if GAIN_FROM in m and GAIN_TO in m else None
    return out, frames


def main():
    args = sys.argv[1:]
    if len(args) < 4 or args[1] != "--omega":
        print(__doc__, file=sys.stderr)
        sys.exit(2)
    out, omega, specs = args[0], float(args[2]), args[3:]
    period = 2 * math.pi / omega
    runs = []
    for spec in specs:
        side, seed, dt, d = spec.split(":", 3)
        gains, frames = run_gains(d, float(dt), period)
        runs.append((side, seed, gains, frames))
        print(f"{side} seed {seed}: {frames} frames", file=sys.stderr)
    sides = []
    for side, *_ in runs:
        if side not in sides:
            sides.append(side)
    lines = [
        f"# The W gain against the width rule's edge, drive at w = {omega}",
        "",
        "Made by `scripts/front-rule.py " + " ".join(args) + "`. W gain: the mean W of period "
        f"{GAIN_TO} minus that of period {GAIN_FROM} (d). Rules: `floor F` the peer's centre rule "
        "with floor bins at most F x the lowest bin (F = 1.2 is the tier's W); `depth Z` the "
        "droplet's edge at the innermost bins whose highest grain centre is at most Z d above the "
        "plate spheres' centres.",
        "",
        "| rule | " + " | ".join(f"{s} seed {n}" for s, n, _, _ in runs) + " | "
        + " | ".join(f"{s} mean" for s in sides) + (" | " + f"{sides[0]} / {sides[1]} - 1" if len(sides) == 2 else "") + " |",
        "|---|" + "---|" * (len(runs) + len(sides) + (1 if len(sides) == 2 else 0)),
    ]
    for name, _ in RULES:
        cells = [("-" if g[name] is None else f"{g[name]:.1f}") for _, _, g, _ in runs]
        means = []
        for s in sides:
            v = [g[name] for side, _, g, _ in runs if side == s and g[name] is not None]
            means.append(sum(v) / len(v) if v else None)
        cells += ["-" if m is None else f"{m:.1f}" for m in means]
        if len(sides) == 2:
            a, b = means
            cells.append("-" if a is None or not b else f"{100 * (a / b - 1):+.1f} %")
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    text = "\n".join(lines) + "\n"
    with open(out, "w") as f:
        f.write(text)
    print(text)


if __name__ == "__main__":
    main()

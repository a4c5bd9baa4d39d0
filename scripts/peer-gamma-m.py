#!/usr/bin/env python3
"""The first regime's exponent m, the peer (LAMMPS) against us on the peer's own heap, by Gamma.

usage: peer-gamma-m.py OUT.md PEER_2.47_DUMPS_DIR (writes OUT_peer_gamma2.47_HW.csv too) OURS_2.47_SERIES[:LABEL] [OURS_2.47_SERIES[:LABEL] ...]

The peer's heap (`validation/peer/quarter/settled-quarter.data.gz`, 11,958 grains, 15 d high)
driven at Gamma 1.10 (the peer's stored run, `quarter/gamma1.10-HW.csv`; ours: the peer tier's
`validation/peer/tier/peer_tier.csv`) and at Gamma 2.47 (the peer: `in.vibrate -var w 1.5716` with dumps
every 0.5 time units, `id radius x z`; ours: `grainspread run validation/peer/quarter_gamma_1.10.ron
--set drive.omega=1.5716 ...`, its `series.csv`). W by the peer's grain-centre rule for both codes
(`validation/peer/quarter/README.md`; ours is `W_centre`, `src/analysis/centre_rule.rs`,
which reproduces the peer's file to the last digit). Period means over k <= t/T < k + 1 (as the
peer tier), W(t0) interpolated at t0 = 5 T, m the least-squares slope of log(W - W(t0)) against
log(t/T - 5) over 0.5 <= t/T - 5 <= 14.5 (the peer's 1.10 run is 20 T long; the study's window is
16 T). m's sensitivity to W(t0): the slope again with W(t0) moved by -1 and +1 d (less than one
profile bin, 1.2 d).
"""
import csv
import glob
import math
import os
import sys

import numpy as np

CELL = 1.2  # 2 r_max, d
FLOOR = 1.2
T0 = 5.0
WINDOW = (0.5, 14.5)


def centre_hw(xz):
    """H, W of one frame by the peer's rule (grain centres (x, z), z above the plate sphere centres)."""
    x_min = min(x for x, _ in xz)
    x_max = max(x for x, _ in xz)
    n = int(math.floor((x_max - x_min) / CELL)) + 1
    top = [-math.inf] * n
    for x, z in xz:
        k = min(int(math.floor((x - x_min) / CELL)), n - 1)
        top[k] = max(top[k], z)
    bins = [(x_min + (k + 0.5) * CELL, z) for k, z in enumerate(top) if math.isfinite(z)]
    z_min = min(z for _, z in bins)
    wsum = sum(z - z_min for _, z in bins)
    x_c = sum(x * (z - z_min) for x, z in bins) / wsum
    lo = max([k for k, (x, z) in enumerate(bins) if x < x_c and z <= FLOOR * z_min], default=0)
    hi = min([k for k, (x, z) in enumerate(bins) if x > x_c and z <= FLOOR * z_min],
             default=len(bins) - 1)
    span = [z for _, z in bins[lo:hi + 1]]
    return max(span) - min(span), bins[hi][0] - bins[lo][0]


def peer_dumps(folder, period):
    """(t/T, W) of every dump `dump.vib.<step>` in folder (dt 1e-4)."""
    out = []
    for f in glob.glob(os.path.join(folder, "dump.vib.*")):
        step = int(f.rsplit(".", 1)[1])
        with open(f) as fh:
            lines = fh.read().split("\n")
        start = next(i for i, l in enumerate(lines) if l.startswith("ITEM: ATOMS")) + 1
        xz = [(float(s[2]), float(s[3])) for s in (l.split() for l in lines[start:]) if len(s) >= 4]
        h, w = centre_hw(xz)
        out.append((step * 1e-4 / period, w, h))
    return sorted(out)


def period_means(tw):
    t = np.array([a for a, _ in tw])
    w = np.array([b for _, b in tw])
    out = []
    for k in range(int(t.max()) + 1):
        s = w[(t >= k - 1e-9) & (t < k + 1 - 1e-9)]
        if len(s):
            out.append((k + 0.5, s.mean()))
    return out


def m_of(means, shift=0.0):
    tc = np.array([a for a, _ in means])
    w = np.array([b for _, b in means])
    w0 = np.interp(T0, tc, w) + shift
    tau = tc - T0
    sel = (tau >= WINDOW[0]) & (tau <= WINDOW[1]) & (w - w0 > 0)
    if sel.sum() < 3:
        return float("nan"), w0, 0
    p = np.polyfit(np.log(tau[sel]), np.log(w[sel] - w0), 1)
    return p[0], w0, int(sel.sum())


def gain(means, a=5, b=18):
    d = dict((int(c - 0.5), w) for c, w in means)
    return d.get(b, float("nan")) - d.get(a, float("nan"))


def series_csv(path, period_col="t_over_T", w_col="W_centre"):
    with open(path) as fh:
        return [(float(r[period_col]), float(r[w_col])) for r in csv.DictReader(fh)]


def main():
    if len(sys.argv) < 4:
        print(__doc__, file=sys.stderr)
        sys.exit(2)
    out, dumps, ours = sys.argv[1], sys.argv[2], sys.argv[3:]
    top = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
    rows = []
    # Gamma 1.10: the peer's stored run and the peer tier's period means of ours.
    peer110 = series_csv(os.path.join(top, "validation/peer/quarter/gamma1.10-HW.csv"), "t_over_T", "W")
    rows.append(("1.10", "peer (LAMMPS, dt 1e-4), `quarter/gamma1.10-HW.csv`", period_means(peer110)))
    with open(os.path.join(top, "validation/peer/tier/peer_tier.csv")) as fh:
        ours110 = [(int(r["period"]) + 0.5, float(r["W_ours"])) for r in csv.DictReader(fh)]
    rows.append(("1.10", "ours, the peer tier (dt 0.01 / 4 substeps), `validation/peer/tier/peer_tier.csv`", ours110))
    # Gamma 2.47.
    period = 2 * math.pi / 1.5716
    peer247 = peer_dumps(dumps, period)
    # The peer's H and W by its rule, kept beside the report (the dumps stay outside the work tree).
    hw = os.path.splitext(out)[0] + "_peer_gamma2.47_HW.csv"
    with open(hw + ".partial", "w") as fh:
        fh.write("t,t_over_T,H,W\n")
        for t, w, h in peer247:
            fh.write(f"{t * period:.3f},{t:.4f},{h:.4f},{w:.4f}\n")
    os.replace(hw + ".partial", hw)
    rows.append(("2.47", f"peer (LAMMPS, dt 1e-4), {len(peer247)} dumps (H, W: `{os.path.basename(hw)}`)",
                 period_means([(t, w) for t, w, _ in peer247])))
    for spec in ours:
        path, _, label = spec.partition(":")
        rows.append(("2.47", label or ("ours, " + path), period_means(series_csv(path))))
    md = ["# The first regime's m on the peer's heap: the peer against us at Gamma 1.10 and 2.47", "",
          "Generated by `scripts/peer-gamma-m.py` (its docstring says how each number is had). The peer's",
          "heap (11,958 grains, W 112 d, H 15 d, Ly 10 d, lambda 1), W by the peer's grain-centre rule for",
          f"both codes; m over {WINDOW[0]} <= t/T - 5 <= {WINDOW[1]} on period means, W(t0) at t0 = 5 T.",
          "The Gamma 2.47 runs (2026-12-22; outputs in `$HOME/grainspread-runs/peer-2.47/`):", "",
          "- peer: `mpirun -np 1 --allow-run-as-root lmp -in in.vibrate -var data settled-quarter.data -var w 1.5716 "
          "-var nrun 880000 -var ndump 5000 -var dprefix dumps/dump.vib` (the peer's inputs copied unchanged from "
          "`validation/peer/lammps/`; 22 T, 2,356 s on 1 rank)",
          "- ours: `RAYON_NUM_THREADS=1 grainspread run validation/peer/quarter_gamma_1.10.ron --out $HOME/grainspread-runs/peer-2.47/ours-dt003 "
          "--set name='\"peer_quarter_gamma_2.47\"' --set drive.omega=1.5716 --set duration_periods=22 --set solver.dt=0.03 "
          "--set solver.substeps=6 --set solver.soft_ccd=0.1 --set solver.contact_damping=2` (22 T, 991 s on 1 thread), and "
          "the same without the four solver settings (the defaults, dt 0.01 / 4 substeps; `--out .../ours-dt001`)", "",
          "| Gamma | run | periods | W(t0) (d) | W gain 5 T -> 18 T (d) | m | m, W(t0) - 1 d | m, W(t0) + 1 d |",
          "|---|---|---|---|---|---|---|---|"]
    for g, label, means in rows:
        m, w0, n = m_of(means)
        lo, _, _ = m_of(means, -1.0)
        hi, _, _ = m_of(means, +1.0)
        md.append(f"| {g} | {label} | {len(means)} | {w0:.1f} | {gain(means):.1f} | **{m:.3f}** ({n} means) "
                  f"| {lo:.3f} | {hi:.3f} |")
    text = "\n".join(md) + "\n"
    tmp = out + ".partial"
    with open(tmp, "w") as fh:
        fh.write(text)
    os.replace(tmp, out)
    print(text)


if __name__ == "__main__":
    main()

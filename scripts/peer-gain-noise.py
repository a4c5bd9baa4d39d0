#!/usr/bin/env python3
"""The W gain of each peer-tier run (period 18 minus period 5, centre rule) beside its noise.

Reads the period-mean tables of validation/peer/tier/peer_tier.md (ours and the peer's) and of every
validation/peer_levers_*.md, fits a quadratic in the period to the period means of periods
3-19 (past the first transient), and takes the scatter of the period means about it as the
noise of one period mean (sigma_p); the gain's noise is then sqrt(2) sigma_p. Prints the table
and writes validation/peer_levers_gain_noise.md.

Usage: scripts/peer-gain-noise.py   (from the repository root)
"""
import glob
import os
import re
import sys

import numpy as np

ROW = re.compile(r"^\| (\d+) \| ([-\d.]+) \| ([-\d.]+) \|")


def period_means(path):
    """(ours, the peer's) W period means, centre rule, from a tier report's period table."""
    ours, peer = [], []
    with open(path) as f:
        for line in f:
            m = ROW.match(line)
            if m:
                ours.append(float(m.group(2)))
                peer.append(float(m.group(3)))
    if len(ours) < 19:
        sys.exit(f"{path}: {len(ours)} period rows, 19 or more needed")
    return np.array(ours), np.array(peer)


def gain_and_noise(w):
    k = np.arange(len(w))
    sel = k >= 3
    fit = np.polyfit(k[sel], w[sel], 2)
    sigma = (w[sel] - np.polyval(fit, k[sel])).std(ddof=3)
    return w[18] - w[5], np.polyval(fit, 18) - np.polyval(fit, 5), sigma, np.sqrt(2) * sigma


def main():
    runs = []
    ours, peer = period_means("validation/peer/tier/peer_tier.md")
    runs.append(("the peer (LAMMPS)", "validation/peer/quarter/", peer))
    runs.append(("defaults (`hook_mode: Full`)", "validation/peer/tier/peer_tier.md", ours))
    for p in sorted(glob.glob("validation/peer_levers_*.md")):
        if p.endswith("gain_noise.md"):
            continue
        with open(p) as f:
            title = next(l for l in f if l.startswith("# ")).split(":", 1)[1].strip()
        runs.append((title.split(" (")[0], p, period_means(p)[0]))
    head = (
        "| run | W gain 5 T -> 18 T (d) | gain of the smooth fit (d) | sigma of a period mean (d) "
        "| sigma of the gain (d) | gain - peer's, in sigmas | report |\n|---|---|---|---|---|---|---|"
    )
    peer_gain, _, _, peer_sigma = gain_and_noise(peer)
    lines = [head]
    for name, src, w in runs:
        g, gf, s, sg = gain_and_noise(w)
        z = (g - peer_gain) / np.hypot(sg, peer_sigma)
        lines.append(f"| {name} | {g:.1f} | {gf:.1f} | {s:.2f} | {sg:.1f} | {z:+.1f} | `{src}` |")
    table = "\n".join(lines)
    print(table)
    text = (
        "<!-- Written by `scripts/peer-gain-noise.py` from the period tables of "
        "validation/peer/tier/peer_tier.md and validation/peer_levers_*.md. -->\n"
        "# The peer tier's W gain and its noise, run by run\n\n"
        "W by the peer's grain-centre rule, period means; the gain is period 18 minus period 5. "
        "The noise of one period mean is the scatter of periods 3-19 about a quadratic in the "
        "period (the rule's W jumps by whole 1.2 d bins when one grain moves); the gain's is "
        "sqrt(2) times that. The last column compares each gain with the peer's, both noises "
        "added in quadrature.\n\n" + table + "\n"
    )
    out = "validation/peer/levers/peer_levers_gain_noise.md"
    tmp = out + ".partial"
    with open(tmp, "w") as f:
        f.write(text)
    os.replace(tmp, out)
    print(f"wrote {out}")


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""An independent reader of LAMMPS text dump files, written from LAMMPS' documentation of
`dump custom` (https://docs.lammps.org/dump.html): each snapshot is
  ITEM: TIMESTEP / <int> / ITEM: NUMBER OF ATOMS / <int> /
  ITEM: BOX BOUNDS <3 boundary flags, each 2 letters of p f s m> / 3 lines "lo hi" /
  ITEM: ATOMS <column names> / one line per atom with those columns.
Checks a dump written by grainspread against EXPECTED.json:
  {"timestep": n, "flags": "mm ff mm", "bounds": [[lo,hi]x3],
   "atoms": [[id, type, x, y, z, vx, vy, vz, radius], ...]}
usage: check_dump.py FILE.dump EXPECTED.json ; exits 0 when every value matches exactly.
"""
import json
import sys


def read_dump(path):
    snaps = []
    with open(path) as f:
        lines = [l.rstrip("\n") for l in f]
    i = 0
    while i < len(lines):
        if not lines[i].strip():
            i += 1
            continue
        assert lines[i] == "ITEM: TIMESTEP", f"line {i+1}: {lines[i]!r}"
        step = int(lines[i + 1])
        assert lines[i + 2] == "ITEM: NUMBER OF ATOMS", f"line {i+3}"
        n = int(lines[i + 3])
        head = lines[i + 4].split()
        assert head[:3] == ["ITEM:", "BOX", "BOUNDS"], f"line {i+5}"
        flags = head[3:]
        assert len(flags) == 3 and all(len(x) == 2 and set(x) <= set("pfsm") for x in flags), flags
        bounds = [[float(v) for v in lines[i + 5 + k].split()] for k in range(3)]
        assert all(len(b) == 2 and b[0] <= b[1] for b in bounds), bounds
        cols = lines[i + 8].split()
        assert cols[:2] == ["ITEM:", "ATOMS"], f"line {i+9}"
        cols = cols[2:]
        atoms = []
        for k in range(n):
            vals = lines[i + 9 + k].split()
            assert len(vals) == len(cols), f"line {i+10+k}: {len(vals)} values for {len(cols)} columns"
            rec = dict(zip(cols, vals))
            atoms.append(rec)
        snaps.append({"timestep": step, "flags": " ".join(flags), "bounds": bounds, "cols": cols, "atoms": atoms})
        i += 9 + n
    return snaps


def main():
    snaps = read_dump(sys.argv[1])
    exp = json.load(open(sys.argv[2]))
    if len(snaps) != 1:
        sys.exit(f"{len(snaps)} snapshots, expected 1")
    s = snaps[0]
    if s["timestep"] != exp["timestep"] or s["flags"] != exp["flags"]:
        sys.exit(f"timestep/flags {s['timestep']} {s['flags']!r} != {exp['timestep']} {exp['flags']!r}")
    if s["bounds"] != exp["bounds"]:
        sys.exit(f"bounds {s['bounds']} != {exp['bounds']}")
    want_cols = ["id", "type", "x", "y", "z", "vx", "vy", "vz", "radius"]
    if s["cols"] != want_cols:
        sys.exit(f"columns {s['cols']}")
    if len(s["atoms"]) != len(exp["atoms"]):
        sys.exit(f"{len(s['atoms'])} atoms, expected {len(exp['atoms'])}")
    for rec, want in zip(s["atoms"], exp["atoms"]):
        got = [int(rec["id"]), int(rec["type"])] + [float(rec[c]) for c in want_cols[2:]]
        if got != want:
            sys.exit(f"atom {rec['id']}: {got} != {want}")
    print(f"python dump check ok: {len(s['atoms'])} atoms")


if __name__ == "__main__":
    main()

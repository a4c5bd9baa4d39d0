#!/usr/bin/env python3
"""The variants of the hook against the peer on the isolated plate test, side by side.

Usage: scripts/basal-variants.py OUT.md NAME=BASAL.json [NAME=BASAL.json ...]
Each BASAL.json is the JSON `grainspread bench-basal --table X.md` writes beside X.md (here the
default setting and variants run with `--set F=V` against the same shipped peer). Per variant: the
compared quantities that pass, and per quantity the mean over the cases of |ours / peer - 1|,
with the share of grain/plate contacts whose friction cap the hook raised.
"""
import json
import sys


def main():
    if len(sys.argv) < 3:
        print(__doc__, file=sys.stderr)
        sys.exit(2)
    out, pairs = sys.argv[1], sys.argv[2:]
    variants = []
    for p in pairs:
        name, _, path = p.partition("=")
        with open(path) as f:
            variants.append((name, json.load(f)))
    quantities = []
    for _, j in variants:
        for r in j["rows"]:
            if r["quantity"] not in quantities:
                quantities.append(r["quantity"])
    lines = [
        "# The hook's variants on the isolated plate test",
        "",
        "Made by `scripts/basal-variants.py " + " ".join(sys.argv[1:]) + "` from `grainspread bench-basal` "
        "runs of each variant against the same shipped peer (validation/peer/basal/basal_peer.json). "
        "Cells: the mean over the cases (layers x Gamma) of |ours / peer - 1|; *reported* rows "
        "(never counted) give ours' mean share.",
        "",
        "| quantity | " + " | ".join(n for n, _ in variants) + " |",
        "|---|" + "---|" * len(variants),
    ]
    cells = ["compared quantities that pass"]
    for _, j in variants:
        c = [r for r in j["rows"] if r["pass"] is not None]
        cells.append(f"{sum(1 for r in c if r['pass'])} of {len(c)}")
    lines.append("| " + " | ".join(cells) + " |")
    for q in quantities:
        cells = [q]
        for _, j in variants:
            rows = [r for r in j["rows"] if r["quantity"] == q]
            if not rows:
                cells.append("-")
            elif rows[0]["pass"] is None:
                v = [r["ours"] for r in rows]
                cells.append(f"{sum(v) / len(v):.4f} (reported)")
            else:
                d = [abs(r["diff"]) for r in rows if r["diff"] == r["diff"]]
                n = sum(1 for r in rows if r["pass"])
                cells.append(f"{100 * sum(d) / max(len(d), 1):.1f} % ({n}/{len(rows)} pass)")
        lines.append("| " + " | ".join(cells) + " |")
    with open(out, "w") as f:
        f.write("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()

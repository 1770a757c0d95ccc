#!/usr/bin/env python3
"""How well a sorted effect's draw order follows the true back-to-front
order: Spearman's rank correlation of `snowdrift run --dump`'s `rank`
column (the particle's place in draw order, 0 drawn first) with the order
of the live particles' distances to the eye, farthest first.

    snowdrift run pipelines/snow.ron --frames 286 --dump /tmp/snow.csv
    python3 benches/rank_correlation.py /tmp/snow.csv 5.5 4.2 10.5

prints the live particles and the correlation (1: the true order). The
eye is the one the sort measured from: the effect's `view` eye
(snow.ron's is 5.5, 4.2, 10.5). Python 3's standard library only. Used
for the across-a-doubling table in docs/sorting.md.
"""

import csv
import math
import sys


def ranks(values):
    """Each value's place in ascending order (ties broken by index)."""
    order = sorted(range(len(values)), key=lambda i: values[i])
    out = [0] * len(values)
    for place, i in enumerate(order):
        out[i] = place
    return out


def main():
    if len(sys.argv) != 5:
        sys.exit("usage: rank_correlation.py DUMP.csv EYE_X EYE_Y EYE_Z")
    path = sys.argv[1]
    eye = tuple(float(v) for v in sys.argv[2:5])
    with open(path, newline="") as f:
        rows = [r for r in csv.DictReader(f) if r.get("rank", "") != ""]
    if not rows:
        sys.exit(f"{path}: no row has a `rank` (dump a sorted effect)")
    for column in ("px", "py", "pz"):
        if column not in rows[0]:
            sys.exit(f"{path}: no `{column}` column (the effect needs a position)")
    # Farthest first: the draw order's goal.
    far_first = ranks([-math.dist((float(r["px"]), float(r["py"]), float(r["pz"])), eye) for r in rows])
    drawn = ranks([int(r["rank"]) for r in rows])
    n = len(rows)
    if n < 2:
        sys.exit(f"{path}: {n} live particle: no correlation")
    # Both are permutations of 0..n-1: Pearson's r of the ranks.
    mean = (n - 1) / 2
    num = sum((a - mean) * (b - mean) for a, b in zip(far_first, drawn))
    den = sum((a - mean) ** 2 for a in far_first)
    print(f"{n} live, rank correlation {num / den:.3f}")


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""Where a Stanford (Cyberware) range grid misses samples beside depth steps.

    python3 benches/cls_grid_steps.py SCAN.ply...      (e.g. the bunny training scans)

For each scan, the runs of 2-60 empty cells of its `range_grid` between two measured
cells whose depths differ by more than 5 mm, along rows (u) and along columns (v), and
for each axis which end is nearer the scanner (the nearer side of a convex scan has the
larger z: checked per scan from the centre of the measured blob against its outline).
docs/BENCHMARK.md ("What the obj_info headers give") quotes its output for the bunny
training scans. Needs numpy.
"""
import sys

import numpy as np

STEP = 0.005
MAX_RUN = 60


def read_grid(path):
    with open(path, "rb") as f:
        header = []
        while True:
            line = f.readline().decode().strip()
            header.append(line)
            if line == "end_header":
                break
        info = {l.split()[1]: l.split()[2] for l in header if l.startswith("obj_info") and len(l.split()) > 2}
        nv = int(next(l for l in header if l.startswith("element vertex")).split()[2])
        w, h = int(info["num_cols"]), int(info["num_rows"])
        pts = np.array([list(map(float, f.readline().split()[:3])) for _ in range(nv)])
        idx = np.full(w * h, -1)
        for c in range(w * h):
            t = f.readline().split()
            if t[0] != b"0":
                idx[c] = int(t[1])
    return pts, idx.reshape(h, w)


def main():
    for path in sys.argv[1:]:
        pts, idx = read_grid(path)
        z = np.where(idx >= 0, pts[np.maximum(idx, 0), 2], np.nan)
        vv, uu = np.nonzero(idx >= 0)
        r = np.hypot(uu - uu.mean(), vv - vv.mean())
        zz = pts[idx[vv, uu], 2]
        near_sign = 1.0 if zz[r < np.percentile(r, 20)].mean() > zz[r > np.percentile(r, 90)].mean() else -1.0
        out = []
        for name, a in (("rows (u)", z), ("columns (v)", z.T)):
            flat = near_low = near_high = 0
            for line in a:
                ok = np.nonzero(~np.isnan(line))[0]
                for i, j in zip(ok[:-1], ok[1:]):
                    if j - i < 2 or j - i > MAX_RUN:
                        continue
                    d = (line[j] - line[i]) * near_sign  # > 0: the higher-index end is nearer
                    if abs(d) < STEP:
                        flat += 1
                    elif d > 0:
                        near_high += 1
                    else:
                        near_low += 1
            out.append(f"along {name}: {near_low + near_high} at a step (nearer end lower / higher index {near_low} / {near_high}), {flat} without")
        print(path.split("/")[-1] + ": " + "; ".join(out))


if __name__ == "__main__":
    main()

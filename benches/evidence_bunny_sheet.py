#!/usr/bin/env python3
"""Contact sheet for the eye check of the bunny's cross-view evidence verdicts (issue #11
item 2): one row per hole, each a crop of the scan's own range grid around the hole (grey
by depth, missing cells black, the hole's contour red) beside the same crop with the
other nine scans, aligned by bun.conf (quaternions applied conjugated, as `--poses`
does), drawn into the empty cells (green by depth: surface another scan measured where
this one has none). The grid camera is an affine fit of (column, row) to the scan's
points (lacuna fits a quadratic one; affine is good to about a cell, enough for a
picture); depth runs along the fitted viewing axis, away from the viewer.

usage: benches/evidence_bunny_sheet.py OUT.png BUNNY_DIR REPORT.jsonl SCAN:HOLE [SCAN:HOLE ...]
  (REPORT: `lacuna detect BUNNY_DIR/*.ply --poses BUNNY_DIR/bun.conf --report REPORT.jsonl`;
   SCAN without .ply, e.g. top2:0)

Pure Python + numpy (ASCII range-grid PLY, PNG written with zlib), no imaging library.
"""
import json
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from evidence_sheet import write_png  # noqa: E402

SCALE = 6
PAD = 10


def read_grid(path):
    with open(path) as f:
        cols = rows = nv = None
        for line in f:
            t = line.split()
            if line.startswith('obj_info num_cols'):
                cols = int(t[2])
            elif line.startswith('obj_info num_rows'):
                rows = int(t[2])
            elif line.startswith('element vertex'):
                nv = int(t[2])
            elif line.startswith('end_header'):
                break
        v = np.array([[float(x) for x in next(f).split()[:3]] for _ in range(nv)])
        cells = np.full(cols * rows, -1)
        for k in range(cols * rows):
            t = next(f).split()
            if t[0] != '0':
                cells[k] = int(t[1])
    pts = np.full((rows, cols, 3), np.nan)
    m = cells >= 0
    pts.reshape(-1, 3)[m] = v[cells[m]]
    return pts


def quat(q):
    x, y, z, w = np.array(q) / np.linalg.norm(q)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def read_conf(path):
    poses = {}
    for line in open(path):
        t = line.split()
        if t and t[0] == 'bmesh':
            tx, ty, tz, qx, qy, qz, qw = map(float, t[2:9])
            poses[t[1].rsplit('.', 1)[0]] = (quat([-qx, -qy, -qz, qw]), np.array([tx, ty, tz]))
    return poses


def camera(pts):
    """Affine (u, v) of a point, and the depth axis pointing away from the viewer."""
    rows, cols, _ = pts.shape
    vv, uu = np.mgrid[0:rows, 0:cols]
    m = ~np.isnan(pts[..., 0])
    a = np.c_[pts[m], np.ones(m.sum())]
    cu = np.linalg.lstsq(a, uu[m], rcond=None)[0]
    cv = np.linalg.lstsq(a, vv[m], rcond=None)[0]
    axis = np.cross(cu[:3], cv[:3])
    axis /= np.linalg.norm(axis)
    # the viewer is where the mean (right - here) x (up - here) points (lacuna's rule)
    d1 = pts[:-1, 1:] - pts[:-1, :-1]
    d2 = pts[1:, :-1] - pts[:-1, :-1]
    n = np.cross(d1, d2)
    ln = np.linalg.norm(n, axis=2)
    ok = np.isfinite(ln) & (ln > 0)
    towards = (n[ok] / ln[ok][:, None]).sum(0)
    if axis @ towards > 0:
        axis = -axis
    return cu, cv, axis


def shade(d, lo, hi, colour):
    t = np.clip((d - lo) / max(hi - lo, 1e-9), 0, 1)
    g = (230 - 150 * t)[..., None]
    return (g * np.array(colour)).astype(np.uint8)


def main():
    out, bdir, report, holes = sys.argv[1], sys.argv[2], sys.argv[3], sys.argv[4:]
    poses = read_conf(os.path.join(bdir, 'bun.conf'))
    contours = {}
    for line in open(report):
        r = json.loads(line)
        scan = os.path.basename(r['input']).rsplit('.', 1)[0]
        for h in r['views'][0].get('holes', []):
            contours[(scan, h['id'])] = h['contour_pixels']
    grids = {s: read_grid(os.path.join(bdir, s + '.ply')) for s in poses}
    rows_img = []
    for spec in holes:
        scan, hid = spec.split(':')
        own = grids[scan]
        rows, cols, _ = own.shape
        cu, cv, axis = camera(own)
        r_s, t_s = poses[scan]
        c = np.array(contours[(scan, int(hid))])
        u0, u1 = max(c[:, 0].min() - PAD, 0), min(c[:, 0].max() + PAD, cols - 1)
        v0, v1 = max(c[:, 1].min() - PAD, 0), min(c[:, 1].max() + PAD, rows - 1)
        crop = own[v0:v1 + 1, u0:u1 + 1]
        depth = crop @ axis
        others = np.full(depth.shape, np.inf)
        for s, g in grids.items():
            if s == scan:
                continue
            r_j, t_j = poses[s]
            p = g[~np.isnan(g[..., 0])]
            p = (p @ r_j.T + t_j - t_s) @ r_s  # into the scan's frame
            u = np.rint(np.c_[p, np.ones(len(p))] @ cu).astype(int) - u0
            v = np.rint(np.c_[p, np.ones(len(p))] @ cv).astype(int) - v0
            d = p @ axis
            ok = (u >= 0) & (v >= 0) & (u < depth.shape[1]) & (v < depth.shape[0])
            np.minimum.at(others, (v[ok], u[ok]), d[ok])
        # the other scans' nearest surface is kept only near the scan's own depth range
        fin = depth[np.isfinite(depth)]
        lo, hi = fin.min(), fin.max()
        span = hi - lo
        others[(others < lo - 0.5 * span) | (others > hi + 0.5 * span)] = np.inf
        a = np.zeros(depth.shape + (3,), np.uint8)
        m = np.isfinite(depth)
        a[m] = shade(depth[m], lo, hi, (1, 1, 1))
        b = a.copy()
        f = ~m & np.isfinite(others)
        b[f] = shade(others[f], lo, hi, (0.35, 1, 0.45))
        for img in (a, b):
            img[c[:, 1] - v0, c[:, 0] - u0] = (220, 40, 40)
        a = a.repeat(SCALE, 0).repeat(SCALE, 1)
        b = b.repeat(SCALE, 0).repeat(SCALE, 1)
        row = np.full((a.shape[0], 2 * a.shape[1] + 6, 3), 255, np.uint8)
        row[:, :a.shape[1]] = a
        row[:, a.shape[1] + 6:] = b
        rows_img.append(row)
        print(f'{scan}:{hid}: {f.sum()} empty cells of the crop filled by the other scans, '
              f'{(~m & ~np.isfinite(others)).sum()} left empty')
    w = max(r.shape[1] for r in rows_img)
    sheet = np.full((sum(r.shape[0] + 6 for r in rows_img), w, 3), 255, np.uint8)
    y = 0
    for r in rows_img:
        sheet[y:y + r.shape[0], :r.shape[1]] = r
        y += r.shape[0] + 6
    write_png(out, (sheet // 16 * 16 + 8).astype(np.uint8))


if __name__ == '__main__':
    main()

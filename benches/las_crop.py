#!/usr/bin/env python3
"""A close-up of a detection (docs/BENCHMARK.md, "Real LAS/LAZ samples"): the kept
triangles (grey), the hole contours (vermillion) and the points coloured by height
(blue low, red high; 2nd-98th percentile of the window) of an annotated PLY written by
`lacuna detect FILE -o OUT.ply`, in a square window of the xy plane, as a 600 x 600 PNG.

    python3 benches/las_crop.py OUT.ply CENTRE_X CENTRE_Y HALF_SIDE PICTURE.png

Needs numpy only (the PNG is written with zlib).
"""
import struct
import sys
import zlib

import numpy as np


def read_ply(path):
    f = open(path, "rb")
    header = []
    while True:
        line = f.readline().decode().strip()
        header.append(line)
        if line == "end_header":
            break
    data = f.read()
    elements, current = [], None
    for line in header:
        t = line.split()
        if t[0] == "element":
            current = [t[1], int(t[2]), []]
            elements.append(current)
        elif t[0] == "property":
            current[2].append(t[1:])
    types = {"double": "<f8", "float": "<f4", "int": "<i4", "uchar": "u1"}
    offset, out = 0, {}
    for name, n, props in elements:
        if props[0][0] == "list":  # faces: a uchar count of 3, then 3 ints
            dt = np.dtype([("n", "u1"), ("v", "<i4", 3)])
        else:
            dt = np.dtype([(p[1], types[p[0]]) for p in props])
        out[name] = np.frombuffer(data, dt, n, offset)
        offset += n * dt.itemsize
    return out


def write_png(path, img):
    h, w, _ = img.shape
    raw = b"".join(b"\x00" + img[y].tobytes() for y in range(h))

    def chunk(tag, body):
        c = struct.pack(">I", len(body)) + tag + body
        return c + struct.pack(">I", zlib.crc32(tag + body) & 0xFFFFFFFF)

    with open(path, "wb") as f:
        f.write(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0))
                + chunk(b"IDAT", zlib.compress(raw, 9)) + chunk(b"IEND", b""))


def main():
    ply, cx, cy, half, out = sys.argv[1], float(sys.argv[2]), float(sys.argv[3]), float(sys.argv[4]), sys.argv[5]
    d = read_ply(ply)
    v = d["vertex"]
    p = np.stack([v["x"], v["y"]], 1)
    z = v["z"]
    n = 600
    scale = n / (2 * half)
    img = np.full((n, n, 3), 255, np.uint8)

    def px(q):
        return (q[0] - cx + half) * scale, (half - (q[1] - cy)) * scale

    def line(a, b, colour):
        a, b = px(a), px(b)
        steps = int(max(abs(b[0] - a[0]), abs(b[1] - a[1]))) + 1
        for t in np.linspace(0, 1, steps + 1):
            x, y = int(a[0] + t * (b[0] - a[0])), int(a[1] + t * (b[1] - a[1]))
            if 0 <= x < n and 0 <= y < n:
                img[y, x] = colour

    near = (np.abs(p[:, 0] - cx) < 1.2 * half) & (np.abs(p[:, 1] - cy) < 1.2 * half)
    faces = d["face"]["v"]
    for f in faces[near[faces].any(1)]:
        for i in range(3):
            line(p[f[i]], p[f[(i + 1) % 3]], (205, 205, 205))
    c = d["contour"]
    for hole in np.unique(c["hole"]):
        loop = c["vertex"][c["hole"] == hole]
        if near[loop].any():
            for i in range(len(loop)):
                line(p[loop[i]], p[loop[(i + 1) % len(loop)]], (213, 94, 0))
    idx = np.where(near)[0]
    lo, hi = np.percentile(z[idx], [2, 98])
    for i in idx:
        x, y = (int(a) for a in px(p[i]))
        t = float(np.clip((z[i] - lo) / (hi - lo + 1e-9), 0, 1))
        if 2 <= x < n - 2 and 2 <= y < n - 2:
            img[y - 2:y + 2, x - 2:x + 2] = (int(255 * t), int(120 * (1 - t)), int(255 * (1 - t)))
    write_png(out, img)
    print(f"{out}: {near.sum()} points in the window, heights {lo:.2f}-{hi:.2f}")


main()

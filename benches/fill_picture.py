#!/usr/bin/env python3
"""The README's before/after picture of --fill on a real Kinect frame.

    lacuna detect data/7scenes/frame-000150.depth.png --sensor 7scenes \
      --intrinsics data/7scenes/camera-intrinsics.txt --fill /tmp/filled.png
    /tmp/cv/bin/python benches/fill_picture.py data/7scenes/frame-000150.depth.png \
      /tmp/filled.png docs/images/fill_7scenes.png

Both frames side by side, depth in grey (near = bright, over the frame's 2nd-98th
percentile), no reading (0 or 65535) in black, the pixels --fill wrote tinted
green in the right image. Needs opencv-python-headless and numpy.
"""
import sys

import cv2
import numpy as np


def grey(d, lo, hi):
    valid = (d > 0) & (d < 65535)
    g = np.zeros(d.shape, np.float64)
    g[valid] = 255.0 * (1.0 - np.clip((d[valid] - lo) / (hi - lo), 0.0, 1.0))
    g[valid] = 40.0 + 0.84 * g[valid]
    return g.astype(np.uint8), valid


def main(before_path, after_path, out_path):
    before = cv2.imread(before_path, cv2.IMREAD_UNCHANGED).astype(np.float64)
    after = cv2.imread(after_path, cv2.IMREAD_UNCHANGED).astype(np.float64)
    valid = (before > 0) & (before < 65535)
    lo, hi = np.percentile(before[valid], [2, 98])
    gb, _ = grey(before, lo, hi)
    ga, _ = grey(after, lo, hi)
    left = cv2.cvtColor(gb, cv2.COLOR_GRAY2BGR)
    right = cv2.cvtColor(ga, cv2.COLOR_GRAY2BGR)
    filled = (before != after)
    right[filled] = (0.5 * right[filled] + 0.5 * np.array([60, 200, 60])).astype(np.uint8)
    gap = np.full((before.shape[0], 8, 3), 255, np.uint8)
    cv2.imwrite(out_path, np.hstack([left, gap, right]))


if __name__ == "__main__":
    main(*sys.argv[1:4])

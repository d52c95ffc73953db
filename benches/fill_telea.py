#!/usr/bin/env python3
"""OpenCV Telea inpainting on the fill benchmark's scenes (issue 12, item 5).

    FILL_DUMP=target/fill-dump cargo bench --bench fill
    python3 -m venv /tmp/cv && /tmp/cv/bin/pip install opencv-python-headless numpy
    /tmp/cv/bin/python benches/fill_telea.py target/fill-dump

Reads each scene's measured depth, true depth and labels (1 artifact, 2 opening,
0 else; non-border regions only) written by benches/fill.rs, inpaints every
invalid pixel with cv2.inpaint(..., 5, cv2.INPAINT_TELEA) on the float32 depth
in millimetres (in metres cv2's Telea is far off),
and prints the same row as the Rust benchmark: MAE and RMSE (mm) over the
filled artifact pixels, the MAE on the pixels lacuna filled, the share of
filled pixels more than 10 cm off, the shares of artifact and opening pixels filled, and
the median CPU milliseconds per frame.
"""
import glob
import os
import sys
import time

import cv2
import numpy as np


def main(folder):
    abs_mm = sq_mm = common_abs = 0.0
    common_n = gross = 0
    filled = artifacts = opening_filled = openings = 0
    ms = []
    scenes = sorted(glob.glob(os.path.join(folder, "*.measured.npy")))
    for path in scenes:
        stem = path[: -len(".measured.npy")]
        measured = np.load(path).astype(np.float32)
        truth = np.load(stem + ".truth.npy")
        labels = np.load(stem + ".labels.npy")
        mask = (measured <= 0).astype(np.uint8)
        t = time.process_time()
        # In millimetres: on float32 metres cv2's Telea returns values far off
        # the rim (0.3-5.5 m inside a hole on a 1.47 m surface, cv2 5.1.0).
        out = cv2.inpaint(measured * 1000.0, mask, 5, cv2.INPAINT_TELEA) / 1000.0
        ms.append((time.process_time() - t) * 1000.0)
        hole = mask.astype(bool)
        art = hole & (labels == 1) & (truth > 0)
        got = art & (out > 0)
        e = (out[got].astype(np.float64) - truth[got]) * 1000.0
        common = got & (np.load(stem + ".selective-mask.npy") > 0)
        ec = (out[common].astype(np.float64) - truth[common]) * 1000.0
        common_abs += np.abs(ec).sum()
        common_n += int(common.sum())
        gross += int((np.abs(e) > 100.0).sum())
        abs_mm += np.abs(e).sum()
        sq_mm += (e * e).sum()
        filled += int(got.sum())
        artifacts += int(art.sum())
        op = hole & (labels == 2)
        openings += int(op.sum())
        opening_filled += int((op & (out > 0)).sum())
    f = max(filled, 1)
    print(
        "| OpenCV Telea (r = 5) | %.1f | %.1f | %.1f | %.1f %% | %.1f %% | %.1f %% | %.1f |"
        % (
            abs_mm / f,
            (sq_mm / f) ** 0.5,
            common_abs / max(common_n, 1),
            100.0 * gross / f,
            100.0 * filled / max(artifacts, 1),
            100.0 * opening_filled / max(openings, 1),
            float(np.median(ms)) if ms else float("nan"),
        )
    )
    print("%d scenes, cv2 %s" % (len(scenes), cv2.__version__), file=sys.stderr)


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "target/fill-dump")

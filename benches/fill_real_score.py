#!/usr/bin/env python3
"""Scores `lacuna detect --fill` on real 7-Scenes frames against the fill
benchmark's measured reference (issue 12, item 5: the real-frame table).

    FILL_ONLY=real FILL_DUMP_REAL=target/fill-real cargo bench --bench fill
    F=/work/shared/data/real/multiview/7scenes_tsdf_fusion
    lacuna detect $F/frames/frame-0001[5-7]?.depth.png --intrinsics \
        $F/camera-intrinsics.txt --sensor 7scenes --fill target/fill-out \
        --report target/fill-out.jsonl
    python3 benches/fill_real_score.py target/fill-real target/fill-out [FIRST LAST] \
        [--report target/fill-out.jsonl]

(`python3 -m venv /tmp/cv && /tmp/cv/bin/pip install opencv-python-headless
numpy`; frames FIRST-LAST, default 150-174: the frames choices are made on.
Measure the held-out 175-199 once, after every choice.)

The bench dump holds per frame the measured depth and the reference of its
invalid pixels (`truth`: the nearest depth rendered from the +-10/+-20
neighbours that a second neighbour confirms) and, when the bench wrote it,
`truth-far` (the farthest confirmed depth: the reference's ambiguity). Scored
on the pixels lacuna filled that have a reference (the same pixels for every
method):

* lacuna, and as baselines the nearest / farthest neighbour fill (RealSense
  modes, layer by layer as in benches/fill.rs) and the mean of the measured
  4-neighbours (layer by layer);
* MAE, RMSE and the mean signed error (fill - reference, mm: > 0 is behind);
* the same on the pixels more than 3 px (Chebyshev) from every measured pixel,
  where Kinect's foreground fattening in the neighbours (a near bias of the
  nearest-confirmed rule at the rim) cannot reach;
* with `truth-far`, the error to the interval [truth, truth-far] (0 inside:
  any confirmed depth counts);
* with `--report`, apart in the far_side regions and the others.

The baselines are cached beside the dump (`*.base-*.npy`).
"""
import argparse
import glob
import json
import os
import sys

import cv2
import numpy as np

RIM = 3


def grow(measured, pick):
    """Every invalid pixel takes pick(values of its measured 4-neighbours),
    layer by layer outward from the measured pixels."""
    d = measured.copy()
    h, w = d.shape
    while True:
        ok = d > 0
        if ok.all():
            return d
        stack = []
        for dy, dx in ((0, -1), (0, 1), (-1, 0), (1, 0)):
            s = np.zeros_like(d)
            valid = np.zeros_like(ok)
            ys = slice(max(dy, 0), h + min(dy, 0))
            yd = slice(max(-dy, 0), h + min(-dy, 0))
            xs = slice(max(dx, 0), w + min(dx, 0))
            xd = slice(max(-dx, 0), w + min(-dx, 0))
            s[yd, xd] = d[ys, xs]
            valid[yd, xd] = ok[ys, xs]
            stack.append(np.where(valid, s, np.nan))
        stack = np.array(stack)
        reach = ~ok & np.isfinite(stack).any(axis=0)
        if not reach.any():
            return d
        import warnings

        with np.errstate(all="ignore"), warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            d[reach] = pick(stack, axis=0)[reach]


def cached(stem, what, measured, pick):
    """A baseline fill of `measured`, cached beside the bench's dump."""
    path = f"{stem}.base-{what}.npy"
    if os.path.exists(path):
        return np.load(path)
    d = grow(measured, pick)
    try:
        np.save(path, d)
    except OSError:
        pass
    return d


def far_side_masks(report):
    """Per frame name, the pixels of its far_side regions (contour polygons
    filled, grown by 3 px like the fill's growth), from the JSON Lines report."""
    out = {}
    for line in open(report):
        r = json.loads(line)
        name = os.path.basename(r["input"]).replace(".depth.png", "")
        v = r["views"][0]
        mask = np.zeros((480, 640), np.uint8)
        modes = {g["hole"]: g["mode"] for g in v.get("fill", {}).get("regions", [])}
        for h in v["holes"]:
            if modes.get(int(h["id"])) == "far_side":
                pts = np.array(h["contour_pixels"], np.int32)
                cv2.fillPoly(mask, [pts], 1)
        out[name] = cv2.dilate(mask, np.ones((7, 7), np.uint8)) > 0
    return out


def read_fill(path):
    raw = cv2.imread(path, cv2.IMREAD_UNCHANGED)
    if raw is None:
        sys.exit(f"{path}: cannot read")
    raw = raw.astype(np.float64)
    raw[(raw == 0) | (raw == 65535)] = 0.0
    return raw / 1000.0


class Score:
    def __init__(self):
        self.e = []
        self.far = []

    def add(self, fill, ref, mask, ref_far):
        e = (fill[mask] - ref[mask]) * 1000.0
        self.e.append(e)
        if ref_far is not None:
            lo = np.minimum(ref, ref_far)[mask]
            hi = np.maximum(ref, ref_far)[mask]
            f = fill[mask]
            self.far.append(np.maximum(lo - f, 0) * 1000.0 + np.maximum(f - hi, 0) * 1000.0)

    def row(self):
        e = np.concatenate(self.e) if self.e else np.zeros(0)
        if e.size == 0:
            return "| 0 | - | - | - |"
        out = f"| {e.size} | {np.abs(e).mean():.1f} | {np.sqrt((e * e).mean()):.1f} | {e.mean():+.1f} |"
        if self.far:
            out += f" {np.concatenate(self.far).mean():.1f} |"
        return out


def main(ref_dir, fill_dir, first, last, report):
    names = ["lacuna", "nearest neighbour", "farthest neighbour", "mean of 4-neighbours"]
    subsets = ["all", "interior"]
    if report:
        subsets += ["far_side", "membrane"]
        modes = far_side_masks(report)
    scores = {sub: [Score() for _ in names] for sub in subsets}
    ambiguity = False
    frames = 0
    for path in sorted(glob.glob(os.path.join(ref_dir, "*.measured.npy"))):
        stem = path[: -len(".measured.npy")]
        name = os.path.basename(stem)
        number = int(name.split("-")[-1])
        if not first <= number <= last:
            continue
        measured = np.load(path).astype(np.float64)
        ref = np.load(stem + ".truth.npy").astype(np.float64)
        ref_far = None
        if os.path.exists(stem + ".truth-far.npy"):
            ref_far = np.load(stem + ".truth-far.npy").astype(np.float64)
            ambiguity = True
        fill = read_fill(os.path.join(fill_dir, name + ".depth.png"))
        invalid = measured <= 0
        filled = invalid & (fill > 0)
        if not np.array_equal(fill[~invalid], measured[~invalid].round(3)):
            # measured is float32 metres from millimetres: compare in mm
            same = np.abs(fill[~invalid] - measured[~invalid]) < 5e-4
            if not same.all():
                sys.exit(f"{name}: a measured pixel changed in the fill")
        mask = filled & (ref > 0)
        # Chebyshev distance to the nearest measured pixel
        dist = cv2.distanceTransform(invalid.astype(np.uint8), cv2.DIST_C, 3)
        interior = mask & (dist > RIM)
        methods = [
            fill,
            cached(stem, "nearest", measured, np.nanmin),
            cached(stem, "farthest", measured, np.nanmax),
            cached(stem, "mean4", measured, np.nanmean),
        ]
        masks = {"all": mask, "interior": interior}
        if report:
            masks["far_side"] = mask & modes[name]
            masks["membrane"] = mask & ~modes[name]
        for sub, m in masks.items():
            for s, f in zip(scores[sub], methods):
                s.add(f, ref, m, ref_far)
        frames += 1
    print(f"{frames} frames {first}-{last}; pixels lacuna filled with a reference")
    labels = {
        "all": "all of them",
        "interior": f"more than {RIM} px from every measured pixel",
        "far_side": "in far_side regions (the report's modes)",
        "membrane": "in the other regions (membrane)",
    }
    for sub in subsets:
        label = labels[sub]
        print()
        print(f"{label}:")
        print()
        head = "| method | pixels | MAE mm | RMSE mm | mean signed mm |"
        if ambiguity:
            head += " MAE mm to [nearest, farthest confirmed] |"
        print(head)
        print("| --- " + "| ---: " * (head.count("|") - 2) + "|")
        for n, s in zip(names, scores[sub]):
            print(f"| {n} " + s.row())


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("reference", help="the bench's FILL_DUMP_REAL folder")
    ap.add_argument("fill", help="the --fill folder of lacuna detect")
    ap.add_argument("first", nargs="?", type=int, default=150)
    ap.add_argument("last", nargs="?", type=int, default=174)
    ap.add_argument("--report", help="the run's JSON Lines report: split by fill mode")
    a = ap.parse_args()
    main(a.reference, a.fill, a.first, a.last, a.report)

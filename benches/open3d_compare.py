#!/usr/bin/env python3
"""Side by side on the same cloud and machine: Open3D's boundary detection
(normals + compute_boundary_points) against `lacuna detect`.

Open3D only marks boundary points (no holes, no contours, no classes); lacuna
triangulates, finds and traces every hole and characterizes it. The comparison is
the cost of "where are the holes" in each tool.

Needs: pip install open3d-cpu numpy   (and a release build: cargo build --release)
Usage: python3 benches/open3d_compare.py [--points 300000] [--runs 5] [--lacuna target/release/lacuna]
"""
import argparse
import os
import statistics
import subprocess
import tempfile
import time

import numpy as np


def make_cloud(n_points, seed=3):
    """A jittered, noisy plane 2 m in front of the sensor with round gaps."""
    rng = np.random.default_rng(seed)
    side = int(np.sqrt(n_points * 1.25)) + 1
    u, v = np.meshgrid(np.arange(side), np.arange(side))
    spacing = 0.002
    x = (u + rng.uniform(-0.2, 0.2, u.shape)) * spacing
    y = (v + rng.uniform(-0.2, 0.2, v.shape)) * spacing
    keep = np.ones(u.shape, bool)
    extent = side * spacing
    for cx in np.linspace(0.15, 0.85, 5):
        for cy in np.linspace(0.15, 0.85, 5):
            r = extent * 0.03 * (1 + (cx + cy) % 1.0)
            keep &= np.hypot(x - cx * extent, y - cy * extent) >= r
    # Depth noise of 0.5 mm (a quarter of the spacing), as a real sensor has; an
    # exactly planar cloud also leaves Open3D's normals degenerate (no boundary).
    z = 2.0 + rng.normal(0.0, 0.0005, keep.sum())
    pts = np.stack([x[keep] - extent / 2, y[keep] - extent / 2, z], 1)
    return pts[:n_points].astype(np.float32), spacing


def write_ply(path, pts):
    with open(path, "wb") as f:
        f.write(f"ply\nformat binary_little_endian 1.0\nelement vertex {len(pts)}\n"
                "property float x\nproperty float y\nproperty float z\nend_header\n".encode())
        f.write(pts.astype("<f4").tobytes())


def time_open3d(path, spacing, runs):
    import open3d as o3d
    times, found = [], 0
    for _ in range(runs):
        t0 = time.perf_counter()
        pcd = o3d.t.io.read_point_cloud(path)
        pcd.estimate_normals(max_nn=30, radius=4 * spacing)
        _, mask = pcd.compute_boundary_points(radius=4 * spacing, max_nn=30)
        times.append(time.perf_counter() - t0)
        found = int(mask.numpy().sum())
    return statistics.median(times), found


def time_lacuna(exe, path, runs, jobs):
    times, contour_points = [], 0
    report = path + ".json"
    for _ in range(runs):
        t0 = time.perf_counter()
        subprocess.run([exe, "detect", path, "--report", report, "--jobs", str(jobs)],
                       check=True, stderr=subprocess.DEVNULL)
        times.append(time.perf_counter() - t0)
    import json
    with open(report) as f:
        r = json.load(f)
    contour_points = sum(h["contour_points"] for v in r["views"] for h in v["holes"])
    holes = sum(len(v["holes"]) for v in r["views"])
    return statistics.median(times), contour_points, holes


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=300_000)
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--lacuna", default="target/release/lacuna")
    a = ap.parse_args()
    pts, spacing = make_cloud(a.points)
    with tempfile.TemporaryDirectory() as d:
        path = os.path.join(d, "cloud.ply")
        write_ply(path, pts)
        o3d_t, o3d_found = time_open3d(path, spacing, a.runs)
        lac_t, lac_points, lac_holes = time_lacuna(a.lacuna, path, a.runs, a.jobs)
    print(f"cloud: {len(pts)} points, {a.runs} runs each, medians, {a.jobs} jobs for lacuna")
    print(f"open3d normals + compute_boundary_points: {o3d_t:.3f} s ({o3d_found} boundary points, no holes or classes)")
    print(f"lacuna detect (read, Delaunay, holes, characterize, report): {lac_t:.3f} s "
          f"({lac_holes} holes, {lac_points} contour points)")
    print(f"ratio lacuna / open3d: {lac_t / o3d_t:.2f}")


if __name__ == "__main__":
    main()

"""Loads lacuna's annotated PLY files in independent readers: plyfile, Open3D, PyMeshLab."""
import sys
import numpy as np
from plyfile import PlyData
for f in sys.argv[1:]:
    p = PlyData.read(f)
    v, fa, h, c = p['vertex'], p['face'], p['hole'], p['contour']
    lengths = [int((c['hole'] == i).sum()) for i in h['id']]
    assert lengths == list(h['contour_points']), "contour element matches contour_points"
    print(f"plyfile  {f}: {v.count} vertices, {fa.count} faces, {h.count} holes; labels {np.bincount(v['label']).tolist()}; "
          f"contour lengths {lengths}")
    try:
        import open3d as o3d
        m = o3d.io.read_triangle_mesh(f)
        print(f"open3d   {f}: {len(m.vertices)} vertices, {len(m.triangles)} triangles")
    except Exception as e:
        print("open3d   failed:", e)
    try:
        import pymeshlab
        ms = pymeshlab.MeshSet()
        ms.load_new_mesh(f)
        m = ms.current_mesh()
        print(f"meshlab  {f}: {m.vertex_number()} vertices, {m.face_number()} faces")
    except Exception as e:
        print("pymeshlab failed:", e)

#!/usr/bin/python3
"""Compares hdr3d's back-projection of a depth PNG with Open3D's create_from_depth_image.

Usage: backproject_open3d.py DEPTH.png OURS.ply FX FY CX CY DEPTH_SCALE
OURS.ply is hdr3d's cloud of the same image with the same pinhole model (no distortion), in
row-major pixel order; Open3D reads it through its own PLY reader. Exit 0: the clouds agree point
by point within 1e-5 m; 1: they do not (printed); 77: Open3D is not installed.
"""
import sys

try:
    import numpy as np
    import open3d as o3d
except ImportError as e:  # pragma: no cover
    print(f"skip: {e}")
    sys.exit(77)

png, ours_path = sys.argv[1], sys.argv[2]
fx, fy, cx, cy, scale = (float(v) for v in sys.argv[3:8])
depth = o3d.io.read_image(png)
h, w = np.asarray(depth).shape
intr = o3d.camera.PinholeCameraIntrinsic(w, h, fx, fy, cx, cy)
theirs = np.asarray(
    o3d.geometry.PointCloud.create_from_depth_image(depth, intr, depth_scale=scale,
                                                    depth_trunc=1e6).points)
ours = np.asarray(o3d.io.read_point_cloud(ours_path).points)
if ours.shape != theirs.shape:
    print(f"point counts differ: hdr3d {ours.shape[0]}, open3d {theirs.shape[0]}")
    sys.exit(1)
worst = float(np.abs(ours - theirs).max())
print(f"{ours.shape[0]} points, max |hdr3d - open3d| = {worst:.3g} m")
sys.exit(0 if worst < 1e-5 else 1)

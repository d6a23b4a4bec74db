#!/usr/bin/python3
"""Reads files that hdr3d wrote with the tools users open them in, and compares the values.

Usage: read_with_peers.py DIR. DIR holds rig.yaml, cloud.ply, radiance.exr and expected.json
(written by the C++ test). Exit 0: all agree; 1: a mismatch (printed); 77: a peer is missing.
"""
import json
import os
import sys

os.environ.setdefault("OPENCV_IO_ENABLE_OPENEXR", "1")
try:
    import cv2
    import numpy as np
except ImportError as e:  # pragma: no cover
    print(f"skip: {e}")
    sys.exit(77)

d = sys.argv[1]
expected = json.load(open(os.path.join(d, "expected.json")))
failures = []

# Rig YAML through cv2.FileStorage, the reader OpenCV users have.
fs = cv2.FileStorage(os.path.join(d, "rig.yaml"), cv2.FILE_STORAGE_READ)
if fs.getNode("format").string() != "hdr3d-rig":
    failures.append("cv2: format is not hdr3d-rig")
cams = fs.getNode("cameras")
if cams.size() != len(expected["cameras"]):
    failures.append(f"cv2: {cams.size()} cameras, expected {len(expected['cameras'])}")
for i, exp in enumerate(expected["cameras"]):
    cam = cams.at(i)
    if cam.getNode("name").string() != exp["name"]:
        failures.append(f"cv2: camera {i} name {cam.getNode('name').string()}")
    k = cam.getNode("colour").getNode("camera_matrix").mat()
    dist = cam.getNode("colour").getNode("distortion_coefficients").mat().ravel()
    rot = cam.getNode("ref_from_depth").getNode("rotation").mat()
    t = cam.getNode("ref_from_depth").getNode("translation_m").mat().ravel()
    for name, got, want in [("colour K", k, exp["colour_K"]), ("colour dist", dist, exp["colour_dist"]),
                            ("ref_from_depth R", rot, exp["ref_R"]), ("ref_from_depth t", t, exp["ref_t"])]:
        if not np.array_equal(np.asarray(got, dtype=np.float64).ravel(), np.asarray(want).ravel()):
            failures.append(f"cv2: camera {i} {name}: {np.asarray(got).ravel()} != {want}")
fs.release()

# Radiance EXR through cv2.imread (B, G, R in memory, like hdr3d).
rad = cv2.imread(os.path.join(d, "radiance.exr"), cv2.IMREAD_UNCHANGED)
if rad is None or rad.dtype != np.float32 or rad.shape != (2, 3, 3):
    failures.append(f"cv2: radiance.exr read as {None if rad is None else (rad.dtype, rad.shape)}")
elif not np.array_equal(rad.reshape(-1), np.asarray(expected["radiance_bgr"], dtype=np.float32)):
    failures.append(f"cv2: radiance values {rad.reshape(-1)} != {expected['radiance_bgr']}")

# PLY through Open3D (when installed): same count, positions and display colours.
try:
    import open3d as o3d
except ImportError:
    o3d = None
if o3d is not None:
    pcd = o3d.io.read_point_cloud(os.path.join(d, "cloud.ply"))
    pts = np.asarray(pcd.points)
    cols = np.asarray(pcd.colors)
    exp_xyz = np.asarray(expected["xyz"], dtype=np.float32).reshape(-1, 3)
    exp_rgb = np.asarray(expected["rgb"], dtype=np.float64).reshape(-1, 3) / 255.0
    if pts.shape[0] != exp_xyz.shape[0]:
        failures.append(f"open3d: {pts.shape[0]} points, expected {exp_xyz.shape[0]}")
    else:
        if not np.array_equal(pts.astype(np.float32), exp_xyz):
            failures.append("open3d: positions differ")
        if cols.shape != exp_rgb.shape or np.abs(cols - exp_rgb).max() > 1e-9:
            failures.append("open3d: colours differ")
        exp_n = np.asarray(expected["normals"], dtype=np.float32).reshape(-1, 3)
        if not pcd.has_normals() or not np.array_equal(np.asarray(pcd.normals).astype(np.float32), exp_n):
            failures.append("open3d: normals differ or are missing")
    # The tensor reader keeps every property of a supported type: camera (uchar) and the light.
    t = o3d.t.io.read_point_cloud(os.path.join(d, "cloud.ply"))
    for name in ["camera", "light_r", "light_certainty", "certainty", "exposure", "normals"]:
        if name not in t.point:
            failures.append(f"open3d tensor reader: no '{name}' attribute")
    if "camera" in t.point and not np.array_equal(t.point["camera"].numpy().ravel(), expected["camera"]):
        failures.append(f"open3d tensor reader: camera ids {t.point['camera'].numpy().ravel()[:6]}...")
    if "light_r" in t.point and not np.array_equal(
            t.point["light_r"].numpy().ravel(), np.asarray(expected["light_r"], dtype=np.float32)):
        failures.append("open3d tensor reader: light_r differs")
    print(f"open3d {o3d.__version__}: {pts.shape[0]} points read")
else:
    print("open3d not installed: PLY peer check skipped")

if failures:
    print("\n".join(failures))
    sys.exit(1)
print("peers agree")

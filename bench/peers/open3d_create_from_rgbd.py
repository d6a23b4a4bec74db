#!/usr/bin/python3
"""Times Open3D's PointCloud.create_from_rgbd_image on one VGA frame, the reference the
merge-cloud issue quotes for back-projection with colour (BM_BackProjectColouredVga).

Usage: OMP_NUM_THREADS=1 taskset -c 0 bench/peers/open3d_create_from_rgbd.py
The frame: depth 1.5-4.5 m with 24% of the pixels missing (about the bulb room's 235k valid
points of camera 0), random colour, a pinhole model with no distortion. Open3D does no colour
registration between sensors and no occlusion test. Prints the median and the minimum of 50
calls. Exit 77 when Open3D or numpy is not installed.
"""
import sys
import time

try:
    import numpy as np
    import open3d as o3d
except ImportError as e:  # pragma: no cover
    print(f"skip: {e}")
    sys.exit(77)

w, h = 640, 480
rng = np.random.default_rng(1)
depth = (1500 + rng.integers(0, 3000, (h, w))).astype(np.uint16)
depth[rng.random((h, w)) < 0.24] = 0
colour = rng.integers(0, 255, (h, w, 3), dtype=np.uint8)
rgbd = o3d.geometry.RGBDImage.create_from_color_and_depth(
    o3d.geometry.Image(colour), o3d.geometry.Image(depth), depth_scale=1000, depth_trunc=10,
    convert_rgb_to_intensity=False)
intrinsic = o3d.camera.PinholeCameraIntrinsic(w, h, 525, 525, 319.5, 239.5)
for _ in range(3):
    o3d.geometry.PointCloud.create_from_rgbd_image(rgbd, intrinsic)
times = []
for _ in range(50):
    start = time.perf_counter()
    cloud = o3d.geometry.PointCloud.create_from_rgbd_image(rgbd, intrinsic)
    times.append(time.perf_counter() - start)
print(f"{len(cloud.points)} points; create_from_rgbd_image median {1e3 * np.median(times):.2f} ms,"
      f" min {1e3 * min(times):.2f} ms (Open3D {o3d.__version__})")

#!/usr/bin/python3
"""An independent reference for a frame pair's relative pose: ORB features matched between the
two colour images, the first frame's matches lifted to 3D through its depth, and OpenCV's
solvePnPRansac (2 px, 2000 iterations) refined by solvePnPRefineLM on the inliers (slambook
ch7's pose_estimation_3d2d, in OpenCV's Python API).

Usage: feature_pose_opencv.py FX FY CX CY DEPTH_SCALE COLOUR1 DEPTH1 COLOUR2
Prints one line: "tx ty tz rx ry rz inliers" with frame 1 from frame 2 (world = frame 1), the
rotation as a rotation vector in degrees. Exit 77 when OpenCV or numpy is not installed.
"""
import sys

try:
    import cv2
    import numpy as np
except ImportError as e:  # pragma: no cover
    print(f"skip: {e}")
    sys.exit(77)

fx, fy, cx, cy, scale = (float(a) for a in sys.argv[1:6])
a = cv2.imread(sys.argv[6])
depth = cv2.imread(sys.argv[7], cv2.IMREAD_ANYDEPTH)
b = cv2.imread(sys.argv[8])
k = np.array([[fx, 0, cx], [0, fy, cy], [0, 0, 1]])
orb = cv2.ORB_create(3000)
ka, fa = orb.detectAndCompute(a, None)
kb, fb = orb.detectAndCompute(b, None)
matches = cv2.BFMatcher(cv2.NORM_HAMMING, crossCheck=True).match(fa, fb)
points, pixels = [], []
for m in matches:
    u, v = ka[m.queryIdx].pt
    z = depth[int(round(v)), int(round(u))] / scale
    if z <= 0:
        continue
    points.append([(u - cx) * z / fx, (v - cy) * z / fy, z])
    pixels.append(kb[m.trainIdx].pt)
points, pixels = np.array(points), np.array(pixels)
ok, r, t, inliers = cv2.solvePnPRansac(points, pixels, k, None, reprojectionError=2.0,
                                       iterationsCount=2000, flags=cv2.SOLVEPNP_ITERATIVE)
if not ok:
    print("solvePnPRansac failed")
    sys.exit(1)
r, t = cv2.solvePnPRefineLM(points[inliers[:, 0]], pixels[inliers[:, 0]], k, None, r, t)
rot, _ = cv2.Rodrigues(r)  # frame 2 from frame 1
world_r = rot.T
world_t = -rot.T @ t.ravel()
rv = np.degrees(cv2.Rodrigues(world_r)[0].ravel())
print(" ".join(f"{v:.6f}" for v in list(world_t) + list(rv)), len(inliers))

#!/usr/bin/python3
"""Runs Open3D's RGB-D odometry (compute_rgbd_odometry, the hybrid term of Steinbruecker et al.
and Kerl et al.) frame to frame over registered colour + depth frames, the reference of
hdr3d-odometry (issue 24).

Usage: rgbd_odometry_open3d.py FX FY CX CY DEPTH_SCALE OUT.txt COLOUR DEPTH [COLOUR DEPTH ...]
       [--times T,T,...] [--seconds]
The colour images are converted to intensity by Open3D itself (codes, not light: Open3D assumes
constant brightness), depth is 16-bit PNG with DEPTH_SCALE codes per metre. Writes a TUM
trajectory (world = the first frame's camera) to OUT.txt, timestamps from --times or the frame
index / 30. With --seconds prints the median time of one pair's odometry (one thread). Exit 0,
1 when a pair fails, 77 when Open3D is not installed.
"""
import sys
import time

try:
    import numpy as np
    import open3d as o3d
except ImportError as e:  # pragma: no cover
    print(f"skip: {e}")
    sys.exit(77)


def quaternion(r):
    """x y z w of a rotation matrix (Shepperd's method)."""
    tr = r[0, 0] + r[1, 1] + r[2, 2]
    if tr > 0:
        s = 2 * np.sqrt(tr + 1)
        return [(r[2, 1] - r[1, 2]) / s, (r[0, 2] - r[2, 0]) / s, (r[1, 0] - r[0, 1]) / s, s / 4]
    i = int(np.argmax([r[0, 0], r[1, 1], r[2, 2]]))
    j, k = (i + 1) % 3, (i + 2) % 3
    s = 2 * np.sqrt(1 + r[i, i] - r[j, j] - r[k, k])
    q = [0.0, 0.0, 0.0, (r[k, j] - r[j, k]) / s]
    q[i] = s / 4
    q[j] = (r[j, i] + r[i, j]) / s
    q[k] = (r[k, i] + r[i, k]) / s
    return q


def main():
    args = sys.argv[1:]
    times = None
    seconds = "--seconds" in args
    if seconds:
        args.remove("--seconds")
    if "--times" in args:
        i = args.index("--times")
        times = [float(t) for t in args[i + 1].split(",")]
        del args[i:i + 2]
    fx, fy, cx, cy, scale = (float(a) for a in args[:5])
    out = args[5]
    files = args[6:]
    pairs = list(zip(files[0::2], files[1::2]))
    first = o3d.io.read_image(pairs[0][1])
    h, w = np.asarray(first).shape[:2]
    intrinsic = o3d.camera.PinholeCameraIntrinsic(w, h, fx, fy, cx, cy)
    frames = []
    for colour, depth in pairs:
        frames.append(o3d.geometry.RGBDImage.create_from_color_and_depth(
            o3d.io.read_image(colour), o3d.io.read_image(depth), depth_scale=scale,
            depth_trunc=10.0, convert_rgb_to_intensity=True))
    # depth_max 10 m (Open3D defaults to 4 m, which drops the far walls of a room); the rest
    # as Open3D ships it.
    option = o3d.pipelines.odometry.OdometryOption(depth_max=10.0)
    jacobian = o3d.pipelines.odometry.RGBDOdometryJacobianFromHybridTerm()
    world = np.identity(4)
    poses = [world]
    failed = 0
    spent = []
    for i in range(1, len(frames)):
        start = time.perf_counter()
        ok, trans, _ = o3d.pipelines.odometry.compute_rgbd_odometry(
            frames[i], frames[i - 1], intrinsic, np.identity(4), jacobian, option)
        spent.append(time.perf_counter() - start)
        if not ok:
            failed += 1
            trans = np.identity(4)
        # trans maps frame i's points into frame i-1: previous_from_current.
        world = world @ trans
        poses.append(world)
    with open(out, "w") as f:
        f.write("# Open3D compute_rgbd_odometry (hybrid), frame to frame\n")
        for i, m in enumerate(poses):
            q = quaternion(m[:3, :3])
            t = times[i] if times else i / 30.0
            f.write(f"{t:.6f} {m[0, 3]!r} {m[1, 3]!r} {m[2, 3]!r} "
                    f"{q[0]!r} {q[1]!r} {q[2]!r} {q[3]!r}\n")
    if seconds:
        print(f"median {1e3 * float(np.median(spent)):.2f} ms per pair")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())

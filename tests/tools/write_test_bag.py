#!/usr/bin/python3
"""Writes ROS 1 bags with ROS's own writer (python3-rosbag) for tests/tools/bag_import_test.cc,
and the truth they hold, so that hdr3d's bag reader is checked against an independent writer.

  write_test_bag.py LAYOUT OUT_DIR

LAYOUT:
  ros        /camera/rgb/image_raw (rgb8), /camera/depth_registered/image_raw (16UC1, mm),
             an IR topic (mono16) the depth choice must skip, camera_info for both (identical:
             registered), an unrelated topic; lz4 chunks.
  realsense  librealsense's recorder layout: /device_0/sensor_1/Color_0/image/data (rgb8),
             .../Depth_0/image/data (mono16), their info/camera_info, image/metadata KeyValue
             topics ("Actual Exposure" in microseconds: colour alternating 2000 / 8000, depth
             another value the import must not take), "Depth Units" 0.0001 m; bz2 chunks.
  float      32FC1 depth in metres (with NaN and 0 holes), bgra8 colour as a PNG
             CompressedImage, stamps with one colour frame that has no depth partner;
             uncompressed, chunked.

OUT_DIR gets test.bag and truth/: NNN.colour.png (BGR as OpenCV holds it), NNN.depth.png
(16-bit codes hdr3d must write), and truth.json (frames' stamps, exposures, K, D, units).
The message classes are generated from the message definitions (genpy.dynamic), as rosbag does
for bags whose message packages are not installed; their md5sums equal sensor_msgs's.
Exit 77 when python3-rosbag or genpy is missing.
"""
import json
import os
import sys

try:
    import genpy
    import genpy.dynamic
    import rosbag
except ImportError as e:  # pragma: no cover
    print("skip: %s" % e)
    sys.exit(77)
import cv2
import numpy as np

HEADER = "uint32 seq\ntime stamp\nstring frame_id\n"
SEP = "\n" + "=" * 80 + "\nMSG: "
IMAGE = ("std_msgs/Header header\nuint32 height\nuint32 width\nstring encoding\n"
         "uint8 is_bigendian\nuint32 step\nuint8[] data\n" + SEP + "std_msgs/Header\n" + HEADER)
COMPRESSED = "std_msgs/Header header\nstring format\nuint8[] data\n" + SEP + "std_msgs/Header\n" + HEADER
INFO = ("std_msgs/Header header\nuint32 height\nuint32 width\nstring distortion_model\n"
        "float64[] D\nfloat64[9] K\nfloat64[9] R\nfloat64[12] P\nuint32 binning_x\n"
        "uint32 binning_y\nRegionOfInterest roi\n" + SEP + "std_msgs/Header\n" + HEADER + SEP +
        "sensor_msgs/RegionOfInterest\nuint32 x_offset\nuint32 y_offset\nuint32 height\n"
        "uint32 width\nbool do_rectify\n")

Image = genpy.dynamic.generate_dynamic("sensor_msgs/Image", IMAGE)["sensor_msgs/Image"]
Compressed = genpy.dynamic.generate_dynamic("sensor_msgs/CompressedImage",
                                            COMPRESSED)["sensor_msgs/CompressedImage"]
Info = genpy.dynamic.generate_dynamic("sensor_msgs/CameraInfo", INFO)["sensor_msgs/CameraInfo"]
KeyValue = genpy.dynamic.generate_dynamic("diagnostic_msgs/KeyValue",
                                          "string key\nstring value\n")["diagnostic_msgs/KeyValue"]
Float32 = genpy.dynamic.generate_dynamic("std_msgs/Float32", "float32 data\n")["std_msgs/Float32"]
assert Image._md5sum == "060021388200f6f0f447d0fcd9c64743"
assert Info._md5sum == "c9a58c1b0b154e0e6da7578cb991d214"

W, H = 64, 48
K = [61.5, 0, 31.25, 0, 62.0, 23.5, 0, 0, 1]
D = [0.05, -0.12, 0.001, -0.002, 0.03]


def stamp(t):
    return genpy.Time.from_sec(t)


def image_msg(t, seq, enc, data, step, frame="cam"):
    m = Image()
    m.header.seq = seq
    m.header.stamp = stamp(t)
    m.header.frame_id = frame
    m.height, m.width, m.encoding, m.is_bigendian, m.step = H, W, enc, 0, step
    m.data = data
    return m


def info_msg(t):
    m = Info()
    m.header.stamp = stamp(t)
    m.height, m.width = H, W
    m.distortion_model = "plumb_bob"
    m.D = D
    m.K = K
    m.R = [1, 0, 0, 0, 1, 0, 0, 0, 1]
    m.P = [K[0], 0, K[2], 0, 0, K[4], K[5], 0, 0, 0, 1, 0]
    return m


def main():
    layout, out = sys.argv[1], sys.argv[2]
    os.makedirs(os.path.join(out, "truth"), exist_ok=True)
    rng = np.random.default_rng({"ros": 1, "realsense": 2, "float": 3}[layout])
    compression = {"ros": "lz4", "realsense": "bz2", "float": "none"}[layout]
    bag = rosbag.Bag(os.path.join(out, "test.bag"), "w", compression=compression,
                     chunk_threshold=20000)
    truth = {"frames": [], "K": K, "D": D}
    n = 5
    t0 = 1000.0
    if layout == "ros":
        ct, dt = "/camera/rgb/image_raw", "/camera/depth_registered/image_raw"
        bag.write("/camera/rgb/camera_info", info_msg(t0), stamp(t0))
        bag.write("/camera/depth_registered/camera_info", info_msg(t0), stamp(t0))
        truth["units_per_metre"] = 1000
    elif layout == "realsense":
        ct, dt = "/device_0/sensor_1/Color_0/image/data", "/device_0/sensor_0/Depth_0/image/data"
        bag.write("/device_0/sensor_1/Color_0/info/camera_info", info_msg(t0), stamp(t0))
        bag.write("/device_0/sensor_0/Depth_0/info/camera_info", info_msg(t0), stamp(t0))
        u = Float32()
        u.data = 0.0001
        bag.write("/device_0/sensor_0/option/Depth Units/value", u, stamp(t0))
        truth["units_per_metre"] = 10000
    else:
        ct, dt = "/rgb/compressed", "/depth/image"
        bag.write("/rgb/camera_info", info_msg(t0), stamp(t0))
        truth["units_per_metre"] = 1000
    truth["colour_topic"], truth["depth_topic"] = ct, dt
    frame = 0
    for i in range(n + (1 if layout == "float" else 0)):
        t = t0 + 0.1 + i / 30.0
        bag_t = stamp(t + 0.004)  # received a little after the stamp
        bgr = rng.integers(0, 256, (H, W, 3), dtype=np.uint8)
        extra_colour = layout == "float" and i == 2  # no depth partner
        if layout == "float":
            bgra = np.dstack([bgr, np.full((H, W), 255, np.uint8)])
            ok, png = cv2.imencode(".png", bgra)
            c = Compressed()
            c.header.stamp = stamp(t)
            c.format = "bgra8; png compressed bgra8"
            c.data = png.tobytes()
            bag.write(ct, c, bag_t)
            colour_bytes = png.tobytes()
        else:
            rgb = bgr[:, :, ::-1].copy()
            bag.write(ct, image_msg(t, i, "rgb8", rgb.tobytes(), W * 3), bag_t)
        if layout == "realsense":
            for key, value in (("Frame Timestamp", "%.3f" % (t * 1000)),
                               ("Actual Exposure", "2000" if i % 2 == 0 else "8000")):
                kv = KeyValue()
                kv.key, kv.value = key, value
                bag.write("/device_0/sensor_1/Color_0/image/metadata", kv, bag_t)
        if extra_colour:
            continue
        td = t + 0.003  # depth stamps 3 ms after colour
        if layout == "float":
            metres = rng.uniform(0.5, 4.0, (H, W)).astype(np.float32)
            metres[0, :5] = np.nan
            metres[1, :5] = 0
            metres[2, :5] = 70.0  # beyond 16-bit millimetres: no depth
            codes = np.round(metres.astype(np.float64) * 1000)
            codes[~np.isfinite(codes)] = 0
            codes[(codes < 1) | (codes > 65535)] = 0
            codes = codes.astype(np.uint16)
            bag.write(dt, image_msg(td, i, "32FC1", metres.tobytes(), W * 4), stamp(td + 0.004))
        else:
            codes = rng.integers(0, 5000, (H, W), dtype=np.uint16)
            enc = "16UC1" if layout == "ros" else "mono16"
            bag.write(dt, image_msg(td, i, enc, codes.astype("<u2").tobytes(), W * 2),
                      stamp(td + 0.004))
        if layout == "ros":  # an IR image and an unrelated message in between
            ir = rng.integers(0, 1024, (H, W), dtype=np.uint16)
            bag.write("/camera/ir/image", image_msg(td, i, "mono16", ir.tobytes(), W * 2),
                      stamp(td + 0.005))
            u = Float32()
            u.data = float(i)
            bag.write("/camera/temperature", u, stamp(td + 0.005))
        if layout == "realsense":
            kv = KeyValue()
            kv.key, kv.value = "Actual Exposure", "33000"  # the depth sensor's: not colour's
            bag.write("/device_0/sensor_0/Depth_0/image/metadata", kv, stamp(td + 0.004))
        cv2.imwrite(os.path.join(out, "truth", "%03d.colour.png" % frame), bgr)
        cv2.imwrite(os.path.join(out, "truth", "%03d.depth.png" % frame), codes)
        f = {"stamp_s": td, "exposure_s": (0.002 if i % 2 == 0 else 0.008)
             if layout == "realsense" else 0}
        if layout == "float":
            f["colour_bytes"] = "%03d.colour.bin" % frame
            with open(os.path.join(out, "truth", f["colour_bytes"]), "wb") as g:
                g.write(colour_bytes)
        truth["frames"].append(f)
        frame += 1
    bag.close()
    with open(os.path.join(out, "truth", "truth.json"), "w") as g:
        json.dump(truth, g, indent=1)


if __name__ == "__main__":
    main()

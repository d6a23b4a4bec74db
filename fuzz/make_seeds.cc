// hdr3d_fuzz_seeds OUT_DIR SOURCE_DIR [DEV_DATA_DIR]: writes the seed corpus of every fuzz target
// into OUT_DIR/<target>/ (scripts/fuzz calls it; docs/robustness.md). Seeds are small valid
// files of every format, written by hdr3d's own writers and by OpenCV; the shipped examples
// (by their format key); and small crops of the real images in ../shared/data/dev when present.
// scripts/fuzz adds tests/bad-inputs/<target>/ and fuzz/regressions/<target>/.

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <vector>

#include "hdr3d/capture/oni_frame_log.h"
#include "hdr3d/capture/recording_index.h"
#include "hdr3d/capture/ros_messages.h"
#include "hdr3d/core/error.h"
#include "hdr3d/io/atomic_file.h"
#include "hdr3d/io/camera_formats.h"
#include "hdr3d/io/exr_io.h"
#include "hdr3d/io/frame_io.h"
#include "hdr3d/io/ply_io.h"
#include "hdr3d/io/rig_formats.h"
#include "hdr3d/io/scene_io.h"
#include "hdr3d/io/yaml_io.h"

namespace fs = std::filesystem;
using namespace hdr3d;  // NOLINT: a small program

namespace {

fs::path g_out;

void Put(const std::string& target, const std::string& name, const std::string& bytes) {
  fs::create_directories(g_out / target);
  std::ofstream(g_out / target / name, std::ios::binary) << bytes;
}

void PutImage(const std::string& target, const std::string& name, const cv::Mat& image,
              const std::vector<int>& params = {}) {
  std::vector<uchar> buf;
  if (!cv::imencode(fs::path(name).extension().string(), image, buf, params)) {
    std::cerr << "hdr3d_fuzz_seeds: cannot encode " << name << "\n";
    return;
  }
  Put(target, name, std::string(buf.begin(), buf.end()));
}

std::string ReadAll(const fs::path& p) { return ReadFileBytes(p.string()); }

// A few points with every property used, and one without light.
PointCloud7 SmallCloud() {
  PointCloud7 cloud;
  for (int i = 0; i < 6; ++i) {
    Point7 p;
    p.x = 0.1f * i - 0.2f;
    p.y = -0.05f * i;
    p.z = 1.0f + 0.25f * i;
    p.light_r = 0.2f * i;
    p.light_g = 0.1f;
    p.light_b = 3.5f;
    p.exposure_k = i % 2 == 0 ? 1.0f : 0.25f;
    p.certainty = 2.0f + i;
    p.light_certainty = i == 5 ? 0.0f : 0.5f;
    p.camera_id = static_cast<uint16_t>(i % 2);
    p.red = static_cast<uint8_t>(40 * i);
    p.green = 128;
    p.blue = 255;
    cloud.points.push_back(p);
  }
  return cloud;
}

void PlySeeds() {
  const PointCloud7 cloud = SmallCloud();
  Put("ply", "own-binary.ply", FormatPly(cloud, PlyEncoding::kBinaryLittleEndian));
  Put("ply", "own-ascii.ply", FormatPly(cloud, PlyEncoding::kAscii));
  Put("ply", "foreign-xyzrgb.ply",
      "ply\nformat ascii 1.0\ncomment from another tool\nelement vertex 3\nproperty float x\n"
      "property float y\nproperty float z\nproperty uchar red\nproperty uchar green\n"
      "property uchar blue\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
      "0 0 1 255 0 0\n0.5 0 1 0 255 0\n0 0.5 1.5 0 0 255\n3 0 1 2\n");
  // Big-endian doubles with a face list, as some scanners write.
  std::string be =
      "ply\nformat binary_big_endian 1.0\nelement vertex 2\nproperty double x\n"
      "property double y\nproperty double z\nproperty int camera\nelement face 1\n"
      "property list uchar uint vertex_indices\nend_header\n";
  auto put_be = [&](const void* v, size_t n) {
    const char* c = static_cast<const char*>(v);
    for (size_t i = 0; i < n; ++i) be += c[n - 1 - i];
  };
  for (double v : {0.0, 0.1, 1.0}) put_be(&v, 8);
  int32_t cam = 0;
  put_be(&cam, 4);
  for (double v : {0.2, -0.1, 2.0}) put_be(&v, 8);
  cam = 1;
  put_be(&cam, 4);
  be += '\2';
  for (uint32_t i : {0u, 1u}) put_be(&i, 4);
  Put("ply", "foreign-big-endian.ply", be);
}

void PcdSeeds() {
  Put("pcd", "ascii-xyzrgb.pcd",
      "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS x y z rgb\nSIZE 4 4 4 4\n"
      "TYPE F F F F\nCOUNT 1 1 1 1\nWIDTH 3\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 3\n"
      "DATA ascii\n0 0 1 4.2108e+06\n0.5 0 1 4.808e+06\nnan nan nan 0\n");
  std::string bin =
      "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 2\nHEIGHT 2\n"
      "VIEWPOINT 0 0 0 1 0 0 0\nPOINTS 4\nDATA binary\n";
  for (int i = 0; i < 4; ++i) {
    const float xyz[3] = {0.1f * i, 0.2f, 1.0f + i};
    bin.append(reinterpret_cast<const char*>(xyz), sizeof(xyz));
  }
  Put("pcd", "binary-organised.pcd", bin);
  std::string dbl =
      "VERSION .7\nFIELDS x y z intensity\nSIZE 8 8 8 2\nTYPE F F F U\nCOUNT 1 1 1 1\nWIDTH 1\n"
      "HEIGHT 1\nPOINTS 1\nDATA binary\n";
  const double xyz[3] = {0.5, 0.25, 2.0};
  dbl.append(reinterpret_cast<const char*>(xyz), sizeof(xyz));
  dbl += std::string("\x10\x00", 2);
  Put("pcd", "binary-double-intensity.pcd", dbl);
}

void YamlSeeds(const fs::path& source) {
  const std::map<std::string, std::string> target_of = {
      {"hdr3d-rig", "rig_yaml"},
      {"hdr3d-response", "response_yaml"},
      {"hdr3d-depth-model", "depth_model_yaml"},
      {"hdr3d-virtual-camera", "virtual_camera_yaml"},
      {"hdr3d-scene", "scene_yaml"},
      {"hdr3d-frame", "frame_yaml"}};
  for (const fs::path& dir : {source / "examples", source / "examples/scenes"}) {
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(dir, ec)) {
      if (e.path().extension() != ".yaml") continue;
      const std::string text = ReadAll(e.path());
      auto it = target_of.find(SniffYamlFormat(text));
      if (it != target_of.end()) Put(it->second, e.path().filename().string(), text);
    }
  }
  FrameInfo f;
  f.camera = "kinect0";
  f.index = 3;
  f.timestamp_s = 0.1;
  f.colour_file = "000003.colour.png";
  f.colour_exposure_k = 0.25;
  f.exposure_time_s = 0.004;
  f.gain = 2;
  f.nd_transmission = 0.5;
  f.depth_file = "000003.depth.png";
  f.ir_exposure_k = 0.25;
  f.ir_file = "000003.ir.png";
  Put("frame_yaml", "full.yaml", FormatFrameYaml(f));
  f.depth_file = f.ir_file = "";
  Put("frame_yaml", "colour-only.yaml", FormatFrameYaml(f));
  f.colour_file = "";
  f.depth_file = "000003.depth.pgm";
  f.depth_format = "kinect-pgm-le";
  Put("frame_yaml", "depth-only.yaml", FormatFrameYaml(f));

  Put("response_yaml", "linear-16bit-y.yaml", FormatResponseYaml(Response::Linear(4, 1)));
  Put("depth_model_yaml", "tum.yaml", FormatDepthModelYaml(DepthModel::MetricTum()));

  capture::RecordingIndex index;
  index.complete = true;
  index.stop_reason = "frames";
  index.oni = "session.oni";
  index.sequence = {{16, 100}, {4, 100}, {1, 200}};
  index.hold = 2;
  capture::RecordingCameraIndex cam;
  cam.name = "kinect0";
  cam.uri = "1d27/0601@1/2";
  cam.serial = "A00366A01234";
  cam.streams = {"colour", "depth", "ir"};
  cam.settled = 10;
  cam.written = 7;
  cam.dropped_queue = 2;
  cam.dropped_incomplete = 1;
  cam.dropped = {{3, 4}, {8, 8}};
  index.cameras.push_back(cam);
  cam.name = "kinect1";
  cam.dropped = {};
  cam.written = 10;
  cam.dropped_queue = cam.dropped_incomplete = 0;
  index.cameras.push_back(cam);
  Put("recording_yaml", "complete.yaml", capture::FormatRecordingIndex(index));

  capture::OniFrameLog log;
  log.camera = "kinect0";
  log.uri = "1d27/0601@1/2";
  log.serial = "A00366A01234";
  log.nd_transmission = 0.25;
  for (capture::StreamKind kind : {capture::StreamKind::kColour, capture::StreamKind::kDepth}) {
    capture::OniFrameLog::Stream s;
    s.kind = kind;
    for (int i = 0; i < 3; ++i) {
      capture::FrameLogEntry e;
      e.timestamp_us = 33333 * i + 17;
      e.frame_index = i + 1;
      e.hash = (uint64_t{1} << 51) + 12345 * i;
      e.setting = {i % 2 == 0 ? 16.0 : 4.0, 100};
      e.known = i != 2;
      s.frames.push_back(e);
    }
    log.streams.push_back(s);
  }
  Put("oni_log_yaml", "two-streams.yaml", capture::FormatOniFrameLog(log));

  const fs::path boards = g_out / "boards_yaml";
  fs::create_directories(boards);
  BoardViews views;
  views.board = {9, 6, 0.025};
  Pose p = Pose::Identity();
  p.translation = Eigen::Vector3d(-0.1, -0.06, 0.9);
  views.ref_from_board = {p, p};
  WriteBoardsYaml((boards / "two-views.yaml").string(), views);

  Put("exposure_list", "fractions.txt", "# shutter times\n1/32\n1/16\n\n0.125  # s\n1/4\n1\n");
  Put("exposure_list", "named.txt", "a.png 1/32\nb.png 0.25\n");
  Put("exposure_list", "debevec.txt",
      "# Filename exposure 1/shutter_speed f/stop gain(db) ND_filters\n"
      "m61.png 32 0.03125 8 0 0\nm62.png 16 0.0625 11 6 0\n");
  CameraModel model(Intrinsics{525, 525, 0, 319.5, 239.5, 640, 480},
                    {0.1, -0.2, 0.001, 0.002, 0.05});
  Put("camera_file", "ros.yaml", FormatCameraModel(model, CameraFormat::kRos, "cam"));
  Put("camera_file", "opencv.yml", FormatCameraModel(model, CameraFormat::kOpenCv, "cam"));
  Put("camera_file", "open3d.json",
      FormatCameraModel(CameraModel(model.intrinsics(), {}), CameraFormat::kOpen3d, "cam"));
  Put("camera_file", "tum.txt",
      "1305031102.175304 1.3 0.6 1.6 0.65 0.65 -0.29 -0.22\n1305031102.21 1.31 0.61 1.6 0.65 "
      "0.65 -0.29 -0.22\n");
  SensorPair pair{CameraModel(Intrinsics{521, 522, 0, 325, 248, 640, 480}, {0.2, -0.6, 0, 0, 0}),
                  model, Pose::Identity()};
  pair.colour_from_depth.translation = Eigen::Vector3d(-0.025, 0.0001, 0.002);
  Put("camera_file", "opencv-stereo.yml",
      FormatSensorPair(pair, PairFormat::kOpenCvStereo, true, "cam"));
  pair.depth = CameraModel(model.intrinsics(), {0.1, -0.2, 0.001, 0.002, 0});
  Put("camera_file", "kalibr.yaml", FormatSensorPair(pair, PairFormat::kKalibr, true, "cam"));
  Put("camera_file", "redwood.log", "0 0 1\n1 0 0 2\n0 1 0 2\n0 0 1 -0.3\n0 0 0 1\n");
}

void ExrSeeds() {
  const fs::path depth_dir = g_out / "depth_exr", radiance_dir = g_out / "radiance_exr";
  fs::create_directories(depth_dir);
  fs::create_directories(radiance_dir);
  DepthMap d;
  d.depth_m = cv::Mat1f(6, 8, 1.5f);
  d.depth_m(0, 0) = 0;
  d.depth_m(2, 3) = 4.25f;
  d.certainty = cv::Mat1f(6, 8, 0.5f);
  d.certainty(0, 0) = 0;
  d.model = "kinect disparity, paper certainty";
  WriteDepthExr((depth_dir / "depth.exr").string(), d);
  d.count = cv::Mat1b(6, 8, 2);
  WriteDepthExr((depth_dir / "depth-count.exr").string(), d);
  RadianceImage r;
  r.light = cv::Mat3f(6, 8, cv::Vec3f(0.1f, 2.0f, 30.0f));
  r.certainty = cv::Mat1f(6, 8, 1.0f);
  WriteRadianceExr((radiance_dir / "rgb.exr").string(), r);
  r.light = cv::Mat1f(4, 5, 0.75f);
  r.certainty = cv::Mat1f(4, 5, 0.25f);
  WriteRadianceExr((radiance_dir / "grey.exr").string(), r);
  // Foreign HDR images as OpenCV writes them (B G R or Y, no certainty), float and half.
  const cv::Mat3f foreign(5, 7, cv::Vec3f(0.5f, 1.0f, 8.0f));
  PutImage("radiance_exr", "opencv-float.exr", foreign,
           {cv::IMWRITE_EXR_TYPE, cv::IMWRITE_EXR_TYPE_FLOAT});
  PutImage("radiance_exr", "opencv-half.exr", foreign,
           {cv::IMWRITE_EXR_TYPE, cv::IMWRITE_EXR_TYPE_HALF});
  PutImage("radiance_exr", "opencv-grey.exr", cv::Mat1f(3, 4, 2.0f));
  // Each kind also seeds the other target (sniffing, wrong-kind refusals).
  for (const auto& e : fs::directory_iterator(depth_dir)) {
    fs::copy_file(e.path(), radiance_dir / ("depth-" + e.path().filename().string()),
                  fs::copy_options::overwrite_existing);
  }
  fs::copy_file(radiance_dir / "rgb.exr", depth_dir / "radiance-rgb.exr",
                fs::copy_options::overwrite_existing);
}

void ImageSeeds(const fs::path& dev) {
  cv::Mat1w codes(6, 8);
  for (int y = 0; y < codes.rows; ++y) {
    for (int x = 0; x < codes.cols; ++x) codes(y, x) = static_cast<uint16_t>(600 + 97 * (x + y));
  }
  codes(0, 0) = 0;
  PutImage("depth_image", "codes.png", codes);
  PutImage("depth_image", "codes.pgm", codes);
  PutImage("depth_image", "codes.tiff", codes);
  cv::Mat1w disparity = codes * 0 + 700;
  disparity(1, 1) = 2047;
  PutImage("depth_image", "disparity.pgm", disparity);
  PutImage("depth_image", "eight-bit.png", cv::Mat1b(4, 4, 7));

  cv::Mat3b colour(6, 8, cv::Vec3b(10, 128, 250));
  colour(2, 2) = cv::Vec3b(255, 255, 255);
  PutImage("colour_image", "colour.png", colour);
  PutImage("colour_image", "colour.jpg", colour);
  PutImage("colour_image", "colour.ppm", colour);
  PutImage("colour_image", "colour.bmp", colour);
  PutImage("colour_image", "colour.tiff", colour);
  cv::Mat3w colour16;
  colour.convertTo(colour16, CV_16U, 257);
  PutImage("colour_image", "colour16.png", colour16);
  PutImage("colour_image", "grey.pgm", cv::Mat1b(5, 3, 99));
  cv::Mat4b alpha(3, 3, cv::Vec4b(1, 2, 3, 128));
  PutImage("colour_image", "alpha.png", alpha);

  if (dev.empty() || !fs::is_directory(dev)) return;
  // Small crops of real frames, each in its own format (the decoders' paths for real files).
  struct Crop {
    const char* file;
    const char* target;
    const char* name;
  };
  const Crop crops[] = {
      {"rgbd_tum_fr2_pair_slambook/1_depth.png", "depth_image", "tum-x5000.png"},
      {"rgbd_open3d_testdata/other_formats/TUM_depth.png", "depth_image", "tum.png"},
      {"rgbd_open3d_testdata/other_formats/NYU_depth.pgm", "depth_image", "nyu-le.pgm"},
      {"rgbd_open3d_testdata/other_formats/SUN_depth.png", "depth_image", "sun.png"},
      {"rgbd_open3d_testdata/redwood_synthetic/depth/00000.png", "depth_image", "redwood-mm.png"},
      {"rgbd_tum_fr2_pair_slambook/1.png", "colour_image", "tum.png"},
      {"rgbd_open3d_testdata/other_formats/NYU_color.ppm", "colour_image", "nyu.ppm"},
      {"rgbd_open3d_testdata/other_formats/SUN_color.jpg", "colour_image", "sun.jpg"},
      {"rgbd_open3d_testdata/redwood_synthetic/color/00000.jpg", "colour_image", "redwood.jpg"},
      {"hdr_debevec_memorial/memorial0066.png", "colour_image", "memorial.png"},
      {"opencv_stereo_chessboard/left01.jpg", "colour_image", "chessboard.jpg"},
  };
  for (const Crop& c : crops) {
    const cv::Mat image = cv::imread((dev / c.file).string(), cv::IMREAD_UNCHANGED);
    if (image.empty()) continue;
    // The middle 32 x 24 pixels, re-encoded in the file's own format and bit depth (a PGM's
    // bytes are kept as they are, so NYU's little-endian codes stay little-endian).
    const cv::Rect roi(image.cols / 2 - 16, image.rows / 2 - 12, 32, 24);
    PutImage(c.target, c.name, image(roi).clone());
  }
  for (const char* yml :
       {"opencv_stereo_chessboard/intrinsics.yml", "opencv_stereo_chessboard/calibration.yml"}) {
    std::error_code ec;
    if (!fs::exists(dev / yml, ec)) continue;
    const std::string text = ReadAll(dev / yml);
    Put("rig_yaml", fs::path(yml).filename().string(), text);
    Put("virtual_camera_yaml", fs::path(yml).filename().string(), text);
  }
  std::error_code ec;
  if (fs::exists(dev / "hdr_debevec_memorial/shutter_times.txt", ec)) {
    Put("exposure_list", "memorial-shutter-times.txt",
        ReadAll(dev / "hdr_debevec_memorial/shutter_times.txt"));
  }
}

}  // namespace

// ROS bag 2.0 records, assembled by hand (the format of io/rosbag.h): a bag header, one
// uncompressed chunk holding an Image and a CameraInfo connection and a message of each, and the
// connections again, as the index section repeats them.
std::string BagField(const std::string& name, const std::string& value) {
  const std::string f = name + "=" + value;
  const uint32_t n = static_cast<uint32_t>(f.size());
  return std::string(reinterpret_cast<const char*>(&n), 4) + f;
}
std::string U32Bytes(uint32_t v) { return std::string(reinterpret_cast<const char*>(&v), 4); }
std::string BagRecord(const std::string& header, const std::string& data) {
  return U32Bytes(static_cast<uint32_t>(header.size())) + header +
         U32Bytes(static_cast<uint32_t>(data.size())) + data;
}
std::string BagString(const std::string& s) {
  return U32Bytes(static_cast<uint32_t>(s.size())) + s;
}

void BagSeeds() {
  const std::string time = U32Bytes(100) + U32Bytes(5);
  const std::string header = U32Bytes(0) + time + BagString("cam");  // std_msgs/Header
  auto connection = [](uint32_t id, const std::string& topic, const std::string& type,
                       const std::string& md5) {
    return BagRecord(
        BagField("op", "\x07") + BagField("conn", U32Bytes(id)) + BagField("topic", topic),
        BagField("topic", topic) + BagField("type", type) + BagField("md5sum", md5) +
            BagField("message_definition", ""));
  };
  std::string pixels;
  for (int i = 0; i < 2 * 3 * 3; ++i) pixels += static_cast<char>(i * 13);
  const std::string image = header + U32Bytes(2) + U32Bytes(3) + BagString("rgb8") +
                            std::string(1, '\0') + U32Bytes(9) + BagString(pixels);
  std::string info = header + U32Bytes(2) + U32Bytes(3) + BagString("plumb_bob") + U32Bytes(5);
  const double d[5] = {0.1, -0.2, 0, 0, 0};
  const double k[9] = {3, 0, 1.5, 0, 3, 1, 0, 0, 1};
  const double r[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  const double p[12] = {3, 0, 1.5, 0, 0, 3, 1, 0, 0, 0, 1, 0};
  info += std::string(reinterpret_cast<const char*>(d), sizeof d) +
          std::string(reinterpret_cast<const char*>(k), sizeof k) +
          std::string(reinterpret_cast<const char*>(r), sizeof r) +
          std::string(reinterpret_cast<const char*>(p), sizeof p) + U32Bytes(0) + U32Bytes(0) +
          U32Bytes(0) + U32Bytes(0) + U32Bytes(0) + U32Bytes(0) + std::string(1, '\0');
  const std::string conns =
      connection(0, "/camera/rgb/image_raw", ros::kImageType, ros::kImageMd5) +
      connection(1, "/camera/rgb/camera_info", ros::kCameraInfoType, ros::kCameraInfoMd5);
  const std::string chunk =
      conns +
      BagRecord(BagField("op", "\x02") + BagField("conn", U32Bytes(0)) + BagField("time", time),
                image) +
      BagRecord(BagField("op", "\x02") + BagField("conn", U32Bytes(1)) + BagField("time", time),
                info);
  const std::string bag_header =
      BagRecord(BagField("op", "\x03") + BagField("index_pos", std::string(8, '\0')) +
                    BagField("conn_count", U32Bytes(2)) + BagField("chunk_count", U32Bytes(1)),
                std::string(64, ' '));
  Put("ros_bag", "image_info.bag",
      "#ROSBAG V2.0\n" + bag_header +
          BagRecord(BagField("op", "\x05") + BagField("compression", "none") +
                        BagField("size", U32Bytes(static_cast<uint32_t>(chunk.size()))),
                    chunk) +
          conns);
}

int main(int argc, char** argv) {
  if (argc < 3) {
    std::cerr << "usage: hdr3d_fuzz_seeds OUT_DIR SOURCE_DIR [DEV_DATA_DIR]\n";
    return 2;
  }
  g_out = argv[1];
  try {
    fs::create_directories(g_out);
    PlySeeds();
    PcdSeeds();
    YamlSeeds(argv[2]);
    ExrSeeds();
    ImageSeeds(argc > 3 ? argv[3] : "");
    BagSeeds();
  } catch (const std::exception& e) {
    std::cerr << "hdr3d_fuzz_seeds: " << e.what() << "\n";
    return 1;
  }
  return 0;
}

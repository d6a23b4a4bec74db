// ROS 1 bags (issue 22): bags written by ROS's own writer (python3-rosbag, through
// tests/tools/write_test_bag.py) in three layouts (a ROS driver's topics with lz4 chunks,
// librealsense's recorder layout with bz2 chunks and exposure metadata, 32FC1 depth and a PNG
// CompressedImage uncompressed) import with hdr3d-import --bag to the frames, stamps, exposures,
// camera model and depth units they were written from; damaged bags are refused in one line.

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "hdr3d/capture/ros_messages.h"
#include "hdr3d/core/error.h"
#include "hdr3d/io/frame_io.h"
#include "hdr3d/io/rosbag.h"
#include "hdr3d/io/yaml_io.h"
#include "test_util.h"

namespace hdr3d {
namespace {

using test::RunTool;
namespace fs = std::filesystem;

// Writes `layout`'s bag and truth into dir/layout; false (and a skip message) when
// python3-rosbag is missing.
bool WriteBag(const test::ScratchDir& dir, const std::string& layout, std::string* why) {
  const std::string out = dir / layout;
  const std::string cmd = std::string("/usr/bin/python3 ") + HDR3D_SOURCE_DIR +
                          "/tests/tools/write_test_bag.py " + layout + " " + out + " > " +
                          dir / "py.log" + " 2>&1";
  const int status = std::system(cmd.c_str());
  const int code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  *why = test::ReadText(dir / "py.log");
  if (code == 77) return false;
  EXPECT_EQ(code, 0) << *why;
  return code == 0;
}

bool SameImage(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() && cv::norm(a, b, cv::NORM_INF) == 0;
}

void CheckImport(const test::ScratchDir& dir, const std::string& layout) {
  const std::string bag = dir / (layout + "/test.bag"), out = dir / (layout + "-capture");
  const nlohmann::json truth =
      nlohmann::json::parse(test::ReadText(dir / (layout + "/truth/truth.json")));
  const test::ToolResult r =
      RunTool(dir, "hdr3d-import --bag " + bag + " -o " + out + " --report " + dir / "r.json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err, "");
  const nlohmann::json report = nlohmann::json::parse(test::ReadText(dir / "r.json"));
  EXPECT_EQ(report["results"]["colour_topic"], truth["colour_topic"]);
  EXPECT_EQ(report["results"]["depth_topic"], truth["depth_topic"]);

  // The rig is the CameraInfo's model, registered.
  const Rig rig = ReadRigYaml(out + "/rig.yaml");
  ASSERT_EQ(rig.cameras.size(), 1u);
  for (const CameraModel* m : {&rig.cameras[0].colour, &rig.cameras[0].depth}) {
    const Intrinsics& k = m->intrinsics();
    EXPECT_EQ(k.fx, truth["K"][0].get<double>());
    EXPECT_EQ(k.cx, truth["K"][2].get<double>());
    EXPECT_EQ(k.fy, truth["K"][4].get<double>());
    EXPECT_EQ(k.cy, truth["K"][5].get<double>());
    EXPECT_EQ(k.width, 64);
    EXPECT_EQ(k.height, 48);
    const auto d = m->distortion().AsArray();
    for (size_t i = 0; i < 5; ++i) EXPECT_EQ(d[i], truth["D"][i].get<double>()) << i;
  }
  const DepthModel depth = ReadDepthModelYaml(out + "/depth-model.yaml");
  EXPECT_EQ(depth.encoding, DepthModel::Encoding::kMetric);
  EXPECT_EQ(depth.units_per_metre, truth["units_per_metre"].get<double>());

  // Every frame: its images, stamp and exposure.
  const auto& frames = truth["frames"];
  ASSERT_EQ(report["results"]["frames"].get<size_t>(), frames.size());
  const double t0 = frames[0]["stamp_s"].get<double>();
  for (size_t i = 0; i < frames.size(); ++i) {
    char stem[32];
    std::snprintf(stem, sizeof stem, "%06zu", i);
    const FrameInfo f = ReadFrameYaml(out + "/camera/" + stem + ".yaml");
    EXPECT_NEAR(f.timestamp_s, frames[i]["stamp_s"].get<double>() - t0, 2e-6) << i;
    const double exposure = frames[i]["exposure_s"].get<double>();
    EXPECT_DOUBLE_EQ(f.colour_exposure_k, exposure > 0 ? exposure : 1.0) << i;
    EXPECT_DOUBLE_EQ(f.exposure_time_s, exposure) << i;
    char truth_stem[32];
    std::snprintf(truth_stem, sizeof truth_stem, "%03zu", i);
    const std::string truth_dir = dir / (layout + "/truth/");
    const cv::Mat colour = cv::imread(out + "/camera/" + f.colour_file, cv::IMREAD_UNCHANGED);
    const cv::Mat colour_truth =
        cv::imread(truth_dir + truth_stem + ".colour.png", cv::IMREAD_UNCHANGED);
    if (frames[i].contains("colour_bytes")) {  // a CompressedImage: its bytes, as stored
      EXPECT_EQ(test::ReadText(out + "/camera/" + f.colour_file),
                test::ReadText(truth_dir + frames[i]["colour_bytes"].get<std::string>()))
          << i;
      cv::Mat bgr;
      cv::cvtColor(colour, bgr, cv::COLOR_BGRA2BGR);
      EXPECT_TRUE(SameImage(bgr, colour_truth)) << i;
    } else {
      EXPECT_TRUE(SameImage(colour, colour_truth)) << i;
    }
    const cv::Mat depth_image = cv::imread(out + "/camera/" + f.depth_file, cv::IMREAD_UNCHANGED);
    EXPECT_TRUE(SameImage(depth_image,
                          cv::imread(truth_dir + truth_stem + ".depth.png", cv::IMREAD_UNCHANGED)))
        << i;
  }
}

TEST(BagImport, RosDriverTopicsWithLz4Chunks) {
  test::ScratchDir dir;
  std::string why;
  if (!WriteBag(dir, "ros", &why)) GTEST_SKIP() << "python3-rosbag is not installed: " << why;
  CheckImport(dir, "ros");
}

TEST(BagImport, RealSenseLayoutWithExposureMetadataAndDepthUnitsInBz2Chunks) {
  test::ScratchDir dir;
  std::string why;
  if (!WriteBag(dir, "realsense", &why)) GTEST_SKIP() << "python3-rosbag is not installed: " << why;
  CheckImport(dir, "realsense");
  // The imported capture runs through back-projection with its own rig and depth model.
  const test::ToolResult r = RunTool(
      dir, "hdr3d-backproject --rig " + dir / "realsense-capture/rig.yaml" + " --depth-model " +
               dir / "realsense-capture/depth-model.yaml" + " --depth " +
               dir / "realsense-capture/camera/000000.depth.png" + " -o " + dir / "c.ply");
  EXPECT_EQ(r.exit_code, 0) << r.err;
}

TEST(BagImport, FloatDepthAndCompressedColourUncompressed) {
  test::ScratchDir dir;
  std::string why;
  if (!WriteBag(dir, "float", &why)) GTEST_SKIP() << "python3-rosbag is not installed: " << why;
  CheckImport(dir, "float");
}

TEST(BagImport, RefusesDamagedBagsAndWrongTopicsInOneLine) {
  test::ScratchDir dir;
  std::string why;
  if (!WriteBag(dir, "ros", &why)) GTEST_SKIP() << "python3-rosbag is not installed: " << why;
  const std::string bag = test::ReadText(dir / "ros/test.bag");
  test::WriteText(dir / "cut.bag", bag.substr(0, bag.size() / 2));
  test::WriteText(dir / "notabag.bag", "#ROSBAG V1.2\n" + bag.substr(13));
  test::WriteText(dir / "text.bag", "hello\n");
  std::string flipped = bag;
  flipped[flipped.size() / 3] ^= 0x5a;  // inside an lz4 chunk
  test::WriteText(dir / "flipped.bag", flipped);
  struct Case {
    std::string args, says;
  };
  const std::vector<Case> cases = {
      {"--bag " + dir / "cut.bag", "cut short"},
      {"--bag " + dir / "notabag.bag", "another version"},
      {"--bag " + dir / "text.bag", "not a ROS 1 bag"},
      {"--bag " + dir / "flipped.bag", "byte"},
      {"--bag " + dir / "ros/test.bag" + " --colour-topic /nope", "its topics: /camera"},
      {"--bag " + dir / "ros/test.bag" + " --colour-topic /camera/temperature",
       "holds std_msgs/Float32"},
      {"--bag " + dir / "ros/test.bag" + " --depth-topic /camera/rgb/image_raw", "not as depth"},
  };
  for (const Case& c : cases) {
    const test::ToolResult r = RunTool(dir, "hdr3d-import " + c.args + " -o " + dir / "out");
    EXPECT_EQ(r.exit_code, 2) << c.args << ": " << r.err;
    EXPECT_EQ(test::Lines(r.err), 1) << c.args << ": " << r.err;
    EXPECT_NE(r.err.find(c.says), std::string::npos) << c.args << ": " << r.err;
    EXPECT_FALSE(fs::exists(dir / "out")) << c.args;
  }
}

TEST(BagImport, RefusesAnotherDefinitionOfAMessage) {
  test::ScratchDir dir;
  std::string why;
  if (!WriteBag(dir, "float", &why)) GTEST_SKIP() << "python3-rosbag is not installed: " << why;
  std::string bag = test::ReadText(dir / "float/test.bag");  // uncompressed: md5sums in clear
  const std::string md5 = ros::kImageMd5;
  size_t replaced = 0;
  for (size_t at = bag.find(md5); at != std::string::npos; at = bag.find(md5, at + 1)) {
    bag[at] = 'f';
    ++replaced;
  }
  ASSERT_GE(replaced, 1u);
  test::WriteText(dir / "other.bag", bag);
  const test::ToolResult r =
      RunTool(dir, "hdr3d-import --bag " + dir / "other.bag" + " -o " + dir / "out");
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("another definition"), std::string::npos) << r.err;
}

// Encodings: byte order, channel order and row padding undone as cv_bridge does.
TEST(RosImage, EncodingsByteOrderAndRowPadding) {
  ros::Image im;
  im.width = 2;
  im.height = 2;
  im.encoding = "16UC1";
  im.big_endian = true;
  im.step = 6;  // 2 bytes of padding per row
  im.data = std::string("\x01\x02\x03\x04pp\x05\x06\x07\x08pp", 12);
  cv::Mat m = ros::ImageToMat(im, "t");
  ASSERT_EQ(m.type(), CV_16UC1);
  EXPECT_EQ(m.at<uint16_t>(0, 0), 0x0102);
  EXPECT_EQ(m.at<uint16_t>(1, 1), 0x0708);
  im.big_endian = false;
  EXPECT_EQ(ros::ImageToMat(im, "t").at<uint16_t>(0, 1), 0x0403);
  im.encoding = "rgb16";
  im.width = 1;
  im.step = 6;
  im.big_endian = false;
  im.data = std::string("\x01\x00\x02\x00\x03\x00\x04\x00\x05\x00\x06\x00", 12);
  m = ros::ImageToMat(im, "t");
  ASSERT_EQ(m.type(), CV_16UC3);
  EXPECT_EQ(m.at<cv::Vec3w>(0, 0), cv::Vec3w(3, 2, 1));  // BGR
  EXPECT_EQ(m.at<cv::Vec3w>(1, 0), cv::Vec3w(6, 5, 4));
  im.data.resize(11);  // short
  EXPECT_THROW(ros::ImageToMat(im, "t"), InputError);
  im.encoding = "yuv422";
  EXPECT_THROW(ros::ImageToMat(im, "t"), InputError);
  // A message that is not an Image (a CameraInfo's bytes) is refused, not misread.
  EXPECT_THROW(ros::DecodeImage(std::string(20, '\x7f'), "t"), InputError);
}

// The reader alone: a bag cut anywhere (every 331st byte) is either read or
// refused with InputError, never anything else.
TEST(BagReader, EveryPrefixIsReadOrRefused) {
  test::ScratchDir dir;
  std::string why;
  if (!WriteBag(dir, "realsense", &why)) GTEST_SKIP() << "python3-rosbag is not installed: " << why;
  const std::string bag = test::ReadText(dir / "realsense/test.bag");
  size_t messages_full = 0;
  {
    std::istringstream in(bag);
    rosbag::ReadBag(in, "full", {}, [&](const auto&, const rosbag::Message&) { ++messages_full; });
  }
  EXPECT_EQ(messages_full, 5u * 5 + 3);  // 5 x (colour, 2 metadata, depth, 1 metadata), 3 once
  for (size_t n = 0; n < bag.size(); n += 331) {
    std::istringstream in(bag.substr(0, n));
    rosbag::ReadOptions options;
    options.strict = false;
    size_t messages = 0;
    try {
      rosbag::ReadBag(in, "prefix", options, [&](const auto&, const rosbag::Message& m) {
        ++messages;
        (void)m;
      });
    } catch (const InputError&) {
    }
    EXPECT_LE(messages, messages_full);
  }
}

}  // namespace
}  // namespace hdr3d

// Depth and colour decoders on real dataset frames (../shared/data/dev), against each dataset's
// published conversion evaluated directly.

#include "hdr3d/io/image_io.h"

#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include "hdr3d/core/error.h"
#include "hdr3d/depth/depth_map.h"
#include "test_util.h"

namespace hdr3d {
namespace {

const std::string kOther = "rgbd_open3d_testdata/other_formats";

TEST(DepthDecoders, TumFramesAreRawOver5000) {
  HDR3D_REQUIRE_DEV_DATA("rgbd_tum_fr2_pair_slambook");
  const std::string path = test::DevDataDir() + "/rgbd_tum_fr2_pair_slambook/1_depth.png";
  const cv::Mat1w raw = ReadRawDepthImage(path, DepthImageFormat::kPng16);
  const cv::Mat reference = cv::imread(path, cv::IMREAD_UNCHANGED);  // independent decode
  ASSERT_EQ(cv::norm(raw, reference, cv::NORM_INF), 0);
  DepthModel tum = DepthModel::MetricTum();
  tum.r_max_m = 100;
  const DepthMap d = DecodeDepth(raw, tum);
  int valid = 0;
  for (int y = 0; y < raw.rows; ++y) {
    for (int x = 0; x < raw.cols; ++x) {
      const double expected = raw(y, x) / 5000.0;
      if (raw(y, x) == 0 || expected < tum.r_min_m) {
        ASSERT_EQ(d.depth_m(y, x), 0.0f);
      } else {
        ASSERT_FLOAT_EQ(d.depth_m(y, x), static_cast<float>(expected));
        ++valid;
      }
    }
  }
  // Independent count: pixels with a non-zero code and at least 0.3 m.
  EXPECT_EQ(valid, cv::countNonZero(reference >= 0.3 * 5000));
  EXPECT_GT(valid, 0.5 * raw.total());
}

TEST(DepthDecoders, NyuRawDisparityMatchesTheNyuToolboxConversion) {
  HDR3D_REQUIRE_DEV_DATA(kOther);
  const std::string path = test::DevDataDir() + "/" + kOther + "/NYU_depth.pgm";
  const cv::Mat1w raw = ReadRawDepthImage(path, DepthImageFormat::kKinectPgmLE);
  // NYU Depth v2 (and Open3D) convert as depth = 351.3 / (1092.5 - raw), i.e. eq. 6 with
  // alpha = -1/351.3, beta = 1092.5/351.3.
  DepthModel nyu = DepthModel::KinectDisparity();
  nyu.alpha = -1.0 / 351.3;
  nyu.beta = 1092.5 / 351.3;
  nyu.r_min_m = 0.0;
  nyu.r_max_m = 7.0;
  const DepthMap d = DecodeDepth(raw, nyu);
  int valid = 0, invalid_code = 0;
  for (int y = 0; y < raw.rows; ++y) {
    for (int x = 0; x < raw.cols; ++x) {
      const int code = raw(y, x);
      ASSERT_LE(code, 2047);
      const double expected = 351.3 / (1092.5 - code);
      if (code == 2047) ++invalid_code;
      if (code == 2047 || expected <= 0 || expected > 7.0) {
        ASSERT_EQ(d.depth_m(y, x), 0.0f) << code;
      } else {
        ASSERT_NEAR(d.depth_m(y, x), expected, 2e-6 * expected) << code;
        ++valid;
      }
    }
  }
  EXPECT_GT(valid, 0.8 * raw.total());
  EXPECT_GT(invalid_code, 0);
  // The standard (big-endian) reading of the same file is refused with a byte-order hint.
  try {
    ReadRawDepthImage(path, DepthImageFormat::kKinectPgm);
    ADD_FAILURE() << "big-endian reading accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("byte order"), std::string::npos);
  }
}

TEST(DepthDecoders, SunRgbdUndoesTheBitRotation) {
  HDR3D_REQUIRE_DEV_DATA(kOther);
  const std::string path = test::DevDataDir() + "/" + kOther + "/SUN_depth.png";
  const cv::Mat1w raw = ReadRawDepthImage(path, DepthImageFormat::kSunRgbd);
  const cv::Mat1w stored = cv::imread(path, cv::IMREAD_UNCHANGED);
  for (int y = 0; y < raw.rows; y += 7) {
    for (int x = 0; x < raw.cols; x += 7) {
      const uint16_t v = stored(y, x);
      ASSERT_EQ(raw(y, x), static_cast<uint16_t>((v >> 3) | (v << 13)));
    }
  }
  // Plausible indoor millimetres after the rotation: median between 0.5 and 8 m.
  std::vector<uint16_t> values;
  for (uint16_t v : raw) {
    if (v > 0) values.push_back(v);
  }
  std::nth_element(values.begin(), values.begin() + values.size() / 2, values.end());
  EXPECT_GT(values[values.size() / 2], 500);
  EXPECT_LT(values[values.size() / 2], 8000);
}

TEST(ColourDecoders, ReadDatasetColourImages) {
  HDR3D_REQUIRE_DEV_DATA(kOther);
  for (const char* name : {"TUM_color.png", "NYU_color.ppm", "SUN_color.jpg"}) {
    const std::string path = test::DevDataDir() + "/" + kOther + "/" + name;
    const cv::Mat image = ReadColourImage(path);
    EXPECT_EQ(image.type(), CV_8UC3) << name;
    EXPECT_EQ(image.size(), cv::Size(640, 480)) << name;
  }
}

TEST(ColourDecoders, SixteenBitTiffAndPngKeepTheirValues) {
  test::ScratchDir dir;
  cv::Mat colour(5, 7, CV_16UC3);
  cv::randu(colour, 0, 65535);
  for (const char* name : {"c.tif", "c.png"}) {
    ASSERT_TRUE(cv::imwrite(dir / name, colour));
    const cv::Mat back = ReadColourImage(dir / name);
    ASSERT_EQ(back.type(), CV_16UC3) << name;
    EXPECT_EQ(cv::norm(back, colour, cv::NORM_INF), 0) << name;
  }
}

TEST(Decoders, BadImagesAreRefusedWithTheFileName) {
  test::ScratchDir dir;
  auto expect_error = [](const std::function<void()>& f, const std::string& path,
                         const std::string& fragment) {
    try {
      f();
      ADD_FAILURE() << "accepted " << path;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    }
  };
  test::WriteText(dir / "empty.png", "");
  expect_error([&] { ReadColourImage(dir / "empty.png"); }, dir / "empty.png", "empty");
  test::WriteText(dir / "junk.png", "\x89PNG\r\n\x1a\n but then garbage");
  expect_error([&] { ReadRawDepthImage(dir / "junk.png", DepthImageFormat::kPng16); },
               dir / "junk.png", "cannot decode");
  cv::imwrite(dir / "eight.png", cv::Mat1b(4, 4, 100));
  expect_error([&] { ReadRawDepthImage(dir / "eight.png", DepthImageFormat::kPng16); },
               dir / "eight.png", "16-bit");
  expect_error([&] { ReadColourImage(dir / "absent.jpg"); }, dir / "absent.jpg", "no such file");
  cv::Mat1w big(2, 2, 3000);
  cv::imwrite(dir / "disp.pgm", big);
  expect_error([&] { ReadRawDepthImage(dir / "disp.pgm", DepthImageFormat::kKinectPgm); },
               dir / "disp.pgm", "0..2047");
}

TEST(WriteImage, IsAtomicAndReportsFailure) {
  test::ScratchDir dir;
  const cv::Mat1w depth(6, 8, 1234);
  WriteImage(dir / "d.png", depth);
  EXPECT_EQ(cv::norm(cv::imread(dir / "d.png", cv::IMREAD_UNCHANGED), depth, cv::NORM_INF), 0);
  EXPECT_THROW(WriteImage(dir / "d.unknownext", depth), RuntimeError);
  EXPECT_EQ(dir.Count(), 1u);
}

}  // namespace
}  // namespace hdr3d

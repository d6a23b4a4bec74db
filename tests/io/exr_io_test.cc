// Depth and radiance EXR: exact round trips, foreign files, and bad input.

#include "hdr3d/io/exr_io.h"

#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfOutputFile.h>
#include <gtest/gtest.h>

#include <cstring>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "hdr3d/core/error.h"
#include "hdr3d/io/atomic_file.h"
#include "test_util.h"

namespace hdr3d {
namespace {

DepthMap TestDepth(bool with_count) {
  DepthMap d;
  d.depth_m.create(37, 53);
  d.certainty.create(37, 53);
  cv::RNG rng(7);
  for (int y = 0; y < d.height(); ++y) {
    for (int x = 0; x < d.width(); ++x) {
      const bool valid = (x * 7 + y * 3) % 11 != 0;
      d.depth_m(y, x) = valid ? static_cast<float>(rng.uniform(0.3, 5.3)) : 0.0f;
      d.certainty(y, x) = valid ? static_cast<float>(rng.uniform(1.0, 400.0)) : 0.0f;
    }
  }
  if (with_count) {
    d.count.create(d.depth_m.size());
    for (int y = 0; y < d.height(); ++y) {
      for (int x = 0; x < d.width(); ++x) d.count(y, x) = d.depth_m(y, x) > 0 ? 1 + (x % 3) : 0;
    }
  }
  d.model = "disparity alpha=-0.0030711016 beta=3.3309495161";
  return d;
}

bool Identical(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() &&
         cv::norm(a.reshape(1), b.reshape(1), cv::NORM_INF) == 0;
}

TEST(DepthExr, RoundTripsExactly) {
  test::ScratchDir dir;
  for (bool with_count : {false, true}) {
    const DepthMap d = TestDepth(with_count);
    WriteDepthExr(dir / "d.exr", d);
    const DepthMap back = ReadDepthExr(dir / "d.exr");
    EXPECT_TRUE(Identical(back.depth_m, d.depth_m));
    EXPECT_TRUE(Identical(back.certainty, d.certainty));
    EXPECT_EQ(back.count.empty(), !with_count);
    if (with_count) {
      EXPECT_TRUE(Identical(back.count, d.count));
    }
    EXPECT_EQ(back.model, d.model);
    EXPECT_EQ(SniffExrKind(ReadFileBytes(dir / "d.exr")), "depth");
  }
  EXPECT_EQ(dir.Count(), 1u);
}

TEST(RadianceExr, RoundTripsAndOpenCvReadsTheSameRgb) {
  test::ScratchDir dir;
  RadianceImage r;
  r.light.create(24, 31, CV_32FC3);
  cv::RNG rng(3);
  rng.fill(r.light, cv::RNG::UNIFORM, 0.0, 1000.0);
  r.certainty.create(24, 31);
  rng.fill(r.certainty, cv::RNG::UNIFORM, 0.0, 1.0);
  WriteRadianceExr(dir / "r.exr", r);
  const RadianceImage back = ReadRadianceExr(dir / "r.exr");
  EXPECT_TRUE(Identical(back.light, r.light));
  EXPECT_TRUE(Identical(back.certainty, r.certainty));
  // An independent reader: OpenCV's EXR decoder gives B, G, R in memory, as we keep it.
  const cv::Mat cv_read = cv::imread(dir / "r.exr", cv::IMREAD_UNCHANGED);
  ASSERT_EQ(cv_read.type(), CV_32FC3);
  EXPECT_TRUE(Identical(cv_read, r.light));

  RadianceImage grey;
  grey.light = cv::Mat1f(5, 6, 2.5f);
  grey.certainty = cv::Mat1f(5, 6, 1.0f);
  WriteRadianceExr(dir / "g.exr", grey);
  EXPECT_TRUE(Identical(ReadRadianceExr(dir / "g.exr").light, grey.light));
}

// Writes an EXR with the given float channels and no hdr3d attributes (a "foreign" file).
void WriteForeignExr(const std::string& path, const std::vector<std::string>& names,
                     std::vector<cv::Mat1f> planes) {
  Imf::Header h(planes[0].cols, planes[0].rows);
  Imf::FrameBuffer fb;
  for (size_t i = 0; i < names.size(); ++i) {
    h.channels().insert(names[i], Imf::Channel(Imf::FLOAT));
    fb.insert(names[i], Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(planes[i].ptr<float>()),
                                   sizeof(float), sizeof(float) * planes[i].cols));
  }
  Imf::OutputFile f(path.c_str(), h);
  f.setFrameBuffer(fb);
  f.writePixels(planes[0].rows);
}

TEST(DepthExr, ForeignZOnlyFileGetsUniformCertainty) {
  test::ScratchDir dir;
  cv::Mat1f z(4, 5, 1.5f);
  z(1, 2) = 0;
  WriteForeignExr(dir / "z.exr", {"Z"}, {z});
  const DepthMap d = ReadDepthExr(dir / "z.exr");
  EXPECT_EQ(d.certainty(0, 0), 1.0f);
  EXPECT_EQ(d.certainty(1, 2), 0.0f);
}

TEST(DepthExr, BadInputsAreRefusedWithTheFileName) {
  test::ScratchDir dir;
  auto expect_error = [&](const std::string& path, const std::string& fragment) {
    try {
      ReadDepthExr(path);
      ADD_FAILURE() << "accepted " << path;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    }
  };
  test::WriteText(dir / "empty.exr", "");
  expect_error(dir / "empty.exr", "wrong magic");
  test::WriteText(dir / "magic-only.exr", std::string("\x76\x2f\x31\x01", 4));
  expect_error(dir / "magic-only.exr", "wrong magic");  // too short to hold a version field
  test::WriteText(dir / "text.exr", "this is not an EXR file at all");
  expect_error(dir / "text.exr", "wrong magic");
  expect_error(dir / "missing.exr", "no such file");

  WriteDepthExr(dir / "good.exr", TestDepth(false));
  const std::string good = ReadFileBytes(dir / "good.exr");
  for (size_t keep : {size_t{8}, good.size() / 3, good.size() - 10}) {
    test::WriteText(dir / "cut.exr", good.substr(0, keep));
    EXPECT_THROW(ReadDepthExr(dir / "cut.exr"), InputError) << keep;
  }

  // A header declaring a 100000 x 100000 image is refused before allocating.
  std::string huge = good;
  const std::string key = std::string("dataWindow") + '\0' + "box2i" + '\0';
  const size_t at = huge.find(key);
  ASSERT_NE(at, std::string::npos);
  const int32_t box[4] = {0, 0, 99999, 99999};
  std::memcpy(&huge[at + key.size() + 4], box, sizeof(box));
  test::WriteText(dir / "huge.exr", huge);
  expect_error(dir / "huge.exr", "dataWindow");

  cv::Mat1f z(3, 3, 1.0f), c(3, 3, 1.0f);
  z(1, 1) = NAN;
  WriteForeignExr(dir / "nan.exr", {"Z", "certainty"}, {z, c});
  expect_error(dir / "nan.exr", "not finite");
  z(1, 1) = -2;
  WriteForeignExr(dir / "neg.exr", {"Z", "certainty"}, {z, c});
  expect_error(dir / "neg.exr", "negative");
  WriteForeignExr(dir / "noz.exr", {"R", "G", "B"}, {z, z, z});
  expect_error(dir / "noz.exr", "Z");

  // A radiance EXR is not a depth EXR.
  RadianceImage r{cv::Mat1f(2, 2, 1.0f), cv::Mat1f(2, 2, 1.0f)};
  WriteRadianceExr(dir / "rad.exr", r);
  expect_error(dir / "rad.exr", "expected 'depth'");
}

TEST(DepthExr, WriterValidatesAndLeavesNothingOnFailure) {
  test::ScratchDir dir;
  DepthMap d = TestDepth(false);
  d.certainty(0, 0) = 5;
  d.depth_m(0, 0) = 0;  // certainty without depth
  EXPECT_THROW(WriteDepthExr(dir / "bad.exr", d), InputError);
  EXPECT_THROW(WriteDepthExr(dir / "no-such-dir/d.exr", TestDepth(false)), RuntimeError);
  EXPECT_EQ(dir.Count(), 0u);
}

}  // namespace
}  // namespace hdr3d

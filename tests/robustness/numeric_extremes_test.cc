// Arithmetic on extreme finite input (issue 27, docs/robustness.md): valid files whose values lie
// near the float limits (certainty or light 3.4e38, exposures 1e+-300, a truth pixel at 1e-38 m,
// a uniform or one-pixel image). Every stage must give a finite, valid result or refuse the
// input with one line naming it; no NaN may reach an index. The library cases check the values;
// the tool cases check what a user sees (exit code, one stderr line, a finite output file).

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <vector>

#include "hdr3d/camera/rig.h"
#include "hdr3d/cloud/merge_cloud.h"
#include "hdr3d/cloud/merge_pipeline.h"
#include "hdr3d/core/error.h"
#include "hdr3d/depth/depth_model_fit.h"
#include "hdr3d/depth/merge_depth.h"
#include "hdr3d/io/exr_io.h"
#include "hdr3d/io/ply_io.h"
#include "hdr3d/io/yaml_io.h"
#include "hdr3d/photometric/merge_radiance.h"
#include "hdr3d/photometric/tonemap.h"
#include "hdr3d/render/render.h"
#include "test_util.h"

namespace hdr3d {
namespace {

constexpr float kFloatMax = std::numeric_limits<float>::max();
const std::string kExamples = std::string(HDR3D_SOURCE_DIR) + "/examples";

// (Not cv::checkRange: it counts FLT_MAX, a finite saturated certainty, as out of range.)
bool AllFinite(const cv::Mat& m) {
  const cv::Mat flat = m.reshape(1, static_cast<int>(m.total()));
  for (int i = 0; i < flat.rows; ++i) {
    for (int c = 0; c < flat.cols; ++c) {
      if (!std::isfinite(flat.at<float>(i, c))) return false;
    }
  }
  return true;
}

VirtualCamera SmallCamera() {
  VirtualCamera camera;
  camera.name = "small";
  Intrinsics k;
  k.fx = k.fy = 16;
  k.cx = 8;
  k.cy = 6;
  k.width = 16;
  k.height = 12;
  camera.model = CameraModel(k, Distortion{});
  return camera;
}

// The cloud: 10 identical points 1 m in front of the camera.
PointCloud7 TenPoints(float certainty, float light_certainty, float light) {
  PointCloud7 cloud;
  for (int i = 0; i < 10; ++i) {
    Point7 p;
    p.z = 1;
    p.light_r = light;
    p.light_g = light / 2;
    p.light_b = light / 4;
    p.certainty = certainty;
    p.light_certainty = light_certainty;
    cloud.points.push_back(p);
  }
  return cloud;
}

const TonemapOptions::Operator kOperators[] = {TonemapOptions::Operator::kReinhardGlobal,
                                               TonemapOptions::Operator::kLinear,
                                               TonemapOptions::Operator::kLog,
                                               TonemapOptions::Operator::kDrago,
                                               TonemapOptions::Operator::kMantiuk,
                                               TonemapOptions::Operator::kReinhardDevlin};

// --- library ---------------------------------------------------------------------------------

// The crash of the issue: the float sums of pass 2 overflowed to inf, the mean became NaN, and
// the tonemap turned the NaN into a table index (SIGSEGV).
TEST(NumericExtremes, RenderOfCertaintiesAndLightAt3p4e38IsFiniteAndExact) {
  struct Variant {
    float c, lc, light;
  };
  for (const Variant& v : {Variant{3.4e38f, 1, 0.5f}, Variant{1, 3.4e38f, 0.5f},
                           Variant{1, 1, 3.4e38f}, Variant{3.4e38f, 3.4e38f, 3.4e38f}}) {
    SCOPED_TRACE(testing::Message() << "c " << v.c << " lc " << v.lc << " light " << v.light);
    const RenderResult r = RenderCloud(TenPoints(v.c, v.lc, v.light), SmallCamera(), nullptr, {});
    ASSERT_TRUE(AllFinite(r.radiance.light));
    ASSERT_TRUE(AllFinite(r.radiance.certainty));
    ASSERT_TRUE(AllFinite(r.depth.depth_m));
    ASSERT_TRUE(AllFinite(r.depth.certainty));
    EXPECT_NO_THROW(r.depth.Validate("render"));
    // The points' own values come back: the means of identical points.
    EXPECT_GT(r.stats.covered_pixels, 0u);
    EXPECT_NEAR(r.depth.depth_m(6, 8), 1.0f, 1e-6);
    const cv::Vec3f q = r.radiance.light.at<cv::Vec3f>(6, 8);
    EXPECT_NEAR(q[2] / v.light, 1.0, 1e-6);
    EXPECT_NEAR(q[0] / v.light, 0.25, 1e-6);
    EXPECT_GT(r.radiance.certainty(6, 8), 0.0f);
    if (v.c > 1) {
      EXPECT_EQ(r.depth.certainty(6, 8), kFloatMax);  // saturated, not infinite
    }
    for (TonemapOptions::Operator op : kOperators) {
      TonemapOptions options;
      options.op = op;
      const cv::Mat out = Tonemap(r.radiance, options);
      EXPECT_EQ(out.size(), r.radiance.light.size()) << ToString(op);
    }
  }
}

// NaN and infinite light (not from a reader: readers refuse them) must never index the sRGB
// table; they come out black.
TEST(NumericExtremes, TonemapNeverTurnsNanIntoAnIndex) {
  RadianceImage radiance;
  cv::Mat3f light(2, 3, cv::Vec3f(0.2f, 0.3f, 0.4f));
  light(0, 0) = cv::Vec3f(std::nanf(""), std::nanf(""), std::nanf(""));
  light(0, 1) = cv::Vec3f(1, std::numeric_limits<float>::infinity(), 1);
  radiance.light = light;
  radiance.certainty = cv::Mat1f(2, 3, 1.0f);
  for (TonemapOptions::Operator op : kOperators) {
    TonemapOptions options;
    options.op = op;
    const cv::Mat out = Tonemap(radiance, options);
    ASSERT_EQ(out.size(), radiance.light.size()) << ToString(op);
  }
  TonemapOptions reinhard;
  EXPECT_EQ(Tonemap(radiance, reinhard).at<cv::Vec3b>(0, 0), cv::Vec3b(0, 0, 0));
}

// Mantiuk's operator (OpenCV) asserted on a uniform and on a one-pixel image.
TEST(NumericExtremes, MantiukOnUniformAndTinyImagesGivesAnImage) {
  TonemapOptions mantiuk;
  mantiuk.op = TonemapOptions::Operator::kMantiuk;
  for (const cv::Size size : {cv::Size(8, 8), cv::Size(1, 1), cv::Size(1, 5), cv::Size(7, 1),
                              cv::Size(2, 2), cv::Size(3, 3)}) {
    for (const cv::Vec3f& value : {cv::Vec3f(0.5f, 0.5f, 0.5f), cv::Vec3f(0.1f, 0.4f, 0.9f)}) {
      RadianceImage radiance;
      radiance.light = cv::Mat3f(size, value);
      radiance.certainty = cv::Mat1f(size, 1.0f);
      cv::Mat out;
      try {
        out = Tonemap(radiance, mantiuk);
      } catch (const cv::Exception& e) {
        FAIL() << size << ": OpenCV's assertion reached the caller: " << e.what();
      }
      EXPECT_EQ(out.size(), size);
    }
  }
  // A varied image of a few pixels still goes through Mantiuk's operator.
  RadianceImage varied;
  cv::Mat3f varied_light(4, 4, cv::Vec3f(0.2f, 0.2f, 0.2f));
  varied_light(1, 1) = cv::Vec3f(2, 2, 2);
  varied.light = varied_light;
  varied.certainty = cv::Mat1f(4, 4, 1.0f);
  const cv::Mat out = Tonemap(varied, mantiuk);
  EXPECT_GT(out.at<cv::Vec3b>(1, 1)[1], out.at<cv::Vec3b>(0, 0)[1]);
}

// Eq. 10-11's running means summed certainties in float: 3.4e38 + 3.4e38 = inf, a cloud the
// PLY writer then refused ("bad output file").
TEST(NumericExtremes, MergedCloudOfCertaintiesAt3p4e38IsValid) {
  PointCloud7 a, b;
  Point7 p;
  p.z = 1.5f;
  p.light_r = p.light_g = p.light_b = 0.5f;
  p.certainty = 3.4e38f;
  p.light_certainty = 3.4e38f;
  a.points.push_back(p);
  p.light_r = 0.7f;
  b.points.push_back(p);
  const PointCloud7 paper = MergeClouds({a, b}, MergeCloudOptions{});
  ASSERT_EQ(paper.size(), 1u);
  EXPECT_NO_THROW(paper.Validate("merged"));
  EXPECT_EQ(paper.points[0].certainty, kFloatMax);
  EXPECT_NEAR(paper.points[0].light_r, 0.6f, 1e-6);
  for (auto method : {MergePipelineOptions::Method::kFuse, MergePipelineOptions::Method::kPaper}) {
    MergePipelineOptions options;
    options.method = method;
    const PointCloud7 merged = RunMergePipeline({a, b}, nullptr, {}, options).merged;
    EXPECT_NO_THROW(merged.Validate("merged"));
  }
}

// Eq. 8 in float: c z and sum c overflowed (NaN or infinite depth, infinite certainty).
TEST(NumericExtremes, MergedDepthOfExtremeValuesIsValid) {
  const auto map = [](float z, float c) {
    DepthMap m;
    m.depth_m = cv::Mat1f(2, 2, z);
    m.certainty = cv::Mat1f(2, 2, c);
    m.count = cv::Mat1b(2, 2, uint8_t{1});
    return m;
  };
  for (size_t n : {2, 3}) {  // the float fast path and the general one
    SCOPED_TRACE(n);
    const DepthMap big_c =
        MergeDepth(std::vector<DepthMap>(n, map(2, 3.4e38f)), DepthModel::MetricMillimetres(), {});
    EXPECT_NO_THROW(big_c.Validate("merged"));
    EXPECT_EQ(big_c.depth_m(0, 0), 2.0f);
    EXPECT_EQ(big_c.certainty(0, 0), kFloatMax);
    const DepthMap far = MergeDepth(std::vector<DepthMap>(n, map(3e38f, 3e38f)),
                                    DepthModel::MetricMillimetres(), {});
    EXPECT_NO_THROW(far.Validate("merged"));
    EXPECT_NEAR(far.depth_m(0, 0) / 3e38f, 1.0, 1e-6);
    const DepthMap tiny = MergeDepth(std::vector<DepthMap>(n, map(1e-30f, 1e-30f)),
                                     DepthModel::MetricMillimetres(), {});
    EXPECT_NO_THROW(tiny.Validate("merged"));
    EXPECT_NEAR(tiny.depth_m(0, 0) / 1e-30f, 1.0, 1e-6);
  }
}

// Pairs of metric depth codes (mm) and truth over a slanted plane from 0.6 to 3.5 m.
struct DepthPairs {
  cv::Mat1w raw;
  cv::Mat1f truth;
};
DepthPairs MetricPairs() {
  DepthPairs p{cv::Mat1w(48, 64), cv::Mat1f(48, 64)};
  for (int y = 0; y < 48; ++y) {
    for (int x = 0; x < 64; ++x) {
      const float z = 0.6f + 0.045f * x + 0.001f * y;
      p.truth(y, x) = z;
      p.raw(y, x) = static_cast<uint16_t>(std::lround(z * 1000 + ((x * 7 + y * 3) % 5 - 2)));
    }
  }
  return p;
}

// One truth pixel at 1e-38 m gave sigma_at_1m = 4e74 (its residual over Z^2).
TEST(NumericExtremes, DepthModelFitIgnoresAStrayTruthPixel) {
  const DepthPairs clean = MetricPairs();
  const DepthModelFit reference =
      FitDepthModel({clean.raw}, {clean.truth}, DepthModel::Encoding::kMetric, 0);
  EXPECT_EQ(reference.outliers, 0);
  EXPECT_LT(reference.model.sigma_at_1m_m, 0.01);
  for (float stray : {1e-38f, 0.02f}) {
    SCOPED_TRACE(stray);
    DepthPairs dirty = MetricPairs();
    dirty.truth(10, 10) = stray;
    const DepthModelFit fit =
        FitDepthModel({dirty.raw}, {dirty.truth}, DepthModel::Encoding::kMetric, 0);
    EXPECT_LT(fit.model.sigma_at_1m_m, 2 * reference.model.sigma_at_1m_m);
    EXPECT_NEAR(fit.model.units_per_metre, reference.model.units_per_metre, 1e-3);
    EXPECT_GE(fit.model.r_min_m, 0.5);
    EXPECT_EQ(fit.pairs, reference.pairs - 1);
  }
}

// x / k and k^2 of 1e300 leave float: refused as bad exposures, not written as an infinite EXR.
TEST(NumericExtremes, MergeRadianceRefusesExposuresBeyondTheFloatRange) {
  const Response response = ReadResponseYaml(kExamples + "/response-linear-8bit.yaml");
  const std::vector<cv::Mat> images(2, cv::Mat(4, 4, CV_8UC3, cv::Scalar(100, 120, 140)));
  for (const std::vector<double>& k :
       {std::vector<double>{1e300, 2e300}, std::vector<double>{1e-300, 2e-300}}) {
    try {
      MergeRadiance(images, k, response);
      ADD_FAILURE() << "exposures " << k[0] << " accepted";
    } catch (const InputError& e) {
      EXPECT_EQ(e.source(), "exposures");
      EXPECT_NE(e.reason().find("outside"), std::string::npos) << e.what();
    }
  }
  EXPECT_NO_THROW(MergeRadiance(images, {1e-9, 2e-9}, response));
}

// --- tools -----------------------------------------------------------------------------------

class NumericExtremesTools : public ::testing::Test {
 protected:
  test::ToolResult Run(const std::string& args) { return test::RunTool(dir_, args); }
  std::string Path(const std::string& name) const { return dir_ / name; }
  test::ScratchDir dir_;
};

TEST_F(NumericExtremesTools, RenderOfTenPointsAt3p4e38Succeeds) {
  WriteVirtualCameraYaml(Path("camera.yaml"), SmallCamera());
  for (const auto& [name, cloud] :
       {std::pair{"c", TenPoints(3.4e38f, 1, 0.5f)}, std::pair{"lc", TenPoints(1, 3.4e38f, 0.5f)},
        std::pair{"light", TenPoints(1, 1, 3.4e38f)}}) {
    SCOPED_TRACE(name);
    const std::string ply = Path(std::string(name) + ".ply");
    WritePly(ply, cloud);
    const test::ToolResult r =
        Run("hdr3d-render --cloud " + ply + " --view " + Path("camera.yaml") + " --png " +
            Path("out.png") + " --out-radiance " + Path("out.exr") + " --out-depth " +
            Path("depth.exr"));
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const RadianceImage radiance = ReadRadianceExr(Path("out.exr"));
    EXPECT_TRUE(AllFinite(radiance.light));
    EXPECT_NO_THROW(ReadDepthExr(Path("depth.exr")));
  }
}

TEST_F(NumericExtremesTools, MergeCloudOfCertaintiesAt3p4e38WritesAValidCloud) {
  for (const char* method : {"fuse", "paper"}) {
    SCOPED_TRACE(method);
    WritePly(Path("a.ply"), TenPoints(3.4e38f, 3.4e38f, 0.5f));
    WritePly(Path("b.ply"), TenPoints(3.4e38f, 3.4e38f, 0.7f));
    const test::ToolResult r = Run("hdr3d-merge-cloud " + Path("a.ply") + " " + Path("b.ply") +
                                   " --method " + method + " -o " + Path("out.ply"));
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_NO_THROW(ReadPly(Path("out.ply")).Validate("out.ply"));
  }
}

TEST_F(NumericExtremesTools, MergeImageNamesExposuresBeyondTheFloatRange) {
  const cv::Mat image(8, 8, CV_8UC3, cv::Scalar(100, 120, 140));
  cv::imwrite(Path("a.png"), image);
  cv::imwrite(Path("b.png"), image);
  test::WriteText(Path("exposures.txt"), "1e300\n2e300\n");
  const std::string common = "hdr3d-merge-image " + Path("a.png") + " " + Path("b.png") +
                             " --response " + kExamples + "/response-linear-8bit.yaml -o " +
                             Path("out.exr");
  for (const auto& [flags, names] :
       {std::pair<std::string, std::string>{" --exposures 1e-300,2e-300", "--exposures"},
        std::pair<std::string, std::string>{" --exposure-file " + Path("exposures.txt"),
                                            Path("exposures.txt")}}) {
    const test::ToolResult r = Run(common + flags);
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_EQ(test::Lines(r.err), 1) << r.err;
    EXPECT_NE(r.err.find(names), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("outside [1e-12, 1e12]"), std::string::npos) << r.err;
    EXPECT_FALSE(std::filesystem::exists(Path("out.exr")));
  }
}

// A frame whose colour.exposure_k is 1e300 (a valid frame file): the tools that turn it into light
// name the frame, where the writer used to refuse the infinite output.
TEST_F(NumericExtremesTools, FrameExposuresBeyondTheFloatRangeNameTheFrame) {
  Rig rig = ReadRigYaml(kExamples + "/rig-two-kinects.yaml");
  for (RigCamera& c : rig.cameras) {
    for (CameraModel* m : {&c.colour, &c.depth}) {
      Intrinsics k = m->intrinsics();
      const double s = 64.0 / k.width;
      k.fx *= s, k.fy *= s, k.cx = (k.cx + 0.5) * s - 0.5, k.cy = (k.cy + 0.5) * s - 0.5;
      k.skew *= s, k.width = 64, k.height = 48;
      *m = CameraModel(k, m->distortion());
    }
  }
  WriteRigYaml(Path("rig.yaml"), rig);
  const test::ToolResult synth =
      Run("hdr3d-synth --scene " + kExamples + "/scenes/bulb-room.yaml --rig " + Path("rig.yaml") +
          " --exposures 1 --frames 1 --supersampling 1 -o " + Path("cap"));
  ASSERT_EQ(synth.exit_code, 0) << synth.err;
  const std::string frame = Path("cap/kinect0/000000.yaml");
  std::string text = test::ReadText(frame);
  const size_t at = text.find("exposure_k: ");
  ASSERT_NE(at, std::string::npos);
  text = text.substr(0, at) + "exposure_k: 1e300" + text.substr(text.find('\n', at));
  test::WriteText(frame, text);
  const std::string response = Path("cap/gt/response.yaml");
  for (const std::string& args :
       {"hdr3d-backproject --rig " + Path("rig.yaml") + " --camera kinect0 --depth " +
            Path("cap/gt/kinect0.depth.exr") + " --frame " + frame + " --response " + response +
            " -o " + Path("out.ply"),
        "hdr3d-merge-image --frame " + frame + " --response " + response + " -o " +
            Path("out.exr")}) {
    SCOPED_TRACE(args);
    const test::ToolResult r = Run(args);
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_EQ(test::Lines(r.err), 1) << r.err;
    EXPECT_NE(r.err.find(frame), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("exposure_k"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("outside [1e-12, 1e12]"), std::string::npos) << r.err;
  }
}

// A Wyckoff set of a linear 8-bit sensor: a gradient of light over 4 exposures.
void WriteWyckoffSet(const test::ScratchDir& dir) {
  for (int i = 0; i < 4; ++i) {
    const double k = std::ldexp(1.0, i - 3);  // 1/8 .. 1
    cv::Mat3b image(48, 64);
    for (int y = 0; y < 48; ++y) {
      for (int x = 0; x < 64; ++x) {
        const double q = 0.02 * std::pow(400.0, (y * 64 + x) / (48.0 * 64.0));  // 0.02 .. 8
        const double noise = ((x * 13 + y * 7 + i * 5) % 9 - 4) * 0.15;
        const int code = static_cast<int>(std::clamp(std::lround(q * k * 255 + noise), 0L, 255L));
        image(y, x) = cv::Vec3b(code, code, code);
      }
    }
    cv::imwrite(dir / ("w" + std::to_string(i) + ".png"), image);
  }
}

TEST_F(NumericExtremesTools, EstimateResponseOnExposuresScaledBy1e300GivesTheSameResponse) {
  WriteWyckoffSet(dir_);
  const std::string images =
      Path("w0.png") + " " + Path("w1.png") + " " + Path("w2.png") + " " + Path("w3.png");
  std::vector<Response> responses;
  for (const char* exposures :
       {"0.125,0.25,0.5,1", "1.25e299,2.5e299,5e299,1e300", "1.25e-301,2.5e-301,5e-301,1e-300"}) {
    SCOPED_TRACE(exposures);
    for (const char* method : {"noise-wls", "robertson", "debevec"}) {
      SCOPED_TRACE(method);
      const test::ToolResult r =
          Run("hdr3d-estimate-response " + images + " --exposures " + exposures + " --method " +
              method + " -o " + Path(std::string(method) + ".yaml"));
      ASSERT_EQ(r.exit_code, 0) << r.err;
      responses.push_back(ReadResponseYaml(Path(std::string(method) + ".yaml")));
    }
  }
  // Same response (f^-1 normalised at the middle code) whatever the exposures' unit.
  for (size_t m = 0; m < 3; ++m) {
    for (size_t s = 1; s < 3; ++s) {
      const Response& a = responses[m];
      const Response& b = responses[3 * s + m];
      ASSERT_EQ(a.inverse.size(), b.inverse.size());
      for (size_t c = 0; c < a.inverse.size(); ++c) {
        for (size_t p = 0; p < a.inverse[c].size(); ++p) {
          EXPECT_NEAR(b.inverse[c][p], a.inverse[c][p], 1e-5 * (1 + std::abs(a.inverse[c][p])))
              << "method " << m << " scale " << s << " code " << p;
        }
      }
    }
  }
}

TEST_F(NumericExtremesTools, EstimateDistanceResponseIgnoresAStrayTruthPixel) {
  DepthPairs pairs = MetricPairs();
  pairs.truth(5, 5) = 1e-38f;
  cv::imwrite(Path("raw.png"), pairs.raw);
  DepthMap truth;
  truth.depth_m = pairs.truth;
  truth.certainty = cv::Mat1f(pairs.truth.size(), 1.0f);
  truth.count = cv::Mat1b(pairs.truth.size(), uint8_t{1});
  WriteDepthExr(Path("truth.exr"), truth);
  const test::ToolResult r =
      Run("hdr3d-estimate-response --kind distance --encoding metric --raw " + Path("raw.png") +
          " --truth " + Path("truth.exr") + " -o " + Path("model.yaml"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const DepthModel model = ReadDepthModelYaml(Path("model.yaml"));
  EXPECT_LT(model.sigma_at_1m_m, 0.01);
  EXPECT_GT(model.r_min_m, 0.5);
}

TEST_F(NumericExtremesTools, TonemapMantiukOnUniformAndOnePixelImages) {
  for (const cv::Size size : {cv::Size(16, 12), cv::Size(1, 1)}) {
    SCOPED_TRACE(size);
    RadianceImage radiance;
    radiance.light = cv::Mat3f(size, cv::Vec3f(0.5f, 0.5f, 0.5f));
    radiance.certainty = cv::Mat1f(size, 1.0f);
    WriteRadianceExr(Path("in.exr"), radiance);
    const test::ToolResult r =
        Run("hdr3d-tonemap " + Path("in.exr") + " --operator mantiuk -o " + Path("out.png"));
    EXPECT_EQ(r.exit_code, 0) << r.err;
    EXPECT_EQ(r.err, "");
    const cv::Mat out = cv::imread(Path("out.png"));
    EXPECT_EQ(out.size(), size);
  }
}

}  // namespace
}  // namespace hdr3d

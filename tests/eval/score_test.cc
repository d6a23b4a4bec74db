// Ground-truth scores on inputs with known answers, and the hdr3d-score tool.

#include "hdr3d/eval/score.h"

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <Eigen/Geometry>
#include <cmath>
#include <iostream>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <random>

#include "hdr3d/core/error.h"
#include "hdr3d/depth/depth_map.h"
#include "hdr3d/io/exr_io.h"
#include "hdr3d/io/image_io.h"
#include "hdr3d/io/ply_io.h"
#include "hdr3d/io/yaml_io.h"
#include "test_objects.h"
#include "test_util.h"

namespace hdr3d {
namespace {

constexpr double kDeg = M_PI / 180.0;

DepthMap MakeDepth(const cv::Mat1f& z) {
  DepthMap d;
  d.depth_m = z.clone();
  d.certainty = cv::Mat1f(z.size(), 0.0f);
  d.certainty.setTo(1.0f, z > 0);
  return d;
}

// Truth: 50x40, row 0 without depth (50 holes), elsewhere Z = 1 + 1 mm * x + 2 mm * y.
// Estimate: 5 spurious depths in row 0; in rows 1..39 a hole where x % 5 == 4 (20% of the truth's
// pixels) and +1 cm where x % 5 == 0 (25% of the jointly valid pixels), exact elsewhere.
struct DepthCase {
  DepthMap estimate, truth;
};

DepthCase KnownDepthCase() {
  cv::Mat1f truth(40, 50, 0.0f), estimate(40, 50, 0.0f);
  for (int y = 1; y < 40; ++y) {
    for (int x = 0; x < 50; ++x) {
      truth(y, x) = 1.0f + 0.001f * x + 0.002f * y;
      if (x % 5 == 4) continue;
      estimate(y, x) = truth(y, x) + (x % 5 == 0 ? 0.01f : 0.0f);
    }
  }
  for (int x = 0; x < 5; ++x) estimate(0, 10 * x) = 2.0f;
  return {MakeDepth(estimate), MakeDepth(truth)};
}

TEST(ScoreDepth, KnownErrorsAndHoles) {
  const DepthCase c = KnownDepthCase();
  const DepthScore s = ScoreDepth(c.estimate, c.truth);
  EXPECT_EQ(s.truth_pixels, 39 * 50);
  EXPECT_EQ(s.joint_pixels, 39 * 40);
  EXPECT_EQ(s.spurious_pixels, 5);
  EXPECT_DOUBLE_EQ(s.coverage, 0.8);
  // float depths: an added 1 cm is 0.01 to within a few 1e-8 m.
  EXPECT_NEAR(s.mean_error_m, 0.0025, 1e-7);
  EXPECT_NEAR(s.mean_abs_error_m, 0.0025, 1e-7);
  EXPECT_NEAR(s.rmse_m, 0.005, 1e-7);
  EXPECT_NEAR(s.median_abs_error_m, 0.0, 1e-7);
  EXPECT_NEAR(s.p90_abs_error_m, 0.01, 1e-7);
  EXPECT_EQ(s.outlier_fraction, 0.0);  // default threshold 5 cm
  EXPECT_EQ(s.outlier_m, 0.05);
  EXPECT_DOUBLE_EQ(ScoreDepth(c.estimate, c.truth, 0.005).outlier_fraction, 0.25);
}

TEST(ScoreDepth, SignAndPercentileInterpolation) {
  // Four jointly valid pixels with errors -4, -1, 2, 3 cm (estimate - truth).
  cv::Mat1f truth(1, 4, 2.0f), estimate(1, 4);
  const float err[] = {-0.04f, -0.01f, 0.02f, 0.03f};
  for (int x = 0; x < 4; ++x) estimate(0, x) = 2.0f + err[x];
  const DepthScore s = ScoreDepth(MakeDepth(estimate), MakeDepth(truth));
  EXPECT_NEAR(s.mean_error_m, 0.0, 1e-7);
  EXPECT_NEAR(s.mean_abs_error_m, 0.025, 1e-7);
  EXPECT_NEAR(s.median_abs_error_m, 0.025, 1e-7);           // (2 + 3) / 2 cm
  EXPECT_NEAR(s.p90_abs_error_m, 0.03 + 0.7 * 0.01, 1e-7);  // 3 -> 4 cm at 0.7
  EXPECT_NEAR(s.rmse_m, std::sqrt((16 + 1 + 4 + 9) / 4.0) * 0.01, 1e-7);
}

TEST(ScoreDepth, EmptyEstimateAndBadInputs) {
  const DepthCase c = KnownDepthCase();
  const DepthMap none = MakeDepth(cv::Mat1f(40, 50, 0.0f));
  const DepthScore s = ScoreDepth(none, c.truth);
  EXPECT_EQ(s.coverage, 0.0);
  EXPECT_TRUE(std::isnan(s.mean_abs_error_m));
  EXPECT_TRUE(std::isnan(s.outlier_fraction));
  EXPECT_THROW(ScoreDepth(c.estimate, none), InputError);  // nothing to score against
  EXPECT_THROW(ScoreDepth(MakeDepth(cv::Mat1f(40, 51, 1.0f)), c.truth), InputError);
  EXPECT_THROW(ScoreDepth(c.estimate, c.truth, -1), InputError);
  try {
    ScoreDepth(MakeDepth(cv::Mat1f(20, 50, 1.0f)), c.truth);
    FAIL() << "no exception";
  } catch (const InputError& e) {
    EXPECT_EQ(e.source(), "estimate");
    EXPECT_NE(std::string(e.what()).find("50x20"), std::string::npos) << e.what();
  }
}

TEST(ScoreDepth, MaskSelectsThePixelsScored) {
  // Masking out columns x % 5 == 4 (the estimate's holes) and x % 5 == 0 (its +1 cm errors)
  // leaves full coverage, no error; the spurious pixels of row 0 count only where the mask is on.
  const DepthCase c = KnownDepthCase();
  cv::Mat1b mask(40, 50, uint8_t(255));
  for (int y = 0; y < 40; ++y) {
    for (int x = 0; x < 50; ++x) {
      if (x % 5 == 4 || x % 5 == 0) mask(y, x) = 0;
    }
  }
  mask(0, 10) = 255;  // one of the five spurious pixels
  const DepthScore s = ScoreDepth(c.estimate, c.truth, 0.05, mask);
  EXPECT_EQ(s.truth_pixels, 39 * 30);
  EXPECT_EQ(s.joint_pixels, 39 * 30);
  EXPECT_DOUBLE_EQ(s.coverage, 1.0);
  EXPECT_EQ(s.spurious_pixels, 1);
  EXPECT_NEAR(s.mean_abs_error_m, 0.0, 1e-7);
  EXPECT_THROW(ScoreDepth(c.estimate, c.truth, 0.05, cv::Mat1b(40, 49, uint8_t(1))), InputError);
  EXPECT_THROW(ScoreDepth(c.estimate, c.truth, 0.05, cv::Mat1b(40, 50, uint8_t(0))), InputError);
}

RadianceImage RandomRadiance(int channels, uint64_t seed) {
  RadianceImage r;
  r.light.create(30, 40, CV_32FC(channels));
  cv::RNG rng(seed);
  rng.fill(r.light, cv::RNG::UNIFORM, 0.01, 10.0);
  r.certainty = cv::Mat1f(30, 40, 1.0f);
  return r;
}

// A deep copy with the light times `scale` (a copied cv::Mat shares its pixels: assigning an
// expression to it would write through to the original).
RadianceImage Scaled(const RadianceImage& r, double scale) {
  RadianceImage out;
  out.light = r.light * scale;
  out.certainty = r.certainty.clone();
  return out;
}

TEST(ScoreRadiance, PureScaleScoresZeroAndReportsTheInverseScale) {
  for (int channels : {1, 3}) {
    const RadianceImage truth = RandomRadiance(channels, 7);
    const RadianceImage estimate = Scaled(truth, 3.7);
    const RadianceScore s = ScoreRadiance(estimate, truth);
    // s maps the estimate onto the truth: s * q_estimate = q_truth, so s = 1 / 3.7.
    EXPECT_NEAR(s.scale, 1 / 3.7, 1e-6);
    EXPECT_LT(s.log_rmse, 1e-6);
    EXPECT_LT(s.median_abs_log_error, 1e-6);
    EXPECT_EQ(s.pixels_used, 30 * 40);
    EXPECT_EQ(s.samples_used, 30 * 40 * channels);
  }
}

TEST(ScoreRadiance, KnownLogErrorMaskAndCertainty) {
  const RadianceImage truth = RandomRadiance(3, 11);
  RadianceImage estimate = Scaled(truth, 2.0);
  // A quarter of the pixels (columns 0..9) are exp(0.2) too bright in every channel.
  cv::Mat roi = estimate.light.colRange(0, 10);
  roi *= std::exp(0.2);
  RadianceScore s = ScoreRadiance(estimate, truth);
  EXPECT_NEAR(s.scale, 0.5, 1e-6);                        // the median sample is unperturbed
  EXPECT_NEAR(s.log_rmse, std::sqrt(0.25 * 0.04), 1e-6);  // residual -0.2 on 25% of samples
  EXPECT_NEAR(s.median_abs_log_error, 0.0, 1e-6);
  // Masking the perturbed columns out leaves a pure scale.
  cv::Mat1b mask(30, 40, uint8_t{255});
  mask.colRange(0, 10).setTo(0);
  s = ScoreRadiance(estimate, truth, mask);
  EXPECT_LT(s.log_rmse, 1e-6);
  EXPECT_EQ(s.pixels_used, 30 * 30);
  // Zero estimate certainty excludes pixels the same way; zero light excludes single samples.
  estimate.certainty.colRange(0, 10).setTo(0);
  estimate.light.at<cv::Vec3f>(5, 20)[1] = 0;
  s = ScoreRadiance(estimate, truth);
  EXPECT_LT(s.log_rmse, 1e-6);
  EXPECT_EQ(s.pixels_used, 30 * 30);
  EXPECT_EQ(s.samples_used, 30 * 30 * 3 - 1);
}

TEST(ScoreRadiance, BadInputs) {
  const RadianceImage truth = RandomRadiance(3, 1);
  EXPECT_THROW(ScoreRadiance(RandomRadiance(1, 1), truth), InputError);
  RadianceImage small;
  small.light = cv::Mat(10, 10, CV_32FC3, cv::Scalar::all(1));
  small.certainty = cv::Mat1f(10, 10, 1.0f);
  EXPECT_THROW(ScoreRadiance(small, truth), InputError);
  EXPECT_THROW(ScoreRadiance(truth, truth, cv::Mat1b(10, 10, uint8_t{1})), InputError);
  RadianceImage dark = truth;
  dark.certainty = cv::Mat1f(truth.certainty.size(), 0.0f);
  const RadianceScore s = ScoreRadiance(dark, truth);
  EXPECT_EQ(s.samples_used, 0);
  EXPECT_TRUE(std::isnan(s.scale));
}

TEST(ScoreRig, KnownRotationTranslationAndIntrinsicErrors) {
  const Rig truth = test::TwoKinectRig();
  EXPECT_EQ(ScoreRig(truth, truth).max_rotation_error_deg, 0.0);
  Rig estimate = truth;
  Pose& p = estimate.cameras[1].ref_from_depth;
  p.rotation =
      p.rotation *
      Eigen::AngleAxisd(0.1 * kDeg, Eigen::Vector3d(1, -2, 0.5).normalized()).toRotationMatrix();
  p.translation += 0.002 * Eigen::Vector3d(2, 1, -2) / 3.0;  // a unit vector times 2 mm
  Pose& q = estimate.cameras[0].colour_from_depth;
  q.rotation =
      Eigen::AngleAxisd(0.25 * kDeg, Eigen::Vector3d::UnitY()).toRotationMatrix() * q.rotation;
  Intrinsics k = estimate.cameras[0].colour.intrinsics();
  k.fx += 1.5;
  k.cy -= 0.25;
  Distortion d = estimate.cameras[0].colour.distortion();
  d.k1 += 0.01;
  d.p2 -= 0.001;
  estimate.cameras[0].colour = CameraModel(k, d);

  const RigScore s = ScoreRig(estimate, truth);
  ASSERT_EQ(s.cameras.size(), 2u);
  EXPECT_EQ(s.cameras[1].name, "kinect1");
  EXPECT_NEAR(s.cameras[1].ref_from_depth.rotation_error_deg, 0.1, 1e-9);
  EXPECT_NEAR(s.cameras[1].ref_from_depth.translation_error_m, 0.002, 1e-12);
  EXPECT_NEAR(s.cameras[1].colour_from_depth.rotation_error_deg, 0.0, 1e-9);
  EXPECT_NEAR(s.cameras[0].colour_from_depth.rotation_error_deg, 0.25, 1e-9);
  EXPECT_NEAR(s.cameras[0].colour_from_depth.translation_error_m, 0.0, 1e-12);
  EXPECT_NEAR(s.cameras[0].colour.dfx_px, 1.5, 1e-9);
  EXPECT_NEAR(s.cameras[0].colour.dcy_px, 0.25, 1e-9);
  EXPECT_EQ(s.cameras[0].colour.dfy_px, 0.0);
  EXPECT_EQ(s.cameras[0].colour.dcx_px, 0.0);
  EXPECT_NEAR(s.cameras[0].colour.ddistortion[0], 0.01, 1e-12);
  EXPECT_NEAR(s.cameras[0].colour.ddistortion[3], 0.001, 1e-12);
  EXPECT_EQ(s.cameras[0].depth.dfx_px, 0.0);
  EXPECT_NEAR(s.max_rotation_error_deg, 0.25, 1e-9);
  EXPECT_NEAR(s.max_translation_error_m, 0.002, 1e-12);
}

TEST(ScoreRig, LargeRotationAnglesAreExact) {
  const Rig truth = test::TwoKinectRig();
  for (double deg : {1e-4, 30.0, 90.0, 179.0}) {
    Rig estimate = truth;
    Pose& p = estimate.cameras[1].colour_from_depth;
    p.rotation = Eigen::AngleAxisd(deg * kDeg, Eigen::Vector3d(0.3, 0.4, -1).normalized())
                     .toRotationMatrix() *
                 p.rotation;
    EXPECT_NEAR(ScoreRig(estimate, truth).cameras[1].colour_from_depth.rotation_error_deg, deg,
                1e-9)
        << deg;
  }
}

TEST(ScoreRig, DifferentCamerasAreRefused) {
  const Rig truth = test::TwoKinectRig();
  Rig one = truth;
  one.cameras.pop_back();
  EXPECT_THROW(ScoreRig(one, truth), InputError);
  Rig renamed = truth;
  renamed.cameras[1].name = "other";
  EXPECT_THROW(ScoreRig(renamed, truth), InputError);
  Rig resized = truth;
  Intrinsics k = resized.cameras[1].depth.intrinsics();
  k.width = 320;
  resized.cameras[1].depth = CameraModel(k, resized.cameras[1].depth.distortion());
  EXPECT_THROW(ScoreRig(resized, truth), InputError);
}

Response Scaled(const Response& r, float scale) {
  Response out = r;
  for (auto& channel : out.inverse) {
    for (float& v : channel) v *= scale;
  }
  return out;
}

TEST(ScoreResponse, ScaleOnlyDifferenceScoresZero) {
  const Response truth = test::CurvedResponse(8);
  const ResponseScore s = ScoreResponse(Scaled(truth, 4.2f), truth);
  EXPECT_EQ(s.middle_code, 128);
  ASSERT_EQ(s.channels.size(), 3u);
  EXPECT_LT(s.rms_relative_error, 1e-6);
  EXPECT_LT(s.max_relative_error, 1e-6);
  EXPECT_EQ(s.codes_used, 3 * 254);  // codes 1..254 of each channel
  for (const auto& c : s.channels) EXPECT_EQ(c.codes_used, 254);
}

TEST(ScoreResponse, KnownRelativeErrorAndObservedCodes) {
  const Response truth = test::CurvedResponse(8);
  Response estimate = Scaled(truth, 0.5f);
  // Channel R (row 0) 1% too high above the middle code: still monotonic.
  for (int p = 129; p < 256; ++p) estimate.inverse[0][p] *= 1.01f;
  ResponseScore s = ScoreResponse(estimate, truth);
  EXPECT_NEAR(s.channels[0].max_relative_error, 0.01, 1e-6);
  EXPECT_NEAR(s.channels[0].rms_relative_error, 0.01 * std::sqrt(126.0 / 254.0), 1e-6);
  EXPECT_LT(s.channels[1].max_relative_error, 1e-6);
  EXPECT_NEAR(s.rms_relative_error, 0.01 * std::sqrt(126.0 / 762.0), 1e-6);
  EXPECT_NEAR(s.max_relative_error, 0.01, 1e-6);
  // Only codes below the middle observed: the error is never seen.
  std::vector<bool> observed(256, false);
  for (int p = 0; p < 128; ++p) observed[p] = true;
  s = ScoreResponse(estimate, truth, &observed);
  EXPECT_LT(s.max_relative_error, 1e-6);
  EXPECT_EQ(s.codes_used, 3 * 127);
}

TEST(ScoreResponse, BadInputs) {
  const Response truth = test::CurvedResponse(8);
  EXPECT_THROW(ScoreResponse(test::CurvedResponse(10), truth), InputError);
  EXPECT_THROW(ScoreResponse(Response::Linear(8, 1), truth), InputError);
  const std::vector<bool> short_flags(100, true);
  EXPECT_THROW(ScoreResponse(truth, truth, &short_flags), InputError);
  EXPECT_THROW(ScoreResponse(Scaled(truth, 0.0f), truth), InputError);  // f^-1(mid) = 0
}

// A 40 x 40 x 5 grid with 2 cm spacing around z = 2 m.
PointCloud7 Grid() {
  PointCloud7 cloud;
  for (int i = 0; i < 40; ++i) {
    for (int j = 0; j < 40; ++j) {
      for (int k = 0; k < 5; ++k) {
        Point7 p;
        p.x = -0.4f + 0.02f * i;
        p.y = -0.4f + 0.02f * j;
        p.z = 2.0f + 0.02f * k;
        p.certainty = 1;
        cloud.points.push_back(p);
      }
    }
  }
  return cloud;
}

TEST(ScoreCloud, ShiftedGrid) {
  const PointCloud7 truth = Grid();
  PointCloud7 estimate = truth;
  for (Point7& p : estimate.points) {  // 3 mm along (1, 2, 2) / 3
    p.x += 0.001f;
    p.y += 0.002f;
    p.z += 0.002f;
  }
  CloudScore s = ScoreCloud(estimate, truth);
  EXPECT_EQ(s.estimate_points, 8000);
  EXPECT_EQ(s.truth_points, 8000);
  EXPECT_NEAR(s.accuracy_median_m, 0.003, 1e-6);  // float positions near 2 m
  EXPECT_NEAR(s.accuracy_mean_m, 0.003, 1e-6);
  EXPECT_EQ(s.completeness, 1.0);
  EXPECT_EQ(s.precision, 1.0);
  EXPECT_EQ(s.f_score, 1.0);
  s = ScoreCloud(estimate, truth, 0.001);
  EXPECT_EQ(s.completeness, 0.0);
  EXPECT_EQ(s.precision, 0.0);
  EXPECT_EQ(s.f_score, 0.0);
  EXPECT_NEAR(s.accuracy_median_m, 0.003, 1e-6);
}

TEST(ScoreCloud, HalfThePointsRemoved) {
  const PointCloud7 truth = Grid();
  PointCloud7 estimate;
  for (size_t i = 0; i < truth.size(); i += 2) estimate.points.push_back(truth.points[i]);
  const CloudScore s = ScoreCloud(estimate, truth);
  EXPECT_EQ(s.completeness, 0.5);  // the nearest kept neighbour is 2 cm away
  EXPECT_EQ(s.precision, 1.0);
  EXPECT_EQ(s.accuracy_mean_m, 0.0);
  EXPECT_NEAR(s.f_score, 2 * 0.5 / 1.5, 1e-12);
}

PointCloud7 RandomCloud(size_t n, uint32_t seed, float extent_m) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-extent_m, extent_m);
  PointCloud7 cloud;
  cloud.points.resize(n);
  for (Point7& p : cloud.points) {
    p.x = u(rng);
    p.y = u(rng);
    p.z = 2.0f + u(rng);
  }
  return cloud;
}

TEST(ScoreCloud, MatchesBruteForceOnRandomClouds) {
  const PointCloud7 estimate = RandomCloud(1500, 1, 0.2f), truth = RandomCloud(2000, 2, 0.2f);
  auto nearest = [](const Point7& p, const PointCloud7& cloud) {
    double best = 1e300;
    for (const Point7& q : cloud.points) {
      const double dx = double{p.x} - q.x, dy = double{p.y} - q.y, dz = double{p.z} - q.z;
      best = std::min(best, dx * dx + dy * dy + dz * dz);
    }
    return std::sqrt(best);
  };
  const double threshold = 0.012;
  std::vector<double> to_truth;
  double sum = 0;
  int precise = 0, complete = 0;
  for (const Point7& p : estimate.points) {
    to_truth.push_back(nearest(p, truth));
    sum += to_truth.back();
    precise += to_truth.back() <= threshold;
  }
  for (const Point7& p : truth.points) complete += nearest(p, estimate) <= threshold;
  std::sort(to_truth.begin(), to_truth.end());
  const double median = 0.5 * (to_truth[749] + to_truth[750]);
  const CloudScore s = ScoreCloud(estimate, truth, threshold);
  EXPECT_NEAR(s.accuracy_median_m, median, 1e-12);
  EXPECT_NEAR(s.accuracy_mean_m, sum / 1500, 1e-12);
  EXPECT_DOUBLE_EQ(s.precision, precise / 1500.0);
  EXPECT_DOUBLE_EQ(s.completeness, complete / 2000.0);
  EXPECT_GT(s.precision, 0.05);  // the threshold is neither trivially small nor large
  EXPECT_LT(s.precision, 0.95);
}

TEST(ScoreCloud, EmptyCloudsAndBadThreshold) {
  const PointCloud7 truth = Grid();
  const CloudScore s = ScoreCloud(PointCloud7(), truth);
  EXPECT_EQ(s.completeness, 0.0);
  EXPECT_TRUE(std::isnan(s.precision));
  EXPECT_TRUE(std::isnan(s.accuracy_median_m));
  EXPECT_THROW(ScoreCloud(truth, PointCloud7()), InputError);
  EXPECT_THROW(ScoreCloud(truth, truth, 0), InputError);
  EXPECT_THROW(ScoreCloud(truth, truth, std::nan("")), InputError);
}

// ---- hdr3d-score ------------------------------------------------------------------------------

test::ToolResult RunScore(const test::ScratchDir& dir, const std::string& args) {
  return test::RunTool(dir, "hdr3d-score " + args);
}

using test::Lines;
using Result = test::ToolResult;

TEST(ScoreTool, DepthReportHasEveryNumber) {
  test::ScratchDir dir;
  const DepthCase c = KnownDepthCase();
  WriteDepthExr(dir / "est.exr", c.estimate);
  WriteDepthExr(dir / "truth.exr", c.truth);
  const Result r =
      RunScore(dir, "--kind depth --estimate " + dir / "est.exr" + " --truth " + dir / "truth.exr" +
                        " --outlier-m 0.005 --report " + dir / "report.json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err, "");
  EXPECT_NE(r.out.find("coverage 0.8\n"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("outlier_fraction 0.25\n"), std::string::npos) << r.out;
  EXPECT_EQ(Lines(r.out), 8) << r.out;
  const nlohmann::json report = nlohmann::json::parse(test::ReadText(dir / "report.json"));
  EXPECT_EQ(report["tool"], "hdr3d-score");
  EXPECT_EQ(report["parameters"]["kind"], "depth");
  const nlohmann::json& res = report["results"];
  EXPECT_EQ(res["truth_pixels"], 1950);
  EXPECT_EQ(res["joint_pixels"], 1560);
  EXPECT_EQ(res["spurious_pixels"], 5);
  EXPECT_DOUBLE_EQ(res["coverage"].get<double>(), 0.8);
  EXPECT_NEAR(res["mean_abs_error_m"].get<double>(), 0.0025, 1e-7);
  EXPECT_NEAR(res["median_abs_error_m"].get<double>(), 0.0, 1e-7);
  EXPECT_NEAR(res["rmse_m"].get<double>(), 0.005, 1e-7);
  EXPECT_NEAR(res["p90_abs_error_m"].get<double>(), 0.01, 1e-7);
  EXPECT_DOUBLE_EQ(res["outlier_fraction"].get<double>(), 0.25);
  EXPECT_DOUBLE_EQ(res["outlier_m"].get<double>(), 0.005);
  EXPECT_TRUE(res.contains("mean_error_m"));
  // --quiet: the report only.
  const Result q = RunScore(
      dir, "-q --kind depth --estimate " + dir / "est.exr" + " --truth " + dir / "truth.exr");
  EXPECT_EQ(q.exit_code, 0) << q.err;
  EXPECT_EQ(q.out, "");
}

TEST(ScoreTool, DepthMaskRestrictsThePixels) {
  test::ScratchDir dir;
  const DepthCase c = KnownDepthCase();
  WriteDepthExr(dir / "est.exr", c.estimate);
  WriteDepthExr(dir / "truth.exr", c.truth);
  cv::Mat1b mask(40, 50, uint8_t(255));
  for (int x = 0; x < 50; x += 5) mask.col(x + 4).setTo(0);  // the estimate's holes
  WriteImage(dir / "mask.png", mask);
  const Result r =
      RunScore(dir, "--kind depth --estimate " + dir / "est.exr" + " --truth " + dir / "truth.exr" +
                        " --mask " + dir / "mask.png" + " --report " + dir / "report.json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("coverage 1\n"), std::string::npos) << r.out;
  const nlohmann::json j = nlohmann::json::parse(test::ReadText(dir / "report.json"));
  EXPECT_EQ(j["parameters"]["mask"], dir / "mask.png");
  EXPECT_EQ(j["results"]["truth_pixels"], 39 * 40);
}

TEST(ScoreTool, EveryKind) {
  test::ScratchDir dir;
  const Rig rig = test::TwoKinectRig();
  Rig moved = rig;
  moved.cameras[1].ref_from_depth.translation.x() += 0.002;
  WriteRigYaml(dir / "rig.yaml", rig);
  WriteRigYaml(dir / "rig-est.yaml", moved);
  WriteResponseYaml(dir / "resp.yaml", test::CurvedResponse(8));
  WriteResponseYaml(dir / "resp-est.yaml", Scaled(test::CurvedResponse(8), 3.0f));
  const RadianceImage truth = RandomRadiance(3, 5);
  const RadianceImage estimate = Scaled(truth, 3.7);
  WriteRadianceExr(dir / "rad.exr", truth);
  WriteRadianceExr(dir / "rad-est.exr", estimate);
  PointCloud7 shifted = Grid();
  for (Point7& p : shifted.points) p.z += 0.003f;
  WritePly(dir / "cloud.ply", Grid());
  WritePly(dir / "cloud-est.ply", shifted);
  struct Case {
    std::string kind, estimate, truth, key;
    double value, tolerance;
  };
  const std::vector<Case> cases = {
      {"rig", "rig-est.yaml", "rig.yaml", "max_translation_error_m", 0.002, 1e-12},
      {"response", "resp-est.yaml", "resp.yaml", "rms_relative_error", 0, 1e-6},
      {"radiance", "rad-est.exr", "rad.exr", "scale", 1 / 3.7, 1e-6},
      {"cloud", "cloud-est.ply", "cloud.ply", "accuracy_median_m", 0.003, 1e-6},
  };
  for (const Case& c : cases) {
    const Result r = RunScore(dir, "--kind " + c.kind + " --estimate " + dir / c.estimate +
                                       " --truth " + dir / c.truth + " --report " + dir / "r.json");
    ASSERT_EQ(r.exit_code, 0) << c.kind << ": " << r.err;
    EXPECT_GT(Lines(r.out), 1) << r.out;
    const nlohmann::json report = nlohmann::json::parse(test::ReadText(dir / "r.json"));
    EXPECT_NEAR(report["results"][c.key].get<double>(), c.value, c.tolerance) << c.kind;
  }
  const Result cloud =
      RunScore(dir, "--kind cloud --threshold-m 0.001 --estimate " + dir / "cloud-est.ply" +
                        " --truth " + dir / "cloud.ply" + " --report " + dir / "r.json");
  ASSERT_EQ(cloud.exit_code, 0) << cloud.err;
  const nlohmann::json report = nlohmann::json::parse(test::ReadText(dir / "r.json"));
  EXPECT_EQ(report["results"]["completeness"].get<double>(), 0.0);
  EXPECT_EQ(report["parameters"]["threshold_m"].get<double>(), 0.001);
  // The rig report has per-camera pose errors.
  const Result rig_run =
      RunScore(dir, "--kind rig --estimate " + dir / "rig-est.yaml" + " --truth " +
                        dir / "rig.yaml" + " --report " + dir / "r.json");
  ASSERT_EQ(rig_run.exit_code, 0) << rig_run.err;
  const nlohmann::json rig_report = nlohmann::json::parse(test::ReadText(dir / "r.json"));
  EXPECT_NEAR(
      rig_report["results"]["cameras"][1]["ref_from_depth"]["translation_error_m"].get<double>(),
      0.002, 1e-12);
  EXPECT_EQ(rig_report["results"]["cameras"][0]["colour"]["dfx_px"].get<double>(), 0.0);
}

TEST(ScoreTool, BadInputsExitTwoWithOneLine) {
  test::ScratchDir dir;
  const DepthCase c = KnownDepthCase();
  WriteDepthExr(dir / "truth.exr", c.truth);
  WriteDepthExr(dir / "small.exr", MakeDepth(cv::Mat1f(20, 25, 1.0f)));
  WritePly(dir / "empty.ply", PointCloud7());
  WritePly(dir / "grid.ply", Grid());
  WriteImage(dir / "wide-mask.png", cv::Mat1b(40, 51, uint8_t(255)));
  WriteRigYaml(dir / "rig.yaml", test::TwoKinectRig());
  Rig renamed = test::TwoKinectRig();
  renamed.cameras[1].name = "other";
  WriteRigYaml(dir / "renamed.yaml", renamed);
  struct Case {
    std::string args, fragment;
  };
  const std::vector<Case> cases = {
      {"--kind depth --estimate " + dir / "small.exr" + " --truth " + dir / "truth.exr",
       dir / "small.exr" + ": size 25x20 differs"},
      {"--kind depth --estimate " + dir / "missing.exr" + " --truth " + dir / "truth.exr",
       "missing.exr"},
      {"--kind depth --estimate " + dir / "truth.exr" + " --truth " + dir / "truth.exr" +
           " --outlier-m -1",
       "--outlier-m"},
      {"--kind cloud --estimate " + dir / "grid.ply" + " --truth " + dir / "empty.ply",
       dir / "empty.ply" + ": has no points"},
      {"--kind rig --estimate " + dir / "renamed.yaml" + " --truth " + dir / "rig.yaml",
       "cameras[1].name"},
      {"--kind rig --estimate " + dir / "truth.exr" + " --truth " + dir / "rig.yaml", "truth.exr"},
      {"--kind volume --estimate " + dir / "truth.exr" + " --truth " + dir / "truth.exr",
       "usage error"},
      {"--kind depth --estimate " + dir / "truth.exr", "usage error"},
      {"--kind depth --estimate " + dir / "truth.exr" + " --truth " + dir / "truth.exr" +
           " --mask " + dir / "wide-mask.png",
       dir / "wide-mask.png" + ": size 51x40 differs"},
      {"--kind depth --estimate " + dir / "truth.exr" + " --truth " + dir / "truth.exr" +
           " --mask " + dir / "grid.ply",
       dir / "grid.ply"},
      {"--kind cloud --estimate " + dir / "grid.ply" + " --truth " + dir / "grid.ply" + " --mask " +
           dir / "wide-mask.png",
       "--mask"},
  };
  for (const Case& k : cases) {
    const Result r = RunScore(dir, k.args + " --report " + dir / "r.json");
    EXPECT_EQ(r.exit_code, 2) << k.args << "\n" << r.err;
    EXPECT_EQ(Lines(r.err), 1) << k.args << "\n" << r.err;
    EXPECT_NE(r.err.find(k.fragment), std::string::npos) << k.args << "\n" << r.err;
    EXPECT_EQ(r.out, "") << k.args;
    // The report of a failed run records the error (docs/tools.md), and nothing else is written;
    // a usage error stops before the outputs are checked, so it writes none.
    if (r.err.find("usage error") != std::string::npos) {
      EXPECT_FALSE(std::filesystem::exists(dir / "r.json")) << k.args;
      continue;
    }
    const std::string report = test::ReadText(dir / "r.json");
    EXPECT_NE(report.find("\"exit_code\": 2"), std::string::npos) << k.args << "\n" << report;
    EXPECT_NE(report.find(k.fragment), std::string::npos) << k.args << "\n" << report;
    std::filesystem::remove(dir / "r.json");
  }
}

}  // namespace
}  // namespace hdr3d

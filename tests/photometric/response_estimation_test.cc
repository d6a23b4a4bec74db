// Response estimation against known answers: a synthetic Wyckoff set with the true response,
// OpenCV's own CalibrateRobertson on Debevec's memorial set, and its reference table.

#include "hdr3d/photometric/response_estimation.h"

#include <gtest/gtest.h>

#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/photo.hpp>

#include "hdr3d/core/error.h"
#include "hdr3d/eval/score.h"
#include "hdr3d/io/scene_io.h"
#include "hdr3d/io/yaml_io.h"
#include "hdr3d/photometric/merge_radiance.h"
#include "hdr3d/photometric/response_pipeline.h"
#include "hdr3d/synth/simulate.h"
#include "test_util.h"

namespace hdr3d {
namespace {

const std::string kMemorial = "hdr_debevec_memorial";

WyckoffSet Memorial() {
  const std::string d = test::DevDataDir() + "/" + kMemorial + "/";
  WyckoffSet set;
  std::ifstream times(d + "shutter_times.txt");
  std::string token;
  for (int i = 0; i < 16 && times >> token; ++i) {
    const size_t slash = token.find('/');
    const double t = slash == std::string::npos
                         ? std::stod(token)
                         : std::stod(token.substr(0, slash)) / std::stod(token.substr(slash + 1));
    char name[32];
    std::snprintf(name, sizeof(name), "memorial%04d.png", 61 + i);
    set.images.push_back(cv::imread(d + name));
    set.exposures.push_back(t);
  }
  return set;
}

void ExpectMonotonicAndFinite(const Response& r) {
  for (int c = 0; c < r.channels(); ++c) {
    for (int p = 0; p < r.levels(); ++p) {
      ASSERT_TRUE(std::isfinite(r.inverse[c][p])) << c << "," << p;
      ASSERT_TRUE(std::isfinite(r.certainty[c][p]));
      if (p > 0) {
        ASSERT_GE(r.inverse[c][p], r.inverse[c][p - 1]) << c << "," << p;
      }
    }
  }
  EXPECT_NO_THROW(r.Validate("estimate"));
}

TEST(Robertson, MatchesOpenCvOnTheMemorialSetAndStaysMonotonic) {
  HDR3D_REQUIRE_DEV_DATA(kMemorial);
  const WyckoffSet set = Memorial();
  ASSERT_EQ(set.images.size(), 16u);
  const ResponseEstimate ours = EstimateResponseRobertson(set, {});
  ExpectMonotonicAndFinite(ours.response);
  std::vector<float> times(set.exposures.begin(), set.exposures.end());
  cv::Mat reference;
  cv::createCalibrateRobertson()->process(set.images, reference, times);
  // Before our gap filling and monotonic fit, the table is OpenCV's wherever OpenCV's is finite.
  double worst = 0;
  int worst_code = 0;
  for (int p = 1; p < 256; ++p) {
    for (int bgr = 0; bgr < 3; ++bgr) {
      const float theirs = reference.at<cv::Vec3f>(p)[bgr];
      const float mine = ours.raw_inverse[2 - bgr][p];
      if (!std::isfinite(theirs)) continue;
      const double d = std::abs(mine - theirs) / std::max(1.0f, theirs);
      if (d > worst) {
        worst = d;
        worst_code = p;
      }
    }
  }
  EXPECT_LT(worst, 1e-3) << "at code " << worst_code;
  // The monotonic fit moves the well-observed codes (32..254) by little; the sparse dark codes
  // (OpenCV leaves 9 of them NaN in red) are where it has to work.
  // (The response is normalised at the full well, the raw table at the middle code: compare
  // shapes, both scaled to 1 at code 128.)
  double moved = 0;
  int moved_code = 0;
  for (int c = 0; c < 3; ++c) {
    const double scale = ours.raw_inverse[c][128] / ours.response.inverse[c][128];
    for (int p = 32; p < 255; ++p) {
      const double m = std::abs(ours.response.inverse[c][p] * scale - ours.raw_inverse[c][p]) /
                       ours.raw_inverse[c][p];
      if (m > moved) {
        moved = m;
        moved_code = p;
      }
    }
  }
  std::cout << "memorial: max relative change by the monotonic fit over codes 32..254: " << moved
            << " (code " << moved_code << ")\n";
  EXPECT_LT(moved, 0.02);
  // OpenCV leaves NaN at codes it never saw (OpenCV issue 18180); ours lists and fills them.
  int nan_codes = 0;
  for (int p = 0; p < 256; ++p) nan_codes += !std::isfinite(reference.at<cv::Vec3f>(p)[2]);
  EXPECT_EQ(static_cast<int>(ours.unobserved[0].size()), nan_codes);
  EXPECT_GT(nan_codes, 0);
}

TEST(Robertson, AgreesWithOpenCvsReferenceTable) {
  HDR3D_REQUIRE_DEV_DATA(kMemorial);
  const ResponseEstimate ours = EstimateResponseRobertson(Memorial(), {});
  std::ifstream csv(test::DevDataDir() + "/" + kMemorial + "/opencv_ref/calibrate_robertson.csv");
  std::string line;
  double worst = 0;
  for (int row = 0; std::getline(csv, line); ++row) {
    float b, g, r;
    if (std::sscanf(line.c_str(), "%f; %f; %f", &b, &g, &r) != 3 || row < 20 || row > 250) {
      continue;
    }
    const float ref[3] = {r, g, b};
    // OpenCV's table is normalised near 1 at code 128, ours at the full well: compare shapes.
    for (int c = 0; c < 3; ++c) {
      const double ours_at_128 = ours.raw_inverse[c][128] / ours.response.inverse[c][128];
      worst = std::max(worst, std::abs(ours.response.inverse[c][row] * ours_at_128 - ref[c]));
    }
  }
  std::cout << "max |ours - calibrate_robertson.csv| over codes 20..250: " << worst << "\n";
  // OpenCV's own test asks 0.1 against its newer test images; Debian's OpenCV 4.6 itself gives
  // 0.226 on these files (PROVENANCE.txt). Ours equals OpenCV 4.6 (test above).
  EXPECT_LT(worst, 0.25);
}

// A synthetic Wyckoff set of 8 exposures one stop apart (1/32 .. 4) and its true response.
struct Chart {
  WyckoffSet set;
  Response truth;
};

Chart WyckoffChart() {
  const std::string examples = std::string(HDR3D_SOURCE_DIR) + "/examples";
  // The shipped response chart: a wall lit by a lamp close to it, radiance falling off smoothly
  // over ~200:1, so every code is linked to its neighbours through many pixels (a scene of a few
  // flat plateaus leaves Robertson's iteration free to bend the curve between them).
  const synth::Scene scene = ReadSceneYaml(examples + "/scenes/wyckoff-chart.yaml");
  const Rig rig = ReadRigYaml(examples + "/rig-two-kinects.yaml");
  const synth::RigRays rays(rig);
  const synth::CameraTruth truth = synth::RenderTruth(scene, rig, rays, 0, 1);
  WyckoffSet set;
  for (int i = 0; i < 8; ++i) {
    synth::Exposure e;
    e.colour_k = e.ir_k = std::pow(2.0, i - 5);  // 1/32 .. 4
    set.images.push_back(synth::SimulateCapture(scene.sensor, truth, e, 100 + i).colour);
    set.exposures.push_back(e.colour_k);
  }
  return {set, synth::TrueResponse(scene.sensor)};
}

// RMS error of f^-1 in units of f^-1 at the middle code (both normalised to 1 there) over the
// codes the estimate observed, 1..254: relative error per code explodes near code 0, where
// f^-1 ~ 0 and read noise dominates.
double ResponseRms(const ResponseEstimate& e, const Response& truth) {
  double sq = 0;
  int n = 0;
  for (int c = 0; c < 3; ++c) {
    std::vector<bool> observed(256, true);
    for (int p : e.unobserved[c]) observed[p] = false;
    const double se = e.response.inverse[c][128], st = truth.inverse[c][128];
    for (int p = 1; p < 255; ++p) {
      if (!observed[p]) continue;
      const double d = e.response.inverse[c][p] / se - truth.inverse[c][p] / st;
      sq += d * d;
      ++n;
    }
  }
  return std::sqrt(sq / n);
}

TEST(Robertson, RecoversTheTrueResponseOfASyntheticWyckoffSet) {
  const Chart chart = WyckoffChart();
  const ResponseEstimate robertson = EstimateResponseRobertson(chart.set, {});
  ExpectMonotonicAndFinite(robertson.response);
  const ResponseEstimate debevec = EstimateResponseDebevec(chart.set, {});
  ExpectMonotonicAndFinite(debevec.response);
  const double rms_r = ResponseRms(robertson, chart.truth),
               rms_d = ResponseRms(debevec, chart.truth);
  std::cout << "synthetic Wyckoff set (8 exposures 1 stop apart), f^-1 RMS error in units of "
               "f^-1(128): robertson "
            << rms_r << ", debevec " << rms_d << "\n";
  EXPECT_LT(rms_r, 0.01);  // the default method
  EXPECT_LT(rms_d, 0.05);
}

TEST(RefineExposures, RecoversPerturbedExposuresOfASyntheticSet) {
  Chart chart = WyckoffChart();
  const std::vector<double> truth = chart.set.exposures;
  // Nominal values off by up to 12% (an ND filter with no exact marked value), ends exact.
  const double error[] = {1, 1.12, 0.9, 1.08, 0.93, 1.1, 0.88, 1};
  for (size_t i = 0; i < truth.size(); ++i) chart.set.exposures[i] = truth[i] * error[i];
  std::vector<double> refined;
  RobertsonOptions o;
  o.sample_stride = 2;
  const ResponseEstimate e = RefineExposuresRobertson(chart.set, o, 8, &refined);
  double worst = 0;
  for (size_t i = 0; i < truth.size(); ++i) {
    worst = std::max(worst, std::abs(refined[i] / truth[i] - 1));
  }
  std::cout << "refined exposures: worst relative error " << worst << " (nominal up to 0.12)\n";
  EXPECT_LT(worst, 0.02);
  EXPECT_LT(ResponseRms(e, chart.truth), 0.02);
  // The response returned is the one that goes with the refined exposures.
  WyckoffSet refined_set = chart.set;
  refined_set.exposures = refined;
  EXPECT_EQ(e.response.inverse, EstimateResponseRobertson(refined_set, o).response.inverse);
}

TEST(FinishResponse, FillsGapsMonotonicallyAndListsThem) {
  Response r;
  r.bits = 4;
  r.inverse = {{0, 0.1f, NAN, NAN, 0.5f, 0.45f, 0.7f, 0, 0, 1.0f, 1.2f, 1.1f, 1.5f, 2, 3, 4}};
  std::vector<std::vector<double>> counts = {{5, 9, 0, 0, 9, 1, 9, 0, 0, 9, 9, 9, 9, 9, 9, 9}};
  std::vector<std::vector<int>> unobserved;
  FinishResponse(counts, &r, &unobserved);
  EXPECT_EQ(unobserved[0], (std::vector<int>{2, 3, 7, 8}));
  ExpectMonotonicAndFinite(r);
  EXPECT_NEAR(r.inverse[0][2], 0.1 + 0.4 / 3, 1e-6);  // interpolated between codes 1 and 4
  EXPECT_GE(r.inverse[0][5], r.inverse[0][4]);        // the violation is pooled
  EXPECT_LE(r.inverse[0][5], 0.5f);
  EXPECT_EQ(r.certainty[0][0], 0.0f);
  EXPECT_EQ(r.certainty[0][15], 0.0f);
}

TEST(WyckoffSet, RefusesBadSets) {
  WyckoffSet set;
  set.images = {cv::Mat3b(4, 4, cv::Vec3b(1, 2, 3))};
  set.exposures = {1};
  EXPECT_THROW(set.Validate(), InputError);  // one image
  set.images.push_back(cv::Mat3b(4, 5));
  set.exposures.push_back(2);
  EXPECT_THROW(set.Validate(), InputError);  // size mismatch
  set.images[1] = cv::Mat3b(4, 4, cv::Vec3b(9, 9, 9));
  set.exposures[1] = 1;
  EXPECT_THROW(set.Validate(), InputError);  // duplicate exposure
  set.exposures[1] = NAN;
  EXPECT_THROW(set.Validate(), InputError);
  set.exposures[1] = 2;
  EXPECT_NO_THROW(set.Validate());
  set.bits = 3;
  EXPECT_THROW(set.Validate(), InputError);  // code 9 >= 2^3
}

// The response pipeline (response_pipeline.h) only sequences the steps: Robertson with the noise
// fitted afterwards and a grey-world balance equal, bit for bit, the calls made by hand.
TEST(ResponsePipeline, RobertsonNoiseAndWhiteBalanceEqualTheStepsByHand) {
  const Chart chart = WyckoffChart();
  ResponsePipelineOptions options;
  options.method = ParseResponseMethod("robertson", "--method");
  options.robertson.sample_stride = 2;
  options.white_balance = ParseWhiteBalance("grey-world", "--white-balance");
  options.white_balance_method = "grey-world";
  const ResponsePipelineResult r = RunResponsePipeline(chart.set, options);

  ResponseEstimate by_hand = EstimateResponseRobertson(chart.set, options.robertson);
  const std::vector<std::string> warnings = AssessEstimate(by_hand);
  ASSERT_FALSE(by_hand.response.noise.known());  // Robertson fits none: the pipeline does
  by_hand.response.noise = EstimateNoise(chart.set, by_hand.response);
  const RadianceImage merged =
      MergeRadiance(chart.set.images, chart.set.exposures, by_hand.response);
  const std::vector<double> gains = WhiteBalanceGains(merged.light, merged.certainty, {});
  ApplyWhiteBalance(&by_hand.response, gains, "grey-world");

  EXPECT_EQ(r.estimate.response.inverse, by_hand.response.inverse);
  EXPECT_EQ(r.estimate.response.noise.shot, by_hand.response.noise.shot);
  EXPECT_EQ(r.estimate.response.noise.read, by_hand.response.noise.read);
  EXPECT_EQ(r.white_balance_gains, gains);
  EXPECT_EQ(r.exposures, chart.set.exposures);
  // AssessEstimate's lines come first; then one per channel whose clip was not measured.
  ASSERT_GE(r.warnings.size(), warnings.size());
  EXPECT_TRUE(std::equal(warnings.begin(), warnings.end(), r.warnings.begin()));
  size_t unmeasured = 0;
  for (bool m : by_hand.clip_measured) unmeasured += !m;
  EXPECT_EQ(r.warnings.size(), warnings.size() + unmeasured);
}

TEST(ResponsePipeline, RefinesExposuresOnlyForRobertsonAndRejectsUnknownNames) {
  Chart chart = WyckoffChart();
  chart.set.exposures[3] *= 1.1;  // approximately known
  ResponsePipelineOptions options;
  options.method = ResponsePipelineOptions::Method::kRobertson;
  options.robertson.sample_stride = 2;
  options.refine_exposure_rounds = 2;
  std::vector<double> refined;
  const ResponseEstimate by_hand =
      RefineExposuresRobertson(chart.set, options.robertson, 2, &refined);
  const ResponsePipelineResult r = RunResponsePipeline(chart.set, options);
  EXPECT_EQ(r.exposures, refined);
  EXPECT_EQ(r.estimate.response.inverse, by_hand.response.inverse);

  EXPECT_THROW(ParseResponseMethod("mitsunaga", "--method"), InputError);
  EXPECT_THROW(ParseWhiteBalance("auto", "--white-balance"), InputError);
  cv::Mat grey(4, 4, CV_8UC1, cv::Scalar(7));
  EXPECT_THROW(FillColourMask({grey}, cv::Scalar(0, 0, 255), "--mask-colour"), InputError);
  cv::Mat colour(2, 2, CV_8UC3, cv::Scalar(0, 0, 255));
  colour.at<cv::Vec3b>(0, 1) = {1, 2, 3};
  const cv::Mat1b mask = FillColourMask({colour}, cv::Scalar(0, 0, 255), "--mask-colour");
  EXPECT_EQ(cv::countNonZero(mask), 1);
  EXPECT_EQ(mask(0, 1), 255);
}

}  // namespace
}  // namespace hdr3d

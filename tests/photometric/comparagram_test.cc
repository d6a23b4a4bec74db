// Comparagrams: exact counts on a tiny pair, exposure ratios through a known response (synthetic
// and Debevec's memorial set), and the paper's depth finding g(d) = d.

#include "hdr3d/photometric/comparagram.h"

#include <gtest/gtest.h>

#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "hdr3d/core/error.h"
#include "hdr3d/depth/depth_map.h"
#include "hdr3d/depth/depth_model_fit.h"
#include "hdr3d/io/image_io.h"
#include "hdr3d/io/scene_io.h"
#include "hdr3d/io/yaml_io.h"
#include "hdr3d/photometric/response_estimation.h"
#include "hdr3d/synth/simulate.h"
#include "test_util.h"

namespace hdr3d {
namespace {

TEST(Comparagram, CountsEveryJointlyValidPixelInItsCell) {
  cv::Mat1b a = (cv::Mat1b(2, 3) << 10, 10, 20, 255, 0, 30);
  cv::Mat1b b = (cv::Mat1b(2, 3) << 40, 40, 80, 255, 5, 90);
  ComparagramOptions o;
  o.exclude_saturated = true;
  o.exclude_zero = true;
  o.min_count = 1;
  const Comparagram c = ComputeComparagram(a, b, {}, o);
  ASSERT_EQ(c.counts.size(), 1u);
  EXPECT_EQ(c.pixels_used, 4);  // (255, 255) saturated and (0, 5) zero are excluded
  EXPECT_EQ(c.counts[0](40, 10), 2);
  EXPECT_EQ(c.counts[0](80, 20), 1);
  EXPECT_EQ(c.counts[0](90, 30), 1);
  EXPECT_DOUBLE_EQ(cv::sum(c.counts[0])[0], 4.0);
  EXPECT_EQ(c.ridge[0][10], 40);
  EXPECT_TRUE(std::isnan(c.ridge[0][11]));
  EXPECT_THROW(ComputeComparagram(a, cv::Mat1b(3, 2), {}, o), InputError);
}

TEST(Comparagram, KeepsEachChannelInItsOwnCounts) {
  cv::Mat3b a(1, 2), b(1, 2);
  a(0, 0) = {10, 20, 30};  // B G R
  a(0, 1) = {40, 50, 60};
  b(0, 0) = {11, 22, 33};
  b(0, 1) = {44, 55, 66};
  ComparagramOptions o;
  o.min_count = 1;
  const Comparagram c = ComputeComparagram(a, b, {}, o);
  ASSERT_EQ(c.counts.size(), 3u);
  for (int ch = 0; ch < 3; ++ch) EXPECT_DOUBLE_EQ(cv::sum(c.counts[ch])[0], 2.0) << ch;
  EXPECT_EQ(c.counts[0](33, 30), 1);  // R
  EXPECT_EQ(c.counts[1](22, 20), 1);  // G
  EXPECT_EQ(c.counts[2](11, 10), 1);  // B
  EXPECT_EQ(c.counts[0](11, 10), 0);
  EXPECT_EQ(c.ridge[2][40], 44);
}

synth::Scene Wall() {
  synth::Scene scene =
      ReadSceneYaml(std::string(HDR3D_SOURCE_DIR) + "/examples/scenes/bulb-room.yaml");
  return scene;
}

TEST(ExposureRatio, RecoversTheSyntheticRatioThroughTheTrueResponse) {
  const synth::Scene scene = Wall();
  const Rig rig = ReadRigYaml(std::string(HDR3D_SOURCE_DIR) + "/examples/rig-two-kinects.yaml");
  const synth::RigRays rays(rig);
  const synth::CameraTruth truth = synth::RenderTruth(scene, rig, rays, 0, 1);
  synth::Exposure e1, e2;
  e2.colour_k = e2.ir_k = 0.25;
  const synth::Frame f1 = synth::SimulateCapture(scene.sensor, truth, e1, 1);
  const synth::Frame f2 = synth::SimulateCapture(scene.sensor, truth, e2, 2);
  const RatioEstimate r =
      EstimateExposureRatio(f1.colour, f2.colour, {}, synth::TrueResponse(scene.sensor));
  std::cout << "synthetic pair k=1, 0.25: ratio " << r.ratio << " (spread " << r.spread << ", "
            << r.pixels << " samples)\n";
  EXPECT_NEAR(r.ratio, 0.25, 0.25 * 0.01);

  // Depth: where both exposures give depth, they agree (paper Fig. 7-8: g(d) = d).
  const DepthModel& model = scene.sensor.depth_model;
  const DepthMap d1 = DecodeDepth(f1.depth_raw, model), d2 = DecodeDepth(f2.depth_raw, model);
  const DepthAgreement agree = CompareDepths(d1.depth_m, d2.depth_m, 0.0, 0.03);
  std::cout << "depth at k=1 vs k=0.25: " << agree.joint_pixels << " joint pixels, "
            << agree.off_diagonal_fraction << " off the diagonal by > 3%, median |diff| "
            << agree.median_abs_difference_m << " m\n";
  EXPECT_GT(agree.joint_pixels, 10000);
  EXPECT_LT(agree.off_diagonal_fraction, 0.01);
  ComparagramOptions o;
  o.exclude_zero = true;
  o.max_value = 6;
  o.bins = 120;
  const Comparagram c = ComputeComparagram(d1.depth_m, d2.depth_m, {}, o);
  for (int bin = 0; bin < c.bins; ++bin) {
    if (std::isfinite(c.ridge[0][bin])) {
      EXPECT_NEAR(c.ridge[0][bin], c.BinCentre(bin), 0.06);
    }
  }
}

TEST(ExposureRatio, MemorialPairOneStopApartShowsTwo) {
  HDR3D_REQUIRE_DEV_DATA("hdr_debevec_memorial");
  const std::string d = test::DevDataDir() + "/hdr_debevec_memorial/";
  WyckoffSet set;
  for (int i = 0; i < 16; ++i) {
    char name[32];
    std::snprintf(name, sizeof(name), "memorial%04d.png", 61 + i);
    set.images.push_back(cv::imread(d + name));
    set.exposures.push_back(32.0 / std::pow(2.0, i));
  }
  // The registration border is pure blue (0, 0, 255) in some images: mask it out.
  cv::Mat1b mask(set.images[0].size(), 255);
  for (const cv::Mat& im : set.images) {
    cv::Mat blue;
    cv::inRange(im, cv::Scalar(0, 0, 255), cv::Scalar(0, 0, 255), blue);
    mask.setTo(0, blue);
  }
  set.mask = mask;
  const Response response = EstimateResponseNoiseWls(set, {}).response;
  // Consecutive exposures 1 stop apart: k2 / k1 = 0.5 nominal, memorial0061 (32 s) to 0068
  // (1/4 s); in the shorter ones the scene sinks into the film's fog. These are nominal shutter
  // times of a film camera, not measured ones: the errors of neighbouring pairs alternate in
  // sign (an exposure a little long makes one ratio high and the next low), so allow 2.5%.
  std::cout << "memorial consecutive pairs, ratio k2/k1 (nominal 0.5):";
  for (int i = 0; i < 7; ++i) {
    const RatioEstimate r = EstimateExposureRatio(set.images[i], set.images[i + 1], mask, response);
    std::cout << " " << r.ratio;
    EXPECT_NEAR(r.ratio, 0.5, 0.5 * 0.025) << "memorial" << 61 + i << " vs " << 62 + i;
  }
  std::cout << "\n";
  // Two stops apart (0.25 nominal): within 2%.
  std::cout << "memorial pairs two stops apart, k2/k1 (nominal 0.25):";
  for (int i = 0; i < 6; ++i) {
    const RatioEstimate r = EstimateExposureRatio(set.images[i], set.images[i + 2], mask, response);
    std::cout << " " << r.ratio;
    EXPECT_NEAR(r.ratio, 0.25, 0.25 * 0.02) << "memorial" << 61 + i << " vs " << 63 + i;
  }
  std::cout << "\n";
  ComparagramOptions o;
  o.use_fill_colour = true;
  o.fill_colour = cv::Scalar(0, 0, 255);
  const Comparagram c = ComputeComparagram(set.images[7], set.images[8], mask, o);
  // The ridge of a darker second image lies below the diagonal and rises with the first (over
  // 8 codes: neighbouring medians of 8-bit codes may tie or jitter by one).
  int below = 0, rising = 0, n = 0;
  for (int bin = 30; bin < 222; ++bin) {
    const double g = c.ridge[1][bin], g8 = c.ridge[1][bin + 8];
    if (!std::isfinite(g) || !std::isfinite(g8)) continue;
    below += g < c.BinCentre(bin);
    rising += g8 > g;
    ++n;
  }
  EXPECT_GT(n, 150);
  EXPECT_EQ(below, n);
  EXPECT_GT(rising, 0.9 * n);
}

TEST(DepthModelFit, RecoversAlphaAndBetaFromSyntheticPairs) {
  const synth::Scene scene = Wall();
  const Rig rig = ReadRigYaml(std::string(HDR3D_SOURCE_DIR) + "/examples/rig-two-kinects.yaml");
  const synth::RigRays rays(rig);
  std::vector<cv::Mat1w> raw;
  std::vector<cv::Mat1f> truth;
  for (int c = 0; c < 2; ++c) {
    const synth::CameraTruth t = synth::RenderTruth(scene, rig, rays, c, 1);
    for (double k : {1.0, 0.25}) {
      synth::Exposure e;
      e.colour_k = e.ir_k = k;
      raw.push_back(synth::SimulateCapture(scene.sensor, t, e, 7 + c).depth_raw);
      truth.push_back(t.depth_m);
    }
  }
  const DepthModel& m = scene.sensor.depth_model;
  const DepthModelFit fit = FitDepthModel(raw, truth, DepthModel::Encoding::kDisparity, 2047);
  std::cout << "fitted alpha " << fit.model.alpha << " (true " << m.alpha << "), beta "
            << fit.model.beta << " (true " << m.beta << "), rms " << fit.rms_residual
            << " codes over " << fit.pairs << " pairs\n";
  EXPECT_NEAR(fit.model.alpha, m.alpha, 0.005 * std::abs(m.alpha));
  EXPECT_NEAR(fit.model.beta, m.beta, 0.005 * std::abs(m.beta));
  EXPECT_NEAR(fit.rms_residual, 0.45, 0.1);  // disparity noise 0.35 plus rounding
}

TEST(DepthModelFit, MetricScaleAndNoise) {
  const synth::Scene scene =
      ReadSceneYaml(std::string(HDR3D_SOURCE_DIR) + "/examples/scenes/far-dark.yaml");
  const Rig rig = ReadRigYaml(std::string(HDR3D_SOURCE_DIR) + "/examples/rig-two-kinects.yaml");
  const synth::RigRays rays(rig);
  const synth::CameraTruth t = synth::RenderTruth(scene, rig, rays, 0, 1);
  synth::Exposure e;
  e.colour_k = e.ir_k = 8;
  const DepthModelFit fit = FitDepthModel({synth::SimulateCapture(scene.sensor, t, e, 3).depth_raw},
                                          {t.depth_m}, DepthModel::Encoding::kMetric, 0);
  EXPECT_NEAR(fit.model.units_per_metre, 1000, 1);
  EXPECT_NEAR(fit.model.sigma_at_1m_m, scene.sensor.metric_noise_at_1m_m, 0.2 * 0.0015);
  EXPECT_THROW(FitDepthModel({cv::Mat1w(4, 4, uint16_t(0))}, {cv::Mat1f(4, 4, 1.0f)},
                             DepthModel::Encoding::kMetric, 0),
               InputError);
}

}  // namespace
}  // namespace hdr3d

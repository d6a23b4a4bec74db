// The paper's distance response (eq. 6) and certainty (eq. 7), and the metric alternative.

#include "hdr3d/depth/depth_model.h"

#include <gtest/gtest.h>

#include <cmath>

#include "hdr3d/core/error.h"
#include "hdr3d/depth/depth_map.h"
#include "hdr3d/io/image_io.h"

namespace hdr3d {
namespace {

TEST(DepthModel, KinectDisparityFollowsEquation6) {
  const DepthModel m = DepthModel::KinectDisparity();
  for (uint32_t d : {400u, 600u, 800u, 1000u, 1050u}) {
    const double expected = 1.0 / (-0.0030711016 * d + 3.3309495161);
    if (expected < 0.3 || expected > 5.3) {
      EXPECT_EQ(m.DistanceM(d), 0.0f) << d;
    } else {
      EXPECT_NEAR(m.DistanceM(d), expected, 1e-6 * expected) << d;
    }
  }
  EXPECT_EQ(m.DistanceM(2047), 0.0f);  // Kinect's "no depth"
  // The pole at d = -beta/alpha ~ 1084.6: at and past it there is no distance.
  EXPECT_EQ(m.DistanceM(1085), 0.0f);
  EXPECT_EQ(m.DistanceM(1500), 0.0f);
  // Inverse map g(r) = (1/r - beta)/alpha.
  EXPECT_NEAR(m.DistanceM(static_cast<uint32_t>(std::lround(m.DisparityForDistance(2.0)))), 2.0,
              0.02);
}

TEST(DepthModel, PaperCertaintyIsTheSlopeOfTheDisparityResponse) {
  const DepthModel m = DepthModel::KinectDisparity();
  for (double r : {0.5, 1.0, 2.0, 4.0}) {
    // eq. 7: c(r) = dg/dr = -1/(alpha r^2); check against a numerical derivative of g.
    const double h = 1e-5;
    const double slope =
        std::abs(m.DisparityForDistance(r + h) - m.DisparityForDistance(r - h)) / (2 * h);
    EXPECT_NEAR(m.Certainty(static_cast<float>(r)), slope, 1e-3 * slope);
    EXPECT_NEAR(m.Certainty(static_cast<float>(r)), -1.0 / (-0.0030711016 * r * r), 1e-3);
  }
  EXPECT_GT(m.Certainty(1.0f), m.Certainty(2.0f));  // falls with distance
  EXPECT_EQ(m.Certainty(0.2f), 0.0f);               // outside [r_min, r_max]
  EXPECT_EQ(m.Certainty(5.4f), 0.0f);
}

TEST(DepthModel, InverseVarianceCertainty) {
  const DepthModel m = DepthModel::MetricMillimetres();
  const double sigma2 = 0.0015 * 4;  // sigma(2 m) = sigma_at_1m * r^2
  EXPECT_NEAR(m.Certainty(2.0f), 1.0 / (sigma2 * sigma2), 1e-2);
  EXPECT_NEAR(m.Certainty(1.0f) / m.Certainty(2.0f), 16.0, 1e-4);  // 1/r^4
  EXPECT_EQ(m.DistanceM(0), 0.0f);
  EXPECT_FLOAT_EQ(m.DistanceM(1234), 1.234f);
  EXPECT_FLOAT_EQ(DepthModel::MetricTum().DistanceM(5000), 1.0f);
}

// The noise model (DepthModel::DistanceSigmaM and the certainty <-> sigma conversions) agrees
// with the distance response and with each certainty model: for the disparity model sigma(r) is
// the code noise times |dr/dd| (measured numerically from eq. 6), and for both models the sigma a
// certainty converts to is sigma(r) of the distance that certainty belongs to.
TEST(DepthModel, NoiseModelAgreesWithTheResponseAndTheCertainties) {
  const double codes = 0.5;
  const DepthModel disparity = DepthModel::KinectDisparity();
  const DepthModel metric = DepthModel::MetricMillimetres();
  for (double r : {0.5, 1.0, 2.0, 4.0}) {
    const double h = 1e-5;
    const double dd_dr =
        std::abs(disparity.DisparityForDistance(r + h) - disparity.DisparityForDistance(r - h)) /
        (2 * h);
    const double sigma = disparity.DistanceSigmaM(r, codes);
    EXPECT_NEAR(sigma, codes / dd_dr, 1e-6 * sigma) << r;
    EXPECT_NEAR(disparity.SigmaFromCertaintyM(disparity.Certainty(float(r)), codes), sigma,
                1e-6 * sigma)
        << r;
    const double sigma_metric = metric.DistanceSigmaM(r, codes);  // codes unused: metric model
    EXPECT_NEAR(sigma_metric, metric.sigma_at_1m_m * r * r, 1e-12) << r;
    EXPECT_NEAR(metric.SigmaFromCertaintyM(metric.Certainty(float(r)), codes), sigma_metric,
                1e-6 * sigma_metric)
        << r;
    for (const DepthModel* m : {&disparity, &metric}) {
      const double c = m->Certainty(float(r));
      EXPECT_NEAR(m->CertaintyFromSigma(m->SigmaFromCertaintyM(c, codes), codes), c, 1e-9 * c);
    }
  }
  EXPECT_TRUE(std::isinf(disparity.SigmaFromCertaintyM(0, codes)));  // no information
  EXPECT_TRUE(std::isinf(metric.SigmaFromCertaintyM(-1, codes)));
}

TEST(DepthModel, ValidateRejectsUnusableModels) {
  DepthModel m = DepthModel::KinectDisparity();
  EXPECT_NO_THROW(m.Validate("m.yaml"));
  m.alpha = 0.001;  // positive alpha gives a negative eq.-7 certainty
  EXPECT_THROW(m.Validate("m.yaml"), InputError);
  m = DepthModel::KinectDisparity();
  m.r_min_m = 6;
  EXPECT_THROW(m.Validate("m.yaml"), InputError);
  m = DepthModel::MetricMillimetres();
  m.units_per_metre = 0;
  EXPECT_THROW(m.Validate("m.yaml"), InputError);
  m = DepthModel::MetricMillimetres();
  m.certainty_model = DepthModel::CertaintyModel::kPaper;  // eq. 7 needs disparity
  EXPECT_THROW(m.Validate("m.yaml"), InputError);
  m = DepthModel::MetricMillimetres();
  m.sigma_at_1m_m = NAN;
  EXPECT_THROW(m.Validate("m.yaml"), InputError);
}

TEST(DecodeDepth, MatchesDirectEvaluationPerPixel) {
  cv::Mat1w raw(3, 4);
  const uint16_t codes[] = {0, 500, 700, 900, 1000, 1080, 1084, 1085, 2047, 300, 650, 1020};
  for (int i = 0; i < 12; ++i) raw(i / 4, i % 4) = codes[i];
  const DepthModel m = DepthModel::KinectDisparity();
  const DepthMap d = DecodeDepth(raw, m);
  for (int i = 0; i < 12; ++i) {
    const float z = m.DistanceM(codes[i]);
    EXPECT_EQ(d.depth_m(i / 4, i % 4), z) << codes[i];
    EXPECT_EQ(d.certainty(i / 4, i % 4), z > 0 ? m.Certainty(z) : 0.0f) << codes[i];
  }
  EXPECT_NO_THROW(d.Validate("decoded"));
}

}  // namespace
}  // namespace hdr3d

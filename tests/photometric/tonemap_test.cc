#include "hdr3d/photometric/tonemap.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <opencv2/core.hpp>
#include <string>
#include <utility>
#include <vector>

#include "hdr3d/core/error.h"
#include "hdr3d/io/scene_io.h"
#include "hdr3d/io/yaml_io.h"
#include "hdr3d/synth/simulate.h"

namespace hdr3d {
namespace {

// The documented default operator, written out independently: Reinhard global, sRGB, rounding.
cv::Mat ReferenceReinhard(const cv::Mat& light, double key) {
  double sum_log = 0;
  long long n = 0;
  for (int y = 0; y < light.rows; ++y) {
    for (int x = 0; x < light.cols; ++x) {
      const cv::Vec3f q = light.at<cv::Vec3f>(y, x);
      const double l = 0.2126 * q[2] + 0.7152 * q[1] + 0.0722 * q[0];
      if (l > 0) sum_log += std::log(l), ++n;
    }
  }
  const double s = key / std::exp(sum_log / n);
  cv::Mat out(light.size(), CV_8UC3);
  for (int y = 0; y < light.rows; ++y) {
    for (int x = 0; x < light.cols; ++x) {
      const cv::Vec3f q = light.at<cv::Vec3f>(y, x);
      const double l = (0.0722 * q[0] + 0.7152 * q[1] + 0.2126 * q[2]) * s;
      for (int c = 0; c < 3; ++c) {
        const double v = l > 0 ? std::min(1.0, q[c] * ((l / (1 + l)) / l * s)) : 0.0;
        const double e = v <= 0.0031308 ? 12.92 * v : 1.055 * std::pow(v, 1 / 2.4) - 0.055;
        out.at<cv::Vec3b>(y, x)[c] = static_cast<uint8_t>(std::lround(e * 255));
      }
    }
  }
  return out;
}

TEST(Tonemap, DefaultIsTheDocumentedOperatorAndEveryOperatorIsDeterministic) {
  const std::string ex = std::string(HDR3D_SOURCE_DIR) + "/examples";
  const synth::Scene scene = ReadSceneYaml(ex + "/scenes/bulb-room.yaml");
  const Rig rig = ReadRigYaml(ex + "/rig-two-kinects.yaml");
  const synth::RigRays rays(rig);
  const synth::CameraTruth truth = synth::RenderTruth(scene, rig, rays, 0, 1);
  const RadianceImage radiance{truth.radiance.clone(), cv::Mat1f(truth.radiance.size(), 1.0f)};
  EXPECT_EQ(cv::norm(Tonemap(radiance), ReferenceReinhard(radiance.light, 0.18), cv::NORM_INF), 0);
  EXPECT_EQ(cv::norm(Tonemap(radiance, 0.4), ReferenceReinhard(radiance.light, 0.4), cv::NORM_INF),
            0);
  EXPECT_EQ(cv::norm(Tonemap(radiance, TonemapOptions()), Tonemap(radiance), cv::NORM_INF), 0);
  // 3 million distinct values spread over 6 decades (every display code, many near the codes'
  // boundaries), against the definition with a pow per value.
  RadianceImage ramp{cv::Mat(1024, 1024, CV_32FC3), cv::Mat1f(1024, 1024, 1.0f)};
  for (int i = 0; i < 1024 * 1024 * 3; ++i) {
    ramp.light.ptr<float>()[i] =
        static_cast<float>(std::exp(-9.0 + 14.0 * ((i * 7919LL) % 3145728) / 3145728.0));
  }
  EXPECT_EQ(cv::norm(Tonemap(ramp), ReferenceReinhard(ramp.light, 0.18), cv::NORM_INF), 0);
  RadianceImage grey;
  cv::extractChannel(radiance.light, grey.light, 1);
  grey.certainty = radiance.certainty;
  using Op = TonemapOptions::Operator;
  for (const Op op : {Op::kReinhardGlobal, Op::kLinear, Op::kLog, Op::kDrago, Op::kMantiuk,
                      Op::kReinhardDevlin}) {
    TonemapOptions o;
    o.op = op;
    EXPECT_EQ(ParseTonemapOperator(ToString(op), "test"), op);
    const cv::Mat a = Tonemap(radiance, o);
    ASSERT_EQ(a.type(), CV_8UC3) << ToString(op);
    ASSERT_EQ(a.size(), radiance.light.size());
    EXPECT_EQ(cv::norm(a, Tonemap(radiance, o), cv::NORM_INF), 0) << ToString(op);
    double lo, hi;
    cv::minMaxLoc(a.reshape(1), &lo, &hi);
    EXPECT_GT(hi - lo, 150) << ToString(op) << ": uses the display range";
    cv::Scalar mean = cv::mean(a);
    EXPECT_GT(mean[1], 40) << ToString(op);
    EXPECT_LT(mean[1], 230) << ToString(op);
    const cv::Mat g = Tonemap(grey, o);
    ASSERT_EQ(g.type(), CV_8UC1) << ToString(op);
    if (op != Op::kMantiuk) {
      // Mantiuk's operator works on local contrast; the others are per-pixel functions of the
      // light: brighter light never gives a darker display value.
      std::vector<std::pair<float, uint8_t>> pairs;
      for (int y = 0; y < g.rows; ++y) {
        for (int x = 0; x < g.cols; ++x)
          pairs.push_back({grey.light.at<float>(y, x), g.at<uint8_t>(y, x)});
      }
      std::sort(pairs.begin(), pairs.end());
      long long inversions = 0;
      for (size_t i = 1; i < pairs.size(); ++i) {
        inversions += pairs[i].first > pairs[i - 1].first && pairs[i].second < pairs[i - 1].second;
      }
      EXPECT_EQ(inversions, 0) << ToString(op);
    }
  }
  // The log operator spans exactly the display range between its percentiles.
  TonemapOptions log;
  log.op = Op::kLog;
  const cv::Mat l = Tonemap(grey, log);
  EXPECT_GT(cv::countNonZero(l == 255), 0);
  EXPECT_GT(cv::countNonZero(l == 0), 0);
  // linear clips the bulb; reinhard compresses it.
  TonemapOptions linear;
  linear.op = Op::kLinear;
  EXPECT_GT(cv::countNonZero(Tonemap(grey, linear) == 255),
            cv::countNonZero(Tonemap(grey, TonemapOptions()) == 255));
  EXPECT_THROW(ParseTonemapOperator("durand", "--operator"), InputError);
}

}  // namespace
}  // namespace hdr3d

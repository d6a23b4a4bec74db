// HDR depth merging (eq. 8) on the synthetic bulb room: coverage, accuracy, surface guard, and
// the librealsense first-valid rule on the same input.

#include "hdr3d/depth/merge_depth.h"

#include <gtest/gtest.h>

#include <opencv2/core.hpp>

#include "hdr3d/core/error.h"
#include "hdr3d/io/image_io.h"
#include "hdr3d/io/scene_io.h"
#include "hdr3d/io/yaml_io.h"
#include "hdr3d/synth/simulate.h"

namespace hdr3d {
namespace {

TEST(MergeDepth, EquationEightOnKnownValues) {
  DepthMap a, b;
  a.depth_m = cv::Mat1f(1, 3, 2.0f);
  a.certainty = cv::Mat1f(1, 3, 3.0f);
  b.depth_m = cv::Mat1f(1, 3, 2.01f);
  b.certainty = cv::Mat1f(1, 3, 1.0f);
  a.depth_m(0, 1) = 0;  // only b
  a.certainty(0, 1) = 0;
  b.depth_m(0, 2) = 3.0f;  // another surface behind: 1 m away, far beyond the noise
  const DepthMap m = MergeDepth({a, b}, DepthModel::KinectDisparity(), {});
  EXPECT_NEAR(m.depth_m(0, 0), (3 * 2.0 + 1 * 2.01) / 4, 1e-6);
  EXPECT_EQ(m.certainty(0, 0), 4.0f);
  EXPECT_EQ(m.count(0, 0), 2);
  EXPECT_EQ(m.depth_m(0, 1), 2.01f);
  EXPECT_EQ(m.count(0, 1), 1);
  EXPECT_EQ(m.depth_m(0, 2), 2.0f);  // the more certain surface, never 2.5
  EXPECT_EQ(m.count(0, 2), 1);
  MergeDepthOptions first;
  first.rule = MergeDepthOptions::Rule::kFirstValid;
  const DepthMap f = MergeDepth({a, b}, DepthModel::KinectDisparity(), first);
  EXPECT_EQ(f.depth_m(0, 0), 2.0f);
  EXPECT_EQ(f.depth_m(0, 1), 2.01f);
  DepthMap small;
  small.depth_m = cv::Mat1f(2, 2, 1.0f);
  small.certainty = cv::Mat1f(2, 2, 1.0f);
  const std::vector<DepthMap> mismatched = {a, small};
  EXPECT_THROW(MergeDepth(mismatched, DepthModel::KinectDisparity(), {}), InputError);
}

struct Errors {
  double rms = 0;
  long long n = 0;
};

Errors ErrorOn(const cv::Mat1f& depth, const cv::Mat1f& truth, const cv::Mat& mask) {
  Errors e;
  double sq = 0;
  for (int y = 0; y < depth.rows; ++y) {
    for (int x = 0; x < depth.cols; ++x) {
      if (!mask.at<uint8_t>(y, x)) continue;
      const double d = depth(y, x) - truth(y, x);
      sq += d * d;
      ++e.n;
    }
  }
  e.rms = std::sqrt(sq / std::max<long long>(1, e.n));
  return e;
}

TEST(MergeDepth, BulbRoomCoversTheUnionAndBeatsEachExposureWhereTheyOverlap) {
  const std::string ex = std::string(HDR3D_SOURCE_DIR) + "/examples";
  const synth::Scene scene = ReadSceneYaml(ex + "/scenes/bulb-room.yaml");
  const Rig rig = ReadRigYaml(ex + "/rig-two-kinects.yaml");
  const synth::RigRays rays(rig);
  const synth::CameraTruth truth = synth::RenderTruth(scene, rig, rays, 0, 1);
  const DepthModel& model = scene.sensor.depth_model;
  std::vector<DepthMap> maps;
  for (double k : {1.0, 0.5, 0.25}) {
    synth::Exposure e;
    e.colour_k = e.ir_k = k;
    maps.push_back(
        DecodeDepth(synth::SimulateCapture(scene.sensor, truth, e, 30 + k * 8).depth_raw, model));
  }
  cv::Mat union_valid = cv::Mat::zeros(truth.depth_m.size(), CV_8U), several = union_valid.clone();
  cv::Mat count = cv::Mat::zeros(truth.depth_m.size(), CV_8U);
  double best_single = 0;
  for (const DepthMap& m : maps) {
    const cv::Mat valid = m.depth_m > 0;
    cv::bitwise_or(union_valid, valid, union_valid);
    count += valid / 255;
    best_single = std::max(best_single, double(cv::countNonZero(valid)));
  }
  several = count >= 2;
  const DepthMap merged = MergeDepth(maps, model, {});
  MergeDepthOptions first;
  first.rule = MergeDepthOptions::Rule::kFirstValid;
  const DepthMap first_valid = MergeDepth(maps, model, first);
  const double u = cv::countNonZero(union_valid);
  const double coverage = cv::countNonZero((merged.depth_m > 0) & union_valid) / u;
  const Errors merged_err = ErrorOn(merged.depth_m, truth.depth_m, several);
  const Errors first_err = ErrorOn(first_valid.depth_m, truth.depth_m, several);
  std::cout << "bulb-room k=1,0.5,0.25: merged covers " << coverage << " of the union ("
            << u / merged.depth_m.total() << " of the image; best single "
            << best_single / merged.depth_m.total() << "); on " << merged_err.n
            << " pixels valid in >= 2 inputs, RMS error merged " << merged_err.rms
            << " m, first-valid " << first_err.rms << " m";
  EXPECT_GE(coverage, 0.995);
  EXPECT_GT(u, best_single * 1.03);
  // Per input, on the same pixels: those it shares with at least one other input.
  for (size_t i = 0; i < maps.size(); ++i) {
    const cv::Mat mask = several & (maps[i].depth_m > 0);
    const Errors e = ErrorOn(maps[i].depth_m, truth.depth_m, mask);
    const Errors m = ErrorOn(merged.depth_m, truth.depth_m, mask);
    std::cout << ", input " << i << " " << e.rms << " m vs merged " << m.rms << " m";
    EXPECT_LT(m.rms, e.rms) << "input " << i;
  }
  std::cout << "\n";
  EXPECT_LT(merged_err.rms, first_err.rms);
  // Never a value between two surfaces: every merged depth lies within the noise of some input.
  long long between = 0;
  for (int y = 0; y < merged.depth_m.rows; ++y) {
    for (int x = 0; x < merged.depth_m.cols; ++x) {
      const float z = merged.depth_m(y, x);
      if (z <= 0) continue;
      float lo = 1e9f, hi = 0;
      for (const DepthMap& m : maps) {
        if (m.depth_m(y, x) > 0) {
          lo = std::min(lo, m.depth_m(y, x));
          hi = std::max(hi, m.depth_m(y, x));
        }
      }
      between += z < lo - 1e-6f || z > hi + 1e-6f;
    }
  }
  EXPECT_EQ(between, 0);
}

}  // namespace
}  // namespace hdr3d

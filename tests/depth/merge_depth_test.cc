// HDR depth merging (eq. 8) on the synthetic bulb room: coverage, accuracy, surface guard, and
// the librealsense first-valid rule on the same input.

#include "hdr3d/depth/merge_depth.h"

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/core.hpp>

#include "hdr3d/core/error.h"
#include "hdr3d/depth/depth_map.h"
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
  // Never a value between two surfaces: every merged depth lies within the noise of some input
  // (consistency_sigmas combined standard deviations of eq. 6), also where the inputs see two
  // surfaces (they differ by more than that), where a mean would lie between them. ([min, max]
  // of the inputs would not do: a mean of two surfaces lies inside it.) The exposures of one
  // still camera rarely disagree (one pixel here), so the check also runs with the second
  // exposure moved by 3 pixels, as a camera moving between exposures gives: every depth edge
  // then has pixels that see two surfaces.
  const MergeDepthOptions defaults;
  const double s1 = defaults.disparity_sigma_codes * std::abs(model.alpha);
  const double k2 = defaults.consistency_sigmas * defaults.consistency_sigmas;
  auto sigma2 = [&](double z) { return (s1 * z * z) * (s1 * z * z); };
  auto check = [&](const std::vector<DepthMap>& in, const DepthMap& out, const char* what) {
    long long off_every_input = 0, two_surfaces = 0;
    for (int y = 0; y < out.depth_m.rows; ++y) {
      for (int x = 0; x < out.depth_m.cols; ++x) {
        const double z = out.depth_m(y, x);
        if (z <= 0) continue;
        bool near_one = false;
        double lo = 1e9, hi = 0;
        for (const DepthMap& m : in) {
          const double zi = m.depth_m(y, x);
          if (!(zi > 0)) continue;
          near_one = near_one || (z - zi) * (z - zi) <= k2 * (sigma2(zi) + sigma2(z));
          lo = std::min(lo, zi);
          hi = std::max(hi, zi);
        }
        off_every_input += !near_one;
        two_surfaces += hi > lo && (hi - lo) * (hi - lo) > k2 * (sigma2(lo) + sigma2(hi));
      }
    }
    std::cout << what << ": pixels whose inputs see two surfaces " << two_surfaces
              << ", merged depths off every input " << off_every_input << "\n";
    EXPECT_EQ(off_every_input, 0) << what;
    return two_surfaces;
  };
  check(maps, merged, "still");
  std::vector<DepthMap> moved = maps;
  for (cv::Mat1f* plane : {&moved[1].depth_m, &moved[1].certainty}) {
    cv::Mat1f shifted(plane->size(), 0.0f);
    (*plane)(cv::Rect(0, 0, plane->cols - 3, plane->rows))
        .copyTo(shifted(cv::Rect(3, 0, plane->cols - 3, plane->rows)));
    *plane = shifted;
  }
  EXPECT_GT(check(moved, MergeDepth(moved, model, {}), "second exposure moved 3 px"), 1000);
}

}  // namespace
}  // namespace hdr3d

#pragma once
// Joint refinement of a set of sensors that watched the same checkerboard views: every sensor's
// intrinsics and distortion, the rigid poses linking the sensors, and one board pose per
// synchronous view, by minimising the (robustified) reprojection error of every corner in every
// sensor (Ceres). Uncertainties from the Gauss-Newton covariance at the optimum. Pure
// function: no file I/O, no printing. Ceres stays inside bundle_adjust.cc.

#include <string>
#include <vector>

#include "hdr3d/calib/checkerboard.h"
#include "hdr3d/calib/intrinsics.h"
#include "hdr3d/camera/pose.h"

namespace hdr3d::calib {

enum class RobustLoss { kNone, kHuber, kCauchy };
// "none", "huber", "cauchy"; throws InputError naming `option` otherwise.
RobustLoss ParseRobustLoss(const std::string& name, const std::string& option);
const char* ToString(RobustLoss loss);

struct SolveOptions {
  IntrinsicsOptions intrinsics;
  // Applied to each corner's 2-D error: quadratic below `loss_scale_px`, then growing linearly
  // (Huber) or logarithmically (Cauchy), so that one bad view does not spoil the rest.
  RobustLoss loss = RobustLoss::kHuber;
  double loss_scale_px = 1.0;
  int max_iterations = 200;
  bool covariance = true;  // compute the one-sigma uncertainties
  // Hold every sensor's intrinsics and every link fixed and move only the board poses: scores a
  // given rig (e.g. one chained from pairwise calibrations) on the views. No covariance then.
  bool fix_sensors = false;
  // A sensor-view is reported as an outlier when its RMS exceeds both outlier_factor x the
  // median view RMS and outlier_min_px (FlagOutlierViews).
  double outlier_factor = 3.0;
  double outlier_min_px = 0.5;

  // Throws InputError naming the option when a value is out of range.
  void Validate() const;
};

// A rigid pose between two sensors to estimate: target_from_source (p_target = R p_source + t).
struct Link {
  std::string name;
  int target = 0;  // sensor index
  int source = 0;  // sensor index
};

// The sensors, the links that tie them into a tree whose root is sensor 0 (the reference
// frame: gauge-fixed, it has no pose of its own), and the views.
struct BundleProblem {
  Checkerboard board;
  std::vector<std::string> sensor_names;
  std::vector<CameraModel> initial_models;   // per sensor: initial intrinsics and image size
  std::vector<std::vector<Corners>> views;   // [sensor][view]: corners, empty = not seen
  std::vector<Link> links;                   // every sensor but 0 reached from 0 in <= 2 links
  std::vector<Pose> initial_links;           // per link
  std::vector<Pose> initial_ref_from_board;  // per view (ignored for views no sensor saw)
};

// One-sigma uncertainty of a pose, from the covariance at the optimum scaled by the estimated
// corner noise (sigma0_px below): a rotation exp([w]x) * R with w ~ N(0, diag(rotation_deg)^2)
// about the target frame's axes, and the translation per component.
struct PoseSigma {
  Eigen::Vector3d rotation_deg = Eigen::Vector3d::Zero();
  Eigen::Vector3d translation_m = Eigen::Vector3d::Zero();
};

struct BundleResult {
  std::vector<SensorFit> sensors;  // per sensor: model, sigma, per-view errors, board poses
  std::vector<Pose> links;         // per link
  std::vector<PoseSigma> link_sigma;
  bool has_sigma = false;            // false when the covariance was not requested or is singular
  std::vector<Pose> ref_from_board;  // per view (identity for views no sensor saw)
  double rms_px = 0;                 // over every corner of every sensor
  int corners = 0;
  // a-posteriori corner noise, sqrt(sum r^2 / (2 corners - free parameters)), pixels: the
  // covariance is scaled by its square (Ceres assumes unit-variance residuals).
  double sigma0_px = 0;
  int free_parameters = 0;
  int iterations = 0;
  double initial_cost = 0, final_cost = 0;  // Ceres cost (robustified), px^2 / 2
  std::string termination;                  // Ceres' one-line summary
};

// Refines everything jointly. Throws InputError when the link tree is malformed, a sensor saw
// no view, or the sizes disagree; RuntimeError when Ceres fails.
BundleResult SolveBundle(const BundleProblem& problem, const SolveOptions& options);

}  // namespace hdr3d::calib

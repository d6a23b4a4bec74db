#pragma once
// Refinement of a cloud's pose against another when the rig calibration has drifted: coloured
// ICP (Park, Zhou and Koltun, "Colored Point Cloud Registration Revisited", ICCV 2017; the
// method of Open3D's registration_colored_icp), point-to-plane geometry plus the gradient of the
// light on each target point's tangent plane.

#include <Eigen/Core>

#include "hdr3d/camera/pose.h"
#include "hdr3d/cloud/cloud_ops.h"
#include "hdr3d/cloud/point_cloud7.h"
#include "hdr3d/depth/depth_model.h"

namespace hdr3d {

struct IcpOptions {
  double max_distance_m = 0.05;  // a source point's nearest target point must be this close
  int iterations = 30;           // at most
  // Weight of the geometric term, 1 - it that of the light term (Open3D's lambda_geometric);
  // 1 = plain point-to-plane ICP.
  double lambda_geometric = 0.968;
  // k nearest target points for each normal and light gradient (fewer make the gradient follow
  // the colour noise: with 10 the light term biased the pose by 0.05 degrees on exact depth).
  int neighbours = 30;
  // Light residuals (in units of I, below) beyond this are down-weighted (Huber).
  double light_huber = 0.01;
  int subsample = 4;  // every n-th source point takes part
  // When set, each geometric residual is weighted by (2 mm)^2 / (e_source^2 + e_target^2), the
  // points' position uncertainties from their certainties through this model
  // (DepthModel::SigmaFromCertaintyM), so that far points (a Kinect's disparity steps grow as Z^2)
  // count less. Not owned.
  const DepthModel* depth_model = nullptr;
  double disparity_sigma_codes = 0.5;
  // Stop when an update rotates by less than this (radians) and moves by less than this (m).
  double converged_rad = 1e-6, converged_m = 1e-6;
};

struct IcpResult {
  Pose target_from_source;     // apply to the source's points: X_target = T * X_source
  int iterations = 0;          // Gauss-Newton steps taken
  bool converged = false;      // the last update was below the thresholds
  size_t correspondences = 0;  // at the final pose
  double fitness = 0;          // correspondences / source points taking part, 0..1
  double rmse_m = 0;           // point-to-plane RMS residual at the final pose, metres
  double initial_rmse_m = 0;   // the same at the start
  // The Gauss-Newton normal matrix J^T W J at the final pose, for a twist (rotation, then
  // translation) applied on the left of target_from_source in the target's frame: the
  // information of the estimate, as a pose graph weighs it (zero when nothing was paired).
  Eigen::Matrix<double, 6, 6> information = Eigen::Matrix<double, 6, 6>::Zero();
};

// Light enters as I = ln(luminance) / ln(1000) (a 1000:1 range spans about one unit, like
// Open3D's intensities in [0, 1]); points without certain light take part in the geometric
// term only, and target points whose neighbours lack it have no light gradient. Both clouds
// are in the same frame (the rig's); the refinement starts from the identity. Deterministic.
// Throws InputError for bad options or a target with fewer than `neighbours` points.
IcpResult RefineColouredIcp(const PointCloud7& target, const PointCloud7& source,
                            const IcpOptions& options = {});

// TransformCloud (X <- T * X for every point's position): hdr3d/cloud/cloud_ops.h.

}  // namespace hdr3d

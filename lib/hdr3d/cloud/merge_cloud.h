#pragma once
// Clouds of differently exposed cameras merge in 3-D (paper §IV-E, eq. 10-11).

#include <cstddef>
#include <vector>

#include "hdr3d/camera/rig.h"
#include "hdr3d/cloud/point_cloud7.h"
#include "hdr3d/depth/depth_model.h"

namespace hdr3d {

struct MergeCloudOptions {
  enum class Association {
    kKdTree,      // candidates from a k-d tree over the base cloud (morton_kdtree.h), any geometry
    kProjective,  // candidates from the base cloud's own depth images (needs the rig): O(n)
  };
  Association association = Association::kKdTree;

  // Noise model: how certainties become position uncertainties e(Z)
  // (DepthModel::SigmaFromCertaintyM).
  DepthModel depth_model = DepthModel::KinectDisparity();
  double disparity_sigma_codes = 0.5;  // disparity noise plus quantisation, codes RMS
  // Angular sample spacing of the depth sensors (radians; 1/fx of a Kinect's IR camera). Two
  // cameras sample a surface at different places: a partner is up to about one spacing away
  // along the surface even when both are exact.
  double sample_spacing_rad = 1.0 / 580;

  // Gate: a candidate pair (a, b) is the same surface point only when
  //   |X_a - X_b| <= gate_sigmas * (e_a + e_b) + 2 * spacing * |X_b|
  // and never beyond max_radius_m.
  double gate_sigmas = 3;
  double max_radius_m = 0.1;
  int max_candidates = 4;  // k-d tree: nearest candidates examined per point
  // Projective association: the base points in the (2r + 1)^2 depth pixels around a point's
  // projection are its candidates (0: the pixel it falls in, as KinectFusion does).
  int projective_window_px = 1;

  // Eq. 10-11: score I = (w d + c l) / (w + c), lower is better, with d = |X_a - X_b| (metres),
  // w = s_d / (e_a + e_b), c = s_c, and l the light difference in metres:
  //   l = light_scale_m * |q_a - q_b| / max(|q_a|, |q_b|)
  // (relative, so that the unknown global scale of q does not matter). c = 0 when either point
  // has no certain light (clipped or unseen): then the score is the distance alone.
  double s_d_m = 0.01;
  double s_c = 1;
  double light_scale_m = 0.01;
};

struct MergeCloudStats {
  size_t points_in = 0;
  size_t points_out = 0;
  size_t matched = 0;         // points of later clouds fused into an earlier point
  size_t kept_unmatched = 0;  // points of later clouds with no partner, kept as they are
  double mean_score_m = 0;    // mean score I of the accepted matches
};

// Merges clouds that are already in the rig's reference frame. The first cloud is the base;
// every later cloud is merged into the running result in order. Per point b of the next cloud:
// the candidates (within the gate) are scored by eq. 10-11 and the best one, a, is chosen
// (many-to-one: several b may choose the same a). All b that chose a are then fused into it
// (as running means, in the order of b, in float):
//   position  X = sum c_i X_i / sum c_i          (position certainties c_i)
//   light     q = sum lc_i q_i / sum lc_i        (light certainties lc_i; if all are 0, a's
//                                                  light, the bound, stays)
//   exposure  k likewise; certainty = sum c_i; light_certainty = sum lc_i;
//   camera_id = the camera of the most certain contributor.
// Points with no partner are kept unchanged, with their light. The result is deterministic.
// For two clouds it equals reference::MergeTwo (cloud/reference.h: the plain eq. 10-11 score in
// double over reference::NearestCandidates or ProjectiveCandidates) but for near-ties of the
// float and double scores (tested: fewer than 1 point in 10^4 differs).
//
// Projective association needs `rig`: base points are re-projected into the depth sensor of
// their camera_id to rebuild each camera's pixel grid, and each b is compared with the base
// points in the (2 projective_window_px + 1)^2 pixels around its projection in every such grid.
// Throws InputError for options that make no sense, or a projective merge without a rig or with
// camera ids the rig does not have.
PointCloud7 MergeClouds(const std::vector<PointCloud7>& clouds, const MergeCloudOptions& options,
                        MergeCloudStats* stats = nullptr, const Rig* rig = nullptr);
// The same without copying the inputs, into `out` (not one of the inputs), whose memory is
// reused: the form for a live loop. Scratch buffers are kept per thread between calls.
void MergeClouds(const std::vector<const PointCloud7*>& clouds, const MergeCloudOptions& options,
                 PointCloud7* out, MergeCloudStats* stats = nullptr, const Rig* rig = nullptr);

}  // namespace hdr3d

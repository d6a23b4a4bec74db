#pragma once
// The order-free N-way merge of clouds of differently exposed cameras (paper §IV-E, eq. 10-11
// under anisotropic uncertainty): every point is a measurement along its own sensor's ray, sharp
// along the ray's sideways directions (the pixel footprint) and blurred along it (the depth
// model, eq. 6-7); points of different clouds that agree within that uncertainty are the same
// surface sample, and fusing them moves each point along its own ray only.

#include <Eigen/Core>
#include <cstddef>
#include <vector>

#include "hdr3d/camera/rig.h"
#include "hdr3d/cloud/point_cloud7.h"
#include "hdr3d/depth/depth_model.h"

namespace hdr3d {

struct FuseCloudsOptions {
  // A point's uncertainty: along its ray sigma_r =
  // depth_model.SigmaFromCertaintyM(certainty, disparity_sigma_codes), capped at max_radius_m;
  // across it sigma_t = footprint / 2, the footprint being range * sample_spacing_rad (one depth
  // pixel).
  DepthModel depth_model = DepthModel::KinectDisparity();
  double disparity_sigma_codes = 0.5;
  double sample_spacing_rad = 1.0 / 580;
  // Two points of different clouds are candidates for the same surface sample when their
  // Mahalanobis distance under the sum of their covariances is at most gate_sigmas, and they
  // are never farther apart than max_radius_m. Among a cloud's candidates a point takes the
  // nearest (Mahalanobis); max_candidates nearest points (of all clouds) are examined.
  double gate_sigmas = 3;
  double max_radius_m = 0.1;
  int max_candidates = 16;
  // Fusion moves a point along its own ray by at most this many of its own sigma_r.
  double max_move_sigmas = 2;
  // Keep one point per surface sample: a point is dropped when a kept partner of higher
  // priority (smaller sigma_r; ties by camera id, then position) lies within half a footprint
  // of its ray and within gate_sigmas of its depth, so that it covers the dropped point's pixel
  // in the dropped point's own camera. Off: every input point is kept (each refined).
  bool drop_redundant = false;
  // Mixed ("flying") pixels at depth edges, between a foreground and a background surface: a
  // point whose inverse depth, in its own camera's pixel grid (needs the rig), lies between and
  // more than flying_jump_sigmas of its sigma_r away from both neighbours on either side of it
  // along a row, column or diagonal, while each of those neighbours agrees with the next one
  // outwards within that (two locally smooth surfaces, not a steep one). kDownweight (the
  // default): its sigma_r is inflated by 1/sqrt(flying_weight) for the fusion (it barely pulls
  // its partners, and they pull it to the surface), its certainty and light certainty are
  // scaled by flying_weight (a renderer lets the points around outvote it, yet a pixel only it
  // covers stays covered); kDrop: it is left out; kKeep: no test.
  enum class Flying { kKeep, kDownweight, kDrop };
  Flying flying = Flying::kDownweight;
  double flying_jump_sigmas = 6;
  double flying_weight = 1e-3;

  // Throws InputError naming the field for values out of range.
  void Validate() const;
};

struct FuseCloudsStats {
  size_t points_in = 0;
  size_t points_out = 0;
  size_t matched = 0;            // input points with at least one partner in another cloud
  size_t dropped_redundant = 0;  // covered by a kept partner
  size_t flying = 0;             // mixed pixels found (down-weighted or dropped)
  double median_move_m = 0;      // over the matched points, |move| along the ray
  double max_move_sigmas = 0;    // the largest |move| / sigma_r over the points that are not
                                 // flying (<= options.max_move_sigmas)
};

// Fuses clouds already in the rig's reference frame. A point's sensor origin (the start of its
// ray) is its camera's depth-sensor centre in `rig` (by camera_id) when `rig` is given, else
// `origins[cloud]` (origins empty: the rig frame's origin for every cloud).
//
// For each point i, per other cloud, its partner is the nearest point of that cloud within the
// gate (and i is added to the partner's list when the partner has none from i's cloud: the
// relation is symmetric). Every point is then moved along its own ray to the inverse-variance
// mean of its own range and its partners' positions projected onto the ray (variance: the
// partner's covariance along the ray plus the square of its distance from the ray, for a surface
// tilted by up to 45 degrees), clamped at max_move_sigmas; its position certainty becomes that
// of the combined variance; its light the light-certainty-weighted mean of its own and its
// partners' light (exposure_k likewise, light_certainty the sum): two differently exposed
// samples of one point compose as in single-camera HDR (eq. 9). Every partner contributes its
// input values, so the result does not depend on the order of the clouds or of their points
// (up to float rounding in the sums). Then the redundant and flying points are dropped
// (options). Output order: the points sorted by priority (see drop_redundant). The partner
// search and the fusion run on OpenCV's worker threads (cv::setNumThreads; the tools'
// --threads); the output does not depend on their number.
// Throws InputError for bad options, a camera_id the rig lacks, or a wrong origins count.
PointCloud7 FuseClouds(const std::vector<const PointCloud7*>& clouds,
                       const FuseCloudsOptions& options, const Rig* rig = nullptr,
                       const std::vector<Eigen::Vector3d>& origins = {},
                       FuseCloudsStats* stats = nullptr);

// The same for clouds of a moving rig (a sequence, or clouds whose poses were registered): the
// clouds are in one common (world) frame, and poses[i] is where the rig that took cloud i stood
// (common from rig). A point's sensor origin is then poses[cloud] times its origin above (its
// camera's depth sensor in `rig`, else origins[cloud], both in that rig's own frame), and the
// mixed-pixel test looks through each camera's pixel grid at each cloud's pose. Empty poses:
// the overload above. The partner search costs the same however many clouds there are (at most
// max_candidates candidates, from at most as many clouds, per point). Throws InputError as
// above, and for a wrong poses count.
PointCloud7 FuseClouds(const std::vector<const PointCloud7*>& clouds,
                       const FuseCloudsOptions& options, const Rig* rig,
                       const std::vector<Eigen::Vector3d>& origins, const std::vector<Pose>& poses,
                       FuseCloudsStats* stats = nullptr);

}  // namespace hdr3d

#pragma once
// The whole merge of N clouds of one rig as hdr3d-merge-cloud runs it: certainties for clouds
// that carry none, optionally a multi-view registration of the clouds' poses, then the chosen
// merge (the order-free fusion of fuse_clouds.h, or eq. 10-11 of merge_cloud.h). Each stage is
// the library call of its own header; this file only chooses and sequences them from options.

#include <Eigen/Core>
#include <optional>
#include <vector>

#include "hdr3d/camera/rig.h"
#include "hdr3d/cloud/fuse_clouds.h"
#include "hdr3d/cloud/merge_cloud.h"
#include "hdr3d/cloud/multiview_registration.h"
#include "hdr3d/cloud/point_cloud7.h"

namespace hdr3d {

struct MergePipelineOptions {
  enum class Method {
    kFuse,   // FuseClouds: order-free, each point moved along its own ray
    kPaper,  // MergeClouds: eq. 10-11, later clouds fused into the first in order
  };
  Method method = Method::kFuse;
  // kPaper's options, and the values every stage shares: depth_model, disparity_sigma_codes,
  // sample_spacing_rad, gate_sigmas and max_radius_m are also those of the fusion (they replace
  // `fuse`'s), and depth_model and disparity_sigma_codes weight the registration's residuals.
  MergeCloudOptions merge;
  FuseCloudsOptions fuse;  // kFuse's own options (max_move_sigmas, max_candidates, flying, ...)
  // Certainties recomputed from merge.depth_model at each point's range from its sensor: for
  // every cloud when set, else only for a cloud whose certainties are all exactly 1 (a cloud
  // from another tool: a PCD or a foreign PLY).
  bool recompute_certainty = false;
  // Register the clouds' poses together (RegisterMultiview with `multiview`) before merging.
  bool register_first = false;
  MultiviewOptions multiview;
};

struct MergePipelineResult {
  PointCloud7 merged;
  std::vector<size_t> certainty_recomputed;  // the clouds whose certainties were recomputed
  // Of those, the clouds recomputed because all their certainties were 1 (without
  // recompute_certainty): worth a note to the user.
  std::vector<size_t> certainty_was_flat;
  std::optional<MultiviewResult> registration;  // when register_first
  // The sensor origins the fusion measured from, in the common frame, after the poses and the
  // registration's corrections (a sensor moves with its cloud; without a rig and without origins
  // given, 0,0,0 for every cloud once moved). Empty with a rig and no pose to move it.
  std::vector<Eigen::Vector3d> origins;
  // Where each cloud's rig stood in the common frame (common from rig): the given poses after
  // the registration's corrections; empty when there were neither.
  std::vector<Pose> poses;
  MergeCloudStats merge_stats;                          // kPaper
  FuseCloudsStats fuse_stats;                           // kFuse
  double certainty_s = 0, register_s = 0, merge_s = 0;  // wall time of each stage
};

// Runs the stages on `clouds` (each in its rig's reference frame). `rig` (may be null) gives each
// point's sensor (its camera id must be one of the rig's) and the fusion's pixel grids;
// without it, `origins` (one per cloud, or empty: 0,0,0) are the sensors. `poses` (one per
// cloud, or empty: every cloud in one frame) places each cloud's rig in the common frame
// (world from rig, e.g. a trajectory's pose of the frame the cloud was taken at): the clouds
// are moved by them first and fused as clouds of a moving rig (FuseClouds with poses); the
// output is in the common frame. Throws InputError for options the stages reject, a wrong
// poses count, or poses with Method::kPaper (eq. 10-11 knows one rig pose only).
MergePipelineResult RunMergePipeline(std::vector<PointCloud7> clouds, const Rig* rig,
                                     std::vector<Eigen::Vector3d> origins,
                                     const MergePipelineOptions& options,
                                     std::vector<Pose> poses = {});

}  // namespace hdr3d

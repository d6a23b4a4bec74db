#pragma once
// Camera trajectories scored against the truth with the TUM RGB-D benchmark's definitions
// (Sturm et al. 2012; its evaluate_ate.py and evaluate_rpe.py):
//  - association of estimated and true poses by timestamp (associate.py: nearest first, each
//    pose once, |dt| < max_difference_s, after adding time_offset_s to the estimate's stamps);
//  - ATE, the absolute trajectory error: the estimate's positions aligned to the truth's by the
//    least-squares rigid motion (Horn's closed form, Eigen::umeyama; with `scale`, a similarity,
//    for monocular estimates), then the distance of each aligned position to the true one;
//  - RPE, the relative pose error over a fixed delta (after evaluate_rpe.py --fixed_delta, whose
//    true-pose tolerance is derived from the truth's frame interval instead): for the
//    estimate's poses i and j a delta apart (frames; or the pose nearest to i's time + delta
//    seconds, or to i's distance along the estimate's path + delta metres), each with the true
//    pose nearest in time (within max_difference_s, else the pair is skipped),
//    E = (Q_i^-1 Q_j)^-1 (P_i^-1 P_j) with Q the truth and P the estimate; its translation's
//    length and its rotation's angle. As in evaluate_rpe.py, the last poses pair with the last
//    pose (a delta beyond the end is the end).
// Poses are world_from_camera (a TUM trajectory's lines). No file I/O.

#include <string>
#include <vector>

#include "hdr3d/camera/pose.h"

namespace hdr3d {

struct StampedPose {
  double time_s = 0;
  Pose world_from_camera;
};

enum class RpeUnit { kSeconds, kFrames, kMetres };

struct TrajectoryScoreOptions {
  double max_difference_s = 0.02;
  double time_offset_s = 0;
  bool scale = false;  // align with a similarity (monocular), not a rigid motion
  double rpe_delta = 1;
  RpeUnit rpe_unit = RpeUnit::kSeconds;
};

struct TrajectoryScore {
  size_t estimate_poses = 0, truth_poses = 0, matched = 0;
  Pose truth_from_estimate;  // the alignment (rotation and translation)
  double alignment_scale = 1;
  // ATE over the matched poses, metres.
  double ate_rmse_m = 0, ate_mean_m = 0, ate_median_m = 0, ate_std_m = 0, ate_max_m = 0;
  // RPE over the pairs a delta apart (with --scale, the estimate's motion scaled).
  size_t rpe_pairs = 0;
  double rpe_translation_rmse_m = 0, rpe_translation_mean_m = 0;
  double rpe_rotation_rmse_deg = 0, rpe_rotation_mean_deg = 0;
  double rpe_mean_true_motion_m = 0;  // the truth's mean translation over a pair
  double rpe_rotation_deg_per_m = 0;  // rpe_rotation_rmse_deg / rpe_mean_true_motion_m
  double truth_length_m = 0;          // the matched truth's path length
};

// Throws InputError ("estimate" / "truth" / "options" as the source) when fewer than 3 poses
// match (2 for ATE without alignment is not offered) or no pair is a delta apart.
TrajectoryScore ScoreTrajectory(const std::vector<StampedPose>& estimate,
                                const std::vector<StampedPose>& truth,
                                const TrajectoryScoreOptions& options);

}  // namespace hdr3d

#include "hdr3d/cloud/merge_pipeline.h"

#include <chrono>

#include "hdr3d/cloud/icp.h"
#include "hdr3d/core/error.h"

namespace hdr3d {
namespace {

double SecondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

std::vector<const PointCloud7*> Pointers(const std::vector<PointCloud7>& clouds) {
  std::vector<const PointCloud7*> pointers;
  for (const PointCloud7& c : clouds) pointers.push_back(&c);
  return pointers;
}

}  // namespace

MergePipelineResult RunMergePipeline(std::vector<PointCloud7> clouds, const Rig* rig,
                                     std::vector<Eigen::Vector3d> origins,
                                     const MergePipelineOptions& options, std::vector<Pose> poses) {
  MergePipelineResult result;
  const MergeCloudOptions& o = options.merge;
  if (!poses.empty() && poses.size() != clouds.size()) {
    throw InputError("merge", "poses",
                     "give one pose per cloud (" + std::to_string(clouds.size()) + ") or none");
  }
  if (!poses.empty() && options.method == MergePipelineOptions::Method::kPaper) {
    throw InputError("merge", "poses", "poses of a moving rig go with the fusion, not eq. 10-11");
  }
  auto start = std::chrono::steady_clock::now();
  for (size_t i = 0; i < clouds.size(); ++i) {
    bool flat = !clouds[i].points.empty();
    for (const Point7& p : clouds[i].points) flat = flat && p.certainty == 1.0f;
    if (!options.recompute_certainty && !flat) continue;
    for (Point7& p : clouds[i].points) {
      const Eigen::Vector3d x(p.x, p.y, p.z);
      const Eigen::Vector3d at = rig && p.camera_id < rig->cameras.size()
                                     ? rig->cameras[p.camera_id].ref_from_depth.translation
                                     : (origins.empty() ? Eigen::Vector3d::Zero() : origins[i]);
      p.certainty = o.depth_model.Certainty(static_cast<float>((x - at).norm()));
    }
    result.certainty_recomputed.push_back(i);
    if (!options.recompute_certainty) result.certainty_was_flat.push_back(i);
  }
  result.certainty_s = SecondsSince(start);
  for (size_t i = 0; i < poses.size(); ++i) TransformCloud(poses[i], &clouds[i]);

  if (options.register_first) {
    start = std::chrono::steady_clock::now();
    MultiviewOptions multiview = options.multiview;
    multiview.icp.depth_model = &o.depth_model;  // residuals weighted by the uncertainties
    multiview.icp.disparity_sigma_codes = o.disparity_sigma_codes;
    result.registration = RegisterMultiview(Pointers(clouds), multiview);
    if (poses.empty()) poses.assign(clouds.size(), Pose::Identity());
    for (size_t i = 0; i < clouds.size(); ++i) {
      const Pose& correction = result.registration->corrections[i];
      TransformCloud(correction, &clouds[i]);
      poses[i] = correction * poses[i];  // the sensors move with their clouds
    }
    result.register_s = SecondsSince(start);
  }
  if (!rig && origins.empty() && !poses.empty()) {
    origins.assign(clouds.size(), Eigen::Vector3d::Zero());
  }

  start = std::chrono::steady_clock::now();
  if (options.method == MergePipelineOptions::Method::kFuse) {
    FuseCloudsOptions f = options.fuse;
    f.depth_model = o.depth_model;
    f.disparity_sigma_codes = o.disparity_sigma_codes;
    f.sample_spacing_rad = o.sample_spacing_rad;
    f.gate_sigmas = o.gate_sigmas;
    f.max_radius_m = o.max_radius_m;
    result.merged = FuseClouds(Pointers(clouds), f, rig, origins, poses, &result.fuse_stats);
  } else {
    result.merged = MergeClouds(clouds, o, &result.merge_stats, rig);
  }
  result.merge_s = SecondsSince(start);
  if (!rig) {
    for (size_t i = 0; i < poses.size(); ++i) origins[i] = poses[i] * origins[i];
  } else {
    for (size_t i = 0; i < poses.size(); ++i) {
      origins.push_back(poses[i] * rig->cameras.front().ref_from_depth.translation);
    }
  }
  result.origins = std::move(origins);
  result.poses = std::move(poses);
  return result;
}

}  // namespace hdr3d

#pragma once
// The paper's cloud equations written plainly: per point, per pixel and per channel, in the order
// the documentation states them, with no blocks, vectors or caches. They are the readable
// definition of what the fast paths compute (backproject.h, merge_cloud.h), and the tests hold
// the fast paths to them: each fast function's header says how closely it matches. Slow (the
// merge's candidate search is brute force): for reading and testing, not for data.

#include <cstdint>
#include <functional>
#include <vector>

#include "hdr3d/camera/camera_model.h"
#include "hdr3d/camera/pose.h"
#include "hdr3d/camera/rig.h"
#include "hdr3d/cloud/backproject.h"
#include "hdr3d/cloud/merge_cloud.h"
#include "hdr3d/cloud/point_cloud7.h"
#include "hdr3d/depth/depth_map.h"
#include "hdr3d/photometric/radiance_image.h"

namespace hdr3d {
namespace reference {

// Eq. 4: pixel (u, v) with depth Z in (z_min, z_max) becomes ref_from_depth * (Z * ray(u, v)),
// ray = (x, y, 1) from CameraModel::Unproject (full model, in double); row-major order, pixels
// where undistortion fails skipped. Certainty and camera id as hdr3d::BackProject.
PointCloud7 BackProject(const DepthMap& depth, const CameraModel& depth_model,
                        const Pose& ref_from_depth, uint16_t camera_id,
                        const BackProjectOptions& options = {});

// Eq. 5 / eq. 9 for one colour source, as hdr3d::RegisterColour documents it: a depth buffer of
// the cloud's (and options.extra_occluders') points splatted into (splat_px + 1)^2 squares, the
// occlusion test, and the certainty-weighted bilinear sample fused into each visible point's
// light.
ColourStats RegisterColour(const RadianceImage& radiance, double exposure_k,
                           const CameraModel& colour, const Pose& colour_from_ref,
                           const ColourOptions& options, PointCloud7* cloud);

// The candidates (indices into the base cloud) that a point of the next cloud is scored against.
using Candidates = std::function<std::vector<int>(const Point7&)>;
// k-d association: the max_candidates base points nearest to b within
// min(max_radius_m, 3 gate_sigmas e_b + 2 sample_spacing_rad |X_b|) (e_a is about e_b for the
// same surface point: search a little wider, gate exactly), by brute force.
Candidates NearestCandidates(const PointCloud7& base, const MergeCloudOptions& options);
// Projective association: per camera id of the base, a grid of the nearest base point per depth
// pixel of that camera's depth sensor; b's candidates are the base points in the
// (2 projective_window_px + 1)^2 pixels around its projection into every grid.
Candidates ProjectiveCandidates(const PointCloud7& base, const MergeCloudOptions& options,
                                const Rig& rig);
// Eq. 10-11 and the fusion of hdr3d::MergeClouds for two clouds: per point b of `next`, the
// candidate within the gate with the lowest score I (in double; ties to the lower index), then
// b fused into it as a running certainty-weighted mean (in float); unmatched b appended.
PointCloud7 MergeTwo(const PointCloud7& base, const PointCloud7& next,
                     const MergeCloudOptions& options, const Candidates& candidates);

}  // namespace reference
}  // namespace hdr3d

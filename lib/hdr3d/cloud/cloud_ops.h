#pragma once
// Plain operations on 7-D clouds that keep every hdr3d field: a rigid transform, an axis-aligned
// crop and a certainty-weighted voxel downsample (hdr3d-convert-cloud).

#include <Eigen/Core>

#include "hdr3d/camera/pose.h"
#include "hdr3d/cloud/point_cloud7.h"

namespace hdr3d {

// Moves every point by target_from_source (positions only; light, certainties, exposure and
// camera ids are properties of the point, not of the frame).
void TransformCloud(const Pose& target_from_source, PointCloud7* cloud);

// Keeps the points with min <= (x, y, z) <= max (metres, each axis), in their order.
void CropCloud(const Eigen::Vector3d& min_m, const Eigen::Vector3d& max_m, PointCloud7* cloud);

// One point per occupied voxel of side `side_m` (the grid's origin at 0, 0, 0): its position the
// mean of the voxel's points weighted by their position certainty (plain mean when all are 0),
// its certainty their sum (independent measurements of one surface element); its light and
// exposure the mean weighted by light certainty (light certainty summed; the brightest bound
// kept when none is certain); its camera the most certain point's. Output in the order of each
// voxel's first point, so the result does not depend on anything but the input.
PointCloud7 VoxelDownsample(const PointCloud7& cloud, double side_m);

}  // namespace hdr3d

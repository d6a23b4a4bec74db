#pragma once
// Surface normals of a point cloud, for viewers that shade points (MeshLab, CloudCompare, Open3D):
// written as the PLY's optional nx ny nz (docs/formats.md). No hdr3d computation reads them.

#include <Eigen/Core>
#include <vector>

#include "hdr3d/cloud/point_cloud7.h"

namespace hdr3d {

struct Normal {
  float x = 0, y = 0, z = 0;  // unit length, or all 0 where unknown
};

struct NormalOptions {
  // Neighbours (the point itself included) whose covariance gives the plane.
  int neighbours = 16;
  // Neighbours farther than this from the point are left out (metres); 0 = no limit.
  double max_radius_m = 0;
  // Each point's normal is turned to face its viewpoint: viewpoints[camera_id] in the cloud's
  // frame (the rig: each camera's depth-sensor origin); camera ids beyond the list face the
  // origin (camera 0's depth sensor).
  std::vector<Eigen::Vector3d> viewpoints;
};

// The normal of the least-squares plane through each point's k nearest neighbours (the
// eigenvector of their covariance with the smallest eigenvalue, as PCL's NormalEstimation and
// Open3D's estimate_normals), turned towards the point's viewpoint. {0, 0, 0} where fewer than 3
// neighbours are within the radius or they are collinear. Deterministic; parallel over points.
std::vector<Normal> EstimateNormals(const PointCloud7& cloud, const NormalOptions& options = {});

}  // namespace hdr3d

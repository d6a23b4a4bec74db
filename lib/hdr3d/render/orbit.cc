#include "hdr3d/render/orbit.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <string>

#include "hdr3d/core/error.h"

namespace hdr3d {

Eigen::Vector3d OrbitPivot(const PointCloud7& cloud, const VirtualCamera& start) {
  const Pose camera_from_ref = start.ref_from_camera.Inverse();
  std::vector<double> depths;
  depths.reserve(cloud.size());
  for (const Point7& p : cloud.points) {
    if (!(p.certainty > 0)) continue;
    const Eigen::Vector3d x = camera_from_ref * Eigen::Vector3d(p.x, p.y, p.z);
    if (x.allFinite() && x.z() > 0) depths.push_back(x.z());
  }
  double depth = 1.0;
  if (!depths.empty()) {
    const auto middle = depths.begin() + static_cast<std::ptrdiff_t>(depths.size() / 2);
    std::nth_element(depths.begin(), middle, depths.end());
    depth = *middle;
  }
  return start.ref_from_camera * Eigen::Vector3d(0, 0, depth);
}

std::vector<VirtualCamera> OrbitViews(const VirtualCamera& start, const Eigen::Vector3d& pivot,
                                      int views) {
  if (views < 1 || views > 3600) throw InputError("orbit", "views must be in 1..3600");
  const Eigen::Matrix3d& r = start.ref_from_camera.rotation;
  const Eigen::Vector3d centre = start.ref_from_camera.translation;
  // A turn by +theta about the image's downward y axis moves the camera to its right.
  const Eigen::Vector3d axis = r.col(1).normalized();
  std::vector<VirtualCamera> out;
  out.reserve(static_cast<size_t>(views));
  for (int i = 0; i < views; ++i) {
    const double theta = 2 * M_PI * i / views;
    const Eigen::Matrix3d q = Eigen::AngleAxisd(-theta, axis).toRotationMatrix();
    VirtualCamera v = start;
    v.ref_from_camera.rotation = q * r;
    v.ref_from_camera.translation = pivot + q * (centre - pivot);
    v.name = start.name + "-orbit" + std::to_string(i);
    out.push_back(std::move(v));
  }
  return out;
}

}  // namespace hdr3d

#include "hdr3d/cloud/backproject.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstring>
#include <limits>
#include <opencv2/core.hpp>

#include "hdr3d/cloud/eq4_kernel.h"
#include "hdr3d/core/error.h"

namespace hdr3d {

PixelRays::PixelRays(const CameraModel& model) : width_(model.width()), height_(model.height()) {
  const size_t n = size_t(width_) * height_;
  x_.assign(n, std::numeric_limits<float>::quiet_NaN());
  y_.assign(n, std::numeric_limits<float>::quiet_NaN());
  for (int v = 0; v < height_; ++v) {
    for (int u = 0; u < width_; ++u) {
      Eigen::Vector3d ray;
      if (!model.Unproject(Eigen::Vector2d(u, v), &ray)) continue;
      x_[size_t(v) * width_ + u] = static_cast<float>(ray.x());
      y_[size_t(v) * width_ + u] = static_cast<float>(ray.y());
    }
  }
}

PointCloud7 BackProject(const DepthMap& depth, const PixelRays& rays, const Pose& ref_from_depth,
                        uint16_t camera_id, const BackProjectOptions& options,
                        std::vector<uint32_t>* pixel_of_point) {
  PointCloud7 cloud;
  BackProject(depth, rays, ref_from_depth, camera_id, options, &cloud, pixel_of_point);
  return cloud;
}

using namespace eq4_kernel;  // NOLINT: this file drives it

void BackProject(const DepthMap& depth, const PixelRays& rays, const Pose& ref_from_depth,
                 uint16_t camera_id, const BackProjectOptions& options, PointCloud7* out,
                 std::vector<uint32_t>* pixel_of_point) {
  const Eq4 eq4(depth, rays, ref_from_depth, options);
  const size_t count = eq4.Count();
  out->points.resize(count);
  Point7* next = out->points.data();
  if (pixel_of_point) pixel_of_point->resize(count);
  uint32_t* next_pixel = pixel_of_point ? pixel_of_point->data() : nullptr;
  eq4.Emit([&](float x, float y, float z, float certainty, size_t i) {
    WritePoint(x, y, z, certainty, camera_id, kNoLight, next++);
    if (next_pixel) *next_pixel++ = static_cast<uint32_t>(i);
  });
}

}  // namespace hdr3d

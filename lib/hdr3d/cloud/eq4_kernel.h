#pragma once
// Eq. 4 over a depth map and the point-writing helpers that hdr3d::BackProject (backproject.cc)
// and hdr3d::BackProjectColoured (register_colour.cc) share, so that both perform the same
// arithmetic. Internal to cloud/; the plain form is reference::BackProject (cloud/reference.h).

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstring>
#include <string>

#include "hdr3d/camera/pose.h"
#include "hdr3d/cloud/backproject.h"
#include "hdr3d/cloud/point_cloud7.h"
#include "hdr3d/core/error.h"
#include "hdr3d/depth/depth_map.h"

namespace hdr3d {
namespace eq4_kernel {

inline void CheckSizes(const DepthMap& depth, const PixelRays& rays) {
  if (depth.width() != rays.width() || depth.height() != rays.height()) {
    throw InputError("depth map", "size",
                     "is " + std::to_string(depth.width()) + "x" + std::to_string(depth.height()) +
                         " but the depth sensor's model is " + std::to_string(rays.width()) + "x" +
                         std::to_string(rays.height()));
  }
}

// Eq. 4 over the map, in row-major order, in two passes: Count() the points (so that the caller
// sizes its output once: push_back's capacity check costs ~30% here, and sizing for every pixel
// would write the points that are not there), then Emit() calls emit(x, y, z, certainty, pixel)
// for each. BackProject writes points, BackProjectColoured arrays: the same arithmetic for both.
class Eq4 {
 public:
  Eq4(const DepthMap& depth, const PixelRays& rays, const Pose& ref_from_depth,
      const BackProjectOptions& options)
      : depth_(depth),
        rx_(rays.x().data()),
        ry_(rays.y().data()),
        z_min_(static_cast<float>(options.z_min_m)),
        z_max_(static_cast<float>(std::min(options.z_max_m, 1e30))),
        r_(ref_from_depth.rotation.cast<float>()),
        t_(ref_from_depth.translation.cast<float>()),
        identity_(ref_from_depth.rotation.isIdentity(0) && ref_from_depth.translation.isZero(0)) {
    CheckSizes(depth, rays);
  }

  size_t Count() const {
    const int w = depth_.width();
    size_t count = 0;
    for (int v = 0; v < depth_.height(); ++v) {
      const float* z_row = depth_.depth_m.ptr<float>(v);
      const float* rx_row = rx_ + size_t(v) * w;
      for (int u = 0; u < w; ++u) {
        const float z = z_row[u];
        count += (z > z_min_) & (z < z_max_) & std::isfinite(rx_row[u] * z);
      }
    }
    return count;
  }

  template <class F>
  void Emit(F&& emit) const {
    // Locals, not members: the caller's float stores could alias the members, which the
    // compiler would then reload for every pixel.
    const int w = depth_.width(), h = depth_.height();
    const float z_min = z_min_, z_max = z_max_;
    const float* const rx = rx_;
    const float* const ry = ry_;
    const float r00 = r_(0, 0), r01 = r_(0, 1), r02 = r_(0, 2), r10 = r_(1, 0), r11 = r_(1, 1),
                r12 = r_(1, 2), r20 = r_(2, 0), r21 = r_(2, 1), r22 = r_(2, 2);
    const float tx = t_.x(), ty = t_.y(), tz = t_.z();
    const bool identity = identity_;
    for (int v = 0; v < h; ++v) {
      const float* z_row = depth_.depth_m.ptr<float>(v);
      const float* c_row = depth_.certainty.ptr<float>(v);
      for (int u = 0; u < w; ++u) {
        const float z = z_row[u];
        if (!(z > z_min && z < z_max)) continue;
        const size_t i = size_t(v) * w + u;
        const float x = rx[i] * z, y = ry[i] * z;
        if (!std::isfinite(x)) continue;  // undistortion failed at this pixel
        if (identity) {
          emit(x, y, z, c_row[u], i);
        } else {
          emit(r00 * x + r01 * y + r02 * z + tx, r10 * x + r11 * y + r12 * z + ty,
               r20 * x + r21 * y + r22 * z + tz, c_row[u], i);
        }
      }
    }
  }

 private:
  const DepthMap& depth_;
  const float *rx_, *ry_;
  float z_min_, z_max_;
  Eigen::Matrix3f r_;
  Eigen::Vector3f t_;
  bool identity_;
};

// Four floats in one SSE register (GCC / Clang vector extension: one vector operation on x86,
// lowered to scalar operations on targets without 16-byte vectors).
typedef float Vec4 __attribute__((vector_size(16)));

// A point's light as pass 2 of RegisterColour fuses it: [light_r, light_g, light_b, exposure_k]
// (the layout of those four fields in Point7) and the light certainty.
struct Light {
  Vec4 rgbk;
  float certainty;
};
static_assert(offsetof(Point7, light_g) == offsetof(Point7, light_r) + 4 &&
                  offsetof(Point7, light_b) == offsetof(Point7, light_r) + 8 &&
                  offsetof(Point7, exposure_k) == offsetof(Point7, light_r) + 12,
              "Light::rgbk mirrors four consecutive fields of Point7");

inline Light LightOf(const Point7& p) {
  Light l;
  std::memcpy(&l.rgbk, reinterpret_cast<const char*>(&p) + offsetof(Point7, light_r),
              sizeof l.rgbk);
  l.certainty = p.light_certainty;
  return l;
}
inline void SetLight(const Light& l, Point7* p) {
  std::memcpy(reinterpret_cast<char*>(p) + offsetof(Point7, light_r), &l.rgbk, sizeof l.rgbk);
  p->light_certainty = l.certainty;
}

// A default-constructed point, and its light (none).
inline const Point7 kFreshPoint;
inline const Light kNoLight = LightOf(kFreshPoint);

// Writes a back-projected point, every field once (field by field: a copy of a Point7 assembled
// on the stack costs a store-forwarding stall): position, certainty, camera id, `light`, and a
// default point's display colour.
inline void WritePoint(float x, float y, float z, float certainty, uint16_t camera_id,
                       const Light& light, Point7* q) {
  q->x = x, q->y = y, q->z = z;
  SetLight(light, q);
  q->certainty = certainty;
  q->camera_id = camera_id;
  q->red = kFreshPoint.red, q->green = kFreshPoint.green, q->blue = kFreshPoint.blue;
}

}  // namespace eq4_kernel
}  // namespace hdr3d

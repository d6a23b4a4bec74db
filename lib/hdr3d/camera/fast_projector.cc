#include "hdr3d/camera/fast_projector.h"

#include "hdr3d/core/target_clones.h"

namespace hdr3d {
namespace {

struct Constants {
  float r00, r01, r02, r10, r11, r12, r20, r21, r22, tx, ty, tz;
  float fx, fy, skew, cx, cy, k1, k2, k3, p1, p2;
};

// FastProjector::Project's arithmetic, operation for operation, with no branch in the loop.
template <bool kDistorted>
inline void ProjectLoop(const Constants& c, const float* __restrict x, const float* __restrict y,
                        const float* __restrict z, int n, float* __restrict u, float* __restrict v,
                        float* __restrict depth) {
  for (int i = 0; i < n; ++i) {
    const float xc = c.r00 * x[i] + c.r01 * y[i] + c.r02 * z[i] + c.tx;
    const float yc = c.r10 * x[i] + c.r11 * y[i] + c.r12 * z[i] + c.ty;
    const float zc = c.r20 * x[i] + c.r21 * y[i] + c.r22 * z[i] + c.tz;
    const float inv_z = 1 / zc;
    float xn = xc * inv_z, yn = yc * inv_z;
    if (kDistorted) {
      float xd, yd;
      BrownDistortGrouped(xn, yn, c.k1, c.k2, c.p1, c.p2, c.k3, &xd, &yd);
      xn = xd, yn = yd;
    }
    u[i] = c.fx * xn + c.skew * yn + c.cx;
    v[i] = c.fy * yn + c.cy;
    depth[i] = zc;
  }
}

HDR3D_CLONES void ProjectManyImpl(const Constants& c, bool distorted, const float* x,
                                  const float* y, const float* z, int n, float* u, float* v,
                                  float* depth) {
  if (distorted) {
    ProjectLoop<true>(c, x, y, z, n, u, v, depth);
  } else {
    ProjectLoop<false>(c, x, y, z, n, u, v, depth);
  }
}

}  // namespace

void FastProjector::ProjectMany(const float* x, const float* y, const float* z, int n, float* u,
                                float* v, float* depth) const {
  const Constants c{r_(0, 0), r_(0, 1), r_(0, 2), r_(1, 0), r_(1, 1), r_(1, 2), r_(2, 0), r_(2, 1),
                    r_(2, 2), t_.x(),   t_.y(),   t_.z(),   fx_,      fy_,      skew_,    cx_,
                    cy_,      k1_,      k2_,      k3_,      p1_,      p2_};
  ProjectManyImpl(c, distorted_, x, y, z, n, u, v, depth);
}

}  // namespace hdr3d

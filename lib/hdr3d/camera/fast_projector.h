#pragma once
// Eq. 1-3 in float for inner loops over hundreds of thousands of points: rig frame -> one
// sensor's pixel, with the full model (fx, fy, skew, k1 k2 p1 p2 k3). Agrees with
// CameraModel::Project to ~1e-4 px at VGA; use CameraModel where doubles matter.

#include <Eigen/Core>

#include "hdr3d/camera/camera_model.h"
#include "hdr3d/camera/distortion.h"
#include "hdr3d/camera/pose.h"

namespace hdr3d {

class FastProjector {
 public:
  FastProjector(const CameraModel& model, const Pose& sensor_from_ref)
      : r_(sensor_from_ref.rotation.cast<float>()),
        t_(sensor_from_ref.translation.cast<float>()),
        fx_(float(model.intrinsics().fx)),
        fy_(float(model.intrinsics().fy)),
        skew_(float(model.intrinsics().skew)),
        cx_(float(model.intrinsics().cx)),
        cy_(float(model.intrinsics().cy)),
        k1_(float(model.distortion().k1)),
        k2_(float(model.distortion().k2)),
        k3_(float(model.distortion().k3)),
        p1_(float(model.distortion().p1)),
        p2_(float(model.distortion().p2)),
        distorted_(!model.distortion().IsZero()) {}

  // Pixel (u, v) and depth z along the sensor's axis of the rig-frame point (x, y, z). Returns
  // false for points with z <= 0 (u, v are then unspecified).
  bool Project(float x, float y, float z, float* u, float* v, float* depth) const {
    const float xc = r_(0, 0) * x + r_(0, 1) * y + r_(0, 2) * z + t_.x();
    const float yc = r_(1, 0) * x + r_(1, 1) * y + r_(1, 2) * z + t_.y();
    const float zc = r_(2, 0) * x + r_(2, 1) * y + r_(2, 2) * z + t_.z();
    *depth = zc;
    if (!(zc > 0)) return false;
    const float inv_z = 1 / zc;
    float xn = xc * inv_z, yn = yc * inv_z;
    if (distorted_) {
      float xd, yd;
      BrownDistortGrouped(xn, yn, k1_, k2_, p1_, p2_, k3_, &xd, &yd);
      xn = xd, yn = yd;
    }
    *u = fx_ * xn + skew_ * yn + cx_;
    *v = fy_ * yn + cy_;
    return true;
  }

  // Project for n points at once (structure of arrays), vectorised: the same operations as
  // Project, so the same results, for every point with depth[i] > 0 (u, v are unspecified for
  // the others).
  void ProjectMany(const float* x, const float* y, const float* z, int n, float* u, float* v,
                   float* depth) const;

 private:
  Eigen::Matrix3f r_;
  Eigen::Vector3f t_;
  float fx_, fy_, skew_, cx_, cy_, k1_, k2_, k3_, p1_, p2_;
  bool distorted_;
};

}  // namespace hdr3d

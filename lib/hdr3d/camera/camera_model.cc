#include "hdr3d/camera/camera_model.h"

#include <Eigen/LU>
#include <cmath>

#include "hdr3d/camera/distortion.h"
#include "hdr3d/core/error.h"

namespace hdr3d {

Eigen::Vector2d CameraModel::Distort(const Eigen::Vector2d& ideal) const {
  const Distortion& d = distortion_;
  Eigen::Vector2d out;
  BrownDistort(ideal.x(), ideal.y(), d.k1, d.k2, d.p1, d.p2, d.k3, &out.x(), &out.y());
  return out;
}

Eigen::Vector2d CameraModel::Distort(const Eigen::Vector2d& ideal,
                                     Eigen::Matrix2d* jacobian) const {
  const Distortion& d = distortion_;
  const double x = ideal.x(), y = ideal.y();
  Eigen::Vector2d out;
  double r2 = 0, radial = 0;
  BrownDistort(x, y, d.k1, d.k2, d.p1, d.p2, d.k3, &out.x(), &out.y(), &r2, &radial);
  // d(radial)/d(r2).
  const double dradial = d.k1 + r2 * (2 * d.k2 + 3 * d.k3 * r2);
  (*jacobian)(0, 0) = radial + 2 * x * x * dradial + 2 * d.p1 * y + 6 * d.p2 * x;
  (*jacobian)(0, 1) = 2 * x * y * dradial + 2 * d.p1 * x + 2 * d.p2 * y;
  (*jacobian)(1, 0) = (*jacobian)(0, 1);
  (*jacobian)(1, 1) = radial + 2 * y * y * dradial + 6 * d.p1 * y + 2 * d.p2 * x;
  return out;
}

bool CameraModel::Undistort(const Eigen::Vector2d& distorted, Eigen::Vector2d* ideal) const {
  if (distortion_.IsZero()) {
    *ideal = distorted;
    return true;
  }
  // Newton's method from the distorted point: converges quadratically inside the region where
  // the model is invertible, which covers any image the model was calibrated on.
  Eigen::Vector2d x = distorted;
  for (int iteration = 0; iteration < 30; ++iteration) {
    Eigen::Matrix2d jacobian;
    const Eigen::Vector2d residual = Distort(x, &jacobian) - distorted;
    const double det = jacobian.determinant();
    if (!std::isfinite(det) || std::abs(det) < 1e-12) return false;
    const Eigen::Vector2d step = jacobian.inverse() * residual;
    x -= step;
    if (!x.allFinite()) return false;
    if (step.squaredNorm() < 1e-30 || residual.squaredNorm() < 1e-32) {
      *ideal = x;
      return true;
    }
  }
  // Accept a result that is converged to well below a micro-pixel even if the step test failed.
  if ((Distort(x) - distorted).norm() < 1e-12) {
    *ideal = x;
    return true;
  }
  return false;
}

bool CameraModel::Project(const Eigen::Vector3d& point_m, Eigen::Vector2d* pixel) const {
  if (!(point_m.z() > 0)) return false;
  *pixel = NormalisedToPixel(Distort(point_m.head<2>() / point_m.z()));
  return true;
}

bool CameraModel::Unproject(const Eigen::Vector2d& pixel, Eigen::Vector3d* ray) const {
  Eigen::Vector2d ideal;
  if (!Undistort(PixelToNormalised(pixel), &ideal)) return false;
  *ray = Eigen::Vector3d(ideal.x(), ideal.y(), 1.0);
  return true;
}

void CameraModel::Validate(const std::string& source) const {
  const Intrinsics& k = intrinsics_;
  auto finite = [&](double v, const char* field) {
    if (!std::isfinite(v)) throw InputError(source, field, "must be a finite number");
  };
  finite(k.fx, "fx");
  finite(k.fy, "fy");
  finite(k.skew, "skew");
  finite(k.cx, "cx");
  finite(k.cy, "cy");
  if (!(k.fx > 0)) throw InputError(source, "fx", "focal length must be > 0 pixels");
  if (!(k.fy > 0)) throw InputError(source, "fy", "focal length must be > 0 pixels");
  if (k.width <= 0 || k.height <= 0 || k.width > 65536 || k.height > 65536) {
    throw InputError(source, "width/height", "image size must be 1..65536 pixels");
  }
  // A principal point more than an image away from the image is a unit or field mix-up.
  if (std::abs(k.cx - k.width / 2.0) > 1.5 * k.width ||
      std::abs(k.cy - k.height / 2.0) > 1.5 * k.height) {
    throw InputError(source, "cx/cy", "principal point lies far outside the image");
  }
  const auto coeffs = distortion_.AsArray();
  const char* names[] = {"k1", "k2", "p1", "p2", "k3"};
  for (int i = 0; i < 5; ++i) finite(coeffs[i], names[i]);
}

}  // namespace hdr3d

#pragma once
// Pinhole camera with Brown distortion, in OpenCV's convention (paper eq. 1-3).

#include <Eigen/Core>
#include <array>
#include <string>

namespace hdr3d {

// Paper eq. 2: A = [[fx, skew, cx], [0, fy, cy], [0, 0, 1]], all in pixels. Pixel (0, 0) is the
// centre of the top-left pixel (OpenCV's convention). `width` x `height` is the image size.
struct Intrinsics {
  double fx = 0, fy = 0, skew = 0, cx = 0, cy = 0;
  int width = 0, height = 0;

  Eigen::Matrix3d Matrix() const {
    Eigen::Matrix3d k;
    k << fx, skew, cx, 0, fy, cy, 0, 0, 1;
    return k;
  }
};

// Paper eq. 3 in OpenCV's convention: maps ideal normalised coordinates (x, y) = (X/Z, Y/Z) to
// distorted ones. Coefficient order k1 k2 p1 p2 k3, as cv::calibrateCamera returns them.
struct Distortion {
  double k1 = 0, k2 = 0, p1 = 0, p2 = 0, k3 = 0;

  std::array<double, 5> AsArray() const { return {k1, k2, p1, p2, k3}; }
  bool IsZero() const { return k1 == 0 && k2 == 0 && p1 == 0 && p2 == 0 && k3 == 0; }
};

// One sensor's geometric model. Points are in the sensor's own frame: X right, Y down, Z forward
// along the optical axis, metres.
class CameraModel {
 public:
  CameraModel() = default;
  CameraModel(const Intrinsics& intrinsics, const Distortion& distortion)
      : intrinsics_(intrinsics), distortion_(distortion) {}

  const Intrinsics& intrinsics() const { return intrinsics_; }
  const Distortion& distortion() const { return distortion_; }
  int width() const { return intrinsics_.width; }
  int height() const { return intrinsics_.height; }

  // Ideal normalised -> distorted normalised coordinates (OpenCV's model).
  Eigen::Vector2d Distort(const Eigen::Vector2d& ideal) const;
  // Distort() and its 2x2 Jacobian with respect to `ideal`.
  Eigen::Vector2d Distort(const Eigen::Vector2d& ideal, Eigen::Matrix2d* jacobian) const;
  // Inverse of Distort() by Newton's method. Returns false when it does not converge (far outside
  // the region where the polynomial model is invertible); `ideal` is then unspecified.
  bool Undistort(const Eigen::Vector2d& distorted, Eigen::Vector2d* ideal) const;

  // Distorted normalised coordinates <-> pixels through the intrinsic matrix.
  Eigen::Vector2d NormalisedToPixel(const Eigen::Vector2d& distorted) const {
    return {intrinsics_.fx * distorted.x() + intrinsics_.skew * distorted.y() + intrinsics_.cx,
            intrinsics_.fy * distorted.y() + intrinsics_.cy};
  }
  Eigen::Vector2d PixelToNormalised(const Eigen::Vector2d& pixel) const {
    const double y = (pixel.y() - intrinsics_.cy) / intrinsics_.fy;
    return {(pixel.x() - intrinsics_.cx - intrinsics_.skew * y) / intrinsics_.fx, y};
  }

  // Paper eq. 1: a point in the sensor frame -> pixel. Returns false for points with Z <= 0.
  bool Project(const Eigen::Vector3d& point_m, Eigen::Vector2d* pixel) const;
  // A pixel -> the ray (x, y, 1) through it, so that the point at depth Z is Z * ray (eq. 4 with
  // the full model). Returns false where Undistort() does not converge.
  bool Unproject(const Eigen::Vector2d& pixel, Eigen::Vector3d* ray) const;

  bool InImage(const Eigen::Vector2d& pixel) const {
    return pixel.x() >= -0.5 && pixel.y() >= -0.5 && pixel.x() < intrinsics_.width - 0.5 &&
           pixel.y() < intrinsics_.height - 0.5;
  }

  // Throws InputError naming `source` and the field when the model is unusable: non-finite
  // values, non-positive focal lengths or image size, principal point far outside the image.
  void Validate(const std::string& source) const;

 private:
  Intrinsics intrinsics_;
  Distortion distortion_;
};

}  // namespace hdr3d

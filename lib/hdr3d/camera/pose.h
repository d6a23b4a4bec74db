#pragma once
// A rigid transform between two named frames.

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace hdr3d {

// Maps a point from a source frame to a target frame: p_target = rotation * p_source + translation
// (translation in metres). Name variables target_from_source (e.g. `colour_from_depth`), so
// compositions read right to left: ref_from_colour = ref_from_depth * depth_from_colour.
struct Pose {
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();

  static Pose Identity() { return Pose{}; }
  static Pose FromMatrix(const Eigen::Matrix4d& target_from_source) {
    Pose p;
    p.rotation = target_from_source.topLeftCorner<3, 3>();
    p.translation = target_from_source.topRightCorner<3, 1>();
    return p;
  }

  Eigen::Matrix4d Matrix() const {
    Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
    m.topLeftCorner<3, 3>() = rotation;
    m.topRightCorner<3, 1>() = translation;
    return m;
  }

  // source_from_target.
  Pose Inverse() const {
    Pose p;
    p.rotation = rotation.transpose();
    p.translation = -(p.rotation * translation);
    return p;
  }

  // (a_from_b * b_from_c) = a_from_c.
  Pose operator*(const Pose& b_from_c) const {
    Pose p;
    p.rotation = rotation * b_from_c.rotation;
    p.translation = rotation * b_from_c.translation + translation;
    return p;
  }

  Eigen::Vector3d operator*(const Eigen::Vector3d& p_source) const {
    return rotation * p_source + translation;
  }

  // True when `rotation` is orthonormal with determinant +1 to within `tolerance`.
  bool HasValidRotation(double tolerance = 1e-6) const {
    const Eigen::Matrix3d should_be_identity = rotation.transpose() * rotation;
    return rotation.allFinite() && translation.allFinite() &&
           (should_be_identity - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() < tolerance &&
           std::abs(rotation.determinant() - 1.0) < tolerance;
  }
};

// R = Rz(rz) Ry(ry) Rx(rx) from [rx, ry, rz] in degrees (the scene files' rotation_deg rule:
// rotate about the fixed x axis, then y, then z).
inline Eigen::Matrix3d RotationFromDegrees(const Eigen::Vector3d& rxyz_deg) {
  const double d = 3.14159265358979323846 / 180.0;
  return (Eigen::AngleAxisd(rxyz_deg.z() * d, Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(rxyz_deg.y() * d, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(rxyz_deg.x() * d, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

}  // namespace hdr3d

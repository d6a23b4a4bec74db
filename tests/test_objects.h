#pragma once
// Example objects for format tests: a two-Kinect rig as in the paper's Fig. 9 (the second camera
// upside down, 6 cm below the first), a non-linear response, a virtual camera.

#include <Eigen/Geometry>
#include <cmath>

#include "hdr3d/camera/rig.h"
#include "hdr3d/photometric/response.h"

namespace hdr3d::test {

inline Rig TwoKinectRig() {
  Rig rig;
  for (int i = 0; i < 2; ++i) {
    RigCamera c;
    c.name = "kinect" + std::to_string(i);
    c.colour = CameraModel({525.1 + i, 524.7 + i, 0.0, 319.6, 239.2, 640, 480},
                           {0.0331, -0.1237, 0.0011, -0.0007, 0.0912});
    c.depth = CameraModel({585.3, 585.9 - i, 0.0, 314.1, 242.8, 640, 480},
                          {-0.0710, 0.1923, -0.0012, 0.0003, 0.0});
    c.colour_from_depth.rotation =
        Eigen::AngleAxisd(0.004, Eigen::Vector3d(0.2, 1, 0.1).normalized()).toRotationMatrix();
    c.colour_from_depth.translation = {-0.0254, 0.0003, 0.0011};
    rig.cameras.push_back(c);
  }
  rig.cameras[1].ref_from_depth.rotation =
      Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitZ()).toRotationMatrix() *
      Eigen::AngleAxisd(0.01, Eigen::Vector3d::UnitX()).toRotationMatrix();
  rig.cameras[1].ref_from_depth.translation = {0.0012, 0.0601, -0.0005};
  return rig;
}

// A gamma-like response with a soft shoulder, 3 channels, `bits` bits.
inline Response CurvedResponse(int bits) {
  Response r;
  r.bits = bits;
  r.method = "test-curve";
  const int levels = 1 << bits;
  r.inverse.assign(3, std::vector<float>(levels));
  r.certainty.assign(3, std::vector<float>(levels));
  for (int c = 0; c < 3; ++c) {
    for (int p = 0; p < levels; ++p) {
      const double v = static_cast<double>(p) / (levels - 1);
      r.inverse[c][p] = static_cast<float>(std::pow(v, 2.2 + 0.1 * c));
      r.certainty[c][p] = static_cast<float>(std::exp(-std::pow((v - 0.5) / 0.25, 2)));
    }
  }
  return r;
}

inline VirtualCamera EyeCamera() {
  VirtualCamera v;
  v.name = "point-of-eye";
  v.model = CameraModel({600, 600, 0, 399.5, 299.5, 800, 600}, {});
  v.ref_from_camera.rotation = Eigen::AngleAxisd(0.05, Eigen::Vector3d::UnitY()).toRotationMatrix();
  v.ref_from_camera.translation = {0.03, -0.08, -0.02};
  return v;
}

}  // namespace hdr3d::test

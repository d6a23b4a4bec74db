#include "hdr3d/camera/rgbd_presets.h"

#include <Eigen/LU>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <cstdlib>

#include "hdr3d/core/error.h"

namespace hdr3d {

namespace {

RgbdPreset Make(const std::string& name, const std::string& description, double fx, double fy,
                double cx, double cy, Distortion d, const std::string& depth_preset) {
  RgbdPreset p;
  p.name = name;
  p.description = description;
  p.intrinsics.fx = fx;
  p.intrinsics.fy = fy;
  p.intrinsics.cx = cx;
  p.intrinsics.cy = cy;
  p.intrinsics.width = 640;
  p.intrinsics.height = 480;
  p.distortion = d;
  p.depth_preset = depth_preset;
  return p;
}

// NYU Depth v2's toolbox, camera_params.m (Silberman et al. 2012). Its extrinsic is written for
// its own code: R = inv(M') with M = reshape(-v, 3, 3) and T = [t_x; t_z; t_y], applied as
// R * p + T. That R is minus a rotation (det -1): the toolbox's points come out mirrored through
// the origin, which its projection (x / z) does not see. The same projection is the rigid motion
// inv(N) p - T, N the matrix whose rows are v1..v3, v4..v6, v7..v9: colour_from_depth. On the NYU
// frame in ../shared/data/dev this is the extrinsic that puts depth edges on colour edges
// (tests/tools/own_data_test.cc).
RgbdPreset Nyu() {
  RgbdPreset p = Make("nyu",
                      "NYU Depth v2 raw Kinect frames (toolbox camera_params.m): colour and depth "
                      "sensors with distortion and extrinsic, depth unregistered",
                      5.1885790117450188e+02, 5.1946961112127485e+02, 3.2558244941119034e+02,
                      2.5373616633400465e+02,
                      {2.0796615318809061e-01, -5.8613825163911781e-01, 7.2231363135888329e-04,
                       1.0479627195765181e-03, 4.9856986684705107e-01},
                      "nyu");
  p.depth_format = "kinect-pgm-le";
  p.registered = false;
  p.depth_intrinsics = p.intrinsics;
  p.depth_intrinsics.fx = 5.8262448167737955e+02;
  p.depth_intrinsics.fy = 5.8269103270988637e+02;
  p.depth_intrinsics.cx = 3.1304475870804731e+02;
  p.depth_intrinsics.cy = 2.3844389626620386e+02;
  p.depth_distortion = {-9.9897236553084481e-02, 3.9065324602765344e-01, 1.9290592870229277e-03,
                        -1.9422022475975055e-03, -5.1031725053400578e-01};
  Eigen::Matrix3d n;
  n << 9.9997798940829263e-01, 5.0518419386157446e-03, 4.3011152014118693e-03,
      -5.0359919480810989e-03, 9.9998051861143999e-01, -3.6879781309514218e-03,
      -4.3196624923060242e-03, 3.6662365748484798e-03, 9.9998394948385538e-01;
  // inv(N), made exactly orthonormal (N is one to 2e-9).
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(n.inverse(),
                                              Eigen::ComputeFullU | Eigen::ComputeFullV);
  p.colour_from_depth.rotation = svd.matrixU() * svd.matrixV().transpose();
  p.colour_from_depth.translation =
      -Eigen::Vector3d(2.5031875059141302e-02, -2.9342312935846411e-04, 6.6238747008330102e-04);
  return p;
}

}  // namespace

Rig PresetRig(const std::string& name, const RgbdPreset& preset) {
  Rig rig = RegisteredRig(name, CameraModel(preset.intrinsics, preset.distortion));
  if (!preset.registered) {
    rig.cameras[0].depth = CameraModel(preset.depth_intrinsics, preset.depth_distortion);
    rig.cameras[0].colour_from_depth = preset.colour_from_depth;
  }
  return rig;
}

const std::vector<RgbdPreset>& RgbdPresets() {
  static const std::vector<RgbdPreset> presets = {
      Make("primesense",
           "PrimeSense / Kinect v1 registered stream, nominal: Open3D's PrimeSenseDefault and "
           "ROS openni_camera's defaults",
           525, 525, 319.5, 239.5, {}, "mm"),
      Make("kinect-v1", "as primesense (OpenNI's registered Kinect v1 stream, nominal)", 525, 525,
           319.5, 239.5, {}, "mm"),
      Make("tum-fr1", "TUM RGB-D benchmark, Freiburg 1 colour calibration (depth registered)",
           517.3, 516.5, 318.6, 255.3, {0.2624, -0.9531, -0.0054, 0.0026, 1.1633}, "tum"),
      Make("tum-fr2", "TUM RGB-D benchmark, Freiburg 2 colour calibration (depth registered)",
           520.9, 521.0, 325.1, 249.7, {0.2312, -0.7849, -0.0033, -0.0001, 0.9172}, "tum"),
      Make("tum-fr3",
           "TUM RGB-D benchmark, Freiburg 3 colour calibration (depth registered; images "
           "already undistorted)",
           535.4, 539.2, 320.1, 247.6, {}, "tum"),
      Nyu(),
  };
  return presets;
}

std::string RgbdPresetNames() {
  std::string names;
  for (const RgbdPreset& p : RgbdPresets()) names += (names.empty() ? "" : ", ") + p.name;
  return names;
}

const RgbdPreset& FindRgbdPreset(const std::string& name, const std::string& option) {
  for (const RgbdPreset& p : RgbdPresets()) {
    if (p.name == name) return p;
  }
  throw InputError(option,
                   "unknown camera preset '" + name + "' (known: " + RgbdPresetNames() + ")");
}

Distortion ParseDistortion(const std::string& text, const std::string& option) {
  std::vector<double> v;
  size_t at = 0;
  while (at <= text.size()) {
    const size_t comma = std::min(text.find(',', at), text.size());
    const std::string token = text.substr(at, comma - at);
    char* end = nullptr;
    const double value = std::strtod(token.c_str(), &end);
    if (token.empty() || end != token.c_str() + token.size() || !std::isfinite(value)) {
      throw InputError(option, "'" + text + "' is not k1,k2,p1,p2,k3 (numbers)");
    }
    v.push_back(value);
    at = comma + 1;
  }
  if (v.size() > 5)
    throw InputError(option,
                     "gives " + std::to_string(v.size()) + " values; at most 5 (k1,k2,p1,p2,k3)");
  v.resize(5, 0.0);
  return {v[0], v[1], v[2], v[3], v[4]};
}

Rig RegisteredRig(const std::string& name, const CameraModel& model) {
  Rig rig;
  RigCamera cam;
  cam.name = name;
  cam.colour = model;
  cam.depth = model;
  rig.cameras.push_back(cam);
  rig.Validate("registered rig '" + name + "'");
  return rig;
}

}  // namespace hdr3d

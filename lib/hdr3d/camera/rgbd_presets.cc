#include "hdr3d/camera/rgbd_presets.h"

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

}  // namespace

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

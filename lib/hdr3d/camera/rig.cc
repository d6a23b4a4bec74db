#include "hdr3d/camera/rig.h"

#include <set>

#include "hdr3d/core/error.h"

namespace hdr3d {

RigSensor ParseRigSensor(const std::string& name, const std::string& option) {
  if (name == "colour" || name == "color") return RigSensor::kColour;
  if (name == "depth") return RigSensor::kDepth;
  throw InputError(option, "unknown sensor '" + name + "' (colour or depth)");
}

Rig RigAtPose(const Rig& rig, const Pose& world_from_ref) {
  Rig moved = rig;
  for (RigCamera& c : moved.cameras) c.ref_from_depth = world_from_ref * c.ref_from_depth;
  return moved;
}

VirtualCamera VirtualCameraFromRig(const Rig& rig, int camera, RigSensor sensor,
                                   const Pose& sensor_from_virtual) {
  if (camera < 0 || camera >= static_cast<int>(rig.cameras.size())) {
    throw InputError("--camera", "the rig has no camera " + std::to_string(camera));
  }
  const RigCamera& c = rig.cameras[camera];
  VirtualCamera v;
  v.name = c.name + (sensor == RigSensor::kColour ? "-colour" : "-depth");
  v.model = sensor == RigSensor::kColour ? c.colour : c.depth;
  const Pose ref_from_sensor =
      sensor == RigSensor::kColour ? c.ref_from_colour() : c.ref_from_depth;
  v.ref_from_camera = ref_from_sensor * sensor_from_virtual;
  return v;
}

void Rig::Validate(const std::string& source) const {
  if (cameras.empty()) throw InputError(source, "cameras", "a rig needs at least one camera");
  std::set<std::string> names;
  for (size_t i = 0; i < cameras.size(); ++i) {
    const RigCamera& c = cameras[i];
    const std::string prefix = "cameras[" + std::to_string(i) + "]";
    if (c.name.empty()) throw InputError(source, prefix + ".name", "must not be empty");
    if (!names.insert(c.name).second) {
      throw InputError(source, prefix + ".name", "duplicate camera name '" + c.name + "'");
    }
    try {
      c.colour.Validate("");
    } catch (const Error& e) {
      throw InputError(source, prefix + ".colour." + e.field(), e.reason());
    }
    try {
      c.depth.Validate("");
    } catch (const Error& e) {
      throw InputError(source, prefix + ".depth." + e.field(), e.reason());
    }
    if (!c.colour_from_depth.HasValidRotation(1e-6)) {
      throw InputError(source, prefix + ".colour_from_depth",
                       "rotation is not orthonormal with determinant +1, or not finite");
    }
    if (!c.ref_from_depth.HasValidRotation(1e-6)) {
      throw InputError(source, prefix + ".ref_from_depth",
                       "rotation is not orthonormal with determinant +1, or not finite");
    }
  }
  const Pose& ref = cameras[0].ref_from_depth;
  if ((ref.Matrix() - Eigen::Matrix4d::Identity()).cwiseAbs().maxCoeff() > 1e-9) {
    throw InputError(source, "cameras[0].ref_from_depth",
                     "the reference camera (the first) must have the identity pose");
  }
}

int Rig::Find(const std::string& name) const {
  for (size_t i = 0; i < cameras.size(); ++i) {
    if (cameras[i].name == name) return static_cast<int>(i);
  }
  return -1;
}

void VirtualCamera::Validate(const std::string& source) const {
  try {
    model.Validate("");
  } catch (const Error& e) {
    throw InputError(source, e.field(), e.reason());
  }
  if (!ref_from_camera.HasValidRotation(1e-6)) {
    throw InputError(source, "ref_from_camera",
                     "rotation is not orthonormal with determinant +1, or not finite");
  }
}

}  // namespace hdr3d

#pragma once
// A fixed array of RGB-D cameras (paper Table I) and virtual cameras to render from.

#include <string>
#include <vector>

#include "hdr3d/camera/camera_model.h"
#include "hdr3d/camera/pose.h"

namespace hdr3d {

// One RGB-D camera: a colour sensor and a depth (IR) sensor with their own models.
// Frames: `depth` is the depth sensor's frame, `colour` the colour sensor's, `ref` the rig's
// reference frame, which is the depth frame of camera 0 (paper: camera 1 is the world frame).
struct RigCamera {
  std::string name;
  CameraModel colour;
  CameraModel depth;
  Pose colour_from_depth;  // paper [R_i t_i]: IR -> colour extrinsic
  Pose ref_from_depth;     // paper [R_ji t_ji] for j = this camera, i = the reference camera

  Pose ref_from_colour() const { return ref_from_depth * colour_from_depth.Inverse(); }
};

struct Rig {
  std::vector<RigCamera> cameras;  // cameras[0] is the reference: its ref_from_depth is identity

  // Throws InputError naming `source` and the offending field when the rig is unusable: no
  // cameras, duplicate names, invalid sensor models, non-rigid rotations, a reference camera
  // whose ref_from_depth is not the identity.
  void Validate(const std::string& source) const;
  // Index of the camera called `name`, or -1.
  int Find(const std::string& name) const;
};

// A camera to render the scene from (paper §IV-D: e.g. the wearer's point of eye).
struct VirtualCamera {
  std::string name;
  CameraModel model;
  Pose ref_from_camera;

  void Validate(const std::string& source) const;
};

enum class RigSensor { kColour, kDepth };

// Parses "colour" / "depth" (as on command lines). Throws InputError naming `option` otherwise.
RigSensor ParseRigSensor(const std::string& name, const std::string& option);

// The rig standing at `world_from_ref` (a pose of a trajectory): every camera's ref_from_depth
// becomes world_from_ref * ref_from_depth, so its sensors are where they were in the world
// frame. (The reference camera is then no longer the identity: a rig for placing sensors, e.g.
// the renderer's footprints of a world-frame cloud, not one Rig::Validate accepts.)
Rig RigAtPose(const Rig& rig, const Pose& world_from_ref);

// A virtual camera placed relative to a sensor of a rig camera: the sensor's intrinsics,
// distortion and image size, at ref_from_sensor * sensor_from_virtual (so the identity gives the
// sensor's own view; a translation moves it in the sensor's frame, metres, x right, y down,
// z forward). Throws InputError when `camera` is not a camera of the rig.
VirtualCamera VirtualCameraFromRig(const Rig& rig, int camera, RigSensor sensor,
                                   const Pose& sensor_from_virtual);

}  // namespace hdr3d

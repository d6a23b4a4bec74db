#pragma once
// Rigs without a calibration file: one RGB-D camera from intrinsics given on a command line
// (fx fy cx cy, distortion, registered or not) or from the published models of well-known cameras
// and data sets.

#include <string>
#include <vector>

#include "hdr3d/camera/rig.h"

namespace hdr3d {

// The published model of a camera or data set. `registered`: its depth images are already
// aligned to the colour image pixel for pixel (OpenNI hardware registration, as TUM RGB-D and
// Open3D's PrimeSense default assume), so one model serves both sensors; otherwise the depth
// sensor has its own model and extrinsic (NYU Depth v2's raw frames).
struct RgbdPreset {
  std::string name;
  std::string description;  // where the numbers come from
  Intrinsics intrinsics;    // the colour sensor's; 640 x 480 unless the source says otherwise
  Distortion distortion;
  std::string depth_preset;            // the depth model preset of its raw depth images (mm, tum)
  std::string depth_format = "png16";  // how its raw depth images store codes (--format)
  bool registered = true;
  Intrinsics depth_intrinsics;  // unregistered only
  Distortion depth_distortion;
  Pose colour_from_depth;
};

// primesense (= kinect-v1): fx = fy = 525, cx = 319.5, cy = 239.5 (Open3D's
// PrimeSenseDefault, ROS openni_camera's defaults); tum-fr1, tum-fr2, tum-fr3: the TUM RGB-D
// benchmark's published colour calibrations (Sturm et al. 2012), with their distortion; nyu:
// NYU Depth v2's toolbox (camera_params.m), colour and depth sensors with their distortion and
// extrinsic (docs/tools.md: how the toolbox's R and t become colour_from_depth).
const std::vector<RgbdPreset>& RgbdPresets();
// The preset called `name`; throws InputError naming `option` and the known names otherwise.
const RgbdPreset& FindRgbdPreset(const std::string& name, const std::string& option);
// "primesense, kinect-v1, tum-fr1, ..." for help texts.
std::string RgbdPresetNames();

// "k1,k2,p1,p2,k3" (OpenCV's order; fewer values leave the rest 0). Throws InputError naming
// `option` on anything else.
Distortion ParseDistortion(const std::string& text, const std::string& option);

// A one-camera rig called `name` whose colour and depth sensors share one model
// (colour_from_depth = identity): a registered RGB-D frame.
Rig RegisteredRig(const std::string& name, const CameraModel& model);
// A one-camera rig of a preset: RegisteredRig of its model, or its two sensors and extrinsic.
Rig PresetRig(const std::string& name, const RgbdPreset& preset);

}  // namespace hdr3d

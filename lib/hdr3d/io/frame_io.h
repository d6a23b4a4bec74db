#pragma once
// Per-frame metadata of a capture (format hdr3d-frame, docs/capture-layout.md): what hdr3d-synth
// and hdr3d-capture write beside every frame, and what every later stage reads.

#include <string>
#include <vector>

namespace hdr3d {

struct FrameInfo {
  std::string camera;      // rig camera name
  int index = 0;           // frame number within the camera's sequence, from 0
  double timestamp_s = 0;  // capture time, seconds from the start of the recording
  // Colour image (file names are relative to the folder of the frame YAML; "" = none).
  std::string colour_file;
  double colour_exposure_k = 1;  // exposure relative to the nominal one: time x gain x ND
  double exposure_time_s = 0;    // 0 = unknown
  double gain = 1;
  double nd_transmission = 1;  // 1 = no ND filter
  int colour_bits = 8;
  // Raw depth image, decoded with the capture's depth model (depth-model.yaml).
  std::string depth_file;
  std::string depth_format = "png16";  // a --format name of hdr3d-convert-depth
  double ir_exposure_k = 1;
  // IR image (10-bit codes in a 16-bit PNG), optional.
  std::string ir_file;

  // Throws InputError naming `source`: negative index, non-finite or non-positive exposures,
  // no image at all, unsafe file names (absolute, containing "..").
  void Validate(const std::string& source) const;
};

FrameInfo ReadFrameYaml(const std::string& path);
// Throws InputError naming `path` (field camera) unless the frame is of `camera`, the camera
// the caller reads it for: the camera folder it lies in, the camera it is given for, or the
// camera of the first of several frames (`why` says which, e.g. "the folder of camera 'kinect0'").
void CheckFrameCamera(const FrameInfo& frame, const std::string& path, const std::string& camera,
                      const std::string& why);
// True when the frames have no times: all share one timestamp_s (e.g. frames imported from
// Redwood). Their poses are then labelled by index, as a Redwood .log numbers them
// (hdr3d-odometry writes such labels; hdr3d-merge-image --poses reads them).
bool FramesWithoutTimes(const std::vector<FrameInfo>& frames);
FrameInfo ParseFrameYaml(const std::string& text, const std::string& source);
void WriteFrameYaml(const std::string& path, const FrameInfo& frame);
std::string FormatFrameYaml(const FrameInfo& frame);

}  // namespace hdr3d

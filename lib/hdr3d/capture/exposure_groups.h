#pragma once
// Exposure groups of a capture (docs/pipeline.md, "Groups"): which frames of which cameras are
// merged into one HDR depth map, one HDR radiance image and one cloud. A group is one cycle of
// the exposure sequence: group g holds the frames numbered g*S .. g*S+S-1 of every camera, where
// S, the group size, is given, or the recorded sequence's length (entries x hold, from
// hdr3d-capture's recording.yaml), or else the shortest period of the frames' recorded
// exposures. Groups are formed by frame *number*, so a dropped frame leaves a hole in its group
// and never shifts the later groups.
//
// FormExposureGroups is the algorithm (no I/O); ReadCaptureFrames scans a capture folder for it.

#include <cstdint>
#include <string>
#include <vector>

#include "hdr3d/io/frame_io.h"

namespace hdr3d::capture {

// The frames of one camera: numbers increasing, with the colour exposure k of each.
struct CameraExposures {
  std::string camera;
  std::vector<int64_t> numbers;
  std::vector<double> exposure_k;
};

struct ExposureGroupOptions {
  int group_size = 0;                // frames per group; 0 = from the capture
  int recorded_cycle = 0;            // frames of one recorded cycle (entries x hold); 0 = none
  double exposure_tolerance = 1e-3;  // relative: exposures this close are the same setting
};

struct ExposureGroup {
  int64_t number = 0;                        // g: frames g*S .. g*S+S-1
  std::vector<std::string> cameras;          // the cameras with a frame in the group, rig order
  std::vector<std::vector<int64_t>> frames;  // per camera of `cameras`, its frame numbers
  bool complete = false;                     // every camera has all S frames
};

struct ExposureGrouping {
  int group_size = 0;
  std::string size_from;  // "option", "recording" or "exposures"
  std::vector<std::string> cameras;
  std::vector<ExposureGroup> groups;  // every group with a frame, increasing
  int64_t empty_groups = 0;           // groups between the first and last with no frame at all
};

// The shortest period P >= 1 of the exposure sequence: frames whose numbers are congruent mod P
// have the same exposure (within `tolerance`), in every camera. At most the largest frame number
// + 1 (one cycle holding every frame).
int ExposurePeriod(const std::vector<CameraExposures>& cameras, double tolerance);

// Throws InputError(source, ...) when no camera has a frame or an option is out of range.
ExposureGrouping FormExposureGroups(const std::vector<CameraExposures>& cameras,
                                    const ExposureGroupOptions& options, const std::string& source);

// The frames of a capture folder (docs/capture-layout.md) for grouping: the rig's cameras that
// have a folder with frames, in rig order; for each, its frame YAML paths (relative to the
// capture folder) and contents. `recorded_cycle` is set from recording.yaml when the capture has
// one with an exposure sequence (0 otherwise). Throws InputError naming the path: no such folder,
// no rig.yaml, no frames.
struct CaptureFrames {
  struct Camera {
    std::string name;
    std::vector<std::string> yaml;  // "kinect0/000000.yaml", by frame number
    std::vector<FrameInfo> frames;
  };
  std::vector<Camera> cameras;
  int recorded_cycle = 0;
  std::vector<std::string> files_read;  // rig.yaml, recording.yaml, every frame YAML
};
CaptureFrames ReadCaptureFrames(const std::string& capture_dir);

}  // namespace hdr3d::capture

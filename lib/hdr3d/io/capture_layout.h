#pragma once
// The capture layout (docs/capture-layout.md), owned here and nowhere else: how frames are named
// inside a camera folder, which names a camera folder may have, how a frame is written, and which
// files of a camera folder are its frames. hdr3d-synth, the recording writer of hdr3d-capture,
// hdr3d-calibrate and hdr3d-estimate-response all go through these functions.
//
// The scan rule: a frame of a camera folder is a regular file (or a link to one) whose name is
// FrameStem(i) + ".yaml" for a frame number i >= 0, i.e. i in decimal, zero-padded to six digits
// (000042.yaml; 1234567.yaml past 999999). Frames are listed by increasing i. Other files, other
// YAML files among them, are not frames.

#include <cstdint>
#include <opencv2/core/mat.hpp>
#include <string>
#include <vector>

#include "hdr3d/io/frame_io.h"

namespace hdr3d {

// Suffixes of the files of frame NNNNNN (NNNNNN + suffix).
inline constexpr char kFrameYamlSuffix[] = ".yaml";
inline constexpr char kColourSuffix[] = ".colour.png";
inline constexpr char kDepthSuffix[] = ".depth.png";
inline constexpr char kIrSuffix[] = ".ir.png";

// "%06d" of the frame number: "000042".
std::string FrameStem(int64_t index);

// The frame number of a frame YAML's file name (see the scan rule above), -1 for any other name.
int64_t FrameIndexOfYamlName(const std::string& file_name);

// Throws InputError(source, field, ...) unless `name` can name a camera folder: letters, digits,
// '_', '-', '.', not starting with '.', not "gt" (the truth's folder).
void CheckCameraFolderName(const std::string& name, const std::string& source,
                           const std::string& field = "");

// The images of one frame; nullptr = the frame has no such image.
struct FrameImages {
  const cv::Mat* colour = nullptr;
  const cv::Mat* depth = nullptr;
  const cv::Mat* ir = nullptr;
};

// Writes frame `info.index` into the (existing) folder `camera_dir`: each image given as
// FrameStem + its suffix (setting info's file names), then the frame YAML, last: a frame exists
// once its YAML does. Every file is atomic. When a write fails, the files already written are
// removed and the error is rethrown. Returns the size of the image files in bytes.
uint64_t WriteFrame(const std::string& camera_dir, FrameInfo info, const FrameImages& images);

// Removes every file frame `index` can have in `camera_dir` (missing ones are ignored).
void RemoveFrameFiles(const std::string& camera_dir, int64_t index);

// The frame YAML files of a camera folder by the scan rule, sorted by frame number. The folder
// must exist.
std::vector<std::string> ScanCameraFrames(const std::string& camera_dir);

// The synchronous views of a rig capture: frames of different cameras with the same index (the
// `index` field of their YAML) are one view.
struct CaptureViews {
  std::vector<int> indices;  // the frame index of every view, increasing
  // Per camera (in the order asked for), per view: the image path, "" = none.
  std::vector<std::vector<std::string>> colour, ir;
  std::vector<std::string> frame_files;  // every frame YAML read, camera by camera
};

// Reads the frames of `cameras` in `capture_dir`. Throws InputError when a camera has no folder
// or its folder holds no frames, or a frame YAML is invalid.
CaptureViews ReadCaptureViews(const std::string& capture_dir,
                              const std::vector<std::string>& cameras);

}  // namespace hdr3d

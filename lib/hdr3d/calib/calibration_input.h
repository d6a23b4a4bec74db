#pragma once
// The inputs of a checkerboard calibration and the policy for bad ones: which image each sensor
// has for each view (from a capture folder, docs/capture-layout.md, or from image lists), and
// the detection of the board in all of them. Messages go to the caller's callbacks; nothing is
// printed here.
//
// Skip policy (docs/calibrate.md): an image that exists but cannot be read (corrupt, truncated,
// unreadable) is skipped with a warning and listed; a missing file or a folder is an input error;
// an image whose size differs from its sensor's (the rig's, or the first readable image's) is an
// input error; a view without a board is listed as skipped. No board in any image is an input
// error (naming the first unreadable image when none could be read).

#include <cstddef>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "hdr3d/calib/checkerboard.h"
#include "hdr3d/calib/rig_calibration.h"
#include "hdr3d/camera/rig.h"

namespace hdr3d::calib {

// What one sensor saw: the image of every view and, after DetectBoards, its corners.
struct SensorImages {
  std::string name;
  int width = 0, height = 0;        // 0 = from the first readable image
  std::vector<std::string> images;  // per view, "" = no image
  SensorObservations observations;
};

// An image that gave no corners, and why.
struct SkippedImage {
  std::string sensor, image, reason;
  int view = 0;
};

struct DetectCallbacks {
  std::function<void(const std::string&)> warn;  // an unreadable image is skipped
  std::function<void(const std::string&)> info;  // each image: board found, or why not
  std::function<void(size_t done, size_t total)> progress;
};

// Reads every image of every sensor and detects the board (in batches, detection in parallel),
// filling each sensor's observations (and its size, when 0). Returns the skipped images.
// Throws InputError as the skip policy above says.
std::vector<SkippedImage> DetectBoards(const Checkerboard& board, const DetectOptions& options,
                                       std::vector<SensorImages>* sensors,
                                       const DetectCallbacks& callbacks = {});

// Everything a calibration reads: the sensors and their images, the frame index of every view,
// the files read (for the report) and, from a capture folder, its rig (names and image sizes).
struct CalibrationInput {
  std::vector<SensorImages> sensors;
  std::vector<int> frame_of_view;
  std::vector<std::string> files;
  std::optional<Rig> rig;  // a capture's rig.yaml (its calibration values are not used)
};

// The sensors of a rig capture in `dir` (docs/capture-layout.md), sized as in its rig.yaml: per
// rig camera its depth sensor ("<camera>/depth", the IR images) and its colour sensor
// ("<camera>/colour"); frames with the same index are one view (ReadCaptureViews). The files
// are rig.yaml, the frame YAMLs, then per camera per view its IR and colour image. Throws
// InputError when a camera has no IR image at all.
CalibrationInput ReadCalibrationCapture(const std::string& dir);

// One sensor ("camera") from `images`, or a stereo pair ("left", "right") when `right_images`
// is not empty, matched by position (InputError naming
// `right_option` when the counts differ).
// View v is frame v; the files are the right images, then the left.
CalibrationInput CalibrationImageLists(const std::vector<std::string>& images,
                                       const std::vector<std::string>& right_images,
                                       const std::string& images_option,
                                       const std::string& right_option);

}  // namespace hdr3d::calib

#pragma once
// A whole calibration run (hdr3d-calibrate): the method on the detected boards of a
// CalibrationInput, assembled into what it calibrates. A capture's input (it has a rig) gives a
// rig; two sensors give a stereo pair ("left" the reference, "right"); one sensor gives one
// camera. No file I/O, no printing.

#include <optional>
#include <string>
#include <vector>

#include "hdr3d/calib/calibration_input.h"
#include "hdr3d/calib/rig_calibration.h"
#include "hdr3d/camera/rig.h"

namespace hdr3d::calib {

struct Calibration {
  std::string mode;  // "capture", "stereo" or "images" (one sensor)
  Method method = Method::kJoint;
  Rig rig;  // capture: the calibrated rig
  // stereo: left (ref_from_camera = identity) and right (ref_from_camera = left_from_right);
  // images: the camera (identity).
  std::vector<VirtualCamera> cameras;
  std::vector<SensorFit> sensors;  // in the order of the input's sensors
  std::vector<ExtrinsicFit> extrinsics;
  double rms_px = 0;
  int corners = 0;
  std::optional<double> rig_rms_px;  // capture and stereo (RigCalibration::rig_rms_px)
  double sigma0_px = 0;              // kJoint
  std::optional<double> baseline_m;  // stereo: the distance between the two sensors
  std::string gauge, solver;
};

// Calibrates the input's sensors after DetectBoards. Throws InputError as CalibrateRig,
// CalibrateStereo and CalibrateSingle do.
Calibration Calibrate(const Checkerboard& board, const CalibrationInput& input, Method method,
                      const SolveOptions& options);

}  // namespace hdr3d::calib

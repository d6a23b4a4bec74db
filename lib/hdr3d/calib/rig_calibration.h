#pragma once
// Geometric calibration of an RGB-D rig (paper Table I): for every camera the colour and IR
// (depth) intrinsics with Brown distortion, the IR -> colour extrinsic, and every camera's pose
// relative to the reference camera's depth sensor; also a stereo pair and a single sensor.
//
// Two methods on the same detections:
// - kJoint: Zhang per sensor (cv::calibrateCamera), initial extrinsics from the per-view board
//   poses, then one Ceres refinement of all intrinsics, all extrinsics and one board pose per
//   synchronous view (calib/bundle_adjust.h), robust loss, covariance.
// - kPairwise: Zhang per sensor, then cv::stereoCalibrate per pair with fixed intrinsics,
//   chained to the reference: colour_from_depth from (depth_i, colour_i), ref_from_depth from
//   (depth_0, depth_i). The classic way, known to give inconsistent rigs; kept to compare.
// Pure functions: no file I/O, no printing.

#include <string>
#include <vector>

#include "hdr3d/calib/bundle_adjust.h"
#include "hdr3d/camera/rig.h"

namespace hdr3d::calib {

enum class Method { kJoint, kPairwise };
// "joint" or "pairwise"; throws InputError naming `option` otherwise.
Method ParseMethod(const std::string& name, const std::string& option);
const char* ToString(Method method);

// What one sensor saw: its image size and, per synchronous view, the corners (empty = the
// board was not found or the image is missing).
struct SensorObservations {
  int width = 0, height = 0;
  std::vector<Corners> views;
};

struct RigCameraObservations {
  std::string name;
  SensorObservations colour, depth;  // depth = the IR image of the depth sensor
};

// cameras[0] is the reference; every camera has the same number of views (view v of every
// sensor is one synchronous capture).
struct RigObservations {
  Checkerboard board;
  std::vector<RigCameraObservations> cameras;
};

// A calibrated pose with its uncertainty.
struct ExtrinsicFit {
  std::string name;  // "<camera>/colour_from_depth", "<camera>/ref_from_depth"
  Pose pose;
  PoseSigma sigma;
  bool has_sigma = false;
  int common_views = 0;    // views in which both sensors of the pair saw the board
  double pair_rms_px = 0;  // pairwise only: cv::stereoCalibrate's RMS for this pair
};

struct RigCalibration {
  Method method = Method::kJoint;
  Rig rig;
  // Sensors in the order cameras[0].depth (the reference), cameras[0].colour, cameras[1].depth,
  // cameras[1].colour, ...; named "<camera>/depth" and "<camera>/colour".
  std::vector<SensorFit> sensors;
  // Per camera i: colour_from_depth, then (i >= 1) ref_from_depth.
  std::vector<ExtrinsicFit> extrinsics;
  // Over every corner of every sensor: kJoint with the rig's board pose per view; kPairwise
  // with each sensor's own board pose per view (as cv::calibrateCamera fits them).
  double rms_px = 0;
  int corners = 0;
  // The rig as one body: every sensor through the rig's extrinsics, one board pose per view
  // fitted to all sensors at once (only the board poses move). Equals rms_px for kJoint; for
  // kPairwise it shows how consistent the chained pairs are.
  double rig_rms_px = 0;
  double sigma0_px = 0;  // kJoint: a-posteriori corner noise that scales the covariance
  std::string gauge;     // which parameters are fixed by definition, in words
  std::string solver;    // kJoint: Ceres' one-line summary
};

// Calibrates the whole rig. Throws InputError when a sensor saw the board in fewer than 3 views,
// a pair of sensors that must be linked never saw it together, or sizes disagree.
RigCalibration CalibrateRig(const RigObservations& observations, Method method,
                            const SolveOptions& options);

// A stereo pair (two sensors of any kind, e.g. OpenCV's left/right images): the first is the
// reference.
struct StereoCalibration {
  Method method = Method::kJoint;
  SensorFit first, second;
  ExtrinsicFit second_from_first;
  double rms_px = 0;
  int corners = 0;
  double rig_rms_px = 0;  // as RigCalibration::rig_rms_px
  double sigma0_px = 0;
  std::string gauge, solver;
};
StereoCalibration CalibrateStereo(const Checkerboard& board, const SensorObservations& first,
                                  const SensorObservations& second, Method method,
                                  const SolveOptions& options,
                                  const std::string& first_name = "left",
                                  const std::string& second_name = "right");

// One sensor: kPairwise = cv::calibrateCamera alone; kJoint adds the robust Ceres refinement and
// its covariance (the board poses are free per view).
SensorFit CalibrateSingle(const Checkerboard& board, const SensorObservations& sensor,
                          Method method, const SolveOptions& options,
                          const std::string& name = "camera", std::string* solver = nullptr,
                          double* sigma0_px = nullptr);

}  // namespace hdr3d::calib

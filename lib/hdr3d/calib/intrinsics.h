#pragma once
// Zhang's calibration of one sensor and fixed-intrinsics stereo through OpenCV
// (cv::calibrateCamera, cv::stereoCalibrate), and the reprojection errors every calibration in
// calib/ reports. Pure functions: no file I/O, no printing.

#include <string>
#include <vector>

#include "hdr3d/calib/checkerboard.h"
#include "hdr3d/camera/camera_model.h"
#include "hdr3d/camera/pose.h"

namespace hdr3d::calib {

// Which intrinsic parameters are held fixed, for every sensor of a calibration.
struct IntrinsicsOptions {
  bool fix_aspect = false;           // fy / fx fixed (1 for the Zhang start; else the initial)
  bool fix_k3 = false;               // k3 = 0
  bool zero_tangential = false;      // p1 = p2 = 0
  bool fix_principal_point = false;  // (cx, cy) = image centre ((w - 1) / 2, (h - 1) / 2)
};

// One-sigma uncertainties of a sensor's parameters (pixels for fx fy cx cy, unitless for the
// distortion); 0 for a parameter held fixed.
struct IntrinsicsSigma {
  double fx = 0, fy = 0, cx = 0, cy = 0, k1 = 0, k2 = 0, p1 = 0, p2 = 0, k3 = 0;
};

// Reprojection error of one sensor in one view.
struct ViewError {
  int view = 0;                               // index of the (synchronous) view
  int corners = 0;                            // corners observed
  double rms_px = 0;                          // sqrt(mean squared 2-D error), pixels
  double max_px = 0;                          // largest 2-D error, pixels
  bool outlier = false;                       // see FlagOutlierViews
  std::vector<Eigen::Vector2d> residuals_px;  // projected - observed, board order
  Corners observed;                           // the observed corners, pixels
};

// A calibrated sensor.
struct SensorFit {
  std::string name;
  CameraModel model;
  IntrinsicsSigma sigma;
  bool has_sigma = false;  // false when the uncertainties could not be computed
  double rms_px = 0;       // over all corners of all views of this sensor
  int corners = 0;
  std::vector<ViewError> views;         // one per view the sensor saw, in view order
  std::vector<Pose> sensor_from_board;  // per view (identity for views not seen)
};

// Zhang's method through cv::calibrateCamera (OpenCV model k1 k2 p1 p2 k3, skew 0).
// `views[v]` are the corners of view v (empty = not seen). Needs >= 3 views; throws InputError
// naming `name` otherwise. sigma from OpenCV's stdDeviationsIntrinsics.
SensorFit CalibrateIntrinsicsOpenCV(const std::string& name, const Checkerboard& board, int width,
                                    int height, const std::vector<Corners>& views,
                                    const IntrinsicsOptions& options);

// second_from_first from cv::stereoCalibrate with both sensors' intrinsics fixed, over the
// views both saw. Needs >= 1 common view; throws InputError otherwise. `rms_px` gets OpenCV's
// RMS over both sensors.
Pose StereoCalibrateFixedIntrinsics(const Checkerboard& board, const CameraModel& first,
                                    const std::vector<Corners>& first_views,
                                    const CameraModel& second,
                                    const std::vector<Corners>& second_views, double* rms_px,
                                    int* common_views);

// The mean pose b_from_a over the views both sensors saw (b_from_board * a_from_board^-1 per
// view): rotations averaged around the per-view medoid, translations by the median. Starts the
// joint refinement and cv::stereoCalibrate. Throws InputError when there is no common view.
Pose AverageRelativePose(const std::vector<Pose>& a_from_board, const std::vector<Corners>& a_views,
                         const std::vector<Pose>& b_from_board, const std::vector<Corners>& b_views,
                         int* common_views);

// Board pose in a sensor's frame from one view (cv::solvePnP, iterative).
Pose EstimateBoardPose(const Checkerboard& board, const CameraModel& model, const Corners& corners);

// Per-view errors of `model` with the board at sensor_from_board[v] (views with no corners
// skipped), and the overall RMS and corner count.
std::vector<ViewError> ReprojectionErrors(const Checkerboard& board, const CameraModel& model,
                                          const std::vector<Pose>& sensor_from_board,
                                          const std::vector<Corners>& views, double* rms_px,
                                          int* corners);

// Marks a sensor-view as an outlier when its RMS exceeds both `factor` x the median view RMS
// over all sensors and `min_px`.
void FlagOutlierViews(std::vector<SensorFit>* sensors, double factor, double min_px);

}  // namespace hdr3d::calib

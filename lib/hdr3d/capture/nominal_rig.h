#pragma once
// What hdr3d-capture records when it is given no calibration: a nominal camera model from a
// stream's field of view, and the depth model of a metric depth stream. Both are clearly
// uncalibrated guesses, to be replaced by hdr3d-calibrate's rig.

#include "hdr3d/camera/camera_model.h"
#include "hdr3d/depth/depth_model.h"

namespace hdr3d::capture {

// A pinhole model (no distortion) of a width x height image with the given fields of view in
// radians; a field of view <= 0.1 rad (not reported) is taken as the Kinect's (1.0226 x 0.7938).
// The principal point is the image centre, (w - 1) / 2, (h - 1) / 2.
CameraModel NominalCameraModel(int width, int height, float horizontal_fov_rad,
                               float vertical_fov_rad);

// The metric depth model of a depth stream: `units_per_metre` codes per metre (OpenNI: 1000 for
// 1 mm), code 0 = no depth, range [min_code, max_code] / units_per_metre (min 0 when min_code
// <= 0; max 10 m when max_code <= min_code).
DepthModel StreamDepthModel(double units_per_metre, int min_code, int max_code);

}  // namespace hdr3d::capture

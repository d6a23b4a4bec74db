#pragma once
// A picture of a calibration's reprojection residuals, for people who would rather look than
// read. Pure function: returns the image (the tool writes it).

#include <opencv2/core/mat.hpp>
#include <vector>

#include "hdr3d/calib/intrinsics.h"

namespace hdr3d::calib {

// One panel per sensor, up to 4 per row. Top: the sensor's image frame (scaled to 480 px wide)
// with every observed corner as a dot and its residual (projected - observed) as a line,
// magnified `magnification` times (0 = automatic: the 95th percentile residual drawn 25 px long),
// coloured by view. Bottom: the RMS of every view as a bar, outlier views in red, with the
// sensor's overall RMS as a dashed line. The magnification and units are written on the panel.
cv::Mat3b DrawResiduals(const std::vector<SensorFit>& sensors, double magnification = 0);

}  // namespace hdr3d::calib

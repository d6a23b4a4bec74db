#pragma once
// Fitting the depth sensor's distance response (paper eq. 6) from raw codes at known distances.

#include <opencv2/core/mat.hpp>
#include <vector>

#include "hdr3d/depth/depth_model.h"

namespace hdr3d {

struct DepthModelFit {
  DepthModel model;
  long long pairs = 0;      // pairs the fit used
  long long outliers = 0;   // pairs left out as gross outliers of the first fit
  double rms_residual = 0;  // disparity: codes; metric: metres at 1 m (residual / Z^2)
};

// Least squares from pairs of raw code and true Z (pixels where `raw` is not `invalid_code` and
// `truth_m` > 0). Disparity: the noise is in the code, so d = a / Z + b is fitted by linear
// regression and alpha = 1 / a, beta = -b / a; r_min/r_max are the range of the true distances
// seen (the distances the sensor delivered). Metric: units_per_metre by least squares through
// the origin and sigma_at_1m_m from the residuals' spread over Z^2. Robust to wrong truth
// pixels: true depths outside [1 mm, 10 km] are not physical and are skipped, and pairs more than
// 10 robust standard deviations (1.4826 x the median absolute residual) and 10% of the depth off
// the first fit are left out of a second one (clean pairs give the plain least squares unchanged).
// Throws InputError with fewer than 100 pairs or a degenerate distance range (< 10% spread in 1/Z).
DepthModelFit FitDepthModel(const std::vector<cv::Mat1w>& raw,
                            const std::vector<cv::Mat1f>& truth_m, DepthModel::Encoding encoding,
                            uint32_t invalid_code);

}  // namespace hdr3d

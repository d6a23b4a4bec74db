#include "hdr3d/depth/depth_model_fit.h"

#include <algorithm>
#include <cmath>

#include "hdr3d/core/error.h"

namespace hdr3d {

namespace {

// Calls fn(code, z) for every pair with a valid code and a finite positive true depth.
template <typename Fn>
void ForEachPair(const std::vector<cv::Mat1w>& raw, const std::vector<cv::Mat1f>& truth,
                 uint32_t invalid_code, Fn fn) {
  for (size_t k = 0; k < raw.size(); ++k) {
    for (int y = 0; y < raw[k].rows; ++y) {
      for (int x = 0; x < raw[k].cols; ++x) {
        const uint16_t code = raw[k](y, x);
        const float z = truth[k](y, x);
        if (code != invalid_code && z > 0 && std::isfinite(z)) fn(double(code), double(z));
      }
    }
  }
}

}  // namespace

DepthModelFit FitDepthModel(const std::vector<cv::Mat1w>& raw, const std::vector<cv::Mat1f>& truth,
                            DepthModel::Encoding encoding, uint32_t invalid_code) {
  if (raw.size() != truth.size() || raw.empty()) {
    throw InputError("depth pairs", "need as many truth maps as raw maps, at least one");
  }
  for (size_t k = 0; k < raw.size(); ++k) {
    if (raw[k].size() != truth[k].size()) {
      throw InputError("depth pairs", "pair " + std::to_string(k) + " differs in size");
    }
  }
  const bool disparity = encoding == DepthModel::Encoding::kDisparity;
  // Sums for the regression y = a x + b: disparity x = 1/Z, y = code; metric x = Z, y = code.
  double n = 0, sx = 0, sy = 0, sxx = 0, sxy = 0;
  double z_lo = 1e30, z_hi = 0;
  ForEachPair(raw, truth, invalid_code, [&](double code, double z) {
    const double xv = disparity ? 1.0 / z : z;
    n += 1;
    sx += xv;
    sy += code;
    sxx += xv * xv;
    sxy += xv * code;
    z_lo = std::min(z_lo, z);
    z_hi = std::max(z_hi, z);
  });
  if (n < 100) throw InputError("depth pairs", "fewer than 100 valid pairs");
  if (disparity && (1 / z_lo - 1 / z_hi) < 0.1 / z_lo) {
    throw InputError("depth pairs", "distances span too little range to fit alpha and beta");
  }
  DepthModelFit fit;
  fit.pairs = static_cast<long long>(n);
  DepthModel& m = fit.model;
  m.encoding = encoding;
  m.invalid_code = invalid_code;
  m.r_min_m = z_lo;
  m.r_max_m = z_hi;
  double sq = 0;
  if (disparity) {
    const double a = (n * sxy - sx * sy) / (n * sxx - sx * sx);
    const double b = (sy - a * sx) / n;
    m.alpha = 1.0 / a;
    m.beta = -b / a;
    m.certainty_model = DepthModel::CertaintyModel::kPaper;
    ForEachPair(raw, truth, invalid_code, [&](double code, double z) {
      const double r = code - (a / z + b);  // residual in codes
      sq += r * r;
    });
  } else {
    m.units_per_metre = sxy / sxx;
    m.certainty_model = DepthModel::CertaintyModel::kInverseVariance;
    ForEachPair(raw, truth, invalid_code, [&](double code, double z) {
      const double r = (code / m.units_per_metre - z) / (z * z);  // metres at 1 m
      sq += r * r;
    });
    m.sigma_at_1m_m = std::max(1e-6, std::sqrt(sq / n));
  }
  fit.rms_residual = std::sqrt(sq / n);
  m.Validate("fitted depth model");
  return fit;
}

}  // namespace hdr3d

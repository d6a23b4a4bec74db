#include "hdr3d/depth/depth_model_fit.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "hdr3d/core/error.h"

namespace hdr3d {

namespace {

// True depths outside this window are not physical for any depth sensor (a truth map's stray
// pixel at 1e-38 m, say) and are left out of the fit.
constexpr double kMinTruthM = 1e-3, kMaxTruthM = 1e4;

// Calls fn(code, z) for every pair with a valid code and a true depth in the physical window
// (and, when `keep` is given, a pair `keep` accepts).
template <typename Fn, typename Keep>
void ForEachPair(const std::vector<cv::Mat1w>& raw, const std::vector<cv::Mat1f>& truth,
                 uint32_t invalid_code, const Keep& keep, Fn fn) {
  for (size_t k = 0; k < raw.size(); ++k) {
    for (int y = 0; y < raw[k].rows; ++y) {
      for (int x = 0; x < raw[k].cols; ++x) {
        const uint16_t code = raw[k](y, x);
        const float z = truth[k](y, x);
        if (code != invalid_code && z >= kMinTruthM && z <= kMaxTruthM &&
            keep(double(code), double(z))) {
          fn(double(code), double(z));
        }
      }
    }
  }
}

struct Line {
  double a = 0, b = 0;  // disparity: code = a / Z + b; metric: code = a Z
};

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
  // The residual of a pair under a line: disparity in codes, metric in metres at 1 m.
  const auto residual = [&](const Line& l, double code, double z) {
    return disparity ? code - (l.a / z + l.b) : (code / l.a - z) / (z * z);
  };
  // Least squares over the pairs `keep` accepts: y = a x + b, disparity x = 1/Z, y = code;
  // metric y = a x through the origin, x = Z.
  double n = 0, z_lo = 1e30, z_hi = 0;
  const auto fit_line = [&](const auto& keep) {
    double sx = 0, sy = 0, sxx = 0, sxy = 0;
    n = 0, z_lo = 1e30, z_hi = 0;
    ForEachPair(raw, truth, invalid_code, keep, [&](double code, double z) {
      const double xv = disparity ? 1.0 / z : z;
      n += 1;
      sx += xv;
      sy += code;
      sxx += xv * xv;
      sxy += xv * code;
      z_lo = std::min(z_lo, z);
      z_hi = std::max(z_hi, z);
    });
    Line l;
    if (disparity) {
      l.a = (n * sxy - sx * sy) / (n * sxx - sx * sx);
      l.b = (sy - l.a * sx) / n;
    } else {
      l.a = sxy / sxx;
    }
    return l;
  };
  const auto all = [](double, double) { return true; };
  Line line = fit_line(all);
  if (n < 100) throw InputError("depth pairs", "fewer than 100 valid pairs");
  // Robust refit: a pair is an outlier (a wrong truth pixel) when it lies more than 10 robust
  // standard deviations (1.4826 x the median absolute residual) off the first fit and its code
  // is more than 10% of the depth off (a gross error no sensor makes at a right pixel); outliers
  // are left out of a second fit. Clean pairs have none, so their fit stands unchanged.
  std::vector<double> abs_residuals;
  ForEachPair(raw, truth, invalid_code, all, [&](double code, double z) {
    abs_residuals.push_back(std::abs(residual(line, code, z)));
  });
  auto mid = abs_residuals.begin() + abs_residuals.size() / 2;
  std::nth_element(abs_residuals.begin(), mid, abs_residuals.end());
  const double limit = 10 * 1.4826 * *mid;
  const Line first = line;
  const auto far_off = [&](double code, double z) {
    // The residual of a 10% depth error at z: |dcode/dz| 0.1 z in codes (disparity), or
    // 0.1 z / z^2 in metres at 1 m (metric).
    const double gross = disparity ? 0.1 * std::abs(first.a) / z : 0.1 / z;
    return !(std::abs(residual(first, code, z)) <= std::max(limit, gross));
  };
  long long outliers = 0;
  if (std::isfinite(limit)) {  // (a degenerate first fit is refused below)
    ForEachPair(raw, truth, invalid_code, all,
                [&](double code, double z) { outliers += far_off(code, z); });
  }
  const auto inlier = [&](double code, double z) { return outliers == 0 || !far_off(code, z); };
  if (outliers > 0) {
    line = fit_line(inlier);
    if (n < 100) throw InputError("depth pairs", "fewer than 100 valid pairs besides outliers");
  }
  if (disparity && (1 / z_lo - 1 / z_hi) < 0.1 / z_lo) {
    throw InputError("depth pairs", "distances span too little range to fit alpha and beta");
  }
  DepthModelFit fit;
  fit.pairs = static_cast<long long>(n);
  fit.outliers = outliers;
  DepthModel& m = fit.model;
  m.encoding = encoding;
  m.invalid_code = invalid_code;
  m.r_min_m = z_lo;
  m.r_max_m = z_hi;
  double sq = 0;
  ForEachPair(raw, truth, invalid_code, inlier, [&](double code, double z) {
    const double r = residual(line, code, z);
    sq += r * r;
  });
  if (disparity) {
    m.alpha = 1.0 / line.a;
    m.beta = -line.b / line.a;
    m.certainty_model = DepthModel::CertaintyModel::kPaper;
  } else {
    m.units_per_metre = line.a;
    m.certainty_model = DepthModel::CertaintyModel::kInverseVariance;
    m.sigma_at_1m_m = std::max(1e-6, std::sqrt(sq / n));
  }
  fit.rms_residual = std::sqrt(sq / n);
  m.Validate("fitted depth model");
  return fit;
}

}  // namespace hdr3d

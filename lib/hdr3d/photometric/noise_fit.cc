// The sensor noise fit (EstimateNoise, response_estimation.h): shot, read and relative noise
// from the differences of consecutive exposures of a Wyckoff set.

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numeric>
#include <string>
#include <vector>

#include "hdr3d/core/error.h"
#include "hdr3d/photometric/response_estimation.h"
#include "hdr3d/photometric/response_fit_detail.h"

namespace hdr3d {

using namespace response_detail;  // NOLINT: this file implements FitNoise

ResponseNoise EstimateNoise(const WyckoffSet& set, const Response& response, int max_pixels) {
  set.Validate();
  return FitNoise(set, response, max_pixels);
}

namespace response_detail {

ResponseNoise FitNoise(const WyckoffSet& set, const Response& response, int max_pixels) {
  const cv::Mat& first = set.images[0];
  const int channels = first.channels();
  if (response.channels() != channels) {
    throw InputError("response", "has " + std::to_string(response.channels()) +
                                     " channel(s), the images " + std::to_string(channels));
  }
  const int levels = response.levels(), top = levels - 1;
  std::vector<size_t> order(set.images.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(),
            [&](size_t a, size_t b) { return set.exposures[a] > set.exposures[b]; });
  const size_t pixels = first.total();
  // max_pixels over all pairs together, at least 10000 per pair.
  const size_t per_pair =
      std::max<size_t>(10000, size_t(std::max(1, max_pixels)) / (order.size() - 1));
  const size_t step = std::max<size_t>(1, pixels / per_pair);
  // Per (pair, channel, log-light bin): the differences d and the mean model terms.
  constexpr int kBins = 48;
  struct Bin {
    std::vector<double> d;
    double a = 0, b = 0, r = 0, quant = 0;
  };
  std::vector<Bin> bins((order.size() - 1) * channels * kBins);
  double lo_q = 1e300, hi_q = 0;
  for (int c = 0; c < channels; ++c) {
    const int rc = response.ChannelForBgrIndex(c);
    lo_q = std::min<double>(lo_q, response.inverse[rc][1] / set.exposures[order.front()]);
    hi_q = std::max<double>(hi_q, response.inverse[rc][top] / set.exposures[order.back()]);
  }
  lo_q = std::max(lo_q, hi_q * 1e-12);
  const double span = std::log(hi_q / lo_q);
  if (!(span > 0)) throw InputError("response", "is flat: no noise can be fitted");
  for (size_t pair = 0; pair + 1 < order.size(); ++pair) {
    const size_t ib = order[pair], id = order[pair + 1];
    const double kb = set.exposures[ib], kd = set.exposures[id];
    for (size_t at = 0; at < pixels; at += step) {
      const int y = static_cast<int>(at / first.cols), x = static_cast<int>(at % first.cols);
      if (!set.mask.empty() && !set.mask(y, x)) continue;
      for (int c = 0; c < channels; ++c) {
        const int zb = CodeAt(set.images[ib], at * channels + c);
        const int zd = CodeAt(set.images[id], at * channels + c);
        // Clipped codes, and codes so dark that the clamp at zero skews the noise, say nothing.
        if (zb <= levels / 64 || zb >= top || zd <= levels / 64 || zd >= top) continue;
        const int rc = response.ChannelForBgrIndex(c);
        const double xb = response.inverse[rc][zb], xd = response.inverse[rc][zd];
        const double q = (xb + xd) / (kb + kd);
        if (!(q > lo_q)) continue;
        const int bin = std::min(kBins - 1, static_cast<int>(kBins * std::log(q / lo_q) / span));
        Bin& b = bins[(pair * channels + c) * kBins + bin];
        b.d.push_back(xb / kb - xd / kd);
        b.a += q * kb / (kb * kb) + q * kd / (kd * kd);
        b.b += 1 / (kb * kb) + 1 / (kd * kd);
        b.r += 2 * q * q;  // relative: (x_b / k_b)^2 + (x_d / k_d)^2 = 2 q^2
        const double wb = response.CodeWidth(rc, zb), wd = response.CodeWidth(rc, zd);
        b.quant += wb * wb / 12 / (kb * kb) + wd * wd / 12 / (kd * kd);
      }
    }
  }
  // Robust variance per bin (MAD about the bin's median, which also absorbs a response error
  // common to the bin), minus quantisation; then var = shot A + read B + relative R by least
  // squares relative to each bin's variance, every coefficient >= 0 (the best of the
  // non-negative solutions over the subsets of terms).
  std::vector<std::array<double, 3>> terms;
  std::vector<double> vv, vw;
  for (Bin& b : bins) {
    const size_t n = b.d.size();
    if (n < 30) continue;
    std::nth_element(b.d.begin(), b.d.begin() + n / 2, b.d.end());
    const double median = b.d[n / 2];
    for (double& v : b.d) v = std::abs(v - median);
    std::nth_element(b.d.begin(), b.d.begin() + n / 2, b.d.end());
    const double sigma = 1.4826 * b.d[n / 2];
    const double var = sigma * sigma - b.quant / n;
    if (!(var > 0)) continue;
    terms.push_back({b.a / n, b.b / n, b.r / n});
    vv.push_back(var);
    vw.push_back(std::sqrt(double(n)));
  }
  if (terms.size() < 3) {
    throw InputError("images", "too few well-exposed pixels in consecutive exposures to fit noise");
  }
  double best_residual = std::numeric_limits<double>::infinity();
  std::array<double, 3> best = {0, 0, 0};
  for (int subset = 1; subset < 8; ++subset) {
    std::vector<int> use;
    for (int t = 0; t < 3; ++t) {
      if (subset & (1 << t)) use.push_back(t);
    }
    const int m = static_cast<int>(use.size());
    Eigen::MatrixXd ata = Eigen::MatrixXd::Zero(m, m);
    Eigen::VectorXd atb = Eigen::VectorXd::Zero(m);
    for (size_t i = 0; i < terms.size(); ++i) {
      const double w = vw[i] / (vv[i] * vv[i]);
      for (int p = 0; p < m; ++p) {
        atb(p) += w * terms[i][use[p]] * vv[i];
        for (int q = 0; q < m; ++q) ata(p, q) += w * terms[i][use[p]] * terms[i][use[q]];
      }
    }
    const Eigen::VectorXd x = ata.ldlt().solve(atb);
    if (!x.allFinite() || x.minCoeff() < 0) continue;
    std::array<double, 3> coef = {0, 0, 0};
    for (int p = 0; p < m; ++p) coef[use[p]] = x(p);
    double residual = 0;
    for (size_t i = 0; i < terms.size(); ++i) {
      const double model = coef[0] * terms[i][0] + coef[1] * terms[i][1] + coef[2] * terms[i][2];
      const double r = (model - vv[i]) / vv[i];
      residual += vw[i] * r * r;
    }
    if (residual < best_residual) {
      best_residual = residual;
      best = coef;
    }
  }
  ResponseNoise noise;
  noise.shot = best[0];
  noise.read = best[1];
  noise.relative = best[2];
  noise.source = "fit to the Wyckoff set (differences of consecutive exposures)";
  return noise;
}

}  // namespace response_detail
}  // namespace hdr3d

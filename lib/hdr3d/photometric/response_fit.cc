// The default response estimate (EstimateResponseNoiseWls), the sensor noise fit, the full-well
// normalisation and white balance. See response_estimation.h.

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numeric>
#include <opencv2/core.hpp>

#include "hdr3d/core/error.h"
#include "hdr3d/photometric/response_estimation.h"

namespace hdr3d {
namespace {

int CodeAt(const cv::Mat& im, size_t value_index) {
  return im.depth() == CV_8U ? im.ptr<uint8_t>()[value_index] : im.ptr<uint16_t>()[value_index];
}

// Pixels for the fit of each channel: visited in a fixed order spread over the image (rows in
// bit-reversed order, the columns of a row by a stride coprime with the width), a pixel is taken
// for a channel while any code it shows there (in any image) has fewer than `per_code` pixels,
// so that every code is represented (a plain grid over-samples the codes a scene shows most).
// Only pixels with at least two unclipped samples link codes; masked pixels are skipped.
// Returns pixel indices per channel, in R G B order.
std::vector<std::vector<int>> StratifiedSamples(const WyckoffSet& set, int levels, int per_code) {
  const cv::Mat& first = set.images[0];
  const int channels = first.channels();
  const size_t n_images = set.images.size();
  const int top = levels - 1;
  std::vector<std::vector<uint16_t>> filled(channels, std::vector<uint16_t>(levels, 0));
  std::vector<std::vector<int>> chosen(channels);
  int row_bits = 0;
  while ((1 << row_bits) < first.rows) ++row_bits;
  int col_stride = static_cast<int>(first.cols * 0.6180339887) | 1;
  while (std::gcd(col_stride, first.cols) != 1) col_stride += 2;
  std::vector<int> codes(n_images);
  for (int r = 0; r < (1 << row_bits); ++r) {
    int y = 0;
    for (int b = 0; b < row_bits; ++b) y |= ((r >> b) & 1) << (row_bits - 1 - b);
    if (y >= first.rows) continue;
    const uint8_t* mask = set.mask.empty() ? nullptr : set.mask.ptr<uint8_t>(y);
    for (int j = 0, x = 0; j < first.cols; ++j, x = (x + col_stride) % first.cols) {
      if (mask != nullptr && !mask[x]) continue;
      const size_t at = size_t(y) * first.cols + x;
      for (int bgr = 0; bgr < channels; ++bgr) {
        std::vector<uint16_t>& f = filled[channels == 3 ? 2 - bgr : 0];
        int usable = 0;
        bool wanted = false;
        for (size_t i = 0; i < n_images; ++i) {
          const int z = CodeAt(set.images[i], at * channels + bgr);
          codes[i] = z;
          if (z > 0 && z < top) {
            ++usable;
            wanted = wanted || f[z] < per_code;
          }
        }
        if (usable < 2 || !wanted) continue;
        chosen[channels == 3 ? 2 - bgr : 0].push_back(static_cast<int>(at));
        for (size_t i = 0; i < n_images; ++i) {
          const int z = codes[i];
          if (z > 0 && z < top && f[z] < per_code) ++f[z];
        }
      }
    }
  }
  return chosen;
}

// Linear interpolation of a code onto `knots` knots (every code its own knot when knots ==
// levels): code z lies between knots a and a + 1 at fraction t.
struct KnotMap {
  int levels, knots;
  void Locate(int z, int* a, double* t) const {
    if (knots == levels) {
      *a = std::min(z, knots - 2);
      *t = z - *a;
      return;
    }
    const double pos = double(z) * (knots - 1) / (levels - 1);
    *a = std::min(static_cast<int>(pos), knots - 2);
    *t = pos - *a;
  }
};

// The pairs of samples that say where one channel clips: a sample at or near the top code in
// exposure i and the same pixel's next darker well-exposed sample (code zj in exposure j),
// whose light predicts the first: x_i = f^-1(zj) k_i / k_j. Collected once per set and channel
// (they do not depend on the curve).
struct ClipPairs {
  std::vector<uint16_t> dark_code;
  std::vector<float> log_ratio;  // ln(k_i / k_j)
  std::vector<uint8_t> clipped;  // the brighter sample reads the top code
};

// One channel's fit: the samples (pixel indices) and the current log inverse response.
struct ChannelFit {
  int bgr = 0;
  std::vector<int> pixels;
  std::vector<double> g;       // ln f^-1 per code, in full-well units once normalised
  std::vector<double> weight;  // data weight per code (for the monotonic fit)
  ClipPairs clip_pairs;        // for the full-well normalisation
};

// Solves Debevec & Malik's weighted least squares for ln f^-1 on `knots` knots with the
// per-sample weights `weight_of(i, z)` (0 = unused), a second-difference smoothness term of
// weight `smoothness` (relative to the mean data weight per knot) and g(mid) = 0. The radiance
// of every sample pixel is eliminated (Schur complement: one dense knots x knots system).
// Returns ln f^-1 at every code and adds each code's data weight to *code_weight.
template <typename WeightOf>
std::vector<double> SolveWls(const WyckoffSet& set, const ChannelFit& fit, const KnotMap& map,
                             double smoothness, const WeightOf& weight_of,
                             std::vector<double>* code_weight) {
  const int K = map.knots;
  const int channels = set.images[0].channels();
  const size_t n_images = set.images.size();
  Eigen::MatrixXd s = Eigen::MatrixXd::Zero(K, K);
  Eigen::VectorXd rhs = Eigen::VectorXd::Zero(K);
  std::vector<double> ln_k(n_images);
  for (size_t i = 0; i < n_images; ++i) ln_k[i] = std::log(set.exposures[i]);
  std::vector<int> idx;
  std::vector<double> val;
  code_weight->assign(map.levels, 0.0);
  double total = 0;
  for (const int at : fit.pixels) {
    idx.clear();
    val.clear();
    double d = 0, dl = 0;
    for (size_t i = 0; i < n_images; ++i) {
      const int z = CodeAt(set.images[i], size_t(at) * channels + fit.bgr);
      const double w2 = weight_of(i, z);
      if (!(w2 > 0)) continue;
      int a;
      double t;
      map.Locate(z, &a, &t);
      // H_gg += w2 phi phi^T, b_g += w2 phi ln k; v = sum w2 phi.
      const double pa = 1 - t, pb = t;
      s(a, a) += w2 * pa * pa;
      s(a + 1, a + 1) += w2 * pb * pb;
      s(a, a + 1) += w2 * pa * pb;
      s(a + 1, a) += w2 * pa * pb;
      rhs(a) += w2 * pa * ln_k[i];
      rhs(a + 1) += w2 * pb * ln_k[i];
      idx.push_back(a);
      val.push_back(w2 * pa);
      idx.push_back(a + 1);
      val.push_back(w2 * pb);
      d += w2;
      dl += w2 * ln_k[i];
      (*code_weight)[z] += w2;
      total += w2;
    }
    if (!(d > 0)) continue;
    // v as distinct knots (codes repeat across images; interpolation weights may be 0).
    size_t m = 0;
    for (size_t p = 0; p < idx.size(); ++p) {
      if (val[p] == 0) continue;
      size_t q = 0;
      while (q < m && idx[q] != idx[p]) ++q;
      if (q == m) {
        idx[m] = idx[p];
        val[m++] = val[p];
      } else {
        val[q] += val[p];
      }
    }
    // Eliminate the pixel's log radiance: S -= v v^T / d, rhs -= v (sum w2 ln k) / d.
    for (size_t p = 0; p < m; ++p) {
      rhs(idx[p]) -= val[p] * dl / d;
      const double vp = val[p] / d;
      for (size_t q = 0; q < m; ++q) s(idx[p], idx[q]) -= vp * val[q];
    }
  }
  // Relative to the data weight per knot, and to the knot spacing (a second difference shrinks
  // with its square), so that one setting means the same for any bit depth.
  const double spacing = (K - 1) / 255.0;
  const double lambda =
      smoothness * std::max(total, 1.0) / K * spacing * spacing * spacing * spacing;
  for (int k = 1; k + 1 < K; ++k) {
    const int at[3] = {k - 1, k, k + 1};
    const double c[3] = {1, -2, 1};
    for (int p = 0; p < 3; ++p) {
      for (int q = 0; q < 3; ++q) s(at[p], at[q]) += lambda * c[p] * c[q];
    }
  }
  s((K - 1) / 2, (K - 1) / 2) += std::max(total, 1.0);  // g(middle) = 0
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(s);
  if (ldlt.info() != Eigen::Success) {
    throw RuntimeError("response fit", "the least-squares system is singular");
  }
  const Eigen::VectorXd knots = ldlt.solve(rhs);
  std::vector<double> g(map.levels);
  for (int z = 0; z < map.levels; ++z) {
    int a;
    double t;
    map.Locate(z, &a, &t);
    g[z] = (1 - t) * knots(a) + t * knots(a + 1);
  }
  return g;
}

// The clip level of a log table: ln f^-1 extrapolated one code beyond the last unclipped code
// by the mean slope over the last levels / 32 codes.
double ClipLogLevel(const std::vector<double>& g) {
  const int top = static_cast<int>(g.size()) - 1;
  const int h = std::max(1, static_cast<int>(g.size()) / 32);
  const int from = std::max(1, top - 1 - h);
  const double slope = (g[top - 1] - g[from]) / std::max(1, top - 1 - from);
  return g[top - 1] + std::max(0.0, slope);
}

ClipPairs CollectClipPairs(const WyckoffSet& set, int bgr, int levels) {
  const cv::Mat& first = set.images[0];
  const int channels = first.channels();
  const int top = levels - 1;
  const size_t n_images = set.images.size();
  std::vector<size_t> order(n_images);  // brightest first
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(),
            [&](size_t a, size_t b) { return set.exposures[a] > set.exposures[b]; });
  const size_t pixels = first.total();
  const size_t step = std::max<size_t>(1, pixels / 150000);
  const int lo = std::max(1, levels / 16), hi = top - levels / 16;
  ClipPairs pairs;
  for (size_t at = 0; at < pixels; at += step) {
    const int y = static_cast<int>(at / first.cols), x = static_cast<int>(at % first.cols);
    if (!set.mask.empty() && !set.mask(y, x)) continue;
    for (size_t a = 0; a + 1 < n_images; ++a) {
      const size_t i = order[a];
      const int zi = CodeAt(set.images[i], at * channels + bgr);
      if (zi < hi) continue;  // far from the clip
      for (size_t b = a + 1; b < n_images; ++b) {
        const size_t j = order[b];
        const int zj = CodeAt(set.images[j], at * channels + bgr);
        if (zj < lo || zj > hi) continue;
        pairs.dark_code.push_back(static_cast<uint16_t>(zj));
        pairs.log_ratio.push_back(
            static_cast<float>(std::log(set.exposures[i] / set.exposures[j])));
        pairs.clipped.push_back(zi == top);
        break;
      }
    }
  }
  return pairs;
}

// The clip level of one channel (ln f^-1 in the units of `g`, at the centre of the top code)
// measured rather than extrapolated: the light at which the predictions of clipped and unclipped
// samples are balanced (as many clipped samples below it as unclipped ones above) is where the
// top code starts, half a code below its centre. The balance point is unbiased only where the
// scene's light is evenly spread (with more pixels on one side, the prediction noise pushes
// more of them across): each prediction is weighted by the inverse of how many share its bin of
// width 0.005 in ln x, so that the weighted spread is flat. Returns false when fewer than 50
// clipped or unclipped samples lie within a factor 2 of the extrapolated level (then the
// caller extrapolates).
bool MeasureClipLogLevel(const ClipPairs& pairs, const std::vector<double>& g, double* clip_log) {
  const int levels = static_cast<int>(g.size()), top = levels - 1;
  const double guess = ClipLogLevel(g);
  constexpr double kBin = 0.005;
  const double half = std::log(2.0);
  const int bins = static_cast<int>(2 * half / kBin) + 1;
  std::vector<double> clipped(bins, 0.0), unclipped(bins, 0.0);
  for (size_t k = 0; k < pairs.dark_code.size(); ++k) {
    const double pred = g[pairs.dark_code[k]] + pairs.log_ratio[k] - guess;
    if (!(std::abs(pred) < half)) continue;
    const int bin = std::min(bins - 1, static_cast<int>((pred + half) / kBin));
    (pairs.clipped[k] ? clipped : unclipped)[bin] += 1;
  }
  double n_clipped = 0, n_unclipped = 0;
  for (int b = 0; b < bins; ++b) {
    n_clipped += clipped[b];
    n_unclipped += unclipped[b];
  }
  if (n_clipped < 50 || n_unclipped < 50) return false;
  // Weighted: each occupied bin counts once, split between clipped and unclipped.
  double above_unclipped = 0;
  for (int b = 0; b < bins; ++b) {
    const double n = clipped[b] + unclipped[b];
    if (n > 0) above_unclipped += unclipped[b] / n;
  }
  double below_clipped = 0;
  double threshold = half;
  for (int b = 0; b < bins; ++b) {
    const double n = clipped[b] + unclipped[b];
    if (!(n > 0)) continue;
    const double c = clipped[b] / n, u = unclipped[b] / n;
    // Within the bin the balance moves linearly from (C, U) to (C + c, U - u).
    if (below_clipped + c >= above_unclipped - u) {
      const double f = (c + u) > 0 ? (above_unclipped - below_clipped) / (c + u) : 0.5;
      threshold = -half + kBin * (b + std::clamp(f, 0.0, 1.0));
      break;
    }
    below_clipped += c;
    above_unclipped -= u;
  }
  threshold += guess;
  // Half a code above the threshold, at the slope the curve has there: the code steps
  // d(ln f^-1) over the last 8 unclipped codes, fitted by a line and taken at top - 1/4.
  const int n = std::min(8, top - 2);
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (int k = 0; k < n; ++k) {
    const double x = top - 1 - k - 0.5, y = g[top - 1 - k] - g[top - 2 - k];
    sx += x;
    sy += y;
    sxx += x * x;
    sxy += x * y;
  }
  const double den = n * sxx - sx * sx;
  const double b = den > 0 ? (n * sxy - sx * sy) / den : 0, a = (sy - b * sx) / n;
  const double slope = std::max(0.0, a + b * (top - 0.25));
  *clip_log = threshold + 0.5 * slope;
  return true;
}

}  // namespace

// Mann & Picard's certainty dp / d(ln f^-1) over +-h codes, scaled to peak 1 (95th percentile),
// 0 at the clipped end codes: the same rule as FinishResponse.
std::vector<float> LogSlopeCertainty(const std::vector<double>& f) {
  const int levels = static_cast<int>(f.size());
  const int h = std::max(2, levels / 32);
  std::vector<double> cert(levels, 0.0), positive;
  for (int q = 1; q < levels - 1; ++q) {
    const int a = std::max(1, q - h), b = std::min(levels - 2, q + h);
    if (b > a && f[a] > 0 && f[b] > f[a]) {
      cert[q] = (b - a) / std::log(f[b] / f[a]);
      positive.push_back(cert[q]);
    }
  }
  double peak = 0;
  if (!positive.empty()) {
    const size_t k = positive.size() * 95 / 100;
    std::nth_element(positive.begin(), positive.begin() + k, positive.end());
    peak = positive[k];
  }
  std::vector<float> out(levels, 0.0f);
  for (int q = 1; q < levels - 1; ++q) {
    out[q] = peak > 0 ? static_cast<float>(std::min(1.0, cert[q] / peak)) : 0.0f;
  }
  return out;
}

// Weighted pool-adjacent-violators: the least-squares non-decreasing fit of v with weights w.
void MakeNonDecreasing(std::vector<double>* v, const std::vector<double>& w) {
  std::vector<double> value, weight;
  std::vector<int> length;
  for (size_t p = 0; p < v->size(); ++p) {
    value.push_back((*v)[p]);
    weight.push_back(std::max(w[p], 1e-12));
    length.push_back(1);
    while (value.size() > 1 && value[value.size() - 2] > value.back()) {
      const double wt = weight[weight.size() - 2] + weight.back();
      const double merged =
          (value[value.size() - 2] * weight[weight.size() - 2] + value.back() * weight.back()) / wt;
      const int len = length[length.size() - 2] + length.back();
      value.pop_back();
      weight.pop_back();
      length.pop_back();
      value.back() = merged;
      weight.back() = wt;
      length.back() = len;
    }
  }
  size_t p = 0;
  for (size_t b = 0; b < value.size(); ++b) {
    for (int k = 0; k < length[b]; ++k) (*v)[p++] = value[b];
  }
}

ResponseNoise FitNoise(const WyckoffSet& set, const Response& response, int max_pixels);

ResponseNoise EstimateNoise(const WyckoffSet& set, const Response& response, int max_pixels) {
  set.Validate();
  return FitNoise(set, response, max_pixels);
}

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

std::vector<bool> NormaliseAtClip(Response* response, const WyckoffSet* set) {
  const int levels = response->levels();
  std::vector<bool> measured(response->channels(), false);
  if (levels < 4) return measured;
  for (int c = 0; c < response->channels(); ++c) {
    std::vector<float>& f = response->inverse[c];
    std::vector<double> g(levels);
    for (int p = 0; p < levels; ++p) g[p] = std::log(std::max(f[p], 1e-30f));
    double clip_log = ClipLogLevel(g);
    if (set != nullptr) {
      const ClipPairs pairs = CollectClipPairs(*set, response->channels() == 3 ? 2 - c : 0, levels);
      measured[c] = MeasureClipLogLevel(pairs, g, &clip_log);
    }
    const double clip = std::exp(clip_log);
    if (!(clip > 0) || !std::isfinite(clip)) continue;
    for (float& v : f) v = static_cast<float>(v / clip);
    f.back() = std::max(1.0f, f[levels - 2]);
  }
  response->normalisation = "full well: f^-1 = 1 at the top code in every channel";
  return measured;
}

ResponseEstimate EstimateResponseNoiseWls(const WyckoffSet& set, const NoiseWlsOptions& options) {
  set.Validate();
  if (options.samples_per_code < 1) throw InputError("--samples-per-code", "must be >= 1");
  if (!(options.smoothness > 0) || !std::isfinite(options.smoothness)) {
    throw InputError("--smoothness", "must be > 0");
  }
  if (options.max_iterations < 1) throw InputError("--max-iterations", "must be >= 1");
  const int bits = set.Bits();
  const int levels = 1 << bits, top = levels - 1;
  const cv::Mat& first = set.images[0];
  const int channels = first.channels();
  const KnotMap map{levels, std::min(levels, 1024)};

  ResponseEstimate estimate;
  Response& response = estimate.response;
  response.bits = bits;
  response.method = "noise-wls";
  response.inverse.assign(channels, std::vector<float>(levels));
  response.certainty.assign(channels, std::vector<float>(levels));

  // Every pixel's codes, for the observed-code record.
  std::vector<std::vector<double>> counts(channels, std::vector<double>(levels, 0.0));
  for (const cv::Mat& im : set.images) {
    for (int y = 0; y < im.rows; ++y) {
      const uint8_t* mask = set.mask.empty() ? nullptr : set.mask.ptr<uint8_t>(y);
      const size_t row = size_t(y) * im.cols;
      for (int x = 0; x < im.cols; ++x) {
        if (mask != nullptr && !mask[x]) continue;
        for (int c = 0; c < channels; ++c) {
          counts[channels == 3 ? 2 - c : 0][CodeAt(im, (row + x) * channels + c)] += 1;
        }
      }
    }
  }

  std::vector<std::vector<int>> samples = StratifiedSamples(set, levels, options.samples_per_code);
  std::vector<ChannelFit> fits(channels);
  for (int c = 0; c < channels; ++c) {
    ChannelFit& fit = fits[c];
    fit.bgr = channels == 3 ? 2 - c : 0;
    fit.pixels = std::move(samples[c]);
    fit.clip_pairs = CollectClipPairs(set, fit.bgr, levels);
    if (fit.pixels.size() < 2) {
      throw InputError("images", "channel " + std::to_string(c) +
                                     ": too few pixels are unclipped in two or more images");
    }
  }
  // Round 0: Debevec's hat weights. Later rounds: each sample weighted by its signal-to-noise
  // ratio x / sigma(x) under the noise model fitted to the set with the current response (the
  // inverse of its log-domain standard deviation), so that noisy dark codes and coarse codes
  // count for what they are worth.
  ResponseNoise noise;
  double change = 0;
  int iteration = 0;
  std::vector<bool> clip_measured(channels, false);
  for (; iteration < options.max_iterations; ++iteration) {
    change = 0;
    for (int c = 0; c < channels; ++c) {
      ChannelFit& fit = fits[c];
      std::vector<double> g;
      if (iteration == 0) {
        g = SolveWls(
            set, fit, map, options.smoothness,
            [&](size_t, int z) {
              const double hat = std::min(z, top - z) / (0.5 * top);
              return hat * hat;
            },
            &fit.weight);
      } else {
        std::vector<double> snr2(levels, 0.0);
        for (int z = 1; z < top; ++z) {
          const double x = std::exp(fit.g[z]);
          const double width = response.CodeWidth(c, z);
          const double var = noise.Variance(x, width);
          snr2[z] = var > 0 ? x * x / var : 0.0;
        }
        g = SolveWls(
            set, fit, map, options.smoothness, [&](size_t, int z) { return snr2[z]; }, &fit.weight);
      }
      // Monotonic in the log domain, weighted by the data each code had; then the full-well
      // normalisation (ln f^-1 = 0 at the clip).
      std::vector<double> w = fit.weight;
      for (double& v : w) v += 1e-9;
      MakeNonDecreasing(&g, w);
      double clip = ClipLogLevel(g);
      clip_measured[c] = MeasureClipLogLevel(fit.clip_pairs, g, &clip);
      for (double& v : g) v -= clip;
      g[top] = std::max(0.0, g[top - 1]);
      if (iteration > 0) {
        // The change where the data hold the curve: each code's move weighted by its share of
        // the data (capped at 1 from the median code weight up). A code with almost no weight
        // follows its neighbours through the smoothness term and moves with them.
        std::vector<double> held;
        for (int z = 1; z < top; ++z) {
          if (fit.weight[z] > 0) held.push_back(fit.weight[z]);
        }
        double median = 0;
        if (!held.empty()) {
          std::nth_element(held.begin(), held.begin() + held.size() / 2, held.end());
          median = held[held.size() / 2];
        }
        // The shape's change, not the scale's: the full-well level is measured from a histogram
        // of predictions and jitters by a few thousandths as the curve settles, which moves
        // every code alike (and is refined by each round); remove the median move first.
        std::vector<double> moves;
        for (int z = 1; z < top; ++z) {
          if (counts[c][z] >= options.min_count) moves.push_back(g[z] - fit.g[z]);
        }
        double shift = 0;
        if (!moves.empty()) {
          std::nth_element(moves.begin(), moves.begin() + moves.size() / 2, moves.end());
          shift = moves[moves.size() / 2];
        }
        for (int z = 1; z < top; ++z) {
          if (counts[c][z] < options.min_count || !(median > 0)) continue;
          const double share = std::min(1.0, fit.weight[z] / median);
          change = std::max(change, share * std::abs(g[z] - fit.g[z] - shift));
        }
      }
      fit.g = g;
      for (int z = 0; z < levels; ++z) response.inverse[c][z] = static_cast<float>(std::exp(g[z]));
      response.inverse[c][0] = 0;
    }
    // The noise model follows the first two rounds' curves and is then held, so that the
    // later rounds are a plain reweighting that settles.
    if (iteration < 2) noise = FitNoise(set, response, options.noise_pixels);
    if (iteration > 0 && change < options.tolerance) {
      ++iteration;
      break;
    }
  }
  noise = FitNoise(set, response, options.noise_pixels);
  estimate.iterations = iteration;
  estimate.final_change = change;
  estimate.converged = change < options.tolerance;
  estimate.raw_inverse = response.inverse;
  for (int c = 0; c < channels; ++c) {
    std::vector<double> f(response.inverse[c].begin(), response.inverse[c].end());
    response.certainty[c] = LogSlopeCertainty(f);
  }
  response.noise = noise;
  response.normalisation = "full well: f^-1 = 1 at the top code in every channel";
  estimate.clip_measured = clip_measured;
  RecordObservedCodes(counts, &estimate);
  return estimate;
}

void RecordObservedCodes(const std::vector<std::vector<double>>& counts,
                         ResponseEstimate* estimate) {
  Response& r = estimate->response;
  const int levels = r.levels();
  estimate->unobserved.assign(r.channels(), {});
  r.observed_runs.assign(r.channels(), {});
  estimate->lowest_observed.assign(r.channels(), -1);
  estimate->highest_observed.assign(r.channels(), -1);
  for (int c = 0; c < r.channels(); ++c) {
    std::vector<int>& runs = r.observed_runs[c];
    for (int p = 0; p < levels; ++p) {
      const bool seen = counts[c][p] > 0;
      if (!seen) {
        estimate->unobserved[c].push_back(p);
        continue;
      }
      if (estimate->lowest_observed[c] < 0) estimate->lowest_observed[c] = p;
      estimate->highest_observed[c] = p;
      if (!runs.empty() && runs.back() == p - 1) {
        runs.back() = p;
      } else {
        runs.push_back(p);
        runs.push_back(p);
      }
    }
  }
}

std::vector<std::string> AssessEstimate(const ResponseEstimate& estimate) {
  std::vector<std::string> warnings;
  const Response& r = estimate.response;
  const int levels = r.levels(), top = levels - 1;
  if (!estimate.converged) {
    warnings.push_back("the " + r.method + " fit did not converge (" +
                       std::to_string(estimate.iterations) + " iterations, last change " +
                       std::to_string(estimate.final_change) + ")");
  }
  const char* names = r.channels() == 3 ? "RGB" : "Y";
  for (int c = 0; c < r.channels(); ++c) {
    const int lo =
        c < static_cast<int>(estimate.lowest_observed.size()) ? estimate.lowest_observed[c] : -1;
    const int hi =
        c < static_cast<int>(estimate.highest_observed.size()) ? estimate.highest_observed[c] : -1;
    if (lo < 0) continue;
    // Narrow: the set never comes near the clip (the scale and the bright codes are
    // extrapolated), or never reaches the dark codes, or leaves many codes unseen in between.
    const int unseen =
        c < static_cast<int>(estimate.unobserved.size()) ? int(estimate.unobserved[c].size()) : 0;
    if (hi < top - levels / 16 || lo > levels / 8 || unseen > levels / 4) {
      warnings.push_back(std::string("channel ") + names[c] + ": narrow fit, codes " +
                         std::to_string(lo) + ".." + std::to_string(hi) + " observed (" +
                         std::to_string(unseen) + " of " + std::to_string(levels) +
                         " never seen, extrapolated)");
    }
  }
  return warnings;
}

std::vector<double> WhiteBalanceGains(const cv::Mat& light, const cv::Mat1f& certainty,
                                      const cv::Rect& patch) {
  if (light.empty() || light.depth() != CV_32F || light.channels() != 3) {
    throw InputError("white balance", "needs a 3-channel radiance image");
  }
  const cv::Rect all(0, 0, light.cols, light.rows);
  const cv::Rect area = patch.area() > 0 ? (patch & all) : all;
  if (area.area() <= 0) throw InputError("--grey-patch", "lies outside the image");
  // Geometric means of each channel over the area's certain pixels (grey-world over the whole
  // image; a grey card's patch: its own mean), then gains making them equal, green kept.
  double sum[3] = {0, 0, 0};
  long long n = 0;
  for (int y = area.y; y < area.y + area.height; ++y) {
    const cv::Vec3f* q = light.ptr<cv::Vec3f>(y);
    for (int x = area.x; x < area.x + area.width; ++x) {
      if (!certainty.empty() && !(certainty(y, x) > 0)) continue;
      const cv::Vec3f v = q[x];
      if (!(v[0] > 0 && v[1] > 0 && v[2] > 0)) continue;
      for (int c = 0; c < 3; ++c) sum[c] += std::log(v[c]);
      ++n;
    }
  }
  if (n == 0) throw InputError("white balance", "no certain pixel with light in every channel");
  // B G R in memory; gains in R G B order.
  const double mean_b = sum[0] / n, mean_g = sum[1] / n, mean_r = sum[2] / n;
  return {std::exp(mean_g - mean_r), 1.0, std::exp(mean_g - mean_b)};
}

void ApplyWhiteBalance(Response* response, const std::vector<double>& gains,
                       const std::string& method) {
  if (static_cast<int>(gains.size()) != response->channels()) {
    throw InputError("white balance", "needs one gain per channel");
  }
  for (int c = 0; c < response->channels(); ++c) {
    if (!(gains[c] > 0) || !std::isfinite(gains[c])) {
      throw InputError("white balance", "gains must be finite and > 0");
    }
    for (float& v : response->inverse[c]) v = static_cast<float>(v * gains[c]);
  }
  if (response->white_balance_gains.empty()) {
    response->white_balance_gains = gains;
  } else {
    for (int c = 0; c < response->channels(); ++c) response->white_balance_gains[c] *= gains[c];
  }
  response->white_balance = method;
}

}  // namespace hdr3d

// The default response estimate (EstimateResponseNoiseWls, response_estimation.h): Debevec &
// Malik's least squares on stratified samples, reweighted by the noise model fitted to the set.
// The full-well normalisation is in full_well.cc, the noise fit in noise_fit.cc.

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "hdr3d/core/error.h"
#include "hdr3d/photometric/response_estimation.h"
#include "hdr3d/photometric/response_fit_detail.h"

namespace hdr3d {

using namespace response_detail;  // NOLINT: the pieces this estimate shares with its parts

namespace {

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

}  // namespace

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

}  // namespace hdr3d

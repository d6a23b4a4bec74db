// The full-well normalisation (NormaliseAtClip, response_estimation.h): each channel's clip
// level, measured from the set where it shows enough pixels near it, else extrapolated.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <vector>

#include "hdr3d/photometric/response_estimation.h"
#include "hdr3d/photometric/response_fit_detail.h"

namespace hdr3d {

using namespace response_detail;  // NOLINT: this file implements the clip-level pieces

namespace response_detail {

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

}  // namespace response_detail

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

}  // namespace hdr3d

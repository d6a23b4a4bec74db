// Building blocks every estimation method shares (response_estimation.h): the monotonic fit of
// a table and Mann & Picard's certainty of a response table.

#include <algorithm>
#include <cmath>
#include <vector>

#include "hdr3d/photometric/response_estimation.h"

namespace hdr3d {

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

}  // namespace hdr3d

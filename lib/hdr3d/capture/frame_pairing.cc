#include "hdr3d/capture/frame_pairing.h"

#include <cmath>
#include <cstdlib>

namespace hdr3d::capture {

void SkewStats::Add(int64_t skew_us) {
  const int64_t a = std::llabs(skew_us);
  ++count;
  sum_abs_us += static_cast<double>(a);
  sum_sq_us += static_cast<double>(a) * static_cast<double>(a);
  if (a > max_abs_us) max_abs_us = a;
}

double SkewStats::rms_us() const { return count ? std::sqrt(sum_sq_us / count) : 0; }

std::vector<int64_t> NearestPairs(const std::vector<int64_t>& a, const std::vector<int64_t>& b,
                                  int64_t tolerance_us, SkewStats* stats) {
  std::vector<int64_t> out(a.size(), -1);
  size_t j = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    // b is sorted: advance while the next element is at least as near.
    while (j + 1 < b.size() && std::llabs(b[j + 1] - a[i]) <= std::llabs(b[j] - a[i])) ++j;
    if (j < b.size() && std::llabs(b[j] - a[i]) <= tolerance_us) {
      out[i] = static_cast<int64_t>(j);
      if (stats) stats->Add(b[j] - a[i]);
    }
  }
  return out;
}

}  // namespace hdr3d::capture

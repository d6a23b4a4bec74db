#pragma once
// Pairing two time-stamped streams as TUM RGB-D's associate.py pairs them: every (a, b) with
// |t_a - t_b| < max_difference_s is a candidate; candidates are taken greedily in order of
// increasing difference, each entry used once; the result is sorted by a's time. Used for colour
// and depth frames (capture/dataset_lists.h) and for estimated and true poses (eval/trajectory.h).

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

namespace hdr3d {

struct TimePair {
  size_t a = 0, b = 0;  // indices into the two lists
  double difference_s = 0;
};

inline std::vector<TimePair> AssociateTimes(const std::vector<double>& a,
                                            const std::vector<double>& b, double max_difference_s) {
  // Candidates by a sweep over b sorted by time (30 Hz streams: a window of a few entries).
  std::vector<size_t> order_b(b.size());
  for (size_t i = 0; i < b.size(); ++i) order_b[i] = i;
  std::stable_sort(order_b.begin(), order_b.end(), [&](size_t x, size_t y) { return b[x] < b[y]; });
  std::vector<TimePair> candidates;
  for (size_t i = 0; i < a.size(); ++i) {
    const double t = a[i];
    auto lo = std::lower_bound(order_b.begin(), order_b.end(), t - max_difference_s,
                               [&](size_t j, double v) { return b[j] < v; });
    for (auto it = lo; it != order_b.end() && b[*it] <= t + max_difference_s; ++it) {
      const double difference = std::abs(b[*it] - t);
      if (difference < max_difference_s) candidates.push_back({i, *it, difference});
    }
  }
  std::stable_sort(candidates.begin(), candidates.end(), [](const TimePair& x, const TimePair& y) {
    return x.difference_s < y.difference_s;
  });
  std::vector<bool> used_a(a.size()), used_b(b.size());
  std::vector<TimePair> out;
  for (const TimePair& c : candidates) {
    if (used_a[c.a] || used_b[c.b]) continue;
    used_a[c.a] = used_b[c.b] = true;
    out.push_back(c);
  }
  std::sort(out.begin(), out.end(), [&](const TimePair& x, const TimePair& y) {
    return a[x.a] < a[y.a] || (a[x.a] == a[y.a] && x.a < y.a);
  });
  return out;
}

}  // namespace hdr3d

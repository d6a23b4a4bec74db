#pragma once
// Eq. 8 at one pixel, with the surface guard: the one definition that MergeDepth (over
// exposures, merge_depth.cc) and TemporalDepthFilter (over time, depth_filter.cc) share. Internal
// to depth/ (not part of the library's interface).

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <type_traits>

namespace hdr3d {
namespace eq8 {

// A double certainty (a sum of float ones) as a float: saturated at FLT_MAX, never infinite.
inline float SaturatedFloat(double v) {
  return static_cast<float>(std::min(v, double(std::numeric_limits<float>::max())));
}

// Two distance estimates z (metres) lie on one surface when they differ by at most
// `consistency_sigmas` combined standard deviations, sigma(z) = sigma_1m * z^2
// (DepthModel::DistanceSigmaM); k2 = consistency_sigmas^2. `z` is the candidate, `z_anchor` the
// estimate it is compared with.
template <class Real>
inline bool SameSurface(Real z, Real z_anchor, Real sigma_1m, Real k2) {
  const Real s = sigma_1m * z * z, s_anchor = sigma_1m * z_anchor * z_anchor;
  const Real d = z - z_anchor;
  return d * d <= k2 * (s * s + s_anchor * s_anchor);
}

// What to do with an estimate that lies on another surface than the anchor's.
enum class OtherSurface {
  kSkip,  // leave it out and go on (exposures of one instant: each is judged on its own)
  kStop,  // stop there (a sequence, newest first: the surface changed, older frames are stale)
};

template <class Real>
struct Merged {
  Real depth_m = 0;    // eq. 8: sum c_i z_i / sum c_i over the joined estimates; 0: none
  Real certainty = 0;  // sum c_i
  int joined = 0;      // sum of the joined estimates' counts
};

// Eq. 8 over the estimates i in [begin, n) that have depth (z > 0, c > 0) and lie on the surface
// of estimate `anchor` (in [begin, n), with depth; it always joins), in the order of i, with the
// sums in `Real`. `estimate(i, &z, &c, &count)` reads estimate i. When only the anchor joins, it
// is returned exactly (not through c z / c, which can round in float).
template <class Real, class Estimate>
inline Merged<Real> MergeAtPixel(const Estimate& estimate, size_t begin, size_t anchor, size_t n,
                                 Real sigma_1m, Real k2, OtherSurface other) {
  float z_anchor = 0, c_anchor = 0;
  int count_anchor = 0;
  estimate(anchor, &z_anchor, &c_anchor, &count_anchor);
  Merged<Real> m;
  Real sum_c = 0, sum_cz = 0;
  size_t estimates = 0;
  for (size_t i = begin; i < n; ++i) {
    float z = z_anchor, c = c_anchor;
    int count = count_anchor;
    if (i != anchor) {  // (the anchor lies on its own surface)
      estimate(i, &z, &c, &count);
      if (!(z > 0 && c > 0)) continue;  // a hole: skipped in both modes
      if (!SameSurface<Real>(z, z_anchor, sigma_1m, k2)) {
        if (other == OtherSurface::kStop) break;
        continue;
      }
    }
    sum_c += c;
    sum_cz += Real(c) * Real(z);
    m.joined += count;
    ++estimates;
  }
  if (estimates == 1) {
    m.depth_m = z_anchor, m.certainty = c_anchor;
  } else {
    m.depth_m = sum_cz / sum_c, m.certainty = sum_c;
    if constexpr (std::is_same_v<Real, float>) {
      // Float sums of extreme finite estimates (c or z near 3.4e38, or products below the
      // smallest float) overflow or underflow: then the pixel is merged again in double, its
      // certainty saturated at FLT_MAX. Ordinary pixels never take this branch.
      if (!(m.depth_m > 0 && m.depth_m <= std::numeric_limits<float>::max() &&
            m.certainty <= std::numeric_limits<float>::max())) {
        const Merged<double> d =
            MergeAtPixel<double>(estimate, begin, anchor, n, double(sigma_1m), double(k2), other);
        m.depth_m = static_cast<float>(d.depth_m);
        m.certainty = SaturatedFloat(d.certainty);
        m.joined = d.joined;
      }
    }
  }
  return m;
}

}  // namespace eq8
}  // namespace hdr3d

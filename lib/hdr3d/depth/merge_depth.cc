#include "hdr3d/depth/merge_depth.h"

#include <cmath>

#include "hdr3d/core/error.h"

namespace hdr3d {

DepthMap MergeDepth(const std::vector<DepthMap>& maps, const DepthModel& model,
                    const MergeDepthOptions& options) {
  if (maps.empty()) throw InputError("depth maps", "need at least one");
  const cv::Size size = maps[0].depth_m.size();
  for (size_t i = 0; i < maps.size(); ++i) {
    if (maps[i].depth_m.size() != size || maps[i].certainty.size() != size) {
      throw InputError("depth maps", "map " + std::to_string(i) + " differs in size");
    }
  }
  if (maps.size() > 255) throw InputError("depth maps", "at most 255 maps");
  const double sigma_1m = model.encoding == DepthModel::Encoding::kDisparity
                              ? options.disparity_sigma_codes * std::abs(model.alpha)
                              : model.sigma_at_1m_m;
  const double k2 = options.consistency_sigmas * options.consistency_sigmas;
  const size_t n = maps.size();
  DepthMap out;
  out.depth_m.create(size);
  out.certainty.create(size);
  out.count.create(size);
  out.model = model.Describe();
  if (n == 2 && options.rule == MergeDepthOptions::Rule::kCertaintyWeighted) {
    // The common case (a light and a dark exposure) without the per-input indirection: the same
    // arithmetic as the general loop below, in float.
    const float s1 = static_cast<float>(sigma_1m), k2f = static_cast<float>(k2);
    for (int y = 0; y < size.height; ++y) {
      const float *za = maps[0].depth_m[y], *ca = maps[0].certainty[y];
      const float *zb = maps[1].depth_m[y], *cb = maps[1].certainty[y];
      float* oz = out.depth_m[y];
      float* oc = out.certainty[y];
      uint8_t* on = out.count[y];
      for (int x = 0; x < size.width; ++x) {
        const bool va = za[x] > 0 && ca[x] > 0, vb = zb[x] > 0 && cb[x] > 0;
        if (va && vb) {
          const float sa = s1 * za[x] * za[x], sb = s1 * zb[x] * zb[x];
          const float d = za[x] - zb[x];
          if (d * d <= k2f * (sa * sa + sb * sb)) {
            const float sum = ca[x] + cb[x];
            oz[x] = (ca[x] * za[x] + cb[x] * zb[x]) / sum;  // eq. 8
            oc[x] = sum;
            on[x] = 2;
          } else {  // two surfaces: the more certain one
            const bool a_wins = ca[x] >= cb[x];
            oz[x] = a_wins ? za[x] : zb[x];
            oc[x] = a_wins ? ca[x] : cb[x];
            on[x] = 1;
          }
        } else if (va || vb) {
          oz[x] = va ? za[x] : zb[x];
          oc[x] = va ? ca[x] : cb[x];
          on[x] = 1;
        } else {
          oz[x] = oc[x] = 0;
          on[x] = 0;
        }
      }
    }
    return out;
  }
  std::vector<const float*> z(n), c(n);
  for (int y = 0; y < size.height; ++y) {
    for (size_t i = 0; i < n; ++i) {
      z[i] = maps[i].depth_m[y];
      c[i] = maps[i].certainty[y];
    }
    float* oz = out.depth_m[y];
    float* oc = out.certainty[y];
    uint8_t* on = out.count[y];
    for (int x = 0; x < size.width; ++x) {
      if (options.rule == MergeDepthOptions::Rule::kFirstValid) {
        oz[x] = 0;
        oc[x] = 0;
        on[x] = 0;
        for (size_t i = 0; i < n; ++i) {
          if (z[i][x] > 0 && c[i][x] > 0) {
            oz[x] = z[i][x];
            oc[x] = c[i][x];
            on[x] = 1;
            break;
          }
        }
        continue;
      }
      // The most certain estimate anchors the pixel.
      int best = -1;
      for (size_t i = 0; i < n; ++i) {
        if (z[i][x] > 0 && c[i][x] > 0 && (best < 0 || c[i][x] > c[best][x])) {
          best = static_cast<int>(i);
        }
      }
      if (best < 0) {
        oz[x] = oc[x] = 0;
        on[x] = 0;
        continue;
      }
      const double zb = z[best][x];
      const double sb = sigma_1m * zb * zb;
      double sum_c = 0, sum_cz = 0;
      int joined = 0;
      for (size_t i = 0; i < n; ++i) {
        const double zi = z[i][x], ci = c[i][x];
        if (!(zi > 0 && ci > 0)) continue;
        const double si = sigma_1m * zi * zi;
        const double d = zi - zb;
        if (d * d > k2 * (si * si + sb * sb)) continue;  // another surface: do not average
        sum_c += ci;
        sum_cz += ci * zi;
        ++joined;
      }
      oz[x] = static_cast<float>(sum_cz / sum_c);  // eq. 8
      oc[x] = static_cast<float>(sum_c);
      on[x] = static_cast<uint8_t>(joined);
    }
  }
  return out;
}

}  // namespace hdr3d

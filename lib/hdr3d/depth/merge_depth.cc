#include "hdr3d/depth/merge_depth.h"

#include <cmath>

#include "hdr3d/core/error.h"
#include "hdr3d/depth/eq8.h"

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
  const double sigma_1m = model.SigmaAt1mM(options.disparity_sigma_codes);
  const double k2 = options.consistency_sigmas * options.consistency_sigmas;
  const size_t n = maps.size();
  DepthMap out;
  out.depth_m.create(size);
  out.certainty.create(size);
  out.count.create(size);
  out.model = model.Describe();
  const eq8::OtherSurface skip = eq8::OtherSurface::kSkip;
  if (n == 2 && options.rule == MergeDepthOptions::Rule::kCertaintyWeighted) {
    // The common case (a light and a dark exposure) without the per-input indirection, in float.
    const float s1 = static_cast<float>(sigma_1m), k2f = static_cast<float>(k2);
    for (int y = 0; y < size.height; ++y) {
      const float* z[2] = {maps[0].depth_m[y], maps[1].depth_m[y]};
      const float* c[2] = {maps[0].certainty[y], maps[1].certainty[y]};
      float* oz = out.depth_m[y];
      float* oc = out.certainty[y];
      uint8_t* on = out.count[y];
      for (int x = 0; x < size.width; ++x) {
        // Loaded once (the output rows could alias the inputs for all the compiler knows).
        const float zv[2] = {z[0][x], z[1][x]}, cv[2] = {c[0][x], c[1][x]};
        const bool va = zv[0] > 0 && cv[0] > 0, vb = zv[1] > 0 && cv[1] > 0;
        if (!va && !vb) {
          oz[x] = oc[x] = 0;
          on[x] = 0;
          continue;
        }
        const size_t anchor = va && (!vb || cv[0] >= cv[1]) ? 0 : 1;  // the more certain
        const eq8::Merged<float> m =
            eq8::MergeAtPixel<float>([&](size_t i, float* zi, float* ci,
                                         int* count) { *zi = zv[i], *ci = cv[i], *count = 1; },
                                     0, anchor, 2, s1, k2f, skip);
        oz[x] = m.depth_m;
        oc[x] = m.certainty;
        on[x] = static_cast<uint8_t>(m.joined);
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
      const eq8::Merged<double> m =
          eq8::MergeAtPixel<double>([&](size_t i, float* zi, float* ci,
                                        int* count) { *zi = z[i][x], *ci = c[i][x], *count = 1; },
                                    0, static_cast<size_t>(best), n, sigma_1m, k2, skip);
      oz[x] = static_cast<float>(m.depth_m);
      oc[x] = eq8::SaturatedFloat(m.certainty);
      on[x] = static_cast<uint8_t>(m.joined);
    }
  }
  return out;
}

}  // namespace hdr3d

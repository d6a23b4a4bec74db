#include "hdr3d/depth/depth_filter.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "hdr3d/core/error.h"
#include "hdr3d/depth/eq8.h"

namespace hdr3d {
namespace {

void CheckSigmas(double consistency_sigmas, double disparity_sigma_codes, const char* what) {
  if (!std::isfinite(consistency_sigmas) || !(consistency_sigmas > 0) ||
      !std::isfinite(disparity_sigma_codes) || !(disparity_sigma_codes > 0)) {
    throw InputError(what, "consistency_sigmas and disparity_sigma_codes must be > 0");
  }
}

struct Neighbour {
  int dx, dy;
  float w;  // inverse depth, 1/m
  float z, certainty;
  double weight;
};

}  // namespace

DepthMap FillHoles(const DepthMap& map, const DepthModel& model, const FillHolesOptions& options) {
  if (options.radius_px < 1 || options.radius_px > 32) {
    throw InputError("fill holes", "radius_px must be 1..32");
  }
  CheckSigmas(options.consistency_sigmas, options.disparity_sigma_codes, "fill holes");
  if (!(options.min_valid_fraction > 0) || !(options.min_valid_fraction <= 1) ||
      !std::isfinite(options.certainty_factor) || !(options.certainty_factor > 0)) {
    throw InputError("fill holes", "min_valid_fraction must be in (0, 1], certainty_factor > 0");
  }
  if (map.certainty.size() != map.depth_m.size() ||
      (!map.count.empty() && map.count.size() != map.depth_m.size())) {
    throw InputError("fill holes", "depth map planes differ in size");
  }
  const int r = options.radius_px;
  const int rows = map.depth_m.rows, cols = map.depth_m.cols;
  const double s = model.SigmaAt1mM(options.disparity_sigma_codes);
  const double tolerance = options.consistency_sigmas * s;  // in inverse depth, 1/m
  const int side = 2 * r + 1;
  const size_t min_neighbours =
      std::max<size_t>(3, static_cast<size_t>(std::ceil(options.min_valid_fraction * side * side)));
  // Gaussian applicability, sigma = r / 2.
  std::vector<double> applicability(side * side);
  const double inv_two_sigma2 = 1.0 / (2.0 * (r / 2.0) * (r / 2.0));
  for (int dy = -r; dy <= r; ++dy) {
    for (int dx = -r; dx <= r; ++dx) {
      applicability[(dy + r) * side + dx + r] = std::exp(-(dx * dx + dy * dy) * inv_two_sigma2);
    }
  }
  DepthMap out;
  out.depth_m = map.depth_m.clone();
  out.certainty = map.certainty.clone();
  if (map.count.empty()) {
    out.count = cv::Mat1b(map.depth_m.size(), uint8_t(0));
    out.count.setTo(1, map.depth_m > 0);
  } else {
    out.count = map.count.clone();
  }
  out.model = map.model;
  std::vector<Neighbour> neighbours;
  neighbours.reserve(side * side);
  for (int y = 0; y < rows; ++y) {
    for (int x = 0; x < cols; ++x) {
      if (map.depth_m(y, x) > 0) continue;
      neighbours.clear();
      int quadrants = 0;
      for (int dy = std::max(-r, -y); dy <= std::min(r, rows - 1 - y); ++dy) {
        const float* z = map.depth_m[y + dy];
        const float* c = map.certainty[y + dy];
        for (int dx = std::max(-r, -x); dx <= std::min(r, cols - 1 - x); ++dx) {
          const float zi = z[x + dx], ci = c[x + dx];
          if (!(zi > 0 && ci > 0)) continue;
          neighbours.push_back(
              {dx, dy, 1.0f / zi, zi, ci, ci * applicability[(dy + r) * side + dx + r]});
          // Quadrants, each offset in exactly one: (+x, +y], (-x, +y], ...
          const int q = dx > 0 && dy >= 0 ? 0 : dx <= 0 && dy > 0 ? 1 : dx < 0 && dy <= 0 ? 2 : 3;
          quadrants |= 1 << q;
        }
      }
      if (neighbours.size() < min_neighbours) continue;
      if (__builtin_popcount(quadrants) < 3) continue;
      // Weighted least squares plane in inverse depth: normal equations.
      double sw = 0, sx = 0, sy = 0, sxx = 0, sxy = 0, syy = 0, sv = 0, sxv = 0, syv = 0;
      for (const Neighbour& n : neighbours) {
        const double w = n.weight, dx = n.dx, dy = n.dy, v = n.w;
        sw += w;
        sx += w * dx;
        sy += w * dy;
        sxx += w * dx * dx;
        sxy += w * dx * dy;
        syy += w * dy * dy;
        sv += w * v;
        sxv += w * dx * v;
        syv += w * dy * v;
      }
      // Cramer's rule on [sw sx sy; sx sxx sxy; sy sxy syy] (a b c) = (sv sxv syv).
      const double det =
          sw * (sxx * syy - sxy * sxy) - sx * (sx * syy - sxy * sy) + sy * (sx * sxy - sxx * sy);
      if (!(std::abs(det) > 1e-9 * sw * sw * sw)) continue;  // degenerate (collinear) support
      const double a = (sv * (sxx * syy - sxy * sxy) - sx * (sxv * syy - sxy * syv) +
                        sy * (sxv * sxy - sxx * syv)) /
                       det;
      const double b =
          (sw * (sxv * syy - syv * sxy) - sv * (sx * syy - sxy * sy) + sy * (sx * syv - sxv * sy)) /
          det;
      const double c =
          (sw * (sxx * syv - sxy * sxv) - sx * (sx * syv - sxv * sy) + sv * (sx * sxy - sxx * sy)) /
          det;
      bool consistent = true;
      float z_lo = neighbours[0].z, z_hi = neighbours[0].z, c_min = neighbours[0].certainty;
      for (const Neighbour& n : neighbours) {
        if (std::abs(n.w - (a + b * n.dx + c * n.dy)) > tolerance) {
          consistent = false;
          break;
        }
        z_lo = std::min(z_lo, n.z);
        z_hi = std::max(z_hi, n.z);
        c_min = std::min(c_min, n.certainty);
      }
      if (!consistent || !(a > 0)) continue;
      const double z_fill = 1.0 / a;
      if (z_fill < z_lo || z_fill > z_hi) continue;  // interpolate, never extrapolate
      out.depth_m(y, x) = static_cast<float>(z_fill);
      out.certainty(y, x) = static_cast<float>(options.certainty_factor * c_min);
      out.count(y, x) = 0;
    }
  }
  return out;
}

TemporalDepthFilter::TemporalDepthFilter(const DepthModel& model,
                                         const TemporalFilterOptions& options)
    : options_(options),
      sigma_1m_(model.SigmaAt1mM(options.disparity_sigma_codes)),
      model_(model.Describe()) {
  if (options.window_frames < 2 || options.window_frames > 255) {
    throw InputError("temporal filter", "window_frames must be 2..255");
  }
  CheckSigmas(options.consistency_sigmas, options.disparity_sigma_codes, "temporal filter");
}

DepthMap TemporalDepthFilter::Add(const DepthMap& map) {
  if (map.certainty.size() != map.depth_m.size() ||
      (!map.count.empty() && map.count.size() != map.depth_m.size())) {
    throw InputError("temporal filter", "depth map planes differ in size");
  }
  if (!window_.empty() && map.depth_m.size() != window_.front().depth_m.size()) {
    throw InputError("temporal filter", "map differs in size from the sequence's first");
  }
  DepthMap stored;
  stored.depth_m = map.depth_m.clone();
  stored.certainty = map.certainty.clone();
  if (!map.count.empty()) stored.count = map.count.clone();
  window_.push_front(std::move(stored));
  if (static_cast<int>(window_.size()) > options_.window_frames) window_.pop_back();

  const cv::Size size = map.depth_m.size();
  const size_t n = window_.size();
  const double k2 = options_.consistency_sigmas * options_.consistency_sigmas;
  DepthMap out;
  out.depth_m.create(size);
  out.certainty.create(size);
  out.count.create(size);
  out.model = map.model.empty() ? model_ : map.model;
  std::vector<const float*> z(n), c(n);
  std::vector<const uint8_t*> counts(n);
  for (int y = 0; y < size.height; ++y) {
    for (size_t j = 0; j < n; ++j) {
      z[j] = window_[j].depth_m[y];
      c[j] = window_[j].certainty[y];
      counts[j] = window_[j].count.empty() ? nullptr : window_[j].count[y];
    }
    float* oz = out.depth_m[y];
    float* oc = out.certainty[y];
    uint8_t* on = out.count[y];
    for (int x = 0; x < size.width; ++x) {
      const size_t last = options_.hold_missing ? n : 1;  // where an anchor may be found
      size_t anchor = n;
      for (size_t j = 0; j < last; ++j) {
        if (z[j][x] > 0 && c[j][x] > 0) {
          anchor = j;
          break;
        }
      }
      if (anchor == n) {
        oz[x] = oc[x] = 0;
        on[x] = 0;
        continue;
      }
      const eq8::Merged<double> m = eq8::MergeAtPixel<double>(
          [&](size_t j, float* zj, float* cj, int* count) {
            *zj = z[j][x], *cj = c[j][x], *count = counts[j] ? counts[j][x] : 1;
          },
          anchor, anchor, n, sigma_1m_, k2, eq8::OtherSurface::kStop);
      oz[x] = static_cast<float>(m.depth_m);
      oc[x] = eq8::SaturatedFloat(m.certainty);
      const int joined = m.joined;
      on[x] = static_cast<uint8_t>(std::min(joined, 255));
    }
  }
  return out;
}

}  // namespace hdr3d

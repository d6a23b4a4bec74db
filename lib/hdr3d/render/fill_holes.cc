#include "hdr3d/render/fill_holes.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <opencv2/core.hpp>
#include <vector>

#include "hdr3d/core/error.h"

namespace hdr3d {
namespace render_detail {

// Hole filling by a guarded normalised convolution (see render.h). Reads the rendered planes,
// writes only pixels that had no point. Returns how many it filled.
size_t FillRenderHoles(int radius, double tolerance, RenderResult* r) {
  static constexpr int kLines[4][2] = {{1, 0}, {0, 1}, {1, 1}, {1, -1}};
  const int h = r->depth.depth_m.rows, w = r->depth.depth_m.cols;
  const cv::Mat1f depth = r->depth.depth_m.clone(), certainty = r->depth.certainty.clone();
  const cv::Mat3f light = r->radiance.light.clone();
  const cv::Mat1f light_certainty = r->radiance.certainty.clone();
  const int side = 2 * radius + 1;
  const double sigma = radius / 2.0;
  std::vector<double> applicability(side * side);
  for (int dy = -radius; dy <= radius; ++dy) {
    for (int dx = -radius; dx <= radius; ++dx) {
      applicability[(dy + radius) * side + dx + radius] =
          std::exp(-(dx * dx + dy * dy) / (2 * sigma * sigma));
    }
  }
  size_t filled = 0;
  for (int y = 0; y < h; ++y) {
    const int y0 = std::max(0, y - radius), y1 = std::min(h - 1, y + radius);
    for (int x = 0; x < w; ++x) {
      if (depth(y, x) > 0) continue;
      const int x0 = std::max(0, x - radius), x1 = std::min(w - 1, x + radius);
      // Enclosed: along a row, a column or a diagonal through the hole, rendered pixels lie on
      // both sides within the radius (so the hole is inside a surface, not beyond an outline).
      bool enclosed = false;
      for (const auto& step : kLines) {
        bool ahead = false, behind = false;
        for (int k = 1; k <= radius; ++k) {
          const int xa = x + k * step[0], ya = y + k * step[1];
          const int xb = x - k * step[0], yb = y - k * step[1];
          ahead |= xa >= 0 && xa < w && ya >= 0 && ya < h && depth(ya, xa) > 0;
          behind |= xb >= 0 && xb < w && yb >= 0 && yb < h && depth(yb, xb) > 0;
        }
        enclosed |= ahead && behind;
      }
      if (!enclosed) continue;
      // One surface: every rendered pixel of the window within the tolerance of the nearest.
      float z_min = std::numeric_limits<float>::infinity(), z_max = 0;
      for (int yy = y0; yy <= y1; ++yy) {
        for (int xx = x0; xx <= x1; ++xx) {
          const float z = depth(yy, xx);
          if (z <= 0) continue;
          z_min = std::min(z_min, z);
          z_max = std::max(z_max, z);
        }
      }
      if (z_max > z_min * (1 + tolerance)) continue;  // two surfaces: do not cross the edge
      double sa = 0, sc = 0, scz = 0, sl = 0, slq[3] = {0, 0, 0};
      for (int yy = y0; yy <= y1; ++yy) {
        for (int xx = x0; xx <= x1; ++xx) {
          const double a = applicability[(yy - y + radius) * side + xx - x + radius];
          sa += a;
          const float z = depth(yy, xx);
          if (z <= 0) continue;
          const double ac = a * certainty(yy, xx);
          sc += ac;
          scz += ac * z;
          const double al = a * light_certainty(yy, xx);
          if (al > 0) {
            sl += al;
            for (int c = 0; c < 3; ++c) slq[c] += al * light(yy, xx)[c];
          }
        }
      }
      if (!(sc > 0)) continue;
      // Normalised convolution: value = sum(a c x) / sum(a c), certainty = sum(a c) / sum(a)
      // with sum(a) over the window's pixels inside the image.
      r->depth.depth_m(y, x) = static_cast<float>(scz / sc);
      r->depth.certainty(y, x) = static_cast<float>(sc / sa);
      if (sl > 0) {
        cv::Vec3f& q = r->radiance.light.at<cv::Vec3f>(y, x);
        for (int c = 0; c < 3; ++c) q[c] = static_cast<float>(slq[c] / sl);
        r->radiance.certainty(y, x) = static_cast<float>(sl / sa);
      }
      ++filled;
    }
  }
  return filled;
}

}  // namespace render_detail

}  // namespace hdr3d

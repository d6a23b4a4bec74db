#include "hdr3d/render/reference.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/core.hpp>
#include <vector>

namespace hdr3d {
namespace reference {

RenderResult RenderCloud(const PointCloud7& cloud, const VirtualCamera& view, const Rig& rig,
                         const RenderOptions& o, size_t* large_splats) {
  size_t large_count = 0;
  size_t* large = large_splats ? large_splats : &large_count;
  const CameraModel& m = view.model;
  const int w = m.width(), h = m.height();
  const Pose camera_from_ref = view.ref_from_camera.Inverse();
  const Intrinsics& k = m.intrinsics();
  const Distortion& d = m.distortion();
  struct Splat {
    size_t index;
    double u, v, hx, hy;
    float z;
    int x0, x1, y0, y1;
  };
  std::vector<Splat> splats;
  for (size_t i = 0; i < cloud.size(); ++i) {
    const Point7& p = cloud.points[i];
    if (!(p.certainty > 0) || !std::isfinite(p.certainty)) continue;
    const Eigen::Vector3d ref(p.x, p.y, p.z), q = camera_from_ref * ref;
    Eigen::Vector2d px;
    if (!(q.z() > 0) || !m.Project(q, &px)) continue;
    const RigCamera& source = rig.cameras[p.camera_id];
    const double patch =
        std::abs((source.ref_from_depth.Inverse() * ref).z()) / source.depth.intrinsics().fx;
    const double x = q.x() / q.z(), y = q.y() / q.z(), r2 = x * x + y * y;
    const double radial = 1 + r2 * (d.k1 + r2 * (d.k2 + r2 * d.k3));
    const double stretch = radial + r2 * (d.k1 + r2 * (2 * d.k2 + 3 * d.k3 * r2));
    const double half = 0.5 * o.splat_scale * patch * std::abs(stretch) / q.z();
    Splat s{i,
            px.x(),
            px.y(),
            std::clamp(half * k.fx, o.min_splat_radius_px, o.max_splat_radius_px),
            std::clamp(half * k.fy, o.min_splat_radius_px, o.max_splat_radius_px),
            static_cast<float>(q.z()),
            0,
            0,
            0,
            0};
    // Clamped in floating point first: a point far outside the view projects beyond int's range.
    const auto index = [](double v, int size) {
      return static_cast<int>(std::clamp(v, -1.0, static_cast<double>(size)));
    };
    if (!std::isfinite(s.u) || !std::isfinite(s.v)) continue;
    s.x0 = std::max(0, index(std::ceil(s.u - s.hx), w));
    s.x1 = std::min(w - 1, index(std::floor(s.u + s.hx), w));
    s.y0 = std::max(0, index(std::ceil(s.v - s.hy), h));
    s.y1 = std::min(h - 1, index(std::floor(s.v + s.hy), h));
    if (s.x0 <= s.x1 && s.y0 <= s.y1) splats.push_back(s);
  }
  cv::Mat1f front(h, w, std::numeric_limits<float>::infinity());
  for (const Splat& s : splats) {
    for (int y = s.y0; y <= s.y1; ++y) {
      for (int x = s.x0; x <= s.x1; ++x) front(y, x) = std::min(front(y, x), s.z);
    }
  }
  std::vector<double> sums(static_cast<size_t>(w) * h * 7, 0.0);  // c, cZ, l, n, lB, lG, lR
  for (const Splat& s : splats) {
    const Point7& p = cloud.points[s.index];
    const bool small = s.x1 - s.x0 < 2 && s.y1 - s.y0 < 2;  // weights in 16-bit units
    *large += !small;
    const double l = p.light_certainty > 0 ? p.light_certainty : 0;
    for (int y = s.y0; y <= s.y1; ++y) {
      for (int x = s.x0; x <= s.x1; ++x) {
        if (!(s.z <= front(y, x) * static_cast<float>(1 + o.depth_tolerance))) continue;
        double wt = (1 - std::abs(x - s.u) / (s.hx + 0.5)) * (1 - std::abs(y - s.v) / (s.hy + 0.5));
        if (small) wt = std::round(wt * 65535) / 65535;
        double* a = &sums[(static_cast<size_t>(y) * w + x) * 7];
        a[0] += wt * p.certainty;
        a[1] += wt * p.certainty * s.z;
        a[2] += wt * l;
        a[3] += 1;
        a[4] += wt * l * p.light_b;
        a[5] += wt * l * p.light_g;
        a[6] += wt * l * p.light_r;
      }
    }
  }
  RenderResult r;
  r.depth.depth_m = cv::Mat1f(h, w, 0.0f);
  r.radiance.light = cv::Mat3f(h, w, cv::Vec3f(0, 0, 0));
  r.coverage = cv::Mat1w(h, w, uint16_t(0));
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const double* a = &sums[(static_cast<size_t>(y) * w + x) * 7];
      if (!(a[3] > 0 && a[0] > 0)) continue;
      r.depth.depth_m(y, x) = static_cast<float>(a[1] / a[0]);
      r.coverage(y, x) = static_cast<uint16_t>(std::min(a[3], 65535.0));
      if (a[2] > 0) {
        r.radiance.light.at<cv::Vec3f>(y, x) =
            cv::Vec3f(static_cast<float>(a[4] / a[2]), static_cast<float>(a[5] / a[2]),
                      static_cast<float>(a[6] / a[2]));
      }
    }
  }
  return r;
}

}  // namespace reference
}  // namespace hdr3d

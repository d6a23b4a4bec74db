#include "hdr3d/motion/warp.h"

#include <Eigen/Geometry>
#include <cmath>
#include <limits>
#include <string>

#include "hdr3d/camera/fast_projector.h"
#include "hdr3d/cloud/backproject.h"
#include "hdr3d/core/error.h"

namespace hdr3d {

DepthMap WarpDepth(const DepthMap& source, const CameraModel& sensor,
                   const Pose& target_from_source, const DepthModel& model, WarpStats* stats) {
  const int w = sensor.width(), h = sensor.height();
  if (source.width() != w || source.height() != h) {
    throw InputError("warp", "depth map is " + std::to_string(source.width()) + "x" +
                                 std::to_string(source.height()) + " but the sensor is " +
                                 std::to_string(w) + "x" + std::to_string(h));
  }
  WarpStats s;
  const PixelRays rays(sensor);
  const FastProjector project(sensor, target_from_source);
  const Eigen::Matrix3f r = target_from_source.rotation.cast<float>();
  const Eigen::Vector3f t = target_from_source.translation.cast<float>();
  DepthMap out;
  out.depth_m = cv::Mat1f(h, w, 0.0f);
  out.certainty = cv::Mat1f(h, w, 0.0f);
  out.model = source.model;
  for (int y = 0; y < h; ++y) {
    const float* z = source.depth_m.ptr<float>(y);
    for (int x = 0; x < w; ++x) {
      if (!(z[x] > 0)) continue;
      const size_t i = static_cast<size_t>(y) * w + x;
      // The source surface's normal from its neighbours (none on a depth edge: such a point's
      // depth at the target pixel's centre is not known, so it is not warped).
      auto vertex = [&](int xx, int yy) {
        const size_t j = static_cast<size_t>(yy) * w + xx;
        const float zz = source.depth_m(yy, xx);
        return Eigen::Vector3f(rays.x()[j] * zz, rays.y()[j] * zz, zz);
      };
      if (x == 0 || y == 0 || x + 1 == w || y + 1 == h) {
        ++s.edge;
        continue;
      }
      const float zl = z[x - 1], zr = z[x + 1], zu = source.depth_m(y - 1, x),
                  zd = source.depth_m(y + 1, x);
      const float tol = 0.05f * z[x];
      if (!(zl > 0 && zr > 0 && zu > 0 && zd > 0) || std::abs(zl - z[x]) > tol ||
          std::abs(zr - z[x]) > tol || std::abs(zu - z[x]) > tol || std::abs(zd - z[x]) > tol) {
        ++s.edge;
        continue;
      }
      const Eigen::Vector3f n =
          (vertex(x + 1, y) - vertex(x - 1, y)).cross(vertex(x, y + 1) - vertex(x, y - 1));
      float u, v, depth;
      if (!project.Project(rays.x()[i] * z[x], rays.y()[i] * z[x], z[x], &u, &v, &depth)) {
        ++s.outside;
        continue;
      }
      const int tu = static_cast<int>(std::floor(u + 0.5f)),
                tv = static_cast<int>(std::floor(v + 0.5f));
      if (tu < 0 || tv < 0 || tu >= w || tv >= h) {
        ++s.outside;
        continue;
      }
      // The depth where the moved plane crosses the target pixel's own ray: the point landed up
      // to half a pixel from that pixel's centre, which on a slanted surface is a depth error.
      const Eigen::Vector3f y3 =
          r * Eigen::Vector3f(rays.x()[i] * z[x], rays.y()[i] * z[x], z[x]) + t;
      const Eigen::Vector3f nt = r * n;
      const size_t ti = static_cast<size_t>(tv) * w + tu;
      const Eigen::Vector3f ray(rays.x()[ti], rays.y()[ti], 1.0f);
      const float denom = nt.dot(ray);
      if (!(std::abs(denom) > 1e-6f * nt.norm())) {
        ++s.edge;
        continue;
      }
      const float at_centre = nt.dot(y3) / denom;
      // A grazing plane can put the centre's crossing far away: keep it within 3% of the point.
      if (!(std::abs(at_centre - depth) < 0.03f * depth)) {
        ++s.edge;
        continue;
      }
      float& d = out.depth_m(tv, tu);
      if (d > 0) {
        ++s.hidden;
        if (at_centre >= d) continue;
      }
      d = at_centre;
    }
  }
  // Cracks: a nearer surface, forward-warped, does not cover every pixel it hides (it lands on
  // the nearest pixels only), so farther points show through between its samples. A depth
  // with a nearer one (by more than 3% + 3 sigma-ish 5 cm) among its 3 x 3 neighbours is such
  // a point and is dropped.
  const cv::Mat1f z = out.depth_m.clone();
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const float d = z(y, x);
      if (!(d > 0)) continue;
      const float limit = 0.97f * d - 0.05f;
      bool behind = false;
      for (int dy = -1; dy <= 1 && !behind; ++dy) {
        for (int dx = -1; dx <= 1; ++dx) {
          const int xx = x + dx, yy = y + dy;
          if (xx < 0 || yy < 0 || xx >= w || yy >= h) continue;
          const float n = z(yy, xx);
          if (n > 0 && n < limit) {
            behind = true;
            break;
          }
        }
      }
      if (behind) {
        out.depth_m(y, x) = 0;
        ++s.hidden;
      }
    }
  }
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      float& d = out.depth_m(y, x);
      if (!(d > 0)) continue;
      const float c = model.Certainty(d);
      if (c > 0) {
        out.certainty(y, x) = c;
        ++s.warped;
      } else {
        d = 0;
      }
    }
  }
  if (stats != nullptr) *stats = s;
  return out;
}

}  // namespace hdr3d

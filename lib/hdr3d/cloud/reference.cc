#include "hdr3d/cloud/reference.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/core.hpp>
#include <utility>

#include "hdr3d/camera/fast_projector.h"

namespace hdr3d {
namespace reference {

PointCloud7 BackProject(const DepthMap& depth, const CameraModel& depth_model,
                        const Pose& ref_from_depth, uint16_t camera_id,
                        const BackProjectOptions& options) {
  PointCloud7 cloud;
  for (int v = 0; v < depth.height(); ++v) {
    for (int u = 0; u < depth.width(); ++u) {
      const double z = depth.depth_m(v, u);
      if (!(z > options.z_min_m && z < options.z_max_m)) continue;
      Eigen::Vector3d ray;
      if (!depth_model.Unproject(Eigen::Vector2d(u, v), &ray)) continue;
      const Eigen::Vector3d x = ref_from_depth * (z * ray);
      Point7 p;
      p.x = static_cast<float>(x.x());
      p.y = static_cast<float>(x.y());
      p.z = static_cast<float>(x.z());
      p.certainty = depth.certainty(v, u);
      p.camera_id = camera_id;
      cloud.points.push_back(p);
    }
  }
  return cloud;
}

ColourStats RegisterColour(const RadianceImage& radiance, double exposure_k,
                           const CameraModel& colour, const Pose& colour_from_ref,
                           const ColourOptions& o, PointCloud7* cloud) {
  const int w = colour.width(), h = colour.height(), ch = radiance.light.channels();
  const FastProjector projector(colour, colour_from_ref);
  cv::Mat1f zb(h, w, std::numeric_limits<float>::infinity());
  struct Landing {
    bool in;
    float u, v, z;
  };
  std::vector<Landing> landing;
  auto project = [&](const PointCloud7& c, bool keep) {
    for (const Point7& p : c.points) {
      float u = 0, v = 0, z = 0;
      const bool front = projector.Project(p.x, p.y, p.z, &u, &v, &z);
      u = SnapToImage(u, float(w - 1));
      v = SnapToImage(v, float(h - 1));
      const bool in = front && z > 0 && u >= 0 && v >= 0 && u <= w - 1 && v <= h - 1;
      if (keep) landing.push_back({in, u, v, z});
      if (!in) continue;
      const int u0 = int(u), v0 = int(v), s = std::max(1, o.splat_px);
      for (int vv = std::max(0, v0 + 1 - s); vv <= std::min(h - 1, v0 + s); ++vv) {
        for (int uu = std::max(0, u0 + 1 - s); uu <= std::min(w - 1, u0 + s); ++uu) {
          zb(vv, uu) = std::min(zb(vv, uu), z);
        }
      }
    }
  };
  project(*cloud, true);
  if (o.extra_occluders) project(*o.extra_occluders, false);
  ColourStats stats;
  const float k = float(exposure_k), rel = 1 + float(o.occlusion_rel), tol = float(o.occlusion_m);
  for (size_t i = 0; i < cloud->size(); ++i) {
    Point7& p = cloud->points[i];
    const Landing& l = landing[i];
    if (!l.in) {
      ++stats.off_image;
      continue;
    }
    if (l.z > zb(int(l.v + 0.5f), int(l.u + 0.5f)) * rel + tol) {
      ++stats.occluded;
      continue;
    }
    ++stats.coloured;
    const int u0 = int(l.u), v0 = int(l.v);
    const int u1 = u0 + 1 < w ? u0 + 1 : u0, v1 = v0 + 1 < h ? v0 + 1 : v0;
    const float fu = SnapFraction(l.u - u0), fv = SnapFraction(l.v - v0);
    const float wt[4] = {(1 - fu) * (1 - fv), fu * (1 - fv), (1 - fu) * fv, fu * fv};
    const int tu[4] = {u0, u1, u0, u1}, tv[4] = {v0, v0, v1, v1};
    float cs[4];
    for (int t = 0; t < 4; ++t) cs[t] = radiance.certainty(tv[t], tu[t]) * wt[t];
    const float sum_c = cs[0] + cs[1] + cs[2] + cs[3];
    auto tap = [&](int t, int c) {
      return radiance.light.ptr<float>(tv[t])[tu[t] * ch + (ch == 3 ? c : 0)];
    };
    const float c0 = p.light_certainty;
    float q[3];  // B, G, R
    if (sum_c > 0) {
      for (int c = 0; c < 3; ++c) {
        q[c] = cs[0] * tap(0, c) + cs[1] * tap(1, c) + cs[2] * tap(2, c) + cs[3] * tap(3, c);
      }
      const float inv = 1 / (c0 + sum_c);
      p.light_r = (c0 * p.light_r + q[2]) * inv;
      p.light_g = (c0 * p.light_g + q[1]) * inv;
      p.light_b = (c0 * p.light_b + q[0]) * inv;
      p.exposure_k = (c0 * p.exposure_k + sum_c * k) * inv;
      p.light_certainty = c0 + sum_c;
    } else if (c0 == 0) {
      for (int c = 0; c < 3; ++c) {
        q[c] = wt[0] * tap(0, c) + wt[1] * tap(1, c) + wt[2] * tap(2, c) + wt[3] * tap(3, c);
      }
      const bool first = p.light_r == 0 && p.light_g == 0 && p.light_b == 0;
      p.light_r = std::max(p.light_r, q[2]);
      p.light_g = std::max(p.light_g, q[1]);
      p.light_b = std::max(p.light_b, q[0]);
      if (first) p.exposure_k = k;
    }
  }
  return stats;
}

Candidates NearestCandidates(const PointCloud7& base, const MergeCloudOptions& o) {
  return [&base, o](const Point7& b) {
    const float c = b.certainty, codes = float(o.disparity_sigma_codes);
    const float cap = float(o.max_radius_m);
    const bool paper = o.depth_model.certainty_model == DepthModel::CertaintyModel::kPaper;
    const float e_b = c > 0 ? std::min(cap, paper ? codes / c : 1 / std::sqrt(c)) : cap;
    const float reach =
        float(2 * o.sample_spacing_rad) * std::sqrt(b.x * b.x + b.y * b.y + b.z * b.z);
    const float radius = std::min(cap, float(o.gate_sigmas) * 3 * e_b + reach);
    std::vector<std::pair<float, int>> near;
    for (size_t i = 0; i < base.size(); ++i) {
      const Point7& a = base.points[i];
      const float dx = a.x - b.x, dy = a.y - b.y, dz = a.z - b.z;
      const float d2 = dx * dx + dy * dy + dz * dz;
      if (d2 < radius * radius) near.push_back({d2, int(i)});
    }
    std::sort(near.begin(), near.end());
    std::vector<int> found;
    for (size_t k = 0; k < near.size() && k < size_t(o.max_candidates); ++k) {
      found.push_back(near[k].second);
    }
    return found;
  };
}

namespace {

// One camera's pixel grid of the nearest base point per depth pixel (-1: none).
struct Grid {
  uint16_t id;
  int w, h;
  std::vector<int> index;
  std::vector<float> z;
};

}  // namespace

Candidates ProjectiveCandidates(const PointCloud7& base, const MergeCloudOptions& o,
                                const Rig& rig) {
  std::vector<Grid> grids;
  for (size_t i = 0; i < base.size(); ++i) {
    const Point7& a = base.points[i];
    Grid* g = nullptr;
    for (Grid& x : grids) g = x.id == a.camera_id ? &x : g;
    const CameraModel& depth = rig.cameras[a.camera_id].depth;
    if (!g) {
      grids.push_back({a.camera_id, depth.width(), depth.height(),
                       std::vector<int>(size_t(depth.width()) * depth.height(), -1),
                       std::vector<float>(size_t(depth.width()) * depth.height(), 1e30f)});
      g = &grids.back();
    }
    const FastProjector proj(depth, rig.cameras[a.camera_id].ref_from_depth.Inverse());
    float u, v, z;
    if (!proj.Project(a.x, a.y, a.z, &u, &v, &z) || u < -0.5f || v < -0.5f) continue;
    const int ui = int(std::floor(u + 0.5f)), vi = int(std::floor(v + 0.5f));
    if (ui >= g->w || vi >= g->h) continue;
    const size_t at = size_t(vi) * g->w + ui;
    if (z < g->z[at]) g->z[at] = z, g->index[at] = int(i);
  }
  const int r = o.projective_window_px;
  return [grids, r, rig](const Point7& b) {
    std::vector<int> found;
    for (const Grid& g : grids) {
      const FastProjector proj(rig.cameras[g.id].depth, rig.cameras[g.id].ref_from_depth.Inverse());
      float u, v, z;
      if (!proj.Project(b.x, b.y, b.z, &u, &v, &z) || !(std::abs(u) < 1e6f && std::abs(v) < 1e6f))
        continue;
      const int uc = int(std::floor(u + 0.5f)), vc = int(std::floor(v + 0.5f));
      for (int vv = vc - r; vv <= vc + r; ++vv) {
        for (int uu = uc - r; uu <= uc + r; ++uu) {
          if (uu < 0 || vv < 0 || uu >= g.w || vv >= g.h) continue;
          const int i = g.index[size_t(vv) * g.w + uu];
          if (i >= 0) found.push_back(i);
        }
      }
    }
    return found;
  };
}

PointCloud7 MergeTwo(const PointCloud7& base, const PointCloud7& next, const MergeCloudOptions& o,
                     const Candidates& candidates) {
  auto sigma = [&](const Point7& p) {
    return std::min(o.max_radius_m,
                    o.depth_model.SigmaFromCertaintyM(p.certainty, o.disparity_sigma_codes));
  };
  auto light_norm = [](const Point7& p) {
    return std::sqrt(double(p.light_r) * p.light_r + double(p.light_g) * p.light_g +
                     double(p.light_b) * p.light_b);
  };
  PointCloud7 out = base;
  std::vector<float> best_c(base.size());
  for (size_t i = 0; i < base.size(); ++i) best_c[i] = base.points[i].certainty;
  for (const Point7& b : next.points) {
    const double e_b = sigma(b), n_b = b.light_certainty > 0 ? light_norm(b) : -1;
    const double reach = 2 * o.sample_spacing_rad *
                         std::sqrt(double(b.x) * b.x + double(b.y) * b.y + double(b.z) * b.z);
    int best = -1;
    double best_score = 1e300;
    for (const int i : candidates(b)) {
      const Point7& a = base.points[i];
      const double e_a = sigma(a), n_a = a.light_certainty > 0 ? light_norm(a) : -1;
      const double d = std::sqrt(double(a.x - b.x) * (a.x - b.x) + double(a.y - b.y) * (a.y - b.y) +
                                 double(a.z - b.z) * (a.z - b.z));
      const double es = e_a + e_b;
      if (d > std::min(o.max_radius_m, o.gate_sigmas * es + reach)) continue;
      double s = d;
      if (n_a >= 0 && n_b >= 0 && o.s_c > 0) {
        const double w = o.s_d_m / std::max(es, 1e-9), norm = std::max(n_a, n_b);
        const double dq = std::sqrt(double(a.light_r - b.light_r) * (a.light_r - b.light_r) +
                                    double(a.light_g - b.light_g) * (a.light_g - b.light_g) +
                                    double(a.light_b - b.light_b) * (a.light_b - b.light_b));
        const double l = norm > 0 ? o.light_scale_m * dq / norm : 0;
        s = (w * d + o.s_c * l) / (w + o.s_c);
      }
      if (s < best_score || (s == best_score && i < best)) best_score = s, best = i;
    }
    if (best < 0) {
      out.points.push_back(b);
      continue;
    }
    Point7& a = out.points[best];
    const float c = a.certainty + b.certainty;
    if (c > 0) {
      const float f = b.certainty / c;
      a.x += f * (b.x - a.x), a.y += f * (b.y - a.y), a.z += f * (b.z - a.z);
    }
    a.certainty = c;
    const float lc = a.light_certainty + b.light_certainty;
    if (lc > 0) {
      const float f = b.light_certainty / lc;
      a.light_r += f * (b.light_r - a.light_r), a.light_g += f * (b.light_g - a.light_g);
      a.light_b += f * (b.light_b - a.light_b), a.exposure_k += f * (b.exposure_k - a.exposure_k);
    }
    a.light_certainty = lc;
    if (b.certainty > best_c[best]) best_c[best] = b.certainty, a.camera_id = b.camera_id;
  }
  return out;
}

}  // namespace reference
}  // namespace hdr3d

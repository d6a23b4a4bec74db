#include "hdr3d/cloud/fuse_clouds.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/core/utility.hpp>
#include <string>
#include <tuple>

#include "hdr3d/cloud/merge_cloud.h"
#include "hdr3d/cloud/morton_kdtree.h"
#include "hdr3d/core/error.h"

namespace hdr3d {
namespace {

// A double result as a float, saturated at the float range (not rounded to infinity).
float ToFloat(double v) {
  constexpr double kMax = std::numeric_limits<float>::max();
  return static_cast<float>(std::clamp(v, -kMax, kMax));
}

// One input point as fusion sees it: where its ray starts and points, its range along the ray,
// and its uncertainty along and across the ray.
struct Ray {
  Eigen::Vector3d origin, dir;
  double range = 0;
  double sigma_r = 0, sigma_t = 0, footprint = 0;
  uint32_t cloud = 0;
};

// d^T (Sigma_i + Sigma_j)^-1 d for two points' covariances sigma_t^2 I + (sigma_r^2 -
// sigma_t^2) u u^T, by Sherman-Morrison twice: with c = sigma_ti^2 + sigma_tj^2, M1 = c I +
// b_i u_i u_i^T (b = sigma_r^2 - sigma_t^2), M1^-1 x = x / c - beta u_i (u_i . x), beta =
// b_i / (c (c + b_i)); then the rank-one update by b_j u_j u_j^T.
double Mahalanobis2(const Ray& ri, const Ray& rj, const Eigen::Vector3d& d) {
  const double ai = ri.sigma_t * ri.sigma_t, aj = rj.sigma_t * rj.sigma_t;
  const double bi = ri.sigma_r * ri.sigma_r - ai, bj = rj.sigma_r * rj.sigma_r - aj;
  const double c = ai + aj;
  const double beta = bi / (c * (c + bi));
  const double ud = ri.dir.dot(d), uu = ri.dir.dot(rj.dir), vd = rj.dir.dot(d);
  const double dmd = d.squaredNorm() / c - beta * ud * ud;
  const double dmv = vd / c - beta * ud * uu;
  const double vmv = 1 / c - beta * uu * uu;
  return dmd - bj * dmv * dmv / (1 + bj * vmv);
}

// Each point's partners, at most one per other cloud, in one flat array (a vector per point
// would cost an allocation each for millions of points).
class PartnerLists {
 public:
  PartnerLists(size_t points, size_t capacity)
      : capacity_(capacity), count_(points, 0), slots_(points * capacity) {}
  bool Add(size_t i, uint32_t j) {
    if (count_[i] >= capacity_) return false;
    slots_[i * capacity_ + count_[i]++] = j;
    return true;
  }
  const uint32_t* begin(size_t i) const { return slots_.data() + i * capacity_; }
  const uint32_t* end(size_t i) const { return begin(i) + count_[i]; }
  bool empty(size_t i) const { return count_[i] == 0; }

 private:
  size_t capacity_;
  std::vector<uint8_t> count_;
  std::vector<uint32_t> slots_;
};

// Priority of a point for keeping it: smaller sigma_r first, then camera id, then position
// (a total order that does not depend on the order of the inputs).
std::tuple<double, uint16_t, float, float, float> Priority(const Ray& r, const Point7& p) {
  return {r.sigma_r, p.camera_id, p.x, p.y, p.z};
}
bool Before(const Ray& ra, const Point7& a, const Ray& rb, const Point7& b) {
  return Priority(ra, a) < Priority(rb, b);
}

// Mixed pixels of one camera's points (indices `members` into all/rays), through its depth
// sensor (see FuseCloudsOptions::drop_flying).
void MarkFlying(const std::vector<Point7>& all, const std::vector<Ray>& rays,
                const std::vector<size_t>& members, const RigCamera& cam,
                const Pose& depth_from_ref, double jump_sigmas, std::vector<char>* flying) {
  const int w = cam.depth.width(), h = cam.depth.height();
  std::vector<int64_t> at(size_t(w) * h, -1);
  std::vector<double> inv(size_t(w) * h, 0.0);
  std::vector<std::pair<int, int>> pixel(members.size(), {-1, -1});
  for (size_t m = 0; m < members.size(); ++m) {
    const Point7& p = all[members[m]];
    const Eigen::Vector3d x = depth_from_ref * Eigen::Vector3d(p.x, p.y, p.z);
    Eigen::Vector2d px;
    if (!(x.z() > 0) || !cam.depth.Project(x, &px)) continue;
    // (A far or degenerate projection, NaN included, is no pixel: never converted to one.)
    if (!(std::abs(px.x()) < 1e9 && std::abs(px.y()) < 1e9)) continue;
    const int u = static_cast<int>(std::lround(px.x())), v = static_cast<int>(std::lround(px.y()));
    if (u < 0 || v < 0 || u >= w || v >= h) continue;
    const size_t k = size_t(v) * w + u;
    const double wi = 1 / x.z();
    if (at[k] < 0 || wi > inv[k]) {  // the nearest point of the pixel
      at[k] = static_cast<int64_t>(members[m]);
      inv[k] = wi;
    }
    pixel[m] = {u, v};
  }
  const int dirs[4][2] = {{1, 0}, {0, 1}, {1, 1}, {1, -1}};
  for (size_t m = 0; m < members.size(); ++m) {
    const auto [u, v] = pixel[m];
    if (u < 0) continue;
    const size_t k = size_t(v) * w + u;
    if (at[k] != static_cast<int64_t>(members[m])) continue;  // hidden behind a nearer point
    const Ray& r = rays[members[m]];
    const double wi = inv[k];
    // sigma of 1/z from sigma_r: d(1/z) = dz / z^2.
    const double tau = jump_sigmas * r.sigma_r * wi * wi;
    auto w_at = [&](int uu, int vv, double* out) {
      if (uu < 0 || vv < 0 || uu >= w || vv >= h) return false;
      const size_t kk = size_t(vv) * w + uu;
      if (at[kk] < 0) return false;
      *out = inv[kk];
      return true;
    };
    for (const auto& d : dirs) {
      double a1, a2, b1, b2;
      if (!w_at(u - d[0], v - d[1], &a1) || !w_at(u - 2 * d[0], v - 2 * d[1], &a2) ||
          !w_at(u + d[0], v + d[1], &b1) || !w_at(u + 2 * d[0], v + 2 * d[1], &b2)) {
        continue;
      }
      const bool between = (wi - a1) * (wi - b1) < 0;
      if (between && std::abs(wi - a1) > tau && std::abs(wi - b1) > tau &&
          std::abs(a1 - a2) <= tau && std::abs(b1 - b2) <= tau) {
        (*flying)[members[m]] = 1;
        break;
      }
    }
  }
}

}  // namespace

void FuseCloudsOptions::Validate() const {
  auto positive = [](double v, const char* field) {
    if (!(std::isfinite(v) && v > 0)) throw InputError("fuse options", field, "must be > 0");
  };
  positive(disparity_sigma_codes, "disparity_sigma_codes");
  positive(sample_spacing_rad, "sample_spacing_rad");
  positive(gate_sigmas, "gate_sigmas");
  positive(max_radius_m, "max_radius_m");
  positive(max_move_sigmas, "max_move_sigmas");
  positive(flying_jump_sigmas, "flying_jump_sigmas");
  if (!(flying_weight > 0 && flying_weight <= 1)) {
    throw InputError("fuse options", "flying_weight", "must be in (0, 1]");
  }
  if (max_candidates < 1 || max_candidates > 64) {
    throw InputError("fuse options", "max_candidates", "must be in 1..64");
  }
  depth_model.Validate("fuse options: depth model");
}

PointCloud7 FuseClouds(const std::vector<const PointCloud7*>& clouds, const FuseCloudsOptions& o,
                       const Rig* rig, const std::vector<Eigen::Vector3d>& origins,
                       FuseCloudsStats* stats) {
  return FuseClouds(clouds, o, rig, origins, {}, stats);
}

PointCloud7 FuseClouds(const std::vector<const PointCloud7*>& clouds, const FuseCloudsOptions& o,
                       const Rig* rig, const std::vector<Eigen::Vector3d>& origins,
                       const std::vector<Pose>& poses, FuseCloudsStats* stats) {
  o.Validate();
  if (!origins.empty() && origins.size() != clouds.size()) {
    throw InputError("fuse", "origins", "give one origin per cloud (or none)");
  }
  if (!poses.empty() && poses.size() != clouds.size()) {
    throw InputError("fuse", "poses", "give one pose per cloud (or none)");
  }
  // Every point with its ray.
  std::vector<Point7> all;
  std::vector<Ray> rays;
  size_t total = 0;
  for (const PointCloud7* c : clouds) total += c->size();
  all.reserve(total);
  rays.reserve(total);
  for (size_t ci = 0; ci < clouds.size(); ++ci) {
    for (const Point7& p : clouds[ci]->points) {
      Ray r;
      if (rig != nullptr) {
        if (p.camera_id >= rig->cameras.size()) {
          throw InputError("fuse", "camera_id",
                           "a point of cloud " + std::to_string(ci) + " has camera id " +
                               std::to_string(p.camera_id) + " but the rig has " +
                               std::to_string(rig->cameras.size()) + " cameras");
        }
        r.origin = rig->cameras[p.camera_id].ref_from_depth.translation;
      } else {
        r.origin = origins.empty() ? Eigen::Vector3d::Zero() : origins[ci];
      }
      if (!poses.empty()) r.origin = poses[ci] * r.origin;
      const Eigen::Vector3d x(p.x, p.y, p.z);
      const Eigen::Vector3d d = x - r.origin;
      r.range = d.norm();
      if (!(r.range > 0) || !std::isfinite(r.range)) continue;  // no ray: cannot be fused
      r.dir = d / r.range;
      r.footprint = r.range * o.sample_spacing_rad;
      r.sigma_t = 0.5 * r.footprint;
      r.sigma_r = std::min(o.max_radius_m,
                           o.depth_model.SigmaFromCertaintyM(p.certainty, o.disparity_sigma_codes));
      r.sigma_r = std::max(r.sigma_r, 1e-6);
      r.cloud = static_cast<uint32_t>(ci);
      all.push_back(p);
      rays.push_back(r);
    }
  }
  const size_t n = all.size();
  FuseCloudsStats s;
  s.points_in = total;

  // Partners: per point and other cloud, the nearest within the gate.
  PointCloud7 union_cloud;
  union_cloud.points = all;
  MortonKdTree tree;
  tree.Build(union_cloud);
  // Mixed pixels first, from the input positions: a flying point's sigma_r is inflated (by
  // 1/sqrt(flying_weight)) so that it barely pulls its partners, and its certainties scaled by
  // flying_weight, or it is dropped.
  std::vector<char> flying(n, 0);
  if (o.flying != FuseCloudsOptions::Flying::kKeep && rig != nullptr) {
    // One pixel grid per camera of the rig, and with poses per camera and cloud (the rig moved).
    const size_t n_cams = rig->cameras.size(), grids = poses.empty() ? 1 : clouds.size();
    std::vector<std::vector<size_t>> by_grid(n_cams * grids);
    for (size_t i = 0; i < n; ++i) {
      by_grid[(poses.empty() ? 0 : rays[i].cloud) * n_cams + all[i].camera_id].push_back(i);
    }
    for (size_t g = 0; g < by_grid.size(); ++g) {
      if (by_grid[g].empty()) continue;
      const RigCamera& cam = rig->cameras[g % n_cams];
      const Pose depth_from_ref = poses.empty()
                                      ? cam.ref_from_depth.Inverse()
                                      : cam.ref_from_depth.Inverse() * poses[g / n_cams].Inverse();
      MarkFlying(all, rays, by_grid[g], cam, depth_from_ref, o.flying_jump_sigmas, &flying);
    }
    for (size_t i = 0; i < n; ++i) {
      if (!flying[i]) continue;
      ++s.flying;
      rays[i].sigma_r /= std::sqrt(o.flying_weight);
    }
  }

  const int k = o.max_candidates;
  constexpr int kPacket = MortonKdTree::kPacket;
  // One partner per other cloud at most, and never more than the candidates examined.
  PartnerLists partners(
      n, std::max<size_t>(
             1, std::min<size_t>(std::min<size_t>(clouds.size() - (clouds.size() > 1), size_t(k)),
                                 255)));
  const size_t n_clouds = clouds.size();
  const double gate2 = o.gate_sigmas * o.gate_sigmas;
  std::vector<uint32_t> query_order;
  tree.Order(union_cloud, &query_order);
  // Packets of queries in parallel: each point's partners depend on the inputs only, and each
  // worker writes only its own points' lists, so the result does not depend on the threads.
  const int packets = static_cast<int>((n + kPacket - 1) / kPacket);
  cv::parallel_for_(cv::Range(0, packets), [&](const cv::Range& range) {
    std::vector<uint32_t> found_index(size_t(k) * kPacket);
    std::vector<float> found_d2(size_t(k) * kPacket);
    // Per other cloud the best candidate so far; reset only where touched (the candidates come
    // from at most k clouds, however many clouds a sequence has).
    std::vector<double> best_m2(n_clouds, std::numeric_limits<double>::infinity());
    std::vector<int64_t> best_j(n_clouds, -1);
    std::vector<uint32_t> touched;
    touched.reserve(size_t(k));
    float qx[kPacket], qy[kPacket], qz[kPacket], qr2[kPacket];
    int found[kPacket];
    for (int packet = range.start; packet < range.end; ++packet) {
      const size_t q0 = size_t(packet) * kPacket;
      const int pm = static_cast<int>(std::min<size_t>(kPacket, n - q0));
      for (int q = 0; q < pm; ++q) {
        const uint32_t i = query_order[q0 + q];
        const Ray& ri = rays[i];
        const double radius = std::min(
            o.max_radius_m, 2 * o.gate_sigmas * std::max(ri.sigma_r, ri.sigma_t) + ri.footprint);
        qx[q] = all[i].x;
        qy[q] = all[i].y;
        qz[q] = all[i].z;
        qr2[q] = float(radius * radius);
      }
      tree.NearestPacket(qx, qy, qz, qr2, pm, k, found_index.data(), found_d2.data(), found);
      for (int q = 0; q < pm; ++q) {
        const uint32_t i = query_order[q0 + q];
        const Ray& ri = rays[i];
        const int m = found[q];
        const uint32_t* candidates = found_index.data() + size_t(q) * k;
        touched.clear();
        const Eigen::Vector3d xi(all[i].x, all[i].y, all[i].z);
        for (int c = 0; c < m; ++c) {
          const uint32_t j = candidates[c];
          const Ray& rj = rays[j];
          if (rj.cloud == ri.cloud) continue;
          const Eigen::Vector3d d = Eigen::Vector3d(all[j].x, all[j].y, all[j].z) - xi;
          const double m2 = Mahalanobis2(ri, rj, d);
          if (!(m2 <= gate2)) continue;
          const int64_t prev = best_j[rj.cloud];
          if (prev < 0) touched.push_back(rj.cloud);
          if (m2 < best_m2[rj.cloud] ||
              (m2 == best_m2[rj.cloud] && prev >= 0 && Before(rj, all[j], rays[prev], all[prev]))) {
            best_m2[rj.cloud] = m2;
            best_j[rj.cloud] = j;
          }
        }
        std::sort(touched.begin(), touched.end());  // partners in cloud order, as before
        for (const uint32_t c : touched) {
          partners.Add(i, static_cast<uint32_t>(best_j[c]));
          best_m2[c] = std::numeric_limits<double>::infinity();
          best_j[c] = -1;
        }
      }
    }
  });
  // Symmetric: i is j's partner too, unless j already has one from i's cloud.
  struct Reverse {
    uint32_t j, i, cloud;  // j gains i (of cloud `cloud`)
    double m2;             // their Mahalanobis distance squared
  };
  std::vector<Reverse> reverse;
  for (size_t i = 0; i < n; ++i) {
    for (const uint32_t* pj = partners.begin(i); pj != partners.end(i); ++pj) {
      const uint32_t j = *pj;
      bool has = false;
      for (const uint32_t* q = partners.begin(j); q != partners.end(j); ++q) {
        has = has || rays[*q].cloud == rays[i].cloud;
      }
      if (!has) {
        const Eigen::Vector3d d(all[i].x - double(all[j].x), all[i].y - double(all[j].y),
                                all[i].z - double(all[j].z));
        reverse.push_back(
            {j, static_cast<uint32_t>(i), rays[i].cloud, Mahalanobis2(rays[j], rays[i], d)});
      }
    }
  }
  // Several points of one cloud may choose the same j: keep the nearest of them (Mahalanobis),
  // ties by priority, so that j still has one partner per cloud.
  std::sort(reverse.begin(), reverse.end(), [&](const Reverse& a, const Reverse& b) {
    if (a.j != b.j) return a.j < b.j;
    if (a.cloud != b.cloud) return a.cloud < b.cloud;
    if (a.m2 != b.m2) return a.m2 < b.m2;
    return Before(rays[a.i], all[a.i], rays[b.i], all[b.i]);
  });
  for (size_t r = 0; r < reverse.size(); ++r) {
    if (r > 0 && reverse[r].j == reverse[r - 1].j && reverse[r].cloud == reverse[r - 1].cloud) {
      continue;
    }
    partners.Add(reverse[r].j, reverse[r].i);
  }

  // Fusion along each point's own ray, from the input values only (order-free); in parallel,
  // each point written by one worker.
  std::vector<Point7> fused = all;
  std::vector<double> move_of(n, -1.0);  // |move| of each fused point, -1 = no partner
  cv::parallel_for_(cv::Range(0, static_cast<int>(n)), [&](const cv::Range& range) {
    for (size_t i = size_t(range.start); i < size_t(range.end); ++i) {
      if (partners.empty(i)) continue;
      const Ray& ri = rays[i];
      double precision = 1 / (ri.sigma_r * ri.sigma_r), sum = precision * ri.range;
      double lc = all[i].light_certainty;
      double lr = lc * all[i].light_r, lg = lc * all[i].light_g, lb = lc * all[i].light_b;
      double le = lc * all[i].exposure_k;
      for (const uint32_t* pj = partners.begin(i); pj != partners.end(i); ++pj) {
        const uint32_t j = *pj;
        const Ray& rj = rays[j];
        const Eigen::Vector3d xj(all[j].x, all[j].y, all[j].z);
        const Eigen::Vector3d rel = xj - ri.origin;
        const double t = rel.dot(ri.dir);
        const double lateral2 = (rel - t * ri.dir).squaredNorm();
        const double cosine = ri.dir.dot(rj.dir);
        const double along = rj.sigma_t * rj.sigma_t +
                             (rj.sigma_r * rj.sigma_r - rj.sigma_t * rj.sigma_t) * cosine * cosine;
        // along lies between sigma_r^2 and sigma_t^2 (their mix by cos^2 and sin^2), but far
        // away (sigma_t >> sigma_r) it can cancel to 0: floored at half the smaller (never
        // reached but by that cancellation), so that 1 / v stays finite.
        const double v = std::max(along + lateral2,
                                  0.5 * std::min(rj.sigma_r * rj.sigma_r, rj.sigma_t * rj.sigma_t));
        precision += 1 / v;
        sum += t / v;
        const double lj = all[j].light_certainty;
        lc += lj;
        lr += lj * all[j].light_r;
        lg += lj * all[j].light_g;
        lb += lj * all[j].light_b;
        le += lj * all[j].exposure_k;
      }
      const double limit = o.max_move_sigmas * ri.sigma_r;
      const double move = std::clamp(sum / precision - ri.range, -limit, limit);
      const Eigen::Vector3d x = ri.origin + (ri.range + move) * ri.dir;
      Point7& p = fused[i];
      // (Saturated at the float range: finite input near 3.4e38 sums beyond it in double.)
      p.x = ToFloat(x.x());
      p.y = ToFloat(x.y());
      p.z = ToFloat(x.z());
      move_of[i] = std::abs(move);
      // The combined sigma along the ray, back to the depth model's certainty units.
      const double sigma = 1 / std::sqrt(precision);
      p.certainty = ToFloat(o.depth_model.CertaintyFromSigma(sigma, o.disparity_sigma_codes));
      if (flying[i]) p.certainty *= static_cast<float>(o.flying_weight);
      if (lc > 0) {
        p.light_r = ToFloat(lr / lc);
        p.light_g = ToFloat(lg / lc);
        p.light_b = ToFloat(lb / lc);
        p.exposure_k = std::max(ToFloat(le / lc), std::numeric_limits<float>::denorm_min());
        p.light_certainty = ToFloat(lc);
      }
    }
  });
  std::vector<double> moves;
  for (size_t i = 0; i < n; ++i) {
    if (move_of[i] < 0) continue;
    ++s.matched;
    moves.push_back(move_of[i]);
    if (!flying[i]) s.max_move_sigmas = std::max(s.max_move_sigmas, move_of[i] / rays[i].sigma_r);
  }
  if (!moves.empty()) {
    std::nth_element(moves.begin(), moves.begin() + moves.size() / 2, moves.end());
    s.median_move_m = moves[moves.size() / 2];
  }

  // Flying points without partners keep their position; their certainty is scaled here.
  std::vector<char> drop(n, 0);
  for (size_t i = 0; i < n; ++i) {
    if (!flying[i]) continue;
    if (o.flying == FuseCloudsOptions::Flying::kDrop) {
      drop[i] = 1;
    } else if (partners.empty(i)) {
      fused[i].certainty *= static_cast<float>(o.flying_weight);
      fused[i].light_certainty *= static_cast<float>(o.flying_weight);
    } else {
      fused[i].light_certainty *= static_cast<float>(o.flying_weight);
    }
  }

  // One point per surface sample, greedily in priority order.
  // (Before()'s order, sorted on keys gathered once: the comparisons then read one array.)
  std::vector<std::pair<decltype(Priority(rays[0], all[0])), uint32_t>> keys(n);
  for (size_t i = 0; i < n; ++i) keys[i] = {Priority(rays[i], all[i]), static_cast<uint32_t>(i)};
  std::sort(keys.begin(), keys.end());
  std::vector<uint32_t> order(n);
  for (size_t i = 0; i < n; ++i) order[i] = keys[i].second;
  std::vector<char> kept(n, 0);
  PointCloud7 out;
  out.points.reserve(n);
  for (uint32_t j : order) {
    if (drop[j]) continue;
    bool covered = false;
    if (o.drop_redundant) {
      const Ray& rj = rays[j];
      const Eigen::Vector3d xj(fused[j].x, fused[j].y, fused[j].z);
      const double tj = (xj - rj.origin).dot(rj.dir);
      for (const uint32_t* pi = partners.begin(j); pi != partners.end(j); ++pi) {
        const uint32_t i = *pi;
        if (!kept[i]) continue;
        const Eigen::Vector3d rel = Eigen::Vector3d(fused[i].x, fused[i].y, fused[i].z) - rj.origin;
        const double t = rel.dot(rj.dir);
        const double lateral = (rel - t * rj.dir).norm();
        if (lateral <= 0.5 * rj.footprint && std::abs(t - tj) <= o.gate_sigmas * rj.sigma_r) {
          covered = true;
          break;
        }
      }
    }
    if (covered) {
      ++s.dropped_redundant;
      continue;
    }
    kept[j] = 1;
    out.points.push_back(fused[j]);
  }
  s.points_out = out.size();
  if (stats != nullptr) *stats = s;
  return out;
}

}  // namespace hdr3d

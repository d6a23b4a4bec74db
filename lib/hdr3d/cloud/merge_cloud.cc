#include "hdr3d/cloud/merge_cloud.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <nanoflann.hpp>
#include <opencv2/core.hpp>
#include <string>

#include "hdr3d/camera/fast_projector.h"
#include "hdr3d/core/error.h"

namespace hdr3d {

double PositionSigmaM(const DepthModel& model, double certainty, double disparity_sigma_codes) {
  if (!(certainty > 0)) return std::numeric_limits<double>::infinity();
  if (model.certainty_model == DepthModel::CertaintyModel::kPaper) {
    return disparity_sigma_codes / certainty;
  }
  return 1 / std::sqrt(certainty);
}

namespace {

// Positions packed for the k-d tree (nanoflann's dataset adaptor interface).
struct PackedPoints {
  std::vector<float> xyz;
  size_t kdtree_get_point_count() const { return xyz.size() / 3; }
  float kdtree_get_pt(uint32_t i, size_t dim) const { return xyz[3 * size_t{i} + dim]; }
  template <class BoundingBox>
  bool kdtree_get_bbox(BoundingBox&) const {
    return false;
  }
};
using KdTree =
    nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, PackedPoints, float>,
                                        PackedPoints, 3, uint32_t>;

// Per point, precomputed once: the position uncertainty e (metres, capped at max_radius_m) and
// the norm of the light (-1 when the light is not certain: the light term then drops out).
struct Aux {
  std::vector<float> e, norm;
};

struct Scorer {
  float max_radius, gate_sigmas, s_d, s_c, light_scale;
  explicit Scorer(const MergeCloudOptions& o)
      : max_radius(float(o.max_radius_m)),
        gate_sigmas(float(o.gate_sigmas)),
        s_d(float(o.s_d_m)),
        s_c(float(o.s_c)),
        light_scale(float(o.light_scale_m)) {}
  // Eq. 10-11 score of the pair, or a negative value when it fails the gate. A pair that cannot
  // beat `best` may return early with any value above it (its score is at least w d / (w + c)).
  float operator()(const Point7& a, float e_a, float n_a, const Point7& b, float e_b, float n_b,
                   float reach_b, float d2, float best) const {
    const float es = e_a + e_b;
    const float gate = std::min(max_radius, gate_sigmas * es + reach_b);
    if (d2 > gate * gate) return -1;
    const float d = std::sqrt(d2);
    if (n_a < 0 || n_b < 0 || s_c <= 0) return d;
    const float w = s_d / std::max(es, 1e-9f);
    const float lower = w * d / (w + s_c);
    if (lower > best) return lower;
    const float dr = a.light_r - b.light_r, dg = a.light_g - b.light_g, db = a.light_b - b.light_b;
    const float norm = std::max(n_a, n_b);
    const float l = norm > 0 ? light_scale * std::sqrt(dr * dr + dg * dg + db * db) / norm : 0.f;
    return (w * d + s_c * l) / (w + s_c);
  }
};

void CheckOptions(const MergeCloudOptions& o) {
  auto positive = [](double v, const char* field) {
    if (!(std::isfinite(v) && v > 0)) throw InputError("merge-cloud options", field, "must be > 0");
  };
  auto non_negative = [](double v, const char* field) {
    if (!(std::isfinite(v) && v >= 0)) {
      throw InputError("merge-cloud options", field, "must be >= 0");
    }
  };
  positive(o.disparity_sigma_codes, "disparity_sigma_codes");
  non_negative(o.sample_spacing_rad, "sample_spacing_rad");
  positive(o.gate_sigmas, "gate_sigmas");
  positive(o.max_radius_m, "max_radius_m");
  positive(o.s_d_m, "s_d_m");
  non_negative(o.s_c, "s_c");
  non_negative(o.light_scale_m, "light_scale_m");
  if (o.projective_window_px < 0 || o.projective_window_px > 3) {
    throw InputError("merge-cloud options", "projective_window_px", "must be in 0..3");
  }
  if (o.max_candidates < 1 || o.max_candidates > 64) {
    throw InputError("merge-cloud options", "max_candidates", "must be in 1..64");
  }
  o.depth_model.Validate("merge-cloud options: depth model");
}

// For every point of `next`, the index of its best partner in `base` (or -1) and the score.
void AssociateKdTree(const PointCloud7& base, const Aux& aux_base, const PointCloud7& next,
                     const Aux& aux_next, const MergeCloudOptions& o, std::vector<int32_t>* partner,
                     std::vector<float>* score) {
  thread_local PackedPoints packed;  // reused: a 30 FPS loop should not fault in fresh pages
  packed.xyz.resize(3 * base.size());
  for (size_t i = 0; i < base.size(); ++i) {
    packed.xyz[3 * i] = base.points[i].x;
    packed.xyz[3 * i + 1] = base.points[i].y;
    packed.xyz[3 * i + 2] = base.points[i].z;
  }
  KdTree tree(3, packed, nanoflann::KDTreeSingleIndexAdaptorParams(16));
  tree.buildIndex();
  const Scorer scorer(o);
  const int kmax = o.max_candidates;
  std::vector<uint32_t> idx(kmax);
  std::vector<float> d2(kmax);
  const nanoflann::SearchParams params(32, 0, false);
  for (size_t j = 0; j < next.size(); ++j) {
    const Point7& b = next.points[j];
    const float range = std::sqrt(b.x * b.x + b.y * b.y + b.z * b.z);
    const float reach = float(2 * o.sample_spacing_rad) * range;
    const float e_b = aux_next.e[j], n_b = aux_next.norm[j];
    // e_a is about e_b for the same surface point; search a little wider, gate exactly.
    const float radius = std::min(float(o.max_radius_m), float(o.gate_sigmas) * 3 * e_b + reach);
    nanoflann::KNNResultSet<float, uint32_t> result(kmax);
    result.init(idx.data(), d2.data());
    d2[kmax - 1] = radius * radius;  // prune everything beyond the radius
    const float query[3] = {b.x, b.y, b.z};
    tree.findNeighbors(result, query, params);
    int32_t best = -1;
    float best_score = std::numeric_limits<float>::infinity();
    for (size_t c = 0; c < result.size(); ++c) {
      const uint32_t i = idx[c];
      const Point7& a = base.points[i];
      const float dx = a.x - b.x, dy = a.y - b.y, dz = a.z - b.z;
      const float s = scorer(a, aux_base.e[i], aux_base.norm[i], b, e_b, n_b, reach,
                             dx * dx + dy * dy + dz * dz, best_score);
      if (s >= 0 && (s < best_score || (s == best_score && int32_t(i) < best))) {
        best_score = s;
        best = static_cast<int32_t>(i);
      }
    }
    (*partner)[j] = best;
    (*score)[j] = best >= 0 ? best_score : 0.f;
  }
}

void AssociateProjective(const PointCloud7& base, const Aux& aux_base, const PointCloud7& next,
                         const Aux& aux_next, const MergeCloudOptions& o, const Rig& rig,
                         std::vector<int32_t>* partner, std::vector<float>* score) {
  // One pixel grid per camera id of the base cloud: the nearest base point per depth pixel.
  struct Grid {
    uint16_t id;
    FastProjector projector;
    int w, h;
    std::vector<int32_t> index;
    std::vector<float> z;
  };
  std::vector<Grid> grids;
  auto grid_of = [&](uint16_t id, size_t point) -> Grid& {
    for (Grid& g : grids) {
      if (g.id == id) return g;
    }
    if (id >= rig.cameras.size()) {
      throw InputError("merge-cloud", "camera_id",
                       "point " + std::to_string(point) + " has camera id " + std::to_string(id) +
                           " but the rig has " + std::to_string(rig.cameras.size()) + " cameras");
    }
    const RigCamera& cam = rig.cameras[id];
    const int w = cam.depth.width(), h = cam.depth.height();
    grids.push_back({id, FastProjector(cam.depth, cam.ref_from_depth.Inverse()), w, h,
                     std::vector<int32_t>(size_t(w) * h, -1),
                     std::vector<float>(size_t(w) * h, std::numeric_limits<float>::infinity())});
    return grids.back();
  };
  Grid* last = nullptr;
  for (size_t i = 0; i < base.size(); ++i) {
    const Point7& a = base.points[i];
    Grid& g = last && last->id == a.camera_id ? *last : grid_of(a.camera_id, i);
    last = &g;
    float u, v, z;
    if (!g.projector.Project(a.x, a.y, a.z, &u, &v, &z)) continue;
    if (!(u >= -0.5f && v >= -0.5f)) continue;  // then truncation rounds to the nearest pixel
    const int ui = static_cast<int>(u + 0.5f), vi = static_cast<int>(v + 0.5f);
    if (ui >= g.w || vi >= g.h) continue;
    const size_t at = size_t(vi) * g.w + ui;
    if (z < g.z[at]) {
      g.z[at] = z;
      g.index[at] = static_cast<int32_t>(i);
    }
  }
  const Scorer scorer(o);
  for (size_t j = 0; j < next.size(); ++j) {
    const Point7& b = next.points[j];
    const float range = std::sqrt(b.x * b.x + b.y * b.y + b.z * b.z);
    const float reach = float(2 * o.sample_spacing_rad) * range;
    const float e_b = aux_next.e[j], n_b = aux_next.norm[j];
    int32_t best = -1;
    float best_score = std::numeric_limits<float>::infinity();
    for (const Grid& g : grids) {
      float uf, vf, zf;
      if (!g.projector.Project(b.x, b.y, b.z, &uf, &vf, &zf)) continue;
      if (!(uf >= -1.5f && vf >= -1.5f)) continue;
      const int u = static_cast<int>(uf + 1.5f) - 1, v = static_cast<int>(vf + 1.5f) - 1;
      if (u > g.w || v > g.h) continue;
      const int r = o.projective_window_px;
      for (int vv = std::max(0, v - r); vv <= std::min(g.h - 1, v + r); ++vv) {
        const int32_t* row = g.index.data() + size_t(vv) * g.w;
        for (int uu = std::max(0, u - r); uu <= std::min(g.w - 1, u + r); ++uu) {
          const int32_t i = row[uu];
          if (i < 0) continue;
          const Point7& a = base.points[i];
          const float dx = a.x - b.x, dy = a.y - b.y, dz = a.z - b.z;
          const float s = scorer(a, aux_base.e[i], aux_base.norm[i], b, e_b, n_b, reach,
                                 dx * dx + dy * dy + dz * dz, best_score);
          if (s >= 0 && (s < best_score || (s == best_score && i < best))) {
            best_score = s;
            best = i;
          }
        }
      }
    }
    (*partner)[j] = best;
    (*score)[j] = best >= 0 ? best_score : 0.f;
  }
}

void FillAux(const PointCloud7& cloud, const MergeCloudOptions& o, Aux* aux) {
  aux->e.resize(cloud.size());
  aux->norm.resize(cloud.size());
  for (size_t i = 0; i < cloud.size(); ++i) {
    const Point7& p = cloud.points[i];
    aux->e[i] = static_cast<float>(std::min<double>(
        o.max_radius_m, PositionSigmaM(o.depth_model, p.certainty, o.disparity_sigma_codes)));
    aux->norm[i] =
        p.light_certainty > 0
            ? std::sqrt(p.light_r * p.light_r + p.light_g * p.light_g + p.light_b * p.light_b)
            : -1.f;
  }
}

// Merges `next` into `base`, writing the result to `out` (which must be neither).
void MergeTwo(const PointCloud7& base, const PointCloud7& next, const MergeCloudOptions& o,
              const Rig* rig, MergeCloudStats* stats, PointCloud7* out) {
  thread_local Aux aux_base, aux_next;
  thread_local std::vector<float> score, best_c;
  thread_local std::vector<int32_t> partner;
  FillAux(base, o, &aux_base);
  FillAux(next, o, &aux_next);
  partner.assign(next.size(), -1);
  score.assign(next.size(), 0.f);
  if (!base.points.empty()) {
    if (o.association == MergeCloudOptions::Association::kKdTree) {
      AssociateKdTree(base, aux_base, next, aux_next, o, &partner, &score);
    } else {
      AssociateProjective(base, aux_base, next, aux_next, o, *rig, &partner, &score);
    }
  }
  // Fuse in place: each base point keeps running certainty-weighted means.
  out->points.assign(base.points.begin(), base.points.end());
  best_c.resize(base.size());
  for (size_t i = 0; i < base.size(); ++i) best_c[i] = base.points[i].certainty;
  double score_sum = 0;
  size_t matched = 0;
  for (size_t j = 0; j < next.size(); ++j) {
    const int32_t i = partner[j];
    if (i < 0) continue;
    Point7& a = out->points[i];
    const Point7& b = next.points[j];
    const float c = a.certainty + b.certainty;
    if (c > 0) {
      const float f = b.certainty / c;
      a.x += f * (b.x - a.x);
      a.y += f * (b.y - a.y);
      a.z += f * (b.z - a.z);
    }
    a.certainty = c;
    const float lc = a.light_certainty + b.light_certainty;
    if (lc > 0) {
      const float f = b.light_certainty / lc;
      a.light_r += f * (b.light_r - a.light_r);
      a.light_g += f * (b.light_g - a.light_g);
      a.light_b += f * (b.light_b - a.light_b);
      a.exposure_k += f * (b.exposure_k - a.exposure_k);
    }
    a.light_certainty = lc;
    if (b.certainty > best_c[i]) best_c[i] = b.certainty, a.camera_id = b.camera_id;
    score_sum += score[j];
    ++matched;
  }
  for (size_t j = 0; j < next.size(); ++j) {
    if (partner[j] < 0) out->points.push_back(next.points[j]);
  }
  if (stats) {
    stats->matched += matched;
    stats->kept_unmatched += next.size() - matched;
    stats->mean_score_m += score_sum;  // divided by the total match count at the end
  }
}

}  // namespace

void MergeClouds(const std::vector<const PointCloud7*>& clouds, const MergeCloudOptions& options,
                 PointCloud7* out, MergeCloudStats* stats, const Rig* rig) {
  CheckOptions(options);
  if (options.association == MergeCloudOptions::Association::kProjective && rig == nullptr) {
    throw InputError("merge-cloud", "association", "projective association needs the rig");
  }
  MergeCloudStats local;
  for (const PointCloud7* c : clouds) {
    if (c == out) throw InputError("merge-cloud", "output", "must not be one of the inputs");
    local.points_in += c->size();
  }
  if (clouds.empty()) {
    out->points.clear();
  } else if (clouds.size() == 1) {
    out->points = clouds[0]->points;
  } else {
    PointCloud7 partial;
    for (size_t i = 1; i < clouds.size(); ++i) {
      const PointCloud7& base = i == 1 ? *clouds[0] : partial;
      if (i + 1 == clouds.size()) {
        MergeTwo(base, *clouds[i], options, rig, &local, out);
      } else {
        PointCloud7 next_partial;
        MergeTwo(base, *clouds[i], options, rig, &local, &next_partial);
        partial = std::move(next_partial);
      }
    }
  }
  local.points_out = out->size();
  local.mean_score_m = local.matched ? local.mean_score_m / double(local.matched) : 0;
  if (stats) *stats = local;
}

PointCloud7 MergeClouds(const std::vector<PointCloud7>& clouds, const MergeCloudOptions& options,
                        MergeCloudStats* stats, const Rig* rig) {
  std::vector<const PointCloud7*> pointers;
  for (const PointCloud7& c : clouds) pointers.push_back(&c);
  PointCloud7 out;
  MergeClouds(pointers, options, &out, stats, rig);
  return out;
}

}  // namespace hdr3d

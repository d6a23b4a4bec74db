#include "hdr3d/cloud/merge_cloud.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <nanoflann.hpp>
#include <opencv2/core.hpp>
#include <string>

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

struct Scorer {
  const MergeCloudOptions& o;
  // Score of the pair, or a negative value when it fails the gate.
  double operator()(const Point7& a, double e_a, const Point7& b, double e_b, double reach_b,
                    double d2) const {
    const double gate = std::min(o.max_radius_m, o.gate_sigmas * (e_a + e_b) + reach_b);
    if (d2 > gate * gate) return -1;
    const double d = std::sqrt(d2);
    const double w = o.s_d_m / std::max(e_a + e_b, 1e-9);
    if (!(a.light_certainty > 0 && b.light_certainty > 0) || o.s_c <= 0) return d;
    const double dr = a.light_r - b.light_r, dg = a.light_g - b.light_g, db = a.light_b - b.light_b;
    const double na = std::sqrt(double(a.light_r) * a.light_r + double(a.light_g) * a.light_g +
                                double(a.light_b) * a.light_b);
    const double nb = std::sqrt(double(b.light_r) * b.light_r + double(b.light_g) * b.light_g +
                                double(b.light_b) * b.light_b);
    const double norm = std::max(na, nb);
    const double l = norm > 0 ? o.light_scale_m * std::sqrt(dr * dr + dg * dg + db * db) / norm : 0;
    return (w * d + o.s_c * l) / (w + o.s_c);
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
  if (o.max_candidates < 1 || o.max_candidates > 64) {
    throw InputError("merge-cloud options", "max_candidates", "must be in 1..64");
  }
  o.depth_model.Validate("merge-cloud options: depth model");
}

// For every point of `next`, the index of its best partner in `base` (or -1) and the score.
void AssociateKdTree(const PointCloud7& base, const std::vector<float>& e_base,
                     const PointCloud7& next, const std::vector<float>& e_next,
                     const MergeCloudOptions& o, std::vector<int32_t>* partner,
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
  const Scorer scorer{o};
  const int kmax = o.max_candidates;
  std::vector<uint32_t> idx(kmax);
  std::vector<float> d2(kmax);
  const nanoflann::SearchParams params(32, 0, false);
  for (size_t j = 0; j < next.size(); ++j) {
    const Point7& b = next.points[j];
    const double range = std::sqrt(double(b.x) * b.x + double(b.y) * b.y + double(b.z) * b.z);
    const double reach = 2 * o.sample_spacing_rad * range;
    // e_a is about e_b for the same surface point; search a little wider, gate exactly.
    const double radius = std::min(o.max_radius_m, o.gate_sigmas * 3 * e_next[j] + reach);
    nanoflann::KNNResultSet<float, uint32_t> result(kmax);
    result.init(idx.data(), d2.data());
    d2[kmax - 1] = static_cast<float>(radius * radius);  // prune everything beyond the radius
    const float query[3] = {b.x, b.y, b.z};
    tree.findNeighbors(result, query, params);
    int32_t best = -1;
    double best_score = std::numeric_limits<double>::infinity();
    for (size_t c = 0; c < result.size(); ++c) {
      const uint32_t i = idx[c];
      const Point7& a = base.points[i];
      const double dx = double(a.x) - b.x, dy = double(a.y) - b.y, dz = double(a.z) - b.z;
      const double s = scorer(a, e_base[i], b, e_next[j], reach, dx * dx + dy * dy + dz * dz);
      if (s >= 0 && (s < best_score || (s == best_score && int32_t(i) < best))) {
        best_score = s;
        best = static_cast<int32_t>(i);
      }
    }
    (*partner)[j] = best;
    (*score)[j] = best >= 0 ? static_cast<float>(best_score) : 0.f;
  }
}

void AssociateProjective(const PointCloud7& base, const std::vector<float>& e_base,
                         const PointCloud7& next, const std::vector<float>& e_next,
                         const MergeCloudOptions& o, const Rig& rig, std::vector<int32_t>* partner,
                         std::vector<float>* score) {
  struct Grid {
    Pose depth_from_ref;
    const CameraModel* model;
    cv::Mat1i index;
    cv::Mat1f z;
  };
  std::map<uint16_t, Grid> grids;
  for (size_t i = 0; i < base.size(); ++i) {
    const Point7& a = base.points[i];
    auto it = grids.find(a.camera_id);
    if (it == grids.end()) {
      if (a.camera_id >= rig.cameras.size()) {
        throw InputError("merge-cloud", "camera_id",
                         "point " + std::to_string(i) + " has camera id " +
                             std::to_string(a.camera_id) + " but the rig has " +
                             std::to_string(rig.cameras.size()) + " cameras");
      }
      const RigCamera& cam = rig.cameras[a.camera_id];
      Grid g{
          cam.ref_from_depth.Inverse(), &cam.depth,
          cv::Mat1i(cam.depth.height(), cam.depth.width(), -1),
          cv::Mat1f(cam.depth.height(), cam.depth.width(), std::numeric_limits<float>::infinity())};
      it = grids.emplace(a.camera_id, std::move(g)).first;
    }
    Grid& g = it->second;
    Eigen::Vector2d px;
    const Eigen::Vector3d pd = g.depth_from_ref * Eigen::Vector3d(a.x, a.y, a.z);
    if (!g.model->Project(pd, &px)) continue;
    const int u = static_cast<int>(std::lround(px.x())), v = static_cast<int>(std::lround(px.y()));
    if (u < 0 || v < 0 || u >= g.index.cols || v >= g.index.rows) continue;
    if (pd.z() < g.z(v, u)) {
      g.z(v, u) = static_cast<float>(pd.z());
      g.index(v, u) = static_cast<int>(i);
    }
  }
  const Scorer scorer{o};
  for (size_t j = 0; j < next.size(); ++j) {
    const Point7& b = next.points[j];
    const double range = std::sqrt(double(b.x) * b.x + double(b.y) * b.y + double(b.z) * b.z);
    const double reach = 2 * o.sample_spacing_rad * range;
    int32_t best = -1;
    double best_score = std::numeric_limits<double>::infinity();
    for (auto& [id, g] : grids) {
      Eigen::Vector2d px;
      if (!g.model->Project(g.depth_from_ref * Eigen::Vector3d(b.x, b.y, b.z), &px)) continue;
      const int u = static_cast<int>(std::lround(px.x()));
      const int v = static_cast<int>(std::lround(px.y()));
      for (int vv = std::max(0, v - 1); vv <= std::min(g.index.rows - 1, v + 1); ++vv) {
        const int* row = g.index.ptr<int>(vv);
        for (int uu = std::max(0, u - 1); uu <= std::min(g.index.cols - 1, u + 1); ++uu) {
          const int i = row[uu];
          if (i < 0) continue;
          const Point7& a = base.points[i];
          const double dx = double(a.x) - b.x, dy = double(a.y) - b.y, dz = double(a.z) - b.z;
          const double s = scorer(a, e_base[i], b, e_next[j], reach, dx * dx + dy * dy + dz * dz);
          if (s >= 0 && (s < best_score || (s == best_score && i < best))) {
            best_score = s;
            best = i;
          }
        }
      }
    }
    (*partner)[j] = best;
    (*score)[j] = best >= 0 ? static_cast<float>(best_score) : 0.f;
  }
}

void Sigmas(const PointCloud7& cloud, const MergeCloudOptions& o, std::vector<float>* e) {
  e->resize(cloud.size());
  for (size_t i = 0; i < cloud.size(); ++i) {
    (*e)[i] = static_cast<float>(std::min<double>(
        o.max_radius_m,
        PositionSigmaM(o.depth_model, cloud.points[i].certainty, o.disparity_sigma_codes)));
  }
}

// Merges `next` into `base`, writing the result to `out` (which must be neither).
void MergeTwo(const PointCloud7& base, const PointCloud7& next, const MergeCloudOptions& o,
              const Rig* rig, MergeCloudStats* stats, PointCloud7* out) {
  thread_local std::vector<float> e_base, e_next, score, best_c;
  thread_local std::vector<int32_t> partner;
  Sigmas(base, o, &e_base);
  Sigmas(next, o, &e_next);
  partner.assign(next.size(), -1);
  score.assign(next.size(), 0.f);
  if (!base.points.empty()) {
    if (o.association == MergeCloudOptions::Association::kKdTree) {
      AssociateKdTree(base, e_base, next, e_next, o, &partner, &score);
    } else {
      AssociateProjective(base, e_base, next, e_next, o, *rig, &partner, &score);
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

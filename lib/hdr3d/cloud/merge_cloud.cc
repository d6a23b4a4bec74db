#include "hdr3d/cloud/merge_cloud.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <opencv2/core.hpp>
#include <string>

#include "hdr3d/camera/fast_projector.h"
#include "hdr3d/cloud/merge_cloud_kernels.h"
#include "hdr3d/cloud/morton_kdtree.h"
#include "hdr3d/core/error.h"

namespace hdr3d {

namespace {

using namespace merge_kernels;  // NOLINT: this file drives them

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

// Fuses the points of `next` into `out`, which holds a copy of the base (and grows by the
// unmatched points), in the order of `next`: each base point keeps running certainty-weighted
// means. `best_c` holds, per base point, the certainty of its most certain contributor so far.
class Fusion {
 public:
  Fusion(PointCloud7* out, std::vector<float>* best_c) : out_(out), best_c_(best_c->data()) {}

  // Points b[0, m) with their partners (-1: none) and scores.
  void Block(const Point7* b, size_t m, const int32_t* partner, const float* score) {
    for (size_t j = 0; j < m; ++j) {
      const int32_t i = partner[j];
      if (i < 0) {
        out_->points.push_back(b[j]);
        continue;
      }
      Fuse(b[j], i);
      score_sum_ += score[j];
      ++matched_;
    }
  }
  double score_sum() const { return score_sum_; }
  size_t matched() const { return matched_; }

 private:
  // The share of b in a running mean of a (weight wa) and b (weight wb), and the summed weight:
  // in float, or where the float sum overflows (certainties near 3.4e38) in double, the sum then
  // saturating at FLT_MAX (the mean stays exact; only the total certainty is clamped).
  static float Share(float wa, float wb, float* sum) {
    const float s = wa + wb;
    if (s <= std::numeric_limits<float>::max()) {
      *sum = s;
      return s > 0 ? wb / s : 0.0f;
    }
    *sum = std::numeric_limits<float>::max();
    return static_cast<float>(double(wb) / (double(wa) + double(wb)));
  }
  // a + f (b - a) for f in [0, 1], kept between a and b (where rounding would step out: an
  // exposure of 0 from a = 3e38, b = 1e-45, f = 1), without the overflow of b - a for values of
  // opposite signs near the float limit.
  static float Towards(float a, float b, float f) {
    const float d = b - a;
    const float t = std::abs(d) <= std::numeric_limits<float>::max()
                        ? a + f * d
                        : static_cast<float>(a + f * (double(b) - double(a)));
    return std::clamp(t, std::min(a, b), std::max(a, b));
  }

  void Fuse(const Point7& b, int32_t i) {
    Point7& a = out_->points[i];
    float c = 0;
    const float fc = Share(a.certainty, b.certainty, &c);
    if (c > 0) {
      a.x = Towards(a.x, b.x, fc);
      a.y = Towards(a.y, b.y, fc);
      a.z = Towards(a.z, b.z, fc);
    }
    a.certainty = c;
    float lc = 0;
    const float fl = Share(a.light_certainty, b.light_certainty, &lc);
    if (lc > 0) {
      a.light_r = Towards(a.light_r, b.light_r, fl);
      a.light_g = Towards(a.light_g, b.light_g, fl);
      a.light_b = Towards(a.light_b, b.light_b, fl);
      a.exposure_k = Towards(a.exposure_k, b.exposure_k, fl);
    }
    a.light_certainty = lc;
    if (b.certainty > best_c_[i]) best_c_[i] = b.certainty, a.camera_id = b.camera_id;
  }

  PointCloud7* out_;
  float* best_c_;
  double score_sum_ = 0;
  size_t matched_ = 0;
};

// One pixel grid per camera id of the base cloud: the nearest base point per depth pixel.
struct Grid {
  uint16_t id;
  FastProjector projector;
  int w, h;
  std::vector<int32_t> index;  // -1: no base point
  std::vector<float> z;
  std::vector<float> records;  // (pixels + 1) records of kFields floats, valid where index >= 0
};

// For every point of `next`, the index of its best partner in `base` (or -1) and the score: a
// k-d tree over the base (MortonKdTree), the points of `next` taken kBlock at a time in the
// tree's Morton order (neighbours in space: the searches, a packet at a time, and the candidates'
// records stay in the cache), each block's candidates scored like the projective association's.
void AssociateKdTree(const PointCloud7& base, const PointCloud7& next, const MergeCloudOptions& o,
                     std::vector<int32_t>* partner, std::vector<float>* score) {
  thread_local MortonKdTree tree;  // reused: a 30 FPS loop should not fault in fresh pages
  thread_local std::vector<float> records;
  thread_local std::vector<int32_t> index_of_slot;
  tree.Build(base);
  const float cap = float(o.max_radius_m);
  // The records in the tree's order, and a sentinel slot (no point) at the end.
  const std::vector<uint32_t>& slots = tree.slot_index();
  const size_t n = slots.size();
  if (n >= size_t(std::numeric_limits<int32_t>::max() / kFields)) {  // (record offsets)
    throw InputError("merge-cloud", "base cloud",
                     "has " + std::to_string(n) + " points; the k-d association takes at most " +
                         std::to_string(std::numeric_limits<int32_t>::max() / kFields - 1));
  }
  records.resize(kFields * (n + 1));
  index_of_slot.resize(n + 1);
  QueryBlock q;  // the block of base points, then of `next`
  for (size_t s0 = 0; s0 < n; s0 += kBlock) {
    const int m = static_cast<int>(std::min<size_t>(kBlock, n - s0));
    Prepare(o, base.points.data(), &slots[s0], m, &q);
    for (int k = 0; k < m; ++k) {
      StoreRecord(q, k, records.data() + (s0 + k) * kFields);
      index_of_slot[s0 + k] = static_cast<int32_t>(slots[s0 + k]);
    }
  }
  StoreSentinel(records.data() + n * kFields);
  index_of_slot[n] = -1;
  const ScoreParams params{float(o.max_radius_m), float(o.gate_sigmas), float(o.s_d_m),
                           float(o.s_c), float(o.light_scale_m)};
  const int kmax = o.max_candidates;
  constexpr int kPacket = MortonKdTree::kPacket;
  thread_local std::vector<uint32_t> order;
  thread_local std::vector<int32_t> candidate;  // [c][jb]: slot of candidate c of point jb
  candidate.resize(size_t(kmax) * kBlock);
  tree.Order(next, &order);
  uint32_t slot[kPacket * 64];
  float d2[kPacket * 64], r2[kPacket];
  int found[kPacket];
  for (size_t j0 = 0; j0 < next.size(); j0 += kBlock) {
    const int m = static_cast<int>(std::min<size_t>(kBlock, next.size() - j0));
    Prepare(o, next.points.data(), &order[j0], m, &q);
    for (int p0 = 0; p0 < m; p0 += kPacket) {
      const int pm = std::min(kPacket, m - p0);
      // e_a is about e_b for the same surface point; search a little wider, gate exactly.
      for (int k = 0; k < pm; ++k) {
        const float radius =
            std::min(cap, float(o.gate_sigmas) * 3 * q.e[p0 + k] + q.reach[p0 + k]);
        r2[k] = radius * radius;
      }
      tree.NearestPacket(q.x + p0, q.y + p0, q.z + p0, r2, pm, kmax, nullptr, d2, found, slot);
      for (int k = 0; k < pm; ++k) {
        for (int c = 0; c < kmax; ++c) {
          candidate[size_t(c) * kBlock + p0 + k] =
              c < found[k] ? static_cast<int32_t>(slot[k * kmax + c]) : static_cast<int32_t>(n);
        }
      }
    }
    for (int c = 0; c < kmax; ++c) {
      ScoreCandidates(params, index_of_slot.data(), records.data(),
                      candidate.data() + size_t(c) * kBlock, m, &q);
    }
    for (int k = 0; k < m; ++k) {
      const size_t j = order[j0 + k];
      (*partner)[j] = q.best[k];
      (*score)[j] = q.best[k] >= 0 ? q.best_score[k] : 0.f;
    }
  }
}

// e and the light norm are computed where a point is read anyway (the clouds are
// ~10 MB each, and every pass over them costs about a millisecond).
// Each block of `next` is fused as soon as it is associated, while it is in the cache (the
// grids hold copies of the base points, so fusing into `out` does not change what later blocks
// see). Copies the base into `out` (empty, with capacity for both) and sets best_c on the way.
void MergeProjective(const PointCloud7& base, const PointCloud7& next, const MergeCloudOptions& o,
                     const Rig& rig, PointCloud7* out, std::vector<float>* best_c, Fusion* fusion) {
  // Reused between calls, as a 30 FPS loop needs (fresh pages cost ~1 ms per VGA grid).
  thread_local std::vector<Grid> grid_store;
  size_t grids = 0;
  auto grid_of = [&](uint16_t id, size_t point) -> Grid& {
    for (size_t k = 0; k < grids; ++k) {
      if (grid_store[k].id == id) return grid_store[k];
    }
    if (id >= rig.cameras.size()) {
      throw InputError("merge-cloud", "camera_id",
                       "point " + std::to_string(point) + " has camera id " + std::to_string(id) +
                           " but the rig has " + std::to_string(rig.cameras.size()) + " cameras");
    }
    const RigCamera& cam = rig.cameras[id];
    const FastProjector projector(cam.depth, cam.ref_from_depth.Inverse());
    if (grids == grid_store.size()) grid_store.push_back({id, projector, 0, 0, {}, {}, {}});
    Grid& g = grid_store[grids++];
    g.id = id;
    g.projector = projector;
    g.w = cam.depth.width();
    g.h = cam.depth.height();
    // One more pixel: the sentinel that window pixels outside the image read (no point).
    const size_t pixels = size_t(g.w) * g.h;
    if (pixels >= size_t(std::numeric_limits<int32_t>::max() / kFields)) {  // (record offsets)
      throw InputError("merge-cloud", "rig",
                       "depth sensor " + std::to_string(id) + " is too large");
    }
    g.index.assign(pixels + 1, -1);
    g.z.assign(pixels, std::numeric_limits<float>::infinity());
    g.records.resize(kFields * (pixels + 1));
    StoreSentinel(g.records.data() + pixels * kFields);
    return g;
  };
  float bu[kBlock], bv[kBlock], bd[kBlock];
  QueryBlock q;  // the block of base points, then of `next`
  // The grids: base points in runs of one camera id, a block at a time.
  for (size_t i = 0; i < base.size();) {
    const uint16_t id = base.points[i].camera_id;
    size_t end = i + 1;
    while (end < base.size() && end - i < size_t(kBlock) && base.points[end].camera_id == id) ++end;
    Grid& g = grid_of(id, i);
    const int m = static_cast<int>(end - i);
    Prepare(o, &base.points[i], nullptr, m, &q);
    out->points.insert(out->points.end(), base.points.begin() + i, base.points.begin() + end);
    for (size_t k = i; k < end; ++k) (*best_c)[k] = base.points[k].certainty;
    g.projector.ProjectMany(q.x, q.y, q.z, m, bu, bv, bd);
    for (int k = 0; k < m; ++k) {
      const float u = bu[k], v = bv[k], z = bd[k];
      if (!(z > 0)) continue;
      // The nearest pixel must be in the image (checked on the floats: converting a huge or
      // infinite u to int would be undefined); then truncation rounds to it.
      if (!(u >= -0.5f && v >= -0.5f && u < g.w - 0.5f && v < g.h - 0.5f)) continue;
      const int ui = static_cast<int>(u + 0.5f), vi = static_cast<int>(v + 0.5f);
      if (ui >= g.w || vi >= g.h) continue;  // (u just below w - 0.5 can round up to w)
      const size_t at = size_t(vi) * g.w + ui;
      if (z < g.z[at]) {
        g.z[at] = z;
        g.index[at] = static_cast<int32_t>(i + k);
        StoreRecord(q, k, g.records.data() + at * kFields);
      }
    }
    i = end;
  }
  // Every point of `next`, a block at a time, projected into every grid; then every point's
  // window of candidates in that grid (ScoreWindow).
  const ScoreParams params{float(o.max_radius_m), float(o.gate_sigmas), float(o.s_d_m),
                           float(o.s_c), float(o.light_scale_m)};
  const int r = o.projective_window_px;
  const ScoreWindowFn score_window = ScoreWindowFor(r);  // (CheckOptions: r in 0..3)
  int32_t u_centre[kBlock], v_centre[kBlock];
  for (size_t j0 = 0; j0 < next.size(); j0 += kBlock) {
    const int m = static_cast<int>(std::min<size_t>(kBlock, next.size() - j0));
    Prepare(o, &next.points[j0], nullptr, m, &q);
    for (size_t k = 0; k < grids; ++k) {
      const Grid& g = grid_store[k];
      g.projector.ProjectMany(q.x, q.y, q.z, m, bu, bv, bd);
      // The nearest pixel (u, v) = (floor(uf + 1/2), floor(vf + 1/2)) when its window reaches
      // the image (u in [-r, w - 1 + r]: then the truncation below is a floor), else a pixel
      // whose window lies wholly outside.
      const float u_hi = float(g.w) - 0.5f + float(r), v_hi = float(g.h) - 0.5f + float(r);
      const float lo = -0.5f - float(r), shift = float(r + 1);
      for (int jb = 0; jb < m; ++jb) {
        const float uf = bu[jb], vf = bv[jb];
        const bool ok = bd[jb] > 0 && uf >= lo && vf >= lo && uf < u_hi && vf < v_hi;
        u_centre[jb] = ok ? static_cast<int>(uf + 0.5f + shift) - (r + 1) : -2 - r;
        v_centre[jb] = ok ? static_cast<int>(vf + 0.5f + shift) - (r + 1) : -2 - r;
      }
      score_window(params, g.index.data(), g.records.data(), u_centre, v_centre, g.w, g.h, m, &q);
    }
    fusion->Block(&next.points[j0], m, q.best, q.best_score);
  }
}

// Merges `next` into `base`, writing the result to `out` (which must be neither).
void MergeTwo(const PointCloud7& base, const PointCloud7& next, const MergeCloudOptions& o,
              const Rig* rig, MergeCloudStats* stats, PointCloud7* out) {
  thread_local std::vector<float> score, best_c;
  thread_local std::vector<int32_t> partner;
  out->points.clear();
  out->points.reserve(base.size() + next.size());
  best_c.resize(base.size());
  Fusion fusion(out, &best_c);
  if (o.association == MergeCloudOptions::Association::kProjective && !base.points.empty()) {
    try {
      MergeProjective(base, next, o, *rig, out, &best_c, &fusion);
    } catch (...) {
      out->points.clear();  // (not a partial merge: the base is copied on the way)
      throw;
    }
  } else {
    partner.assign(next.size(), -1);
    score.assign(next.size(), 0.f);
    if (!base.points.empty()) {
      AssociateKdTree(base, next, o, &partner, &score);
    }
    out->points.assign(base.points.begin(), base.points.end());
    for (size_t i = 0; i < base.size(); ++i) best_c[i] = base.points[i].certainty;
    fusion.Block(next.points.data(), next.size(), partner.data(), score.data());
  }
  if (stats) {
    stats->matched += fusion.matched();
    stats->kept_unmatched += next.size() - fusion.matched();
    stats->mean_score_m += fusion.score_sum();  // divided by the total match count at the end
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

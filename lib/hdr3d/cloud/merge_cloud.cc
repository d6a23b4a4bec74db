#include "hdr3d/cloud/merge_cloud.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <opencv2/core.hpp>
#include <string>

#include "hdr3d/camera/fast_projector.h"
#include "hdr3d/cloud/morton_kdtree.h"
#include "hdr3d/core/error.h"
#include "hdr3d/core/target_clones.h"

namespace hdr3d {

namespace {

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
  void Fuse(const Point7& b, int32_t i) {
    Point7& a = out_->points[i];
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
    if (b.certainty > best_c_[i]) best_c_[i] = b.certainty, a.camera_id = b.camera_id;
  }

  PointCloud7* out_;
  float* best_c_;
  double score_sum_ = 0;
  size_t matched_ = 0;
};

// The position uncertainty e of a point: DepthModel::SigmaFromCertaintyM in float, capped at
// max_radius_m (which also maps +inf, certainty <= 0, to the cap). Branch-free, so that loops over
// it vectorise.
template <bool kPaper>
inline float SigmaOf(float certainty, float sigma_codes, float cap) {
  const float sigma = kPaper ? sigma_codes / certainty : 1 / std::sqrt(certainty);
  return certainty > 0 ? std::min(cap, sigma) : cap;
}

// A base point as the scorer reads it: a record of eight floats (in the projective
// association's pixel grid, or in the k-d tree's order). The scorer gathers each field with one
// indexed load per point (vectorised); a candidate's fields share one 32-byte record, so a
// window of candidates touches a few cache lines, not eight per row (one per field, as with a
// plane per field).
enum Field { kX, kY, kZ, kLightR, kLightG, kLightB, kSigma, kLightNorm, kFields };

// One pixel grid per camera id of the base cloud: the nearest base point per depth pixel.
struct Grid {
  uint16_t id;
  FastProjector projector;
  int w, h;
  std::vector<int32_t> index;  // -1: no base point
  std::vector<float> z;
  std::vector<float> records;  // (pixels + 1) records of kFields floats, valid where index >= 0
};

// Points are projected kBlock at a time (FastProjector::ProjectMany, vectorised).
constexpr int kBlock = 256;

// The points of `next` being associated, kBlock at a time, with their best candidate so far.
struct QueryBlock {
  float x[kBlock], y[kBlock], z[kBlock], light_r[kBlock], light_g[kBlock], light_b[kBlock];
  float e[kBlock], norm[kBlock], reach[kBlock];
  float best_score[kBlock];
  int32_t best[kBlock];
};

struct ScoreParams {
  float max_radius, gate_sigmas, s_d, s_c, light_scale;
};

// Fills q's point fields and resets its best candidates for p[0, m) (or p[order[0, m)]):
// position, light, e, light norm, reach. Vectorised (the sqrt and division of every point in one
// pass).
// Two loops: a scalar gather into q (GCC does not vectorise loads of the 44-byte records), then
// the arithmetic over q's arrays, vectorised. q->e and q->norm hold the certainties meanwhile.
template <bool kPaper>
HDR3D_CLONES void PrepareBlock(const Point7* __restrict points, const uint32_t* order, int m,
                               float sigma_codes, float cap, float reach_per_m,
                               QueryBlock* __restrict q) {
  auto gather = [&](int k, const Point7& p) {
    q->x[k] = p.x, q->y[k] = p.y, q->z[k] = p.z;
    q->light_r[k] = p.light_r, q->light_g[k] = p.light_g, q->light_b[k] = p.light_b;
    q->e[k] = p.certainty;
    q->norm[k] = p.light_certainty;
  };
  if (order != nullptr) {
    for (int k = 0; k < m; ++k) gather(k, points[order[k]]);
  } else {
    for (int k = 0; k < m; ++k) gather(k, points[k]);
  }
  for (int k = 0; k < m; ++k) {
    const float x = q->x[k], y = q->y[k], z = q->z[k];
    const float r = q->light_r[k], g = q->light_g[k], b = q->light_b[k];
    q->reach[k] = reach_per_m * std::sqrt(x * x + y * y + z * z);
    q->e[k] = SigmaOf<kPaper>(q->e[k], sigma_codes, cap);
    // The light's norm, or -1 when the light is not certain (the light term then drops out).
    const float norm = std::sqrt(r * r + g * g + b * b);
    q->norm[k] = q->norm[k] > 0 ? norm : -1.f;
    q->best_score[k] = std::numeric_limits<float>::infinity();
    q->best[k] = -1;
  }
}

// PrepareBlock with the options' depth model and scales.
void Prepare(const MergeCloudOptions& o, const Point7* points, const uint32_t* order, int m,
             QueryBlock* q) {
  const float sigma_codes = float(o.disparity_sigma_codes), cap = float(o.max_radius_m);
  const float reach_per_m = float(2 * o.sample_spacing_rad);
  if (o.depth_model.certainty_model == DepthModel::CertaintyModel::kPaper) {
    PrepareBlock<true>(points, order, m, sigma_codes, cap, reach_per_m, q);
  } else {
    PrepareBlock<false>(points, order, m, sigma_codes, cap, reach_per_m, q);
  }
}

// Point k of `q` into the record at `at`, as the scorer reads it.
inline void StoreRecord(const QueryBlock& q, int k, float* at) {
  at[kX] = q.x[k];
  at[kY] = q.y[k];
  at[kZ] = q.z[k];
  at[kLightR] = q.light_r[k];
  at[kLightG] = q.light_g[k];
  at[kLightB] = q.light_b[k];
  at[kSigma] = q.e[k];
  at[kLightNorm] = q.norm[k];
}
// The sentinel record at `at` (no point; its index is -1): NaN in every field.
inline void StoreSentinel(float* at) {
  for (int f = 0; f < kFields; ++f) at[f] = std::numeric_limits<float>::quiet_NaN();
}

// The base points' records, read through a pointer per field: GCC 12 does not vectorise the
// scoring loops when the loads are written as fields of one record pointer.
struct Records {
  const float *x, *y, *z, *r, *g, *b, *e, *n;
  explicit Records(const float* records)
      : x(records + kX),
        y(records + kY),
        z(records + kZ),
        r(records + kLightR),
        g(records + kLightG),
        b(records + kLightB),
        e(records + kSigma),
        n(records + kLightNorm) {}
};

// A point of `next` as the scorer reads it (QueryBlock's fields of one point).
struct Query {
  float x, y, z, light_r, light_g, light_b, e, norm, reach;
};
inline Query QueryOf(const QueryBlock& q, int jb) {
  return {q.x[jb],       q.y[jb], q.z[jb],    q.light_r[jb], q.light_g[jb],
          q.light_b[jb], q.e[jb], q.norm[jb], q.reach[jb]};
}

// The eq. 10-11 score of the candidate in record `at` (index[at] -1: none) for point `a`, which
// keeps it when it passes the gate and scores lower than (best_score, best) (ties: the lower
// index, so that the choice does not depend on the order of the candidates). Branch-free, so
// that the loops over a block vectorise. With w = s_d / es (es = e_a + e_b),
// I = (w d + c l) / (w + c) = (s_d d + c es l) / (s_d + c es), and with
// l = light_scale |dq| / norm, one division:
//   I = (s_d d norm + c es light_scale |dq|) / ((s_d + c es) norm).
// No early exit: a bound computed otherwise can round above the score and so reject a tie.
// Every operation is unconditional, ?: only selects between computed values (GCC does not
// if-convert a division or sqrt under a condition, since it may trap; this file is compiled
// with -fno-trapping-math -fno-math-errno for it). The candidate is read a gather per field.
__attribute__((always_inline)) inline void Score(const ScoreParams& p, const Query& a,
                                                 const int32_t* __restrict index,
                                                 const Records& rec, int32_t at, float* best_score,
                                                 int32_t* best) {
  const int32_t i = index[at];
  const int32_t o = at * kFields;
  const float bx = rec.x[o], by = rec.y[o], bz = rec.z[o], br = rec.r[o], bg = rec.g[o],
              bb = rec.b[o], be = rec.e[o], bn = rec.n[o];
  const float dx = bx - a.x, dy = by - a.y, dz = bz - a.z;
  const float d2 = dx * dx + dy * dy + dz * dz;
  const float es = be + a.e;
  const float gate = std::min(p.max_radius, p.gate_sigmas * es + a.reach);
  const bool pass = (i >= 0) & (d2 <= gate * gate);
  const float d = std::sqrt(d2);
  const float c_es = p.s_c * std::max(es, 1e-9f);
  const float denominator = p.s_d + c_es;
  const float sd_d = p.s_d * d;
  const float norm = std::max(bn, a.norm);
  const float dr = br - a.light_r, dg = bg - a.light_g, db = bb - a.light_b;
  const float dq = std::sqrt(dr * dr + dg * dg + db * db);
  const float with_light = sd_d * norm + c_es * p.light_scale * dq;
  const float scaled_denominator = denominator * norm;
  const bool has_norm = norm > 0;
  const float numerator = has_norm ? with_light : sd_d;
  const float divisor = has_norm ? scaled_denominator : denominator;
  const float ratio = numerator / divisor;
  const bool lit = (p.s_c > 0) & (bn >= 0) & (a.norm >= 0);
  const float s = lit ? ratio : d;
  const bool better = pass & ((s < *best_score) | ((s == *best_score) & (i < *best)));
  *best_score = better ? s : *best_score;
  *best = better ? i : *best;
}

// Score for every point jb of `q` and its candidate in record pixel[jb].
HDR3D_CLONES void ScoreCandidates(const ScoreParams& p, const int32_t* __restrict index,
                                  const float* __restrict records, const int32_t* __restrict pixel,
                                  int m, QueryBlock* __restrict q) {
  const Records rec(records);
  for (int jb = 0; jb < m; ++jb) {
    Score(p, QueryOf(*q, jb), index, rec, pixel[jb], &q->best_score[jb], &q->best[jb]);
  }
}

// Score for every point jb of `q` and the candidates of the (2R+1)^2 pixels of a w x h grid
// around pixel (u_centre[jb], v_centre[jb]), row by row; pixels outside the grid read the
// sentinel record (no point). The point's fields and best candidate stay in registers across
// its window.
template <int R>
HDR3D_CLONES void ScoreWindow(const ScoreParams& p, const int32_t* __restrict index,
                              const float* __restrict records, const int32_t* __restrict u_centre,
                              const int32_t* __restrict v_centre, int w, int h, int m,
                              QueryBlock* __restrict q) {
  const Records rec(records);
  const int32_t sentinel = w * h;
  for (int jb = 0; jb < m; ++jb) {
    const Query a = QueryOf(*q, jb);
    float best_score = q->best_score[jb];
    int32_t best = q->best[jb];
#pragma GCC unroll 7
    for (int dv = -R; dv <= R; ++dv) {
#pragma GCC unroll 7
      for (int du = -R; du <= R; ++du) {
        const int uu = u_centre[jb] + du, vv = v_centre[jb] + dv;
        const bool in = uu >= 0 && vv >= 0 && uu < w && vv < h;
        Score(p, a, index, rec, in ? vv * w + uu : sentinel, &best_score, &best);
      }
    }
    q->best_score[jb] = best_score;
    q->best[jb] = best;
  }
}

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
  const auto score_window = r == 0   ? ScoreWindow<0>
                            : r == 1 ? ScoreWindow<1>
                            : r == 2 ? ScoreWindow<2>
                                     : ScoreWindow<3>;  // (CheckOptions: r in 0..3)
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

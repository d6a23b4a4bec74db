#include "hdr3d/cloud/merge_cloud_kernels.h"

#include <algorithm>
#include <cmath>

#include "hdr3d/core/target_clones.h"

namespace hdr3d {
namespace merge_kernels {
namespace {

// The position uncertainty e of a point: DepthModel::SigmaFromCertaintyM in float, capped at
// max_radius_m (which also maps +inf, certainty <= 0, to the cap). Branch-free, so that loops over
// it vectorise.
template <bool kPaper>
inline float SigmaOf(float certainty, float sigma_codes, float cap) {
  const float sigma = kPaper ? sigma_codes / certainty : 1 / std::sqrt(certainty);
  return certainty > 0 ? std::min(cap, sigma) : cap;
}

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

}  // namespace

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

namespace {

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
HDR3D_CLONES void ScoreCandidatesImpl(const ScoreParams& p, const int32_t* __restrict index,
                                      const float* __restrict records,
                                      const int32_t* __restrict pixel, int m,
                                      QueryBlock* __restrict q) {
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

}  // namespace

void ScoreCandidates(const ScoreParams& p, const int32_t* __restrict index,
                     const float* __restrict records, const int32_t* __restrict pixel, int m,
                     QueryBlock* __restrict q) {
  ScoreCandidatesImpl(p, index, records, pixel, m, q);
}

ScoreWindowFn ScoreWindowFor(int r) {
  return r == 0   ? ScoreWindow<0>
         : r == 1 ? ScoreWindow<1>
         : r == 2 ? ScoreWindow<2>
                  : ScoreWindow<3>;
}

}  // namespace merge_kernels
}  // namespace hdr3d

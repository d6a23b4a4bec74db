#pragma once
// The vector kernels of MergeClouds (merge_cloud.cc): preparing blocks of points and scoring
// candidates by eq. 10-11 (reference::MergeTwo in cloud/reference.h is their plain form). Kept
// in their own file so that the flags they need to vectorise (-fno-math-errno
// -fno-trapping-math, lib/CMakeLists.txt) apply to them alone. Internal to cloud/.

#include <cstdint>
#include <limits>

#include "hdr3d/cloud/merge_cloud.h"
#include "hdr3d/cloud/point_cloud7.h"

namespace hdr3d {
namespace merge_kernels {

// A base point as the scorer reads it: a record of eight floats (in the projective
// association's pixel grid, or in the k-d tree's order). The scorer gathers each field with one
// indexed load per point (vectorised); a candidate's fields share one 32-byte record, so a
// window of candidates touches a few cache lines, not eight per row (one per field, as with a
// plane per field).
enum Field { kX, kY, kZ, kLightR, kLightG, kLightB, kSigma, kLightNorm, kFields };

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

// PrepareBlock (merge_cloud_kernels.cc) with the options' depth model and scales.
void Prepare(const MergeCloudOptions& o, const Point7* points, const uint32_t* order, int m,
             QueryBlock* q);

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

// Score for every point jb of `q` and its candidate in record pixel[jb] (index[record] the
// candidate's base index, -1 for none).
void ScoreCandidates(const ScoreParams& p, const int32_t* __restrict index,
                     const float* __restrict records, const int32_t* __restrict pixel, int m,
                     QueryBlock* __restrict q);

// Score for every point jb of `q` and the candidates of the (2R+1)^2 pixels of a w x h grid
// around pixel (u_centre[jb], v_centre[jb]): ScoreWindowFor(R), R in 0..3.
using ScoreWindowFn = void (*)(const ScoreParams& p, const int32_t* __restrict index,
                               const float* __restrict records, const int32_t* __restrict u_centre,
                               const int32_t* __restrict v_centre, int w, int h, int m,
                               QueryBlock* __restrict q);
ScoreWindowFn ScoreWindowFor(int r);

}  // namespace merge_kernels
}  // namespace hdr3d

#pragma once
// The renderer's kernels (render.h, steps 1-4): the block projection and splat layout, pass 1's
// nearest depth, pass 2's sums and the resolution of a row, with the types and constants the
// passes in render.cc share. The hot loops are HDR3D_CLONES: the AVX2 and the SSE2 build give
// identical images. Internal to render/; the plain form is reference::RenderCloud
// (render/reference.h).

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>
#include <utility>
#include <vector>

#include "hdr3d/cloud/point_cloud7.h"

namespace hdr3d {
namespace render_kernels {

constexpr float kInf = std::numeric_limits<float>::infinity();

// Points at Z >= kMaxZ (4.6e18 m, beyond any sensor) count as outside: with the certainty scale
// below, no product c Z of pass 2 can then overflow.
constexpr float kMaxZ = 0x1p62f;
// Light values are scaled into [0, kMaxLight] for the sums when the cloud's largest exceeds it.
constexpr float kMaxLight = 0x1p64f;

// Eight floats in one AVX register (GCC/Clang vector extension: two SSE registers, or plain
// scalar code, where there is no AVX).
typedef float Vec8 __attribute__((vector_size(32)));

// Points per block: each block is projected in one branch-free loop whose outputs stay in L1.
constexpr int kBlock = 256;

// Pass 2 sums a band of 2^kBandShift image rows at a time, in a buffer that stays in L2.
constexpr int kBandShift = 4, kBandRows = 1 << kBandShift;
constexpr uint32_t kNoBand = 0xffffffffu;  // points not drawn as a small splat

// Footprint of a point in metres, |a . p + b|: its depth in its source depth sensor / that
// sensor's fx.
struct FootprintModel {
  float ax = 0, ay = 0, az = 0, b = 0;
};

// What the block loops need.
struct FrameConstants {
  float r[9], t[3];  // camera_from_ref
  float fx, fy, skew, cx, cy, k1, k2, p1, p2, k3;
  float half_scale;  // splat_scale / 2
  float h_min, h_max;
  float width, height;
  float spacing_rad;  // used when there is no rig
  // Pass 2's scales, powers of two (so exact), 1 unless the cloud's values could make a sum
  // overflow (render.cc, ChooseScales): certainty c, light certainty l and light q enter the
  // sums as c * certainty_scale, l * light_certainty_scale and q * light_scale.
  float certainty_scale = 1, light_certainty_scale = 1, light_scale = 1;
  const FootprintModel* footprints = nullptr;  // per rig camera; null = no rig
  size_t rig_cameras = 0;
};

// Z in the virtual camera's frame; both passes evaluate it by these same float operations, so
// pass 2 sees exactly the depths pass 1 put in the front.
inline float CameraZ(const FrameConstants& c, float x, float y, float z) {
  return c.r[6] * x + c.r[7] * y + c.r[8] * z + c.t[2];
}

// Structure-of-arrays scratch for one block.
struct Block {
  float x[kBlock], y[kBlock], z[kBlock], footprint_m[kBlock];
  int has_certainty[kBlock];
  float u[kBlock], v[kBlock], cam_z[kBlock], half_x_per_m[kBlock], half_y_per_m[kBlock];
  int x0[kBlock], y0[kBlock], nx[kBlock], ny[kBlock];
  float du[kBlock], dv[kBlock], support_x[kBlock], support_y[kBlock];
  int kind[kBlock];       // a Kind
  uint32_t band[kBlock];  // band of rows of a small splat's first row; kNoBand for other points
  // The block's tallies: points of each Kind, small splats, changes of band between neighbours.
  int kinds[4], small, band_changes;
  // The block's largest finite certainty, light certainty and |light| (for the scales).
  float max_certainty, max_light_certainty, max_light;
};

// The splats of all points, structure of arrays indexed like the cloud.
struct SplatView {
  uint32_t* packed;  // first pixel's buffer offset | kSecondColumn | kSecondRow
  uint16_t* w[4];    // tent weights at the 2 x 2 block's pixels, in units of kWeightUnit; 0
                     // outside the splat
};

// A splat of more than 2 pixels along x or y (a point seen from much nearer than it was
// sampled): drawn by plain loops.
struct LargeSplat {
  uint32_t index;
  int x0, y0, nx, ny;
  float z, du, dv, support_x, support_y;  // du, dv: the point relative to (x0, y0)
};

constexpr uint32_t kSecondColumn = 1u << 30, kSecondRow = 1u << 31;
// The stored weights are 16-bit fixed point (a splat's weights are at least (0.5 / 8.5)^2, so
// none rounds to 0; the rounding, 8e-6, is far below anything the weights decide).
constexpr float kWeightScale = 65535.0f, kWeightUnit = 1.0f / 65535.0f;
constexpr uint32_t kOffsetMask = kSecondColumn - 1;

// What becomes of a point.
enum Kind : uint8_t { kDrawn = 0, kNoCertainty = 1, kBehind = 2, kOutside = 3 };

// Asks for the record `ahead` records after `p` (integer arithmetic: it may lie past the end),
// as non-temporal: each pass reads a record once, and keeping the 26 MB of a 600k-point cloud out
// of the shared cache leaves it to the depth and sum buffers (about 7% faster).
inline void Prefetch(const Point7* p, size_t ahead) {
  __builtin_prefetch(
      reinterpret_cast<const void*>(reinterpret_cast<uintptr_t>(p) + ahead * sizeof(Point7)), 0, 0);
}

// ceil / floor of a float in [-1, 32768], branch-free (vectorisable, no libm call).
inline int CeilToInt(float a) {
  const int i = static_cast<int>(a);
  return i + static_cast<int>(static_cast<float>(i) < a);
}
inline int FloorToInt(float b) {
  const int i = static_cast<int>(b);
  return i - static_cast<int>(static_cast<float>(i) > b);
}

// A counting sort by band of rows: item i of n goes to every band in bands_of(i) = [first band,
// last band]; band b's items are then (*items)[(*first)[b] .. (*first)[b + 1]), in item order.
template <class BandsOf>
void SortByBand(size_t n, int bands, BandsOf bands_of, std::vector<uint32_t>* first,
                std::vector<uint32_t>* items) {
  first->assign(bands + 1, 0);
  for (size_t i = 0; i < n; ++i) {
    const std::pair<int, int> range = bands_of(i);
    for (int b = range.first; b <= range.second; ++b) ++(*first)[b + 1];
  }
  for (int b = 0; b < bands; ++b) (*first)[b + 1] += (*first)[b];
  items->resize((*first)[bands]);
  std::vector<uint32_t> next(first->begin(), first->end() - 1);
  for (size_t i = 0; i < n; ++i) {
    const std::pair<int, int> range = bands_of(i);
    for (int b = range.first; b <= range.second; ++b)
      (*items)[next[b]++] = static_cast<uint32_t>(i);
  }
}

// The eight sums a point adds to a pixel it joins, per unit of weight: [c, c Z, l, 1 (the
// count), l q_B, l q_G, l q_R, 0], l = max(light certainty, 0), c, l and q times the frame's
// scales (all 1 on ordinary data: then the products are those of the plain formula). From one
// load of the record's eight floats from light_r on, [r, g, b, k, c, l, -, -] (the last two
// lanes are the camera id, the display colour and padding: never used), as [c, c, r, r, b, g, r,
// r] * [s_c, s_c Z, 0, 0, l s_q, l s_q, l s_q, 0] + [0, 0, l, 1, 0, 0, 0, 0] (light is finite, so
// r * 0 adds nothing): the products of the plain formula, in fewer instructions.
static_assert(offsetof(Point7, light_g) == offsetof(Point7, light_r) + 4 &&
                  offsetof(Point7, light_b) == offsetof(Point7, light_r) + 8 &&
                  offsetof(Point7, certainty) == offsetof(Point7, light_r) + 16 &&
                  offsetof(Point7, light_certainty) == offsetof(Point7, light_r) + 20 &&
                  offsetof(Point7, light_r) + 8 * sizeof(float) <= sizeof(Point7),
              "Values loads eight floats from light_r");
// kScaled = false: the frame's scales are all 1 (every ordinary cloud) and are not applied.
template <bool kScaled = true>
inline void Values(const Point7& p, float z, const FrameConstants& c, Vec8* values) {
  Vec8 v;
  // (From the record's address: the 32 bytes span several members.)
  std::memcpy(&v, reinterpret_cast<const char*>(&p) + offsetof(Point7, light_r), sizeof(v));
  float l = p.light_certainty > 0 ? p.light_certainty : 0.0f, lq = l, cs = 1.0f, csz = z;
  if (kScaled) {
    l *= c.light_certainty_scale;
    lq = l * c.light_scale;
    cs = c.certainty_scale;
    csz = cs * z;
  }
  const Vec8 picked = __builtin_shufflevector(v, v, 4, 4, 0, 0, 2, 1, 0, 0);
  const Vec8 scale = {cs, csz, 0.0f, 0.0f, lq, lq, lq, 0.0f};
  const Vec8 offset = {0.0f, 0.0f, l, 1.0f, 0.0f, 0.0f, 0.0f, 0.0f};
  *values = picked * scale + offset;
}

// Whether the frame's scales are all 1.
inline bool Unscaled(const FrameConstants& c) {
  return c.certainty_scale == 1 && c.light_certainty_scale == 1 && c.light_scale == 1;
}

// Adds `values` with weight w to the sums at `acc` when it joins (the count lane gets 1).
inline void Add(float* acc, const Vec8& values, float w, bool joins) {
  const float wj = joins ? w : 0.0f, one = joins ? 1.0f : 0.0f;
  const Vec8 weights = {wj, wj, wj, one, wj, wj, wj, wj};
  Vec8 sum;  // memcpy: unaligned-safe loads and stores, no aliasing questions
  std::memcpy(&sum, acc, sizeof(sum));
  sum += weights * values;
  std::memcpy(acc, &sum, sizeof(sum));
}

// Projects m points of the cloud from `points` on, lays out their splats in `blk`, and writes
// the small ones to `out` (already offset to the first). Returns -1, or with a rig the first
// point whose camera id the rig does not have (then nothing is written).
int ProjectBlock(const Point7* points, int m, const FrameConstants& c, uint32_t dummy,
                 const SplatView& out, Block* blk);

// Pass 1 over the small splats of a block: the nearest Z at every pixel (the flags give the 2 x 2
// block's second column and row; the other points write to the dummy pixel).
void NearestDepth(const uint32_t* packed, const float* zs, int m, size_t stride, float* front);

// Pass 2 over n consecutive small splats of one band: every point joins the pixels of its splat
// where it lies within the depth tolerance of the front (`threshold`), eight sums per pixel
// (Values) in the band's buffer `sums`, whose first pixel is the image buffer's pixel `base`.
void AccumulateSmall(const SplatView& splats, size_t n, const Point7* points,
                     const FrameConstants& c, const float* threshold, size_t stride, size_t base,
                     float* sums);

// The output pixels of one row from its sums: depth = sum(w c Z) / sum(w c), light = sum(w l
// q) / sum(w l), the frame's scales undone (certainties saturate at FLT_MAX). A pixel whose
// depth is not a positive finite number (sums that underflowed, on extreme input) stays empty,
// as does its light when a light value is not finite.
void ResolveRow(const float* acc, int width, const FrameConstants& c, float* depth,
                float* certainty, uint8_t* count, float* light, float* light_certainty,
                uint16_t* coverage, size_t* covered, size_t* contributions);

}  // namespace render_kernels
}  // namespace hdr3d

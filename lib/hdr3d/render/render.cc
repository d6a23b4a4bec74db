#include "hdr3d/render/render.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstring>
#include <limits>
#include <utility>

#include "hdr3d/camera/distortion.h"
#include "hdr3d/core/error.h"
#include "hdr3d/core/target_clones.h"
#include "hdr3d/render/fill_holes.h"

// The hot loops are HDR3D_CLONES: the AVX2 and the SSE2 build give identical images.

namespace hdr3d {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();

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
  float spacing_rad;                           // used when there is no rig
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

// Tent weights of the small splats of a block, 0 for the other points (see ProjectBlock).
// Separate, with restrict pointers, so that GCC vectorises the loop.
HDR3D_CLONES __attribute__((noinline)) void SplatWeights(
    int m, const int* __restrict small, const int* __restrict nxs, const int* __restrict nys,
    const float* __restrict dus, const float* __restrict dvs, const float* __restrict sxs,
    const float* __restrict sys, uint16_t* __restrict w00, uint16_t* __restrict w10,
    uint16_t* __restrict w01, uint16_t* __restrict w11) {
  for (int i = 0; i < m; ++i) {
    const float keep = static_cast<float>(small[i]);
    const float du = dus[i], dv = dvs[i], sx = sxs[i], sy = sys[i];
    const float second_x = std::min(1.0f, std::max(0.0f, static_cast<float>(nxs[i] - 1)));
    const float second_y = std::min(1.0f, std::max(0.0f, static_cast<float>(nys[i] - 1)));
    const float wx0 = 1 - std::abs(du) * sx, wx1 = (1 - std::abs(1 - du) * sx) * second_x;
    const float wy0 = (1 - std::abs(dv) * sy) * keep,
                wy1 = (1 - std::abs(1 - dv) * sy) * second_y * keep;
    // Rounded to the nearest unit (the products lie in [0, 1]).
    w00[i] = static_cast<uint16_t>(static_cast<int>(wx0 * wy0 * kWeightScale + 0.5f));
    w10[i] = static_cast<uint16_t>(static_cast<int>(wx1 * wy0 * kWeightScale + 0.5f));
    w01[i] = static_cast<uint16_t>(static_cast<int>(wx0 * wy1 * kWeightScale + 0.5f));
    w11[i] = static_cast<uint16_t>(static_cast<int>(wx1 * wy1 * kWeightScale + 0.5f));
  }
}

// ProjectBlock's gather of point i: its position and whether it has a certainty, into `blk`.
inline const Point7& Gather(const Point7* points, int i, Block* blk) {
  Prefetch(points + i, kBlock);
  const Point7& p = points[i];
  blk->x[i] = p.x;
  blk->y[i] = p.y;
  blk->z[i] = p.z;
  blk->has_certainty[i] = static_cast<int>(p.certainty > 0) & static_cast<int>(p.certainty < kInf);
  return p;
}

// Projects m points of the cloud from `points` on, lays out their splats in `blk`, and writes
// the small ones to `out` (already offset to the first). Returns -1, or with a rig the first
// point whose camera id the rig does not have (then nothing is written).
HDR3D_CLONES int ProjectBlock(const Point7* points, int m, const FrameConstants& c, uint32_t dummy,
                              const SplatView& out, Block* blk) {
  // Gather (scalar): positions out of the 44-byte records, certainty, footprint. Each point
  // also asks for the record one block ahead (the hardware prefetcher alone leaves this loop
  // waiting for memory).
  if (c.footprints != nullptr) {
    // Camera ids past the rig's read its last camera's model here, and are reported below.
    const uint32_t last = static_cast<uint32_t>(c.rig_cameras - 1);
    uint32_t largest_id = 0;
    for (int i = 0; i < m; ++i) {
      const Point7& p = Gather(points, i, blk);
      const uint32_t id = p.camera_id;
      largest_id = std::max(largest_id, id);
      const FootprintModel& f = c.footprints[std::min(id, last)];
      blk->footprint_m[i] = std::abs(f.ax * p.x + f.ay * p.y + f.az * p.z + f.b);
    }
    if (largest_id > last) {
      // (Not thrown here: with GCC 12 an exception from a target_clones function terminated the
      // program.)
      for (int i = 0; i < m; ++i) {
        if (points[i].camera_id > last) return i;
      }
    }
  } else {
    for (int i = 0; i < m; ++i) {
      const Point7& p = Gather(points, i, blk);
      blk->footprint_m[i] = c.spacing_rad * std::sqrt(p.x * p.x + p.y * p.y + p.z * p.z);
    }
  }
  // Projection (vectorised, float): camera_from_ref * p, then CameraModel::Project's model
  // (Distort, NormalisedToPixel). Points behind the camera give cam_z <= 0 and meaningless u, v;
  // the caller drops them.
  const float r00 = c.r[0], r01 = c.r[1], r02 = c.r[2], r10 = c.r[3], r11 = c.r[4], r12 = c.r[5];
  const float t0 = c.t[0], t1 = c.t[1];
  const float k1 = c.k1, k2 = c.k2, k3 = c.k3, p1 = c.p1, p2 = c.p2;
  const float fx = c.fx, fy = c.fy, skew = c.skew, cx = c.cx, cy = c.cy;
  const float half_scale = c.half_scale;
  for (int i = 0; i < m; ++i) {
    const float px = blk->x[i], py = blk->y[i], pz = blk->z[i];
    const float cam_x = r00 * px + r01 * py + r02 * pz + t0;
    const float cam_y = r10 * px + r11 * py + r12 * pz + t1;
    const float cam_z = CameraZ(c, px, py, pz);
    const float inv_z = 1.0f / cam_z;
    const float x = cam_x * inv_z, y = cam_y * inv_z;
    float xd, yd, r2, radial;
    BrownDistort(x, y, k1, k2, p1, p2, k3, &xd, &yd, &r2, &radial);
    blk->u[i] = fx * xd + skew * yd + cx;
    blk->v[i] = fy * yd + cy;
    blk->cam_z[i] = cam_z;
    // Local scale of the distortion: the mean of its radial and tangential stretch.
    const float stretch = radial + r2 * (k1 + r2 * (2 * k2 + 3 * k3 * r2));
    const float half_per_m = half_scale * std::abs(stretch) * inv_z;
    blk->half_x_per_m[i] = half_per_m * fx;
    blk->half_y_per_m[i] = half_per_m * fy;
  }
  // Splat geometry (vectorised): half-widths, the covered pixel range, the tent weights. The
  // bounds are clamped to [-1, size] first (which also maps NaN to -1), so that the conversions
  // to int are defined; a splat that covers no pixel centre gets nx <= 0 or ny <= 0.
  const float h_min = c.h_min, h_max = c.h_max, w = c.width, h = c.height;
  for (int i = 0; i < m; ++i) {
    const float hx = std::min(h_max, std::max(h_min, blk->footprint_m[i] * blk->half_x_per_m[i]));
    const float hy = std::min(h_max, std::max(h_min, blk->footprint_m[i] * blk->half_y_per_m[i]));
    const float u = blk->u[i], v = blk->v[i];
    const int x0 = std::max(0, CeilToInt(std::min(w, std::max(-1.0f, u - hx))));
    const int x1 =
        std::min(static_cast<int>(w) - 1, FloorToInt(std::min(w, std::max(-1.0f, u + hx))));
    const int y0 = std::max(0, CeilToInt(std::min(h, std::max(-1.0f, v - hy))));
    const int y1 =
        std::min(static_cast<int>(h) - 1, FloorToInt(std::min(h, std::max(-1.0f, v + hy))));
    blk->x0[i] = x0;
    blk->y0[i] = y0;
    blk->nx[i] = x1 - x0 + 1;
    blk->ny[i] = y1 - y0 + 1;
    blk->du[i] = u - static_cast<float>(x0);
    blk->dv[i] = v - static_cast<float>(y0);
    blk->support_x[i] = 1.0f / (hx + 0.5f);
    blk->support_y[i] = 1.0f / (hy + 0.5f);
  }
  // What becomes of each point, and its splat in the cloud-sized arrays. A point drawn as a
  // splat of at most 2 x 2 pixels gets its block's first pixel (with flags for a second column
  // and row) and tent weights (1 - |dx| / (hx + 0.5)) (1 - |dy| / (hy + 0.5)) at (x0, y0),
  // (x0 + 1, y0), (x0, y0 + 1), (x0 + 1, y0 + 1), 0 outside the splat. Any other point gets the
  // spare pixel `dummy` and weights 0, so that the passes need no branch for it; the caller
  // draws the larger splats separately. Plain arithmetic without conditions on floats, in two
  // loops, so that GCC vectorises them.
  const uint32_t stride = static_cast<uint32_t>(c.width) + 1;
  for (int i = 0; i < m; ++i) {
    const int nx = blk->nx[i], ny = blk->ny[i];
    const float z = blk->cam_z[i];
    const int no_certainty = 1 - blk->has_certainty[i];
    const int behind = static_cast<int>(!(z > 0));
    const int outside =
        static_cast<int>(nx <= 0) | static_cast<int>(ny <= 0) | static_cast<int>(!(z < kInf));
    const int kind = no_certainty * kNoCertainty +
                     (1 - no_certainty) * (behind * kBehind + (1 - behind) * outside * kOutside);
    blk->kind[i] = kind;
    const int small =
        static_cast<int>(kind == kDrawn) & static_cast<int>(nx <= 2) & static_cast<int>(ny <= 2);
    const uint32_t offset =
        (static_cast<uint32_t>(blk->y0[i]) * stride + static_cast<uint32_t>(blk->x0[i])) |
        (nx == 2 ? kSecondColumn : 0u) | (ny == 2 ? kSecondRow : 0u);
    out.packed[i] = small ? offset : dummy;
    blk->band[i] = small ? static_cast<uint32_t>(blk->y0[i]) >> kBandShift : kNoBand;
    blk->has_certainty[i] = small;  // reused: 1 for a small splat
  }
  SplatWeights(m, blk->has_certainty, blk->nx, blk->ny, blk->du, blk->dv, blk->support_x,
               blk->support_y, out.w[0], out.w[1], out.w[2], out.w[3]);
  // Tallies (vectorised sums; a histogram indexed by kind would wait on its own stores).
  int drawn = 0, no_certainty = 0, behind = 0, outside = 0, small = 0, changes = 0;
  for (int i = 0; i < m; ++i) {
    const int kind = blk->kind[i];
    drawn += static_cast<int>(kind == kDrawn);
    no_certainty += static_cast<int>(kind == kNoCertainty);
    behind += static_cast<int>(kind == kBehind);
    outside += static_cast<int>(kind == kOutside);
    small += blk->has_certainty[i];
  }
  for (int i = 1; i < m; ++i) changes += static_cast<int>(blk->band[i] != blk->band[i - 1]);
  blk->kinds[kDrawn] = drawn;
  blk->kinds[kNoCertainty] = no_certainty;
  blk->kinds[kBehind] = behind;
  blk->kinds[kOutside] = outside;
  blk->small = small;
  blk->band_changes = changes;
  return -1;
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

// Pass 1 over the small splats of a block: the nearest Z at every pixel (the flags give the 2 x 2
// block's second column and row; the other points write to the dummy pixel).
void NearestDepth(const uint32_t* packed, const float* zs, int m, size_t stride, float* front) {
  for (int j = 0; j < m; ++j) {
    const float z = zs[j], zx = (packed[j] & kSecondColumn) ? z : kInf;
    float* const base = front + (packed[j] & kOffsetMask);
    base[0] = std::min(base[0], z);
    base[1] = std::min(base[1], zx);
    if (packed[j] & kSecondRow) {
      base[stride] = std::min(base[stride], z);
      base[stride + 1] = std::min(base[stride + 1], zx);
    }
  }
}

// The eight sums a point adds to a pixel it joins, per unit of weight: [c, c Z, l, 1 (the
// count), l q_B, l q_G, l q_R, 0], l = max(light certainty, 0). From one load of the record's
// eight floats from light_r on, [r, g, b, k, c, l, -, -] (the last two lanes are the camera id,
// the display colour and padding: never used), as [c, c, r, r, b, g, r, r] * [1, Z, 0, 0, l, l,
// l, 0] + [0, 0, l, 1, 0, 0, 0, 0] (light is finite, so r * 0 adds nothing): the products of the
// plain formula, in fewer instructions.
static_assert(offsetof(Point7, light_g) == offsetof(Point7, light_r) + 4 &&
                  offsetof(Point7, light_b) == offsetof(Point7, light_r) + 8 &&
                  offsetof(Point7, certainty) == offsetof(Point7, light_r) + 16 &&
                  offsetof(Point7, light_certainty) == offsetof(Point7, light_r) + 20 &&
                  offsetof(Point7, light_r) + 8 * sizeof(float) <= sizeof(Point7),
              "Values loads eight floats from light_r");
inline void Values(const Point7& p, float z, Vec8* values) {
  Vec8 v;
  // (From the record's address: the 32 bytes span several members.)
  std::memcpy(&v, reinterpret_cast<const char*>(&p) + offsetof(Point7, light_r), sizeof(v));
  const float l = p.light_certainty > 0 ? p.light_certainty : 0.0f;
  const Vec8 picked = __builtin_shufflevector(v, v, 4, 4, 0, 0, 2, 1, 0, 0);
  const Vec8 scale = {1.0f, z, 0.0f, 0.0f, l, l, l, 0.0f};
  const Vec8 offset = {0.0f, 0.0f, l, 1.0f, 0.0f, 0.0f, 0.0f, 0.0f};
  *values = picked * scale + offset;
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

// Pass 2 over n consecutive small splats of one band: every point joins the pixels of its splat
// where it lies within the depth tolerance of the front (`threshold`), eight sums per pixel
// (Values) in the band's buffer `sums`, whose first pixel is the image buffer's pixel `base`:
// one 8-float operation per pixel with AVX2, two with SSE2.
HDR3D_CLONES void AccumulateSmall(const SplatView& splats, size_t n, const Point7* points,
                                  const FrameConstants& c, const float* threshold, size_t stride,
                                  size_t base, float* sums) {
  for (size_t j = 0; j < n; ++j) {
    Prefetch(points + j, 48);  // the records pass 2 reads next
    const uint32_t packed = splats.packed[j];
    const Point7& p = points[j];
    const float z = CameraZ(c, p.x, p.y, p.z);  // again (cheaper than storing it)
    const float w0 = splats.w[0][j] * kWeightUnit, w1 = splats.w[1][j] * kWeightUnit;
    Vec8 values;
    Values(p, z, &values);
    const size_t offset = packed & kOffsetMask;
    const float* const thr = threshold + offset;
    float* const acc = sums + 8 * (offset - base);
    Add(acc, values, w0, (w0 > 0) & (z <= thr[0]));
    Add(acc + 8, values, w1, (w1 > 0) & (z <= thr[1]));
    if (packed & kSecondRow) {
      const float w2 = splats.w[2][j] * kWeightUnit, w3 = splats.w[3][j] * kWeightUnit;
      Add(acc + 8 * stride, values, w2, (w2 > 0) & (z <= thr[stride]));
      Add(acc + 8 * (stride + 1), values, w3, (w3 > 0) & (z <= thr[stride + 1]));
    }
  }
}

// The output pixels of one row from its sums: depth = sum(w c Z) / sum(w c), light = sum(w l
// q) / sum(w l), both divisions in one 4-lane operation.
void ResolveRow(const float* acc, int width, float* depth, float* certainty, uint8_t* count,
                float* light, float* light_certainty, uint16_t* coverage, size_t* covered,
                size_t* contributions) {
  typedef float Vec4 __attribute__((vector_size(16)));
  for (int x = 0; x < width; ++x, acc += 8) {
    const float wc = acc[0], wl = acc[2];
    const uint32_t points = static_cast<uint32_t>(acc[3]);
    *contributions += points;
    const bool has_depth = points > 0 && wc > 0, has_light = has_depth && wl > 0;
    const Vec4 numerator = {acc[1], acc[4], acc[5], acc[6]};
    const Vec4 denominator = {has_depth ? wc : 1.0f, has_light ? wl : 1.0f, has_light ? wl : 1.0f,
                              has_light ? wl : 1.0f};
    const Vec4 q = numerator / denominator;
    depth[x] = has_depth ? q[0] : 0.0f;
    certainty[x] = has_depth ? wc : 0.0f;
    count[x] = static_cast<uint8_t>(has_depth ? std::min<uint32_t>(points, 255) : 0);
    coverage[x] = static_cast<uint16_t>(has_depth ? std::min<uint32_t>(points, 65535) : 0);
    *covered += has_depth;
    light[3 * x] = has_light ? q[1] : 0.0f;
    light[3 * x + 1] = has_light ? q[2] : 0.0f;
    light[3 * x + 2] = has_light ? q[3] : 0.0f;
    light_certainty[x] = has_light ? wl : 0.0f;
  }
}

}  // namespace

void RenderOptions::Validate() const {
  auto check = [](bool ok, const char* option, const char* reason) {
    if (!ok) throw InputError(option, reason);
  };
  check(std::isfinite(default_spacing_rad) && default_spacing_rad > 0 && default_spacing_rad < 1,
        "--spacing-rad", "must be in (0, 1) radians");
  check(std::isfinite(splat_scale) && splat_scale > 0 && splat_scale <= 16, "--splat-scale",
        "must be in (0, 16]");
  check(std::isfinite(min_splat_radius_px) && min_splat_radius_px >= 0.5, "--min-splat-px",
        "must be >= 0.5 pixels (every point must cover a pixel)");
  check(std::isfinite(max_splat_radius_px) && max_splat_radius_px >= min_splat_radius_px &&
            max_splat_radius_px <= 64,
        "--max-splat-px", "must be >= --min-splat-px and <= 64 pixels");
  check(std::isfinite(depth_tolerance) && depth_tolerance >= 0 && depth_tolerance < 1,
        "--depth-tolerance", "must be in [0, 1) (a fraction of the depth)");
  check(fill_holes_px >= 0 && fill_holes_px <= 32, "--fill-holes", "must be 0..32 pixels");
}

CloudRenderer::CloudRenderer(const RenderOptions& options) : options_(options) {
  options_.Validate();
}

void CloudRenderer::Render(const PointCloud7& cloud, const VirtualCamera& camera, const Rig* rig,
                           RenderResult* result) {
  camera.Validate("virtual camera");
  const CameraModel& model = camera.model;
  const int width = model.width(), height = model.height();
  if (width > 32767 || height > 32767 || static_cast<long long>(width) * height > (1LL << 28)) {
    throw InputError("virtual camera", "width/height",
                     "the renderer takes images up to 32767 pixels a side and 2^28 pixels");
  }
  if (cloud.size() > std::numeric_limits<uint32_t>::max()) {
    throw InputError("cloud", "more than 2^32 points");
  }
  // The buffers have one spare column and two spare rows, so that a splat of 1 or 2 pixels along
  // x and y can always be handled as a 2 x 2 block (the spare pixels get +inf / zero weight), and
  // points not drawn as such a splat have somewhere harmless to go (the dummy pixel).
  const size_t stride = static_cast<size_t>(width) + 1;
  const size_t buffer_pixels = stride * (height + 2);

  FrameConstants fc;
  const Pose camera_from_ref = camera.ref_from_camera.Inverse();
  auto to_float = [](double v) { return static_cast<float>(v); };
  for (int row = 0; row < 3; ++row) {
    for (int col = 0; col < 3; ++col)
      fc.r[3 * row + col] = to_float(camera_from_ref.rotation(row, col));
    fc.t[row] = to_float(camera_from_ref.translation[row]);
  }
  const Intrinsics& k = model.intrinsics();
  const Distortion& d = model.distortion();
  fc.fx = to_float(k.fx);
  fc.fy = to_float(k.fy);
  fc.skew = to_float(k.skew);
  fc.cx = to_float(k.cx);
  fc.cy = to_float(k.cy);
  fc.k1 = to_float(d.k1);
  fc.k2 = to_float(d.k2);
  fc.k3 = to_float(d.k3);
  fc.p1 = to_float(d.p1);
  fc.p2 = to_float(d.p2);
  fc.half_scale = to_float(0.5 * options_.splat_scale);
  fc.h_min = static_cast<float>(options_.min_splat_radius_px);
  fc.h_max = static_cast<float>(options_.max_splat_radius_px);
  fc.width = static_cast<float>(width);
  fc.height = static_cast<float>(height);
  fc.spacing_rad = static_cast<float>(options_.default_spacing_rad);
  // Footprint per rig camera: Z in its depth sensor's frame / that sensor's fx = a . p + b.
  std::vector<FootprintModel> footprints;
  if (rig != nullptr) {
    for (const RigCamera& c : rig->cameras) {
      const Pose depth_from_ref = c.ref_from_depth.Inverse();
      const double f = c.depth.intrinsics().fx;
      footprints.push_back({static_cast<float>(depth_from_ref.rotation(2, 0) / f),
                            static_cast<float>(depth_from_ref.rotation(2, 1) / f),
                            static_cast<float>(depth_from_ref.rotation(2, 2) / f),
                            static_cast<float>(depth_from_ref.translation.z() / f)});
    }
    // (A rig without cameras gives no models: then the footprint falls back to the spacing, as
    // without a rig; ProjectBlock reads the last model for out-of-range ids, so needs one.)
    fc.footprints = footprints.empty() ? nullptr : footprints.data();
    fc.rig_cameras = footprints.size();
  }

  RenderStats stats;
  stats.input_points = cloud.size();
  const size_t n = cloud.size();
  packed_.resize(n);
  for (auto& w : splat_w_) w.resize(n);
  const SplatView all{
      packed_.data(),
      {splat_w_[0].data(), splat_w_[1].data(), splat_w_[2].data(), splat_w_[3].data()}};
  // Not drawn as a small splat: the spare row's first pixel (its 2 x 2 block stays in the spare
  // rows), with weight 0.
  const uint32_t dummy = static_cast<uint32_t>(height * stride);
  std::vector<LargeSplat> large;
  runs_.clear();
  Run run{0, 0, kNoBand};

  // Projection and pass 1 (the nearest Z at every pixel), a block at a time.
  front_.assign(buffer_pixels, kInf);
  float* const front = front_.data();
  Block blk;  // 20 KB
  for (size_t first = 0; first < n; first += kBlock) {
    const int m = static_cast<int>(std::min<size_t>(kBlock, n - first));
    const SplatView out{all.packed + first,
                        {all.w[0] + first, all.w[1] + first, all.w[2] + first, all.w[3] + first}};
    const int bad = ProjectBlock(cloud.points.data() + first, m, fc, dummy, out, &blk);
    if (bad >= 0) {
      throw InputError("cloud", "camera",
                       "point " + std::to_string(first + bad) + " has camera id " +
                           std::to_string(cloud.points[first + bad].camera_id) +
                           " but the rig has " + std::to_string(fc.rig_cameras) + " camera(s)");
    }
    NearestDepth(out.packed, blk.cam_z, m, stride, front);
    // The runs of points in one band (a block of points in image order mostly lies in one).
    if (blk.band_changes == 0 && blk.band[0] == run.band) {
      run.count += m;
    } else {
      for (int i = 0; i < m; ++i) {
        if (blk.band[i] != run.band) {
          if (run.band != kNoBand) runs_.push_back(run);
          run = {static_cast<uint32_t>(first + i), 0, blk.band[i]};
        }
        ++run.count;
      }
    }
    stats.no_certainty += blk.kinds[kNoCertainty];
    stats.behind += blk.kinds[kBehind];
    stats.outside += blk.kinds[kOutside];
    stats.drawn += blk.kinds[kDrawn];
    if (blk.small < blk.kinds[kDrawn]) {
      for (int i = 0; i < m; ++i) {
        if (blk.kind[i] != kDrawn || blk.has_certainty[i]) continue;
        large.push_back({static_cast<uint32_t>(first + i), blk.x0[i], blk.y0[i], blk.nx[i],
                         blk.ny[i], blk.cam_z[i], blk.du[i], blk.dv[i], blk.support_x[i],
                         blk.support_y[i]});
      }
    }
  }

  if (run.band != kNoBand) runs_.push_back(run);
  for (const LargeSplat& s : large) {
    for (int j = 0; j < s.ny; ++j) {
      float* row = front + (s.y0 + j) * stride + s.x0;
      for (int i = 0; i < s.nx; ++i) row[i] = std::min(row[i], s.z);
    }
  }
  // The pass-2 threshold: the front depth plus the tolerance.
  const float grow = static_cast<float>(1 + options_.depth_tolerance);
  for (size_t j = 0; j < buffer_pixels; ++j) front[j] *= grow;

  // Pass 2 and the output planes, a band of kBandRows image rows at a time: the band's sums
  // (8 per pixel; 350 KB at VGA) stay in L2, where sums over the whole image (10 MB) would be
  // fetched from memory by each sweep of the cloud over the image and again by the resolve.
  // Per band: its runs of small splats in cloud order, then the large splats that overlap it in
  // cloud order. A small splat's second row may be the next band's first: it is summed in the
  // buffer's extra row, which the next band starts from. So each pixel's sums are a fixed
  // order of its contributions: the same bytes every run, on every machine.
  const int bands = (height + kBandRows - 1) >> kBandShift;
  SortByBand(
      runs_.size(), bands,
      [&](size_t k) { return std::pair<int, int>(runs_[k].band, runs_[k].band); }, &band_first_,
      &band_runs_);
  SortByBand(
      large.size(), bands,
      [&](size_t l) {
        return std::pair<int, int>(large[l].y0 >> kBandShift,
                                   (large[l].y0 + large[l].ny - 1) >> kBandShift);
      },
      &band_large_first_, &band_large_);

  // The band's buffer: kBandRows + 1 rows of the image buffer's stride, 8 sums per pixel, 32
  // bytes aligned to 64 (no pixel straddles two cache lines).
  const size_t band_floats = 8 * stride * (kBandRows + 1);
  sums_.assign(band_floats + 16, 0.0f);
  float* const sums =
      reinterpret_cast<float*>((reinterpret_cast<uintptr_t>(sums_.data()) + 63) & ~uintptr_t{63});
  RenderResult& r = *result;
  r.depth.depth_m.create(height, width);
  r.depth.certainty.create(height, width);
  r.depth.count.create(height, width);
  r.depth.model = "";
  r.radiance.light.create(height, width, CV_32FC3);
  r.radiance.certainty.create(height, width);
  r.coverage.create(height, width);
  size_t covered = 0, contributions = 0;
  for (int b = 0; b < bands; ++b) {
    const int row0 = b << kBandShift, rows = std::min(kBandRows, height - row0);
    const size_t base = static_cast<size_t>(row0) * stride;
    for (uint32_t k = band_first_[b]; k < band_first_[b + 1]; ++k) {
      const Run& run_k = runs_[band_runs_[k]];
      const size_t f = run_k.first;
      const SplatView splats{all.packed + f,
                             {all.w[0] + f, all.w[1] + f, all.w[2] + f, all.w[3] + f}};
      AccumulateSmall(splats, run_k.count, cloud.points.data() + f, fc, front, stride, base, sums);
    }
    for (uint32_t k = band_large_first_[b]; k < band_large_first_[b + 1]; ++k) {
      const LargeSplat& sp = large[band_large_[k]];
      Vec8 values;
      Values(cloud.points[sp.index], sp.z, &values);
      const int j0 = std::max(0, row0 - sp.y0), j1 = std::min(sp.ny, row0 + rows - sp.y0);
      for (int j = j0; j < j1; ++j) {
        const float wy = 1 - std::abs(j - sp.dv) * sp.support_y;
        const size_t o = static_cast<size_t>(sp.y0 + j) * stride + sp.x0;
        for (int i = 0; i < sp.nx; ++i) {
          const float w = wy * (1 - std::abs(i - sp.du) * sp.support_x);
          Add(sums + 8 * (o + i - base), values, w, sp.z <= front[o + i]);
        }
      }
    }
    for (int j = 0; j < rows; ++j) {
      const int yy = row0 + j;
      ResolveRow(sums + 8 * static_cast<size_t>(j) * stride, width, r.depth.depth_m.ptr<float>(yy),
                 r.depth.certainty.ptr<float>(yy), r.depth.count.ptr<uint8_t>(yy),
                 r.radiance.light.ptr<float>(yy), r.radiance.certainty.ptr<float>(yy),
                 r.coverage.ptr<uint16_t>(yy), &covered, &contributions);
    }
    // The next band starts from the extra row's sums (its first row), the rest zero.
    const size_t row_floats = 8 * stride;
    std::memcpy(sums, sums + kBandRows * row_floats, row_floats * sizeof(float));
    std::memset(sums + row_floats, 0, kBandRows * row_floats * sizeof(float));
  }
  stats.contributions = contributions;
  stats.covered_pixels = covered;
  if (options_.fill_holes_px > 0) {
    stats.filled_pixels =
        render_detail::FillRenderHoles(options_.fill_holes_px, options_.depth_tolerance, &r);
  }
  r.stats = stats;
}

RenderResult RenderCloud(const PointCloud7& cloud, const VirtualCamera& camera, const Rig* rig,
                         const RenderOptions& options) {
  CloudRenderer renderer(options);
  RenderResult result;
  renderer.Render(cloud, camera, rig, &result);
  return result;
}

}  // namespace hdr3d

#include "hdr3d/render/render_kernels.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "hdr3d/camera/distortion.h"
#include "hdr3d/core/target_clones.h"

namespace hdr3d {
namespace render_kernels {
namespace {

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
HDR3D_CLONES int ProjectBlockImpl(const Point7* points, int m, const FrameConstants& c,
                                  uint32_t dummy, const SplatView& out, Block* blk) {
  // Gather (scalar): positions out of the 44-byte records, certainty, footprint. Each point
  // also asks for the record one block ahead (the hardware prefetcher alone leaves this loop
  // waiting for memory).
  float max_c = 0, max_l = 0, max_q = 0;
  const auto tally = [&](const Point7& p) {
    max_c = std::max(max_c, p.certainty < kInf ? p.certainty : 0.0f);
    max_l = std::max(max_l, p.light_certainty < kInf ? p.light_certainty : 0.0f);
    max_q = std::max(
        max_q, std::max(std::abs(p.light_r), std::max(std::abs(p.light_g), std::abs(p.light_b))));
  };
  if (c.footprints != nullptr) {
    // Camera ids past the rig's read its last camera's model here, and are reported below.
    const uint32_t last = static_cast<uint32_t>(c.rig_cameras - 1);
    uint32_t largest_id = 0;
    for (int i = 0; i < m; ++i) {
      const Point7& p = Gather(points, i, blk);
      tally(p);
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
      tally(p);
      blk->footprint_m[i] = c.spacing_rad * std::sqrt(p.x * p.x + p.y * p.y + p.z * p.z);
    }
  }
  blk->max_certainty = max_c;
  blk->max_light_certainty = max_l;
  blk->max_light = max_q;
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
    // Bounded (NaN, from a position near the float limit, becomes -1e9), so that the splat's
    // offsets and weights below are finite and their conversions to int defined.
    blk->u[i] = std::min(1e9f, std::max(-1e9f, fx * xd + skew * yd + cx));
    blk->v[i] = std::min(1e9f, std::max(-1e9f, fy * yd + cy));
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
        static_cast<int>(nx <= 0) | static_cast<int>(ny <= 0) | static_cast<int>(!(z < kMaxZ));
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

}  // namespace

int ProjectBlock(const Point7* points, int m, const FrameConstants& c, uint32_t dummy,
                 const SplatView& out, Block* blk) {
  return ProjectBlockImpl(points, m, c, dummy, out, blk);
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

namespace {

// Pass 2 over n consecutive small splats of one band: every point joins the pixels of its splat
// where it lies within the depth tolerance of the front (`threshold`), eight sums per pixel
// (Values) in the band's buffer `sums`, whose first pixel is the image buffer's pixel `base`:
// one 8-float operation per pixel with AVX2, two with SSE2.
template <bool kScaled>
HDR3D_CLONES void AccumulateSmallImpl(const SplatView& splats, size_t n, const Point7* points,
                                      const FrameConstants& c, const float* threshold,
                                      size_t stride, size_t base, float* sums) {
  for (size_t j = 0; j < n; ++j) {
    Prefetch(points + j, 48);  // the records pass 2 reads next
    const uint32_t packed = splats.packed[j];
    const Point7& p = points[j];
    const float z = CameraZ(c, p.x, p.y, p.z);  // again (cheaper than storing it)
    const float w0 = splats.w[0][j] * kWeightUnit, w1 = splats.w[1][j] * kWeightUnit;
    Vec8 values;
    Values<kScaled>(p, z, c, &values);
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

}  // namespace

void AccumulateSmall(const SplatView& splats, size_t n, const Point7* points,
                     const FrameConstants& c, const float* threshold, size_t stride, size_t base,
                     float* sums) {
  if (Unscaled(c)) {
    AccumulateSmallImpl<false>(splats, n, points, c, threshold, stride, base, sums);
  } else {
    AccumulateSmallImpl<true>(splats, n, points, c, threshold, stride, base, sums);
  }
}

// The output pixels of one row from its sums: depth = sum(w c Z) / sum(w c), light = sum(w l
// q) / sum(w l), both divisions in one 4-lane operation.
namespace {

// ResolveRow's loop; kScaled: undo the frame's scales and guard against non-finite means (only
// for clouds that needed scales: ordinary ones take the plain loop, as fast as before).
template <bool kScaled>
void ResolveRowImpl(const float* acc, int width, const FrameConstants& c, float* depth,
                    float* certainty, uint8_t* count, float* light, float* light_certainty,
                    uint16_t* coverage, size_t* covered, size_t* contributions) {
  typedef float Vec4 __attribute__((vector_size(16)));
  // The scales' inverses (powers of two: exact).
  const float c_inverse = 1.0f / c.certainty_scale, l_inverse = 1.0f / c.light_certainty_scale,
              q_inverse = 1.0f / c.light_scale, kMax = std::numeric_limits<float>::max();
  for (int x = 0; x < width; ++x, acc += 8) {
    const float wc = acc[0], wl = acc[2];
    const uint32_t points = static_cast<uint32_t>(acc[3]);
    *contributions += points;
    const bool has_sums = points > 0 && wc > 0, has_light_sums = has_sums && wl > 0;
    const Vec4 numerator = {acc[1], acc[4], acc[5], acc[6]};
    const Vec4 denominator = {has_sums ? wc : 1.0f, has_light_sums ? wl : 1.0f,
                              has_light_sums ? wl : 1.0f, has_light_sums ? wl : 1.0f};
    const Vec4 q = numerator / denominator;
    if (!kScaled) {
      // (Unscaled sums cannot overflow, but sum(w c Z) of points at Z ~ 1e-38 can underflow.)
      const bool has_depth = has_sums && q[0] > 0, has_light = has_depth && wl > 0;
      depth[x] = has_depth ? q[0] : 0.0f;
      certainty[x] = has_depth ? wc : 0.0f;
      count[x] = static_cast<uint8_t>(has_depth ? std::min<uint32_t>(points, 255) : 0);
      coverage[x] = static_cast<uint16_t>(has_depth ? std::min<uint32_t>(points, 65535) : 0);
      *covered += has_depth;
      light[3 * x] = has_light ? q[1] : 0.0f;
      light[3 * x + 1] = has_light ? q[2] : 0.0f;
      light[3 * x + 2] = has_light ? q[3] : 0.0f;
      light_certainty[x] = has_light ? wl : 0.0f;
      continue;
    }
    const bool has_depth = has_sums && q[0] > 0 && q[0] < kInf;
    const bool has_light = has_depth && has_light_sums && std::abs(q[1]) < kInf &&
                           std::abs(q[2]) < kInf && std::abs(q[3]) < kInf;
    depth[x] = has_depth ? q[0] : 0.0f;
    certainty[x] = has_depth ? std::min(wc * c_inverse, kMax) : 0.0f;
    count[x] = static_cast<uint8_t>(has_depth ? std::min<uint32_t>(points, 255) : 0);
    coverage[x] = static_cast<uint16_t>(has_depth ? std::min<uint32_t>(points, 65535) : 0);
    *covered += has_depth;
    // (Clamped: the mean of values at the float limit may round one step above it.)
    light[3 * x] = has_light ? std::clamp(q[1] * q_inverse, -kMax, kMax) : 0.0f;
    light[3 * x + 1] = has_light ? std::clamp(q[2] * q_inverse, -kMax, kMax) : 0.0f;
    light[3 * x + 2] = has_light ? std::clamp(q[3] * q_inverse, -kMax, kMax) : 0.0f;
    light_certainty[x] = has_light ? std::min(wl * l_inverse, kMax) : 0.0f;
  }
}

}  // namespace

void ResolveRow(const float* acc, int width, const FrameConstants& c, float* depth,
                float* certainty, uint8_t* count, float* light, float* light_certainty,
                uint16_t* coverage, size_t* covered, size_t* contributions) {
  if (Unscaled(c)) {
    ResolveRowImpl<false>(acc, width, c, depth, certainty, count, light, light_certainty, coverage,
                          covered, contributions);
  } else {
    ResolveRowImpl<true>(acc, width, c, depth, certainty, count, light, light_certainty, coverage,
                         covered, contributions);
  }
}

}  // namespace render_kernels
}  // namespace hdr3d

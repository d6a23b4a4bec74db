#include "hdr3d/render/render.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstring>
#include <limits>
#include <utility>

#include "hdr3d/core/error.h"
#include "hdr3d/render/fill_holes.h"
#include "hdr3d/render/render_kernels.h"

// The passes of render.h over the kernels of render_kernels.cc.

namespace hdr3d {

using namespace render_kernels;  // NOLINT: this file drives them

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

namespace {

// 2^-e for the smallest e >= 0 that brings `bound` to at most 2^126.
float ScaleFor(double bound) {
  if (!(bound > 0x1p126)) return 1.0f;
  int e = 0;
  std::frexp(bound, &e);  // bound < 2^e
  return std::ldexp(1.0f, -(e - 126));
}

// Pass 2's scales (FrameConstants): a pixel sums at most one term per drawn point, each weight is
// at most 1, and drawn points have Z < kMaxZ, so the sums stay below 2^126 when
//   drawn * max c * s_c * kMaxZ <= 2^126,  max |q| * s_q <= kMaxLight,
//   drawn * max l * s_l * max(1, max |q| s_q) <= 2^126.
// Ordinary clouds (certainties far below 2^40) get 1 for all three, and so exactly the sums of
// the plain formula; the scales are powers of two, so on extreme clouds the means are those of
// the unscaled sums wherever those would not have overflowed.
void ChooseScales(size_t drawn, float max_c, float max_l, float max_q, FrameConstants* fc) {
  const double n = static_cast<double>(drawn);
  fc->certainty_scale = ScaleFor(n * max_c * kMaxZ);
  fc->light_scale = max_q > kMaxLight ? ScaleFor(double(max_q) * 0x1p62) : 1.0f;
  fc->light_certainty_scale = ScaleFor(n * max_l * std::max(1.0, double(max_q) * fc->light_scale));
}

}  // namespace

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
  Block blk;                              // 20 KB
  float max_c = 0, max_l = 0, max_q = 0;  // over the cloud, for ChooseScales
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
    max_c = std::max(max_c, blk.max_certainty);
    max_l = std::max(max_l, blk.max_light_certainty);
    max_q = std::max(max_q, blk.max_light);
    // The runs of points in one band (a block of points in image order mostly lies in one).
    if (blk.band_changes == 0 && blk.band[0] == run.band) {
      run.count += m;
    } else {
      for (int i = 0; i < m; ++i) {
        if (blk.band[i] != run.band) {
          if (run.band != kNoBand) runs_.push_back(run);
          ChooseScales(stats.drawn, max_c, max_l, max_q, &fc);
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
  ChooseScales(stats.drawn, max_c, max_l, max_q, &fc);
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
      Values(cloud.points[sp.index], sp.z, fc, &values);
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
      ResolveRow(sums + 8 * static_cast<size_t>(j) * stride, width, fc,
                 r.depth.depth_m.ptr<float>(yy), r.depth.certainty.ptr<float>(yy),
                 r.depth.count.ptr<uint8_t>(yy), r.radiance.light.ptr<float>(yy),
                 r.radiance.certainty.ptr<float>(yy), r.coverage.ptr<uint16_t>(yy), &covered,
                 &contributions);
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

// Colour registration (eq. 5, 9) and the one-pass back-projection with colour: the vector
// passes. The plain form is reference::RegisterColour (cloud/reference.h).

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstring>
#include <limits>
#include <opencv2/core.hpp>

#include "hdr3d/camera/fast_projector.h"
#include "hdr3d/cloud/backproject.h"
#include "hdr3d/cloud/eq4_kernel.h"
#include "hdr3d/core/error.h"

namespace hdr3d {

using namespace eq4_kernel;  // NOLINT: this file drives it

namespace {

constexpr int kBlock = 256;

// Pass 2 of RegisterColour for one source.
struct ColourPass {
  const float* zb;
  int w, h;
  float rel, abs_tol, k_sample;
  const float* light;
  ptrdiff_t light_stride;
  ptrdiff_t light_end;  // one past the last float of the light image
  const float* cert;
  ptrdiff_t cert_stride;
  int channels;

  // The light at a tap as [B, G, R, -] (one load; the fourth lane is the next pixel's, unused),
  // or [g, g, g, g] for a grey image.
  template <int CH>
  Vec4 Tap(ptrdiff_t t) const {
    if (CH == 1) return Vec4{light[t], light[t], light[t], light[t]};
    if (t + 4 <= light_end) {
      Vec4 v;
      std::memcpy(&v, light + t, sizeof v);
      return v;
    }
    return Vec4{light[t], light[t + 1], light[t + 2], 0.0f};  // the image's last pixel
  }

  // Visibility, then the certainty-weighted bilinear light fused into `l` (see RegisterColour).
  // Per channel the same IEEE operations in the same order as a plain per-channel loop; the
  // four channels (B, G, R and the exposure) go in one vector operation.
  // counts: [0] coloured, [1] off-image, [2] occluded.
  template <int CH>
  __attribute__((always_inline)) void Apply(float u, float v, float z, Light* l,
                                            size_t counts[3]) const {
    if (!(z > 0)) {
      ++counts[1];
      return;
    }
    const int un = static_cast<int>(u + 0.5f), vn = static_cast<int>(v + 0.5f);
    if (z > zb[vn * w + un] * rel + abs_tol) {
      ++counts[2];
      return;
    }
    // The 2 x 2 pixel centres around (u, v); at the last row / column, the pair below / right
    // is the same pixel with weight 0.
    const int u0 = static_cast<int>(u), v0 = static_cast<int>(v);
    const int du = u0 + 1 < w ? 1 : 0, dv = v0 + 1 < h ? 1 : 0;
    const float fu = SnapFraction(u - u0), fv = SnapFraction(v - v0);
    const float w0 = (1 - fu) * (1 - fv), w1 = fu * (1 - fv), w2 = (1 - fu) * fv, w3 = fu * fv;
    const float* c_row0 = cert + v0 * cert_stride + u0;
    const float* c_row1 = c_row0 + dv * cert_stride;
    const float cs0 = c_row0[0] * w0, cs1 = c_row0[du] * w1, cs2 = c_row1[0] * w2,
                cs3 = c_row1[du] * w3;
    const ptrdiff_t t0 = v0 * light_stride + u0 * CH, t2 = t0 + dv * light_stride;
    const ptrdiff_t t1 = t0 + du * CH, t3 = t2 + du * CH;
    const float sum_c = cs0 + cs1 + cs2 + cs3;
    ++counts[0];
    const float c0 = l->certainty;
    if (sum_c > 0) {
      const Vec4 q = Tap<CH>(t0) * cs0 + Tap<CH>(t1) * cs1 + Tap<CH>(t2) * cs2 + Tap<CH>(t3) * cs3;
      Vec4 q_rgbk = __builtin_shufflevector(q, q, 2, 1, 0, 3);
      q_rgbk[3] = sum_c * k_sample;
      const float inv = 1 / (c0 + sum_c);
      l->rgbk = (l->rgbk * c0 + q_rgbk) * inv;
      l->certainty = c0 + sum_c;
    } else if (c0 == 0) {
      // No certain sample yet: keep the brighter bound per channel (weights sum to 1).
      const Vec4 q = Tap<CH>(t0) * w0 + Tap<CH>(t1) * w1 + Tap<CH>(t2) * w2 + Tap<CH>(t3) * w3;
      Vec4& L = l->rgbk;
      const bool first = L[0] == 0 && L[1] == 0 && L[2] == 0;
      L[0] = std::max(L[0], q[2]);
      L[1] = std::max(L[1], q[1]);
      L[2] = std::max(L[2], q[0]);
      if (first) L[3] = k_sample;
    }
  }
};

void CheckSource(const ColourSource& source, size_t index) {
  const std::string what = "radiance image " + std::to_string(index);
  if (source.radiance == nullptr || source.colour == nullptr) {
    throw InputError(what, "is missing, or its colour sensor");
  }
  const RadianceImage& radiance = *source.radiance;
  const int w = source.colour->width(), h = source.colour->height();
  if (radiance.light.cols != w || radiance.light.rows != h) {
    throw InputError(
        "radiance image", "size",
        "is " + std::to_string(radiance.light.cols) + "x" + std::to_string(radiance.light.rows) +
            " but the colour sensor's model is " + std::to_string(w) + "x" + std::to_string(h));
  }
  const int channels = radiance.light.channels();
  if (radiance.light.depth() != CV_32F || (channels != 1 && channels != 3)) {
    throw InputError("radiance image", "light", "must be CV_32FC1 or CV_32FC3");
  }
}

}  // namespace

namespace {

// RegisterColour's two passes over a cloud of n points, for every source at once.
class Registration {
 public:
  Registration(const std::vector<ColourSource>& sources, const ColourOptions& options, size_t n)
      : n_sources_(sources.size()), splat_(std::max(1, options.splat_px)), counts_(n_sources_) {
    for (size_t s = 0; s < n_sources_; ++s) CheckSource(sources[s], s);
    // Per source: where each point lands and the depth buffer. Reused between calls (page faults
    // are costly).
    thread_local std::vector<Projection> proj;
    thread_local std::vector<cv::Mat1f> zbuf;
    if (proj.size() < n_sources_) proj.resize(n_sources_);
    if (zbuf.size() < n_sources_) zbuf.resize(n_sources_);
    proj_ = proj.data();
    zbuf_ = zbuf.data();
    for (size_t s = 0; s < n_sources_; ++s) {
      const CameraModel& colour = *sources[s].colour;
      proj[s].u.resize(n), proj[s].v.resize(n), proj[s].z.resize(n);
      zbuf[s].create(colour.height(), colour.width());
      zbuf[s].setTo(std::numeric_limits<float>::infinity());
      projectors_.emplace_back(colour, sources[s].colour_from_ref);
      const RadianceImage& radiance = *sources[s].radiance;
      passes_.push_back(
          {zbuf[s].ptr<float>(0), zbuf[s].cols, zbuf[s].rows,
           1 + static_cast<float>(options.occlusion_rel), static_cast<float>(options.occlusion_m),
           static_cast<float>(sources[s].exposure_k), radiance.light.ptr<float>(0),
           static_cast<ptrdiff_t>(radiance.light.step1()),
           static_cast<ptrdiff_t>((radiance.light.rows - 1) * radiance.light.step1() +
                                  radiance.light.cols * radiance.light.channels()),
           radiance.certainty.ptr<float>(0), static_cast<ptrdiff_t>(radiance.certainty.step1()),
           radiance.light.channels()});
    }
  }

  // Pass 1 (eq. 5 / 9 with the full model, FastProjector::ProjectMany: vectorised, in blocks):
  // project, and fill each depth buffer. Float math: the projection is good to ~1e-4 px, far
  // below what bilinear colour can resolve. The cloud's points as arrays, or as points (keep:
  // false for occluders, which are not coloured).
  void Project(const float* x, const float* y, const float* z, size_t count) {
    for (size_t start = 0; start < count; start += kBlock) {
      const int m = static_cast<int>(std::min<size_t>(kBlock, count - start));
      ProjectBlock(x + start, y + start, z + start, m, start, true);
    }
  }
  void Project(const Point7* points, size_t count, bool keep) {
    float bx[kBlock], by[kBlock], bz[kBlock];
    for (size_t start = 0; start < count; start += kBlock) {
      const int m = static_cast<int>(std::min<size_t>(kBlock, count - start));
      for (int k = 0; k < m; ++k) {
        const Point7& p = points[start + k];
        bx[k] = p.x, by[k] = p.y, bz[k] = p.z;
      }
      ProjectBlock(bx, by, bz, m, start, keep);
    }
  }

  // Pass 2 for point i: each source in order (as calls one source at a time would):
  // visibility, then certainty-weighted bilinear light.
  __attribute__((always_inline)) void Colour(size_t i, Light* l) {
    for (size_t s = 0; s < n_sources_; ++s) {
      const Projection& pr = proj_[s];
      if (passes_[s].channels == 3) {
        passes_[s].Apply<3>(pr.u[i], pr.v[i], pr.z[i], l, counts_[s].data());
      } else {
        passes_[s].Apply<1>(pr.u[i], pr.v[i], pr.z[i], l, counts_[s].data());
      }
    }
  }

  // After the last Project and before Colour: with splat_px 1, each depth buffer holds at
  // (u0, v0) the nearest of the points there; every point's 2 x 2 square (u0..u0+1, v0..v0+1,
  // within the image) then takes its depth by a min over the 2 x 2 pixels up and left of each
  // pixel: the same buffer, bit for bit, as writing each point's square (a min over the same
  // depths), in two vectorised passes instead of three more scattered writes per point.
  void DilateDepthBuffers() {
    if (splat_ != 1) return;
    thread_local std::vector<float> column_min;
    for (size_t s = 0; s < n_sources_; ++s) {
      const int w = zbuf_[s].cols, h = zbuf_[s].rows;
      column_min.resize(w);
      float* const zb = zbuf_[s].ptr<float>(0);
      float* const t = column_min.data();
      for (int v = h - 1; v >= 0; --v) {  // bottom up: row v - 1 is read before it changes
        float* const row = zb + size_t(v) * w;
        const float* const above = v > 0 ? row - w : row;
        for (int u = 0; u < w; ++u) t[u] = std::min(row[u], above[u]);
        row[0] = t[0];
        for (int u = 1; u < w; ++u) row[u] = std::min(t[u], t[u - 1]);
      }
    }
  }

  std::vector<ColourStats> stats() const {
    std::vector<ColourStats> stats(n_sources_);
    for (size_t s = 0; s < n_sources_; ++s) {
      stats[s].coloured = counts_[s][0];
      stats[s].off_image = counts_[s][1];
      stats[s].occluded = counts_[s][2];
    }
    return stats;
  }

 private:
  // Per source: where each point lands (pass 1 writes them a block at a time, vectorised).
  struct Projection {
    std::vector<float> u, v, z;  // z = 0 (and u = v = 0): not in the image
  };

  void ProjectBlock(const float* bx, const float* by, const float* bz, int m, size_t start,
                    bool keep) {
    float bu[kBlock], bv[kBlock], bd[kBlock];
    for (size_t s = 0; s < n_sources_; ++s) {
      projectors_[s].ProjectMany(bx, by, bz, m, bu, bv, bd);
      const int w = zbuf_[s].cols, h = zbuf_[s].rows;
      const float u_max = float(w - 1), v_max = float(h - 1);
      float* const zb = zbuf_[s].ptr<float>(0);  // continuous (created above)
      float* out_u = keep ? proj_[s].u.data() + start : nullptr;
      float* out_v = keep ? proj_[s].v.data() + start : nullptr;
      float* out_z = keep ? proj_[s].z.data() + start : nullptr;
      for (int k = 0; k < m; ++k) {
        const float u = SnapToImage(bu[k], u_max), v = SnapToImage(bv[k], v_max), zc = bd[k];
        // Bilinear interpolation needs the pixel centres around (u, v): keep [0, w-1] x
        // [0, h-1].
        const bool in = zc > 0 && u >= 0 && v >= 0 && u <= u_max && v <= v_max;
        if (keep) out_u[k] = in ? u : 0, out_v[k] = in ? v : 0, out_z[k] = in ? zc : 0;
        if (!in) continue;
        const int u0 = static_cast<int>(u), v0 = static_cast<int>(v);
        if (splat_ == 1) {  // the pixel (u0, v0) only; DilateDepthBuffers spreads it
          float* z00 = zb + size_t(v0) * w + u0;
          z00[0] = std::min(z00[0], zc);
          continue;
        }
        const int u1 = std::min(w - 1, u0 + splat_), v1 = std::min(h - 1, v0 + splat_);
        const int ua = std::max(0, u0 + 1 - splat_), va = std::max(0, v0 + 1 - splat_);
        for (int vv = va; vv <= v1; ++vv) {
          float* row = zb + size_t(vv) * w;
          for (int uu = ua; uu <= u1; ++uu) row[uu] = std::min(row[uu], zc);
        }
      }
    }
  }

  size_t n_sources_;
  int splat_;
  std::vector<std::array<size_t, 3>> counts_;  // per source: coloured, off-image, occluded
  Projection* proj_;
  cv::Mat1f* zbuf_;
  std::vector<FastProjector> projectors_;
  std::vector<ColourPass> passes_;
};

}  // namespace

std::vector<ColourStats> RegisterColour(const std::vector<ColourSource>& sources,
                                        const ColourOptions& options, PointCloud7* cloud) {
  const size_t n = cloud->points.size();
  Registration reg(sources, options, n);
  reg.Project(cloud->points.data(), n, true);
  if (options.extra_occluders) {
    reg.Project(options.extra_occluders->points.data(), options.extra_occluders->size(), false);
  }
  reg.DilateDepthBuffers();
  Point7* points = cloud->points.data();
  for (size_t i = 0; i < n; ++i) {
    Light l = LightOf(points[i]);
    reg.Colour(i, &l);
    SetLight(l, &points[i]);
  }
  return reg.stats();
}

std::vector<ColourStats> BackProjectColoured(const DepthMap& depth, const PixelRays& rays,
                                             const Pose& ref_from_depth, uint16_t camera_id,
                                             const BackProjectOptions& bp_options,
                                             const std::vector<ColourSource>& sources,
                                             const ColourOptions& options, PointCloud7* out,
                                             std::vector<uint32_t>* pixel_of_point) {
  const Eq4 eq4(depth, rays, ref_from_depth, bp_options);
  const size_t n = eq4.Count();
  // The sources are checked (Registration) before anything is written: on a throw, `out` and
  // `pixel_of_point` are unchanged.
  Registration reg(sources, options, n);
  // The positions and certainties as arrays, reused between calls: pass 1 reads them without
  // gathering from the 44-byte points, and pass 2 writes each point once.
  thread_local std::vector<float> x, y, z, c;
  x.resize(n), y.resize(n), z.resize(n), c.resize(n);
  if (pixel_of_point) pixel_of_point->resize(n);
  uint32_t* next_pixel = pixel_of_point ? pixel_of_point->data() : nullptr;
  size_t k = 0;
  eq4.Emit([&](float px, float py, float pz, float certainty, size_t i) {
    x[k] = px, y[k] = py, z[k] = pz, c[k] = certainty;
    ++k;
    if (next_pixel) *next_pixel++ = static_cast<uint32_t>(i);
  });
  reg.Project(x.data(), y.data(), z.data(), n);
  // Occluders that are `out` itself stand, in the two-call form, for the new cloud, whose points
  // are in the depth buffers already (projecting them again changes nothing).
  if (options.extra_occluders && options.extra_occluders != out) {
    reg.Project(options.extra_occluders->points.data(), options.extra_occluders->size(), false);
  }
  reg.DilateDepthBuffers();
  out->points.resize(n);
  Point7* points = out->points.data();
  for (size_t i = 0; i < n; ++i) {
    Light l = kNoLight;
    reg.Colour(i, &l);
    WritePoint(x[i], y[i], z[i], c[i], camera_id, l, points + i);
  }
  return reg.stats();
}

ColourStats RegisterColour(const RadianceImage& radiance, double exposure_k,
                           const CameraModel& colour, const Pose& colour_from_ref,
                           const ColourOptions& options, PointCloud7* cloud) {
  return RegisterColour({{&radiance, exposure_k, &colour, colour_from_ref}}, options, cloud)[0];
}

}  // namespace hdr3d

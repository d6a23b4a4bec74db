#include "hdr3d/cloud/backproject.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/core.hpp>

#include "hdr3d/camera/fast_projector.h"
#include "hdr3d/core/error.h"

namespace hdr3d {

PixelRays::PixelRays(const CameraModel& model) : width_(model.width()), height_(model.height()) {
  const size_t n = size_t(width_) * height_;
  x_.assign(n, std::numeric_limits<float>::quiet_NaN());
  y_.assign(n, std::numeric_limits<float>::quiet_NaN());
  for (int v = 0; v < height_; ++v) {
    for (int u = 0; u < width_; ++u) {
      Eigen::Vector3d ray;
      if (!model.Unproject(Eigen::Vector2d(u, v), &ray)) continue;
      x_[size_t(v) * width_ + u] = static_cast<float>(ray.x());
      y_[size_t(v) * width_ + u] = static_cast<float>(ray.y());
    }
  }
}

PointCloud7 BackProject(const DepthMap& depth, const PixelRays& rays, const Pose& ref_from_depth,
                        uint16_t camera_id, const BackProjectOptions& options,
                        std::vector<uint32_t>* pixel_of_point) {
  PointCloud7 cloud;
  BackProject(depth, rays, ref_from_depth, camera_id, options, &cloud, pixel_of_point);
  return cloud;
}

void BackProject(const DepthMap& depth, const PixelRays& rays, const Pose& ref_from_depth,
                 uint16_t camera_id, const BackProjectOptions& options, PointCloud7* out,
                 std::vector<uint32_t>* pixel_of_point) {
  if (depth.width() != rays.width() || depth.height() != rays.height()) {
    throw InputError("depth map", "size",
                     "is " + std::to_string(depth.width()) + "x" + std::to_string(depth.height()) +
                         " but the depth sensor's model is " + std::to_string(rays.width()) + "x" +
                         std::to_string(rays.height()));
  }
  const float z_min = static_cast<float>(options.z_min_m);
  const float z_max = static_cast<float>(std::min(options.z_max_m, 1e30));
  const Eigen::Matrix3f r = ref_from_depth.rotation.cast<float>();
  const Eigen::Vector3f t = ref_from_depth.translation.cast<float>();
  const bool identity =
      ref_from_depth.rotation.isIdentity(0) && ref_from_depth.translation.isZero(0);

  // Counted first, sized once, then written through a pointer: push_back's capacity check costs
  // ~30% here, and sizing for every pixel would construct (write) the points that are not there.
  const float* rx = rays.x().data();
  const float* ry = rays.y().data();
  const int w = depth.width();
  size_t count = 0;
  for (int v = 0; v < depth.height(); ++v) {
    const float* z_row = depth.depth_m.ptr<float>(v);
    const float* rx_row = rx + size_t(v) * w;
    for (int u = 0; u < w; ++u) {
      const float z = z_row[u];
      count += (z > z_min) & (z < z_max) & std::isfinite(rx_row[u] * z);
    }
  }
  out->points.resize(count);
  Point7* next = out->points.data();
  if (pixel_of_point) pixel_of_point->resize(count);
  uint32_t* next_pixel = pixel_of_point ? pixel_of_point->data() : nullptr;
  Point7 p;
  p.camera_id = camera_id;
  for (int v = 0; v < depth.height(); ++v) {
    const float* z_row = depth.depth_m.ptr<float>(v);
    const float* c_row = depth.certainty.ptr<float>(v);
    for (int u = 0; u < w; ++u) {
      const float z = z_row[u];
      if (!(z > z_min && z < z_max)) continue;
      const size_t i = size_t(v) * w + u;
      const float x = rx[i] * z, y = ry[i] * z;
      if (!std::isfinite(x)) continue;  // undistortion failed at this pixel
      if (identity) {
        p.x = x, p.y = y, p.z = z;
      } else {
        p.x = r(0, 0) * x + r(0, 1) * y + r(0, 2) * z + t.x();
        p.y = r(1, 0) * x + r(1, 1) * y + r(1, 2) * z + t.y();
        p.z = r(2, 0) * x + r(2, 1) * y + r(2, 2) * z + t.z();
      }
      p.certainty = c_row[u];
      *next++ = p;
      if (next_pixel) *next_pixel++ = static_cast<uint32_t>(i);
    }
  }
}

namespace {

// Where a point lands in the colour sensor: pixel coordinates and depth along its axis.
struct Projected {
  float u, v, z;  // z <= 0: not in the image
};

// Pass 2 of RegisterColour for one source, specialised on the channel count so that the taps
// unroll.
struct ColourPass {
  const float* zb;
  int w, h;
  float rel, abs_tol, k_sample;
  const float* light;
  size_t light_stride;
  const float* cert;
  size_t cert_stride;
  int channels;

  template <int CH>
  void Apply(const Projected& pr, Point7& p, ColourStats* stats) const {
    if (!(pr.z > 0)) {
      ++stats->off_image;
      return;
    }
    const int un = static_cast<int>(pr.u + 0.5f), vn = static_cast<int>(pr.v + 0.5f);
    if (pr.z > zb[size_t(vn) * w + un] * rel + abs_tol) {
      ++stats->occluded;
      return;
    }
    // The 2 x 2 pixel centres around (u, v); at the last row / column, the pair below / right
    // is the same pixel with weight 0.
    const int u0 = static_cast<int>(pr.u), v0 = static_cast<int>(pr.v);
    const int du = u0 + 1 < w ? 1 : 0, dv = v0 + 1 < h ? 1 : 0;
    const float fu = pr.u - u0, fv = pr.v - v0;
    const float wt[4] = {(1 - fu) * (1 - fv), fu * (1 - fv), (1 - fu) * fv, fu * fv};
    const float* c_row0 = cert + size_t(v0) * cert_stride + u0;
    const float* c_row1 = c_row0 + dv * cert_stride;
    const float cs[4] = {c_row0[0] * wt[0], c_row0[du] * wt[1], c_row1[0] * wt[2],
                         c_row1[du] * wt[3]};
    const float* l_row0 = light + size_t(v0) * light_stride + size_t(u0) * CH;
    const float* l_row1 = l_row0 + dv * light_stride;
    const float* taps[4] = {l_row0, l_row0 + du * CH, l_row1, l_row1 + du * CH};
    const float sum_c = cs[0] + cs[1] + cs[2] + cs[3];
    ++stats->coloured;
    const float c0 = p.light_certainty;
    float q[3];  // B, G, R (grey: all three the same)
    if (sum_c > 0) {
      for (int c = 0; c < CH; ++c) {
        q[c] = cs[0] * taps[0][c] + cs[1] * taps[1][c] + cs[2] * taps[2][c] + cs[3] * taps[3][c];
      }
      if (CH == 1) q[1] = q[2] = q[0];
      const float inv = 1 / (c0 + sum_c);
      p.light_r = (c0 * p.light_r + q[2]) * inv;
      p.light_g = (c0 * p.light_g + q[1]) * inv;
      p.light_b = (c0 * p.light_b + q[0]) * inv;
      p.exposure_k = (c0 * p.exposure_k + sum_c * k_sample) * inv;
      p.light_certainty = c0 + sum_c;
    } else if (c0 == 0) {
      // No certain sample yet: keep the brighter bound per channel (weights sum to 1).
      for (int c = 0; c < CH; ++c) {
        q[c] = wt[0] * taps[0][c] + wt[1] * taps[1][c] + wt[2] * taps[2][c] + wt[3] * taps[3][c];
      }
      if (CH == 1) q[1] = q[2] = q[0];
      const bool first = p.light_r == 0 && p.light_g == 0 && p.light_b == 0;
      p.light_r = std::max(p.light_r, q[2]);
      p.light_g = std::max(p.light_g, q[1]);
      p.light_b = std::max(p.light_b, q[0]);
      if (first) p.exposure_k = k_sample;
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

std::vector<ColourStats> RegisterColour(const std::vector<ColourSource>& sources,
                                        const ColourOptions& options, PointCloud7* cloud) {
  for (size_t s = 0; s < sources.size(); ++s) CheckSource(sources[s], s);
  const size_t n_sources = sources.size();
  std::vector<ColourStats> stats(n_sources);
  const size_t n = cloud->points.size();
  // Per source: where each point lands and the depth buffer. Reused between calls (page faults
  // are costly).
  thread_local std::vector<std::vector<Projected>> proj;
  thread_local std::vector<cv::Mat1f> zbuf;
  if (proj.size() < n_sources) proj.resize(n_sources);
  if (zbuf.size() < n_sources) zbuf.resize(n_sources);
  std::vector<FastProjector> projectors;
  for (size_t s = 0; s < n_sources; ++s) {
    const CameraModel& colour = *sources[s].colour;
    proj[s].resize(n);
    zbuf[s].create(colour.height(), colour.width());
    zbuf[s].setTo(std::numeric_limits<float>::infinity());
    projectors.emplace_back(colour, sources[s].colour_from_ref);
  }

  // Pass 1, one read of the cloud for all sources: project (eq. 5 / 9 with the full model,
  // FastProjector::ProjectMany: vectorised, in blocks) and fill each depth buffer. Float math:
  // the projection is good to ~1e-4 px, far below what bilinear colour can resolve.
  const int splat = std::max(1, options.splat_px);
  constexpr int kBlock = 256;
  float bx[kBlock], by[kBlock], bz[kBlock], bu[kBlock], bv[kBlock], bd[kBlock];
  auto project = [&](const Point7* points, size_t count, bool keep) {
    for (size_t start = 0; start < count; start += kBlock) {
      const int m = static_cast<int>(std::min<size_t>(kBlock, count - start));
      for (int k = 0; k < m; ++k) {
        const Point7& p = points[start + k];
        bx[k] = p.x, by[k] = p.y, bz[k] = p.z;
      }
      for (size_t s = 0; s < n_sources; ++s) {
        projectors[s].ProjectMany(bx, by, bz, m, bu, bv, bd);
        const int w = zbuf[s].cols, h = zbuf[s].rows;
        const float u_max = float(w - 1), v_max = float(h - 1);
        float* const zb = zbuf[s].ptr<float>(0);  // continuous (created above)
        Projected* out = keep ? proj[s].data() + start : nullptr;
        for (int k = 0; k < m; ++k) {
          const float u = bu[k], v = bv[k], zc = bd[k];
          if (out) out[k].z = 0;
          // Bilinear interpolation needs the pixel centres around (u, v): keep [0, w-1] x
          // [0, h-1].
          if (!(zc > 0 && u >= 0 && v >= 0 && u <= u_max && v <= v_max)) continue;
          if (out) out[k] = {u, v, zc};
          const int u0 = static_cast<int>(u), v0 = static_cast<int>(v);
          if (splat == 1) {
            const int du = u0 + 1 < w ? 1 : 0, dv = v0 + 1 < h ? w : 0;
            float* z00 = zb + size_t(v0) * w + u0;
            z00[0] = std::min(z00[0], zc);
            z00[du] = std::min(z00[du], zc);
            z00[dv] = std::min(z00[dv], zc);
            z00[dv + du] = std::min(z00[dv + du], zc);
            continue;
          }
          const int u1 = std::min(w - 1, u0 + splat), v1 = std::min(h - 1, v0 + splat);
          const int ua = std::max(0, u0 + 1 - splat), va = std::max(0, v0 + 1 - splat);
          for (int vv = va; vv <= v1; ++vv) {
            float* row = zb + size_t(vv) * w;
            for (int uu = ua; uu <= u1; ++uu) row[uu] = std::min(row[uu], zc);
          }
        }
      }
    }
  };
  project(cloud->points.data(), n, true);
  if (options.extra_occluders) {
    project(options.extra_occluders->points.data(), options.extra_occluders->size(), false);
  }

  // Pass 2, one read and write of the cloud: per point, each source in order (as calls one
  // source at a time would): visibility, then certainty-weighted bilinear light.
  std::vector<ColourPass> passes;
  for (size_t s = 0; s < n_sources; ++s) {
    const RadianceImage& radiance = *sources[s].radiance;
    passes.push_back({zbuf[s].ptr<float>(0), zbuf[s].cols, zbuf[s].rows,
                      1 + static_cast<float>(options.occlusion_rel),
                      static_cast<float>(options.occlusion_m),
                      static_cast<float>(sources[s].exposure_k), radiance.light.ptr<float>(0),
                      radiance.light.step1(), radiance.certainty.ptr<float>(0),
                      radiance.certainty.step1(), radiance.light.channels()});
  }
  Point7* points = cloud->points.data();
  for (size_t i = 0; i < n; ++i) {
    for (size_t s = 0; s < n_sources; ++s) {
      if (passes[s].channels == 3) {
        passes[s].Apply<3>(proj[s][i], points[i], &stats[s]);
      } else {
        passes[s].Apply<1>(proj[s][i], points[i], &stats[s]);
      }
    }
  }
  return stats;
}

ColourStats RegisterColour(const RadianceImage& radiance, double exposure_k,
                           const CameraModel& colour, const Pose& colour_from_ref,
                           const ColourOptions& options, PointCloud7* cloud) {
  return RegisterColour({{&radiance, exposure_k, &colour, colour_from_ref}}, options, cloud)[0];
}

}  // namespace hdr3d

#include "hdr3d/motion/warp.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <opencv2/core.hpp>
#include <string>

#include "hdr3d/camera/fast_projector.h"
#include "hdr3d/cloud/backproject.h"
#include "hdr3d/core/error.h"
#include "hdr3d/depth/depth_filter.h"

namespace hdr3d {

namespace {

std::string SizeText(int w, int h) { return std::to_string(w) + "x" + std::to_string(h); }

// WarpDepth with the sensors' rays computed once (the undistortion of every pixel is the
// costliest part of a distorted sensor's warp).
DepthMap WarpDepthRays(const DepthMap& source, const CameraModel& source_sensor,
                       const PixelRays& rays, const CameraModel& target_sensor,
                       const PixelRays& trays, const Pose& target_from_source,
                       const DepthModel& model, WarpStats* stats) {
  const int w = source_sensor.width(), h = source_sensor.height();
  if (source.width() != w || source.height() != h) {
    throw InputError("warp", "depth map is " + SizeText(source.width(), source.height()) +
                                 " but the sensor is " + SizeText(w, h));
  }
  WarpStats s;
  const int tw = target_sensor.width(), th = target_sensor.height();
  const FastProjector project(target_sensor, target_from_source);
  const Eigen::Matrix3f r = target_from_source.rotation.cast<float>();
  const Eigen::Vector3f t = target_from_source.translation.cast<float>();
  DepthMap out;
  out.depth_m = cv::Mat1f(th, tw, 0.0f);
  out.certainty = cv::Mat1f(th, tw, 0.0f);
  out.model = source.model;
  for (int y = 0; y < h; ++y) {
    const float* z = source.depth_m.ptr<float>(y);
    for (int x = 0; x < w; ++x) {
      if (!(z[x] > 0)) continue;
      const size_t i = static_cast<size_t>(y) * w + x;
      // The source surface's normal from its neighbours (none on a depth edge: such a point's
      // depth at the target pixel's centre is not known, so it is not warped).
      auto vertex = [&](int xx, int yy) {
        const size_t j = static_cast<size_t>(yy) * w + xx;
        const float zz = source.depth_m(yy, xx);
        return Eigen::Vector3f(rays.x()[j] * zz, rays.y()[j] * zz, zz);
      };
      if (x == 0 || y == 0 || x + 1 == w || y + 1 == h) {
        ++s.edge;
        continue;
      }
      const float zl = z[x - 1], zr = z[x + 1], zu = source.depth_m(y - 1, x),
                  zd = source.depth_m(y + 1, x);
      const float tol = 0.05f * z[x];
      if (!(zl > 0 && zr > 0 && zu > 0 && zd > 0) || std::abs(zl - z[x]) > tol ||
          std::abs(zr - z[x]) > tol || std::abs(zu - z[x]) > tol || std::abs(zd - z[x]) > tol) {
        ++s.edge;
        continue;
      }
      const Eigen::Vector3f n =
          (vertex(x + 1, y) - vertex(x - 1, y)).cross(vertex(x, y + 1) - vertex(x, y - 1));
      float u, v, depth;
      if (!project.Project(rays.x()[i] * z[x], rays.y()[i] * z[x], z[x], &u, &v, &depth)) {
        ++s.outside;
        continue;
      }
      const int tu = static_cast<int>(std::floor(u + 0.5f)),
                tv = static_cast<int>(std::floor(v + 0.5f));
      if (tu < 0 || tv < 0 || tu >= tw || tv >= th) {
        ++s.outside;
        continue;
      }
      // The depth where the moved plane crosses the target pixel's own ray: the point landed up
      // to half a pixel from that pixel's centre, which on a slanted surface is a depth error.
      const Eigen::Vector3f y3 =
          r * Eigen::Vector3f(rays.x()[i] * z[x], rays.y()[i] * z[x], z[x]) + t;
      const Eigen::Vector3f nt = r * n;
      const size_t ti = static_cast<size_t>(tv) * tw + tu;
      const Eigen::Vector3f ray(trays.x()[ti], trays.y()[ti], 1.0f);
      const float denom = nt.dot(ray);
      if (!(std::abs(denom) > 1e-6f * nt.norm())) {
        ++s.edge;
        continue;
      }
      const float at_centre = nt.dot(y3) / denom;
      // A grazing plane can put the centre's crossing far away: keep it within 3% of the point.
      if (!(std::abs(at_centre - depth) < 0.03f * depth)) {
        ++s.edge;
        continue;
      }
      float& d = out.depth_m(tv, tu);
      if (d > 0) {
        ++s.hidden;
        if (at_centre >= d) continue;
      }
      d = at_centre;
    }
  }
  // Cracks: a nearer surface, forward-warped, does not cover every pixel it hides (it lands on
  // the nearest pixels only), so farther points show through between its samples. A depth
  // with a nearer one (by more than 3% + 3 sigma-ish 5 cm) among its 3 x 3 neighbours is such
  // a point and is dropped.
  const cv::Mat1f z = out.depth_m.clone();
  for (int y = 0; y < th; ++y) {
    for (int x = 0; x < tw; ++x) {
      const float d = z(y, x);
      if (!(d > 0)) continue;
      const float limit = 0.97f * d - 0.05f;
      bool behind = false;
      for (int dy = -1; dy <= 1 && !behind; ++dy) {
        for (int dx = -1; dx <= 1; ++dx) {
          const int xx = x + dx, yy = y + dy;
          if (xx < 0 || yy < 0 || xx >= tw || yy >= th) continue;
          const float n = z(yy, xx);
          if (n > 0 && n < limit) {
            behind = true;
            break;
          }
        }
      }
      if (behind) {
        out.depth_m(y, x) = 0;
        ++s.hidden;
      }
    }
  }
  for (int y = 0; y < th; ++y) {
    for (int x = 0; x < tw; ++x) {
      float& d = out.depth_m(y, x);
      if (!(d > 0)) continue;
      const float c = model.Certainty(d);
      if (c > 0) {
        out.certainty(y, x) = c;
        ++s.warped;
      } else {
        d = 0;
      }
    }
  }
  if (stats != nullptr) *stats = s;
  return out;
}

}  // namespace

DepthMap WarpDepth(const DepthMap& source, const CameraModel& sensor,
                   const Pose& target_from_source, const DepthModel& model, WarpStats* stats) {
  return WarpDepth(source, sensor, PixelRays(sensor), target_from_source, model, stats);
}

DepthMap WarpDepth(const DepthMap& source, const CameraModel& sensor, const PixelRays& rays,
                   const Pose& target_from_source, const DepthModel& model, WarpStats* stats) {
  return WarpDepthRays(source, sensor, rays, sensor, rays, target_from_source, model, stats);
}

DepthMap WarpDepth(const DepthMap& source, const CameraModel& source_sensor,
                   const CameraModel& target_sensor, const Pose& target_from_source,
                   const DepthModel& model, WarpStats* stats) {
  return WarpDepthRays(source, source_sensor, PixelRays(source_sensor), target_sensor,
                       PixelRays(target_sensor), target_from_source, model, stats);
}

namespace {

// One target pixel's sample of channel c from the source's four codes around (u, v).
template <typename T>
void SampleChannels(const cv::Mat& image, int x0, int y0, float fx, float fy, int channels, int top,
                    T* out) {
  const int x1 = std::min(x0 + 1, image.cols - 1), y1 = std::min(y0 + 1, image.rows - 1);
  const T* r0 = image.ptr<T>(y0);
  const T* r1 = image.ptr<T>(y1);
  const float w00 = (1 - fx) * (1 - fy), w10 = fx * (1 - fy), w01 = (1 - fx) * fy, w11 = fx * fy;
  for (int c = 0; c < channels; ++c) {
    const int a = r0[x0 * channels + c], b = r0[x1 * channels + c], d = r1[x0 * channels + c],
              e = r1[x1 * channels + c];
    // A clipped code among the four: the sample is clipped (a mix of a clipped code and another
    // would be a plausible code of neither surface; the nearest tap, up to half a pixel off, can
    // be the unclipped side of an edge whose other side is meant).
    if (std::max({a, b, d, e}) >= top) {
      out[c] = static_cast<T>(top);
    } else if (std::min({a, b, d, e}) == 0) {
      out[c] = 0;
    } else {
      const float v = w00 * a + w10 * b + w01 * d + w11 * e;
      out[c] = static_cast<T>(std::min<float>(std::floor(v + 0.5f), float(top)));
    }
  }
}

cv::Mat WarpColourRays(const cv::Mat& source_image, const cv::Mat1f& source_depth,
                       const cv::Mat1f& target_depth, const CameraModel& colour,
                       const PixelRays& rays, const Pose& target_from_source, int levels,
                       cv::Mat1b* present, ColourWarpStats* stats) {
  const int w = colour.width(), h = colour.height();
  const int channels = source_image.channels();
  if (source_image.cols != w || source_image.rows != h) {
    throw InputError("warp", "image is " + SizeText(source_image.cols, source_image.rows) +
                                 " but the colour sensor is " + SizeText(w, h));
  }
  if ((source_image.depth() != CV_8U && source_image.depth() != CV_16U) ||
      (channels != 1 && channels != 3)) {
    throw InputError("warp", "image must be 8- or 16-bit with 1 or 3 channels");
  }
  if (target_depth.cols != w || target_depth.rows != h ||
      (!source_depth.empty() && (source_depth.cols != w || source_depth.rows != h))) {
    throw InputError("warp", "depth is not the colour sensor's size " + SizeText(w, h));
  }
  if (levels < 2) throw InputError("warp", "levels must be at least 2");
  const int top = levels - 1;
  ColourWarpStats s;
  const FastProjector project(colour, target_from_source.Inverse());
  cv::Mat out(h, w, source_image.type(), cv::Scalar::all(0));
  cv::Mat1b mask(h, w, uint8_t{0});
  const bool wide = source_image.depth() == CV_16U;
  for (int y = 0; y < h; ++y) {
    const float* zt = target_depth[y];
    for (int x = 0; x < w; ++x) {
      const float z = zt[x];
      if (!(z > 0)) {
        ++s.no_depth;
        continue;
      }
      const size_t i = static_cast<size_t>(y) * w + x;
      float u, v, d;
      if (!project.Project(rays.x()[i] * z, rays.y()[i] * z, z, &u, &v, &d) || !(u >= 0) ||
          !(v >= 0) || !(u <= w - 1) || !(v <= h - 1)) {
        ++s.outside;
        continue;
      }
      const int x0 = std::min(static_cast<int>(u), w - 1),
                y0 = std::min(static_cast<int>(v), h - 1);
      const int x1 = std::min(x0 + 1, w - 1), y1 = std::min(y0 + 1, h - 1);
      if (!source_depth.empty()) {
        const float limit = d - (0.03f * d + 0.01f);
        const float taps[4] = {source_depth(y0, x0), source_depth(y0, x1), source_depth(y1, x0),
                               source_depth(y1, x1)};
        bool hidden = false;
        for (float sd : taps) hidden |= sd > 0 && sd < limit;
        if (hidden) {
          ++s.occluded;
          continue;
        }
      }
      const float fx = u - x0, fy = v - y0;
      if (wide) {
        SampleChannels<uint16_t>(source_image, x0, y0, fx, fy, channels, top,
                                 out.ptr<uint16_t>(y) + x * channels);
      } else {
        SampleChannels<uint8_t>(source_image, x0, y0, fx, fy, channels, top,
                                out.ptr<uint8_t>(y) + x * channels);
      }
      mask(y, x) = 255;
      ++s.warped;
    }
  }
  if (present != nullptr) *present = mask;
  if (stats != nullptr) *stats = s;
  return out;
}

}  // namespace

cv::Mat WarpColour(const cv::Mat& source_image, const cv::Mat1f& source_depth,
                   const cv::Mat1f& target_depth, const CameraModel& colour,
                   const Pose& target_from_source, int levels, cv::Mat1b* present,
                   ColourWarpStats* stats) {
  return WarpColourRays(source_image, source_depth, target_depth, colour, PixelRays(colour),
                        target_from_source, levels, present, stats);
}

CompensatedExposures WarpExposuresToFirst(const std::vector<ExposureFrame>& frames,
                                          const RigCamera& camera, const DepthModel& model,
                                          int levels) {
  return WarpExposuresToFirst(frames, camera, CameraRays(camera), model, levels);
}

CompensatedExposures WarpExposuresToFirst(const std::vector<ExposureFrame>& frames,
                                          const RigCamera& camera, const CameraRays& rays,
                                          const DepthModel& model, int levels) {
  if (frames.empty()) throw InputError("warp", "no frames");
  const CameraModel& colour = camera.colour;
  const int w = colour.width(), h = colour.height();
  const Pose& colour_from_depth = camera.colour_from_depth;
  const Pose first_from_world = frames[0].world_from_depth.Inverse();
  CompensatedExposures out;
  const PixelRays &depth_rays = rays.depth, &colour_rays = rays.colour;
  // Each frame's depth in its own colour camera (occlusion), and in frame 0's (the target):
  // frame 0's own, its holes given the nearest of the other frames' depths moved there.
  std::vector<cv::Mat1f> own(frames.size());
  DepthMap target;
  target.depth_m = cv::Mat1f(h, w, 0.0f);
  cv::Mat1b hole;
  for (size_t i = 0; i < frames.size(); ++i) {
    const DepthMap& depth = frames[i].depth;
    if (!depth.depth_m.empty()) {
      if (depth.width() != camera.depth.width() || depth.height() != camera.depth.height()) {
        throw InputError("warp", "frame " + std::to_string(i) + "'s depth is " +
                                     SizeText(depth.width(), depth.height()) +
                                     " but the depth sensor is " +
                                     SizeText(camera.depth.width(), camera.depth.height()));
      }
      own[i] = WarpDepthRays(depth, camera.depth, depth_rays, colour, colour_rays,
                             colour_from_depth, model, nullptr)
                   .depth_m;
    }
    if (i == 0) {
      if (!own[0].empty()) own[0].copyTo(target.depth_m);
      hole = target.depth_m <= 0;
      continue;
    }
    if (own[i].empty()) continue;
    const cv::Mat1f moved =
        WarpDepthRays(depth, camera.depth, depth_rays, colour, colour_rays,
                      colour_from_depth * first_from_world * frames[i].world_from_depth, model,
                      nullptr)
            .depth_m;
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x) {
        const float z = moved(y, x);
        float& t = target.depth_m(y, x);
        if (hole(y, x) && z > 0 && (!(t > 0) || z < t)) t = z;
      }
    }
  }
  out.depth_from_others = static_cast<size_t>(cv::countNonZero(hole & (target.depth_m > 0)));
  target.certainty = cv::Mat1f(h, w, 0.0f);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const float z = target.depth_m(y, x);
      if (z > 0) target.certainty(y, x) = std::max(model.Certainty(z), 1e-6f);
    }
  }
  FillHolesOptions fill;
  fill.radius_px = 8;
  const DepthMap filled = FillHoles(target, model, fill);
  out.depth_filled = static_cast<size_t>(cv::countNonZero(filled.depth_m > 0)) -
                     static_cast<size_t>(cv::countNonZero(target.depth_m > 0));
  out.target_depth = filled.depth_m;
  // Still no depth (beyond the sensor's range, or a surface no frame measured): the far end of
  // the model's range, where parallax is smallest; the merge's reference test rejects the
  // samples this misplaces.
  const float far = static_cast<float>(model.r_max_m);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      float& z = out.target_depth(y, x);
      if (!(z > 0)) {
        z = far;
        ++out.depth_far;
      }
    }
  }
  for (size_t i = 0; i < frames.size(); ++i) {
    const cv::Mat& image = frames[i].image;
    if (image.cols != w || image.rows != h) {
      throw InputError("warp", "frame " + std::to_string(i) + "'s image is " +
                                   SizeText(image.cols, image.rows) + " but the colour sensor is " +
                                   SizeText(w, h));
    }
    if (i == 0) {
      out.images.push_back(image);
      out.present.emplace_back();
      out.stats.emplace_back();
      continue;
    }
    const Pose first_from_frame = colour_from_depth * first_from_world *
                                  frames[i].world_from_depth * colour_from_depth.Inverse();
    cv::Mat1b present;
    ColourWarpStats st;
    out.images.push_back(WarpColourRays(image, own[i], out.target_depth, colour, colour_rays,
                                        first_from_frame, levels, &present, &st));
    out.present.push_back(present);
    out.stats.push_back(st);
  }
  return out;
}

}  // namespace hdr3d

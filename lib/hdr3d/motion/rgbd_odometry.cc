#include "hdr3d/motion/rgbd_odometry.h"

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <utility>

#include "hdr3d/cloud/backproject.h"
#include "hdr3d/core/error.h"

namespace hdr3d {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

void CheckOptions(const OdometryOptions& o) {
  if (o.iterations.empty() || o.iterations.size() > 8) {
    throw InputError("odometry", "iterations", "needs 1 to 8 pyramid levels");
  }
  for (int n : o.iterations) {
    if (n < 0 || n > 1000) throw InputError("odometry", "iterations", "each must be 0..1000");
  }
  if (o.finest_stride < 1 || o.finest_stride > 16) {
    throw InputError("odometry", "finest_stride", "must be 1..16");
  }
  if (!(o.min_depth_m >= 0 && o.max_depth_m > o.min_depth_m)) {
    throw InputError("odometry", "depth range", "needs 0 <= min_depth_m < max_depth_m");
  }
  if (!(o.max_distance_m > 0) || !(o.max_normal_angle_deg > 0 && o.max_normal_angle_deg <= 180)) {
    throw InputError("odometry", "max_distance_m", "needs a distance > 0 and an angle in (0, 180]");
  }
  if (!(o.depth_sigma_at_1m_m >= 0) || !(o.depth_sigma_floor_m >= 0) ||
      !(o.depth_sigma_at_1m_m + o.depth_sigma_floor_m > 0) || !(o.light_sigma_floor > 0) ||
      !(o.huber_sigmas > 0) || !(o.gain_prior_sigma > 0)) {
    throw InputError("odometry", "sigmas", "noise levels must be > 0");
  }
  if (!o.photometric && !o.geometric) {
    throw InputError("odometry", "terms", "needs the photometric or the geometric term");
  }
  if (o.min_pairs < 6) throw InputError("odometry", "min_pairs", "must be at least 6");
}

// Intrinsics of an image downsampled by 2 x 2 blocks (pixel centres at integers).
Eigen::Matrix3d HalfK(const Eigen::Matrix3d& k) {
  Eigen::Matrix3d h = k;
  h(0, 0) /= 2;
  h(1, 1) /= 2;
  h(0, 1) /= 2;
  h(0, 2) = (k(0, 2) + 0.5) / 2 - 0.5;
  h(1, 2) = (k(1, 2) + 0.5) / 2 - 0.5;
  return h;
}

bool Valid(const Eigen::Vector3f& v) { return !std::isnan(v.x()); }

// Maps from the undistorted pinhole grid (same K) to the distorted image, or empty when the
// model has no distortion.
void UndistortMaps(const CameraModel& model, cv::Mat* map_x, cv::Mat* map_y) {
  if (model.distortion().IsZero()) return;
  cv::Mat k;
  cv::eigen2cv(model.intrinsics().Matrix(), k);
  const std::array<double, 5> d = model.distortion().AsArray();
  cv::Mat dist(1, 5, CV_64F, const_cast<double*>(d.data()));
  cv::initUndistortRectifyMap(k, dist, cv::Mat(), k, cv::Size(model.width(), model.height()),
                              CV_32FC1, *map_x, *map_y);
}

void Normals(OdometryFrame::Level* l) {
  const int w = l->depth_w, h = l->depth_h;
  l->normal.assign(static_cast<size_t>(w) * h, Eigen::Vector3f(kNaN, kNaN, kNaN));
  for (int y = 1; y + 1 < h; ++y) {
    for (int x = 1; x + 1 < w; ++x) {
      const size_t i = static_cast<size_t>(y) * w + x;
      const Eigen::Vector3f& c = l->vertex[i];
      if (!Valid(c)) continue;
      const Eigen::Vector3f &xl = l->vertex[i - 1], &xr = l->vertex[i + 1], &yu = l->vertex[i - w],
                            &yd = l->vertex[i + w];
      if (!Valid(xl) || !Valid(xr) || !Valid(yu) || !Valid(yd)) continue;
      // Not across a depth edge: neighbours within 5% of the centre's depth.
      const float tol = 0.05f * c.z();
      if (std::abs(xl.z() - c.z()) > tol || std::abs(xr.z() - c.z()) > tol ||
          std::abs(yu.z() - c.z()) > tol || std::abs(yd.z() - c.z()) > tol) {
        continue;
      }
      Eigen::Vector3f n = (xr - xl).cross(yd - yu);
      const float len = n.norm();
      if (!(len > 0)) continue;
      n /= len;
      if (n.dot(c) > 0) n = -n;
      l->normal[i] = n;
    }
  }
}

void Gradients(OdometryFrame::Level* l) {
  const int w = l->colour_w, h = l->colour_h;
  l->grad_x.assign(static_cast<size_t>(w) * h, kNaN);
  l->grad_y.assign(static_cast<size_t>(w) * h, kNaN);
  for (int y = 1; y + 1 < h; ++y) {
    for (int x = 1; x + 1 < w; ++x) {
      const size_t i = static_cast<size_t>(y) * w + x;
      const float* L = l->light.data();
      l->grad_x[i] = 0.5f * (L[i + 1] - L[i - 1]);  // NaN when either is
      l->grad_y[i] = 0.5f * (L[i + w] - L[i - w]);
    }
  }
}

}  // namespace

OdometryFrame::OdometryFrame(const RigCamera& camera, const DepthMap& depth,
                             const RadianceImage* radiance, const OdometryOptions& options) {
  CheckOptions(options);
  const int dw = camera.depth.width(), dh = camera.depth.height();
  if (depth.width() != dw || depth.height() != dh) {
    throw InputError("odometry", "depth map is " + std::to_string(depth.width()) + "x" +
                                     std::to_string(depth.height()) + " but the depth sensor is " +
                                     std::to_string(dw) + "x" + std::to_string(dh));
  }
  const int n_levels = static_cast<int>(options.iterations.size());
  if ((dw >> (n_levels - 1)) < 8 || (dh >> (n_levels - 1)) < 8) {
    throw InputError("odometry", "iterations",
                     std::to_string(n_levels) + " pyramid levels need larger images");
  }
  colour_from_depth_ = camera.colour_from_depth;
  levels_.resize(n_levels);

  // Level 0 depth: vertices through the exact rays, then on the undistorted pinhole grid (the
  // nearest pixel: the vertex itself stays exact).
  {
    Level& l = levels_[0];
    l.depth_k = camera.depth.intrinsics().Matrix();
    l.depth_w = dw;
    l.depth_h = dh;
    const PixelRays rays(camera.depth);
    std::vector<Eigen::Vector3f> v(static_cast<size_t>(dw) * dh, Eigen::Vector3f(kNaN, kNaN, kNaN));
    for (int y = 0; y < dh; ++y) {
      const float* z = depth.depth_m.ptr<float>(y);
      for (int x = 0; x < dw; ++x) {
        const size_t i = static_cast<size_t>(y) * dw + x;
        if (z[x] > options.min_depth_m && z[x] < options.max_depth_m) {
          v[i] = Eigen::Vector3f(rays.x()[i] * z[x], rays.y()[i] * z[x], z[x]);
        }
      }
    }
    cv::Mat map_x, map_y;
    UndistortMaps(camera.depth, &map_x, &map_y);
    if (map_x.empty()) {
      l.vertex = std::move(v);
    } else {
      l.vertex.assign(v.size(), Eigen::Vector3f(kNaN, kNaN, kNaN));
      for (int y = 0; y < dh; ++y) {
        for (int x = 0; x < dw; ++x) {
          const int sx = static_cast<int>(std::lround(map_x.at<float>(y, x)));
          const int sy = static_cast<int>(std::lround(map_y.at<float>(y, x)));
          if (sx < 0 || sy < 0 || sx >= dw || sy >= dh) continue;
          l.vertex[static_cast<size_t>(y) * dw + x] = v[static_cast<size_t>(sy) * dw + sx];
        }
      }
    }
    for (const Eigen::Vector3f& p : l.vertex) valid_depth_ += Valid(p);
  }
  // Coarser depth: the mean of a 2 x 2 block's valid vertices (at least two, within 3% in depth).
  for (int li = 1; li < n_levels; ++li) {
    const Level& f = levels_[li - 1];
    Level& l = levels_[li];
    l.depth_k = HalfK(f.depth_k);
    l.depth_w = f.depth_w / 2;
    l.depth_h = f.depth_h / 2;
    l.vertex.assign(static_cast<size_t>(l.depth_w) * l.depth_h, Eigen::Vector3f(kNaN, kNaN, kNaN));
    for (int y = 0; y < l.depth_h; ++y) {
      for (int x = 0; x < l.depth_w; ++x) {
        Eigen::Vector3f sum = Eigen::Vector3f::Zero();
        float zmin = std::numeric_limits<float>::infinity(), zmax = 0;
        int n = 0;
        for (int dy = 0; dy < 2; ++dy) {
          for (int dx = 0; dx < 2; ++dx) {
            const Eigen::Vector3f& p =
                f.vertex[static_cast<size_t>(2 * y + dy) * f.depth_w + 2 * x + dx];
            if (!Valid(p)) continue;
            sum += p;
            zmin = std::min(zmin, p.z());
            zmax = std::max(zmax, p.z());
            ++n;
          }
        }
        if (n >= 2 && zmax - zmin < 0.03f * zmin) {
          l.vertex[static_cast<size_t>(y) * l.depth_w + x] = sum / static_cast<float>(n);
        }
      }
    }
  }
  for (Level& l : levels_) {
    Normals(&l);
    l.surface.resize(l.vertex.size());
    for (size_t i = 0; i < l.vertex.size(); ++i) l.surface[i] << l.vertex[i], l.normal[i];
  }

  if (radiance == nullptr) return;
  const int cw = camera.colour.width(), ch = camera.colour.height();
  if (radiance->light.cols != cw || radiance->light.rows != ch) {
    throw InputError("odometry", "radiance image is " + std::to_string(radiance->light.cols) + "x" +
                                     std::to_string(radiance->light.rows) +
                                     " but the colour sensor is " + std::to_string(cw) + "x" +
                                     std::to_string(ch));
  }
  if ((cw >> (n_levels - 1)) < 8 || (ch >> (n_levels - 1)) < 8) {
    throw InputError("odometry", "iterations",
                     std::to_string(n_levels) + " pyramid levels need larger images");
  }
  has_light_ = true;
  // Luminance (Rec. 601 weights on B G R) and the variance of its log; 0 where there is none.
  cv::Mat1f lum(ch, cw), var(ch, cw), ok(ch, cw);
  const bool three = radiance->light.channels() == 3;
  const double var_scale = three ? 0.114 * 0.114 + 0.587 * 0.587 + 0.299 * 0.299 : 1.0;
  for (int y = 0; y < ch; ++y) {
    const float* q = radiance->light.ptr<float>(y);
    const float* c = radiance->certainty.ptr<float>(y);
    for (int x = 0; x < cw; ++x) {
      const float L =
          three ? 0.114f * q[3 * x] + 0.587f * q[3 * x + 1] + 0.299f * q[3 * x + 2] : q[x];
      const bool good = c[x] > 0 && L > 0 && std::isfinite(L);
      lum(y, x) = good ? L : 0;
      var(y, x) = good ? static_cast<float>(var_scale / (double(c[x]) * L * L)) : 0;
      ok(y, x) = good ? 1 : 0;
    }
  }
  cv::Mat map_x, map_y;
  UndistortMaps(camera.colour, &map_x, &map_y);
  if (!map_x.empty()) {
    cv::Mat1f a, b, c;
    cv::remap(lum, a, map_x, map_y, cv::INTER_LINEAR, cv::BORDER_CONSTANT, 0);
    cv::remap(var, b, map_x, map_y, cv::INTER_LINEAR, cv::BORDER_CONSTANT, 0);
    cv::remap(ok, c, map_x, map_y, cv::INTER_LINEAR, cv::BORDER_CONSTANT, 0);
    lum = a;
    var = b;
    ok = c;
  }
  // Linear light per level (0 = none), averaged over complete 2 x 2 blocks.
  std::vector<cv::Mat1f> lin(n_levels), lvar(n_levels);
  lin[0] = cv::Mat1f(ch, cw);
  lvar[0] = cv::Mat1f(ch, cw);
  for (int y = 0; y < ch; ++y) {
    for (int x = 0; x < cw; ++x) {
      const bool good = ok(y, x) > 0.999f;
      lin[0](y, x) = good ? lum(y, x) : 0;
      lvar[0](y, x) = good ? var(y, x) : 0;
    }
  }
  for (int li = 1; li < n_levels; ++li) {
    const cv::Mat1f &f = lin[li - 1], &fv = lvar[li - 1];
    lin[li] = cv::Mat1f(f.rows / 2, f.cols / 2);
    lvar[li] = cv::Mat1f(f.rows / 2, f.cols / 2);
    for (int y = 0; y < lin[li].rows; ++y) {
      for (int x = 0; x < lin[li].cols; ++x) {
        const float a = f(2 * y, 2 * x), b = f(2 * y, 2 * x + 1), c = f(2 * y + 1, 2 * x),
                    d = f(2 * y + 1, 2 * x + 1);
        const bool good = a > 0 && b > 0 && c > 0 && d > 0;
        lin[li](y, x) = good ? 0.25f * (a + b + c + d) : 0;
        // ln of a mean of four: the relative variance of the mean, a quarter of the mean's.
        lvar[li](y, x) = good ? (fv(2 * y, 2 * x) + fv(2 * y, 2 * x + 1) + fv(2 * y + 1, 2 * x) +
                                 fv(2 * y + 1, 2 * x + 1)) /
                                    16.0f
                              : 0;
      }
    }
  }
  Eigen::Matrix3d ck = camera.colour.intrinsics().Matrix();
  for (int li = 0; li < n_levels; ++li) {
    Level& l = levels_[li];
    l.colour_k = ck;
    ck = HalfK(ck);
    l.colour_w = lin[li].cols;
    l.colour_h = lin[li].rows;
    l.light.resize(lin[li].total());
    l.light_var.resize(lin[li].total());
    for (int y = 0; y < l.colour_h; ++y) {
      for (int x = 0; x < l.colour_w; ++x) {
        const size_t i = static_cast<size_t>(y) * l.colour_w + x;
        const float L = lin[li](y, x);
        l.light[i] = L > 0 ? std::log(L) : kNaN;
        l.light_var[i] = lvar[li](y, x);
      }
    }
    // A 3 x 3 binomial blur before the gradients (as Open3D's and DVO's pyramids): without it
    // the target's interpolated light and its gradient share the same noisy samples, which
    // pulls the estimate towards no motion (by two thirds of a 2 mm step in the bulb room).
    // NaN spreads: a pixel next to one without light has none.
    cv::Mat1f ln(l.colour_h, l.colour_w, l.light.data());
    cv::Mat1f blurred;
    const cv::Mat1f kernel = (cv::Mat1f(1, 3) << 0.25f, 0.5f, 0.25f);
    cv::sepFilter2D(ln, blurred, CV_32F, kernel, kernel, cv::Point(-1, -1), 0,
                    cv::BORDER_REPLICATE);
    blurred.copyTo(ln);
    Gradients(&l);
    l.packed.resize(l.light.size());
    for (size_t i = 0; i < l.light.size(); ++i) {
      l.packed[i] = Eigen::Vector4f(l.light[i], l.grad_x[i], l.grad_y[i], l.light_var[i]);
    }
  }
}

namespace {

struct SourcePoint {
  Eigen::Vector3f x;  // source depth frame
  Eigen::Vector3f n;  // source normal (NaN: none)
  float light;        // ln q at its colour pixel, NaN = none
  float light_var;
};

// Bilinear sample of a float image whose corners must all be valid (not NaN).
inline bool Bilinear(const std::vector<float>& img, int w, int h, float u, float v, float* out) {
  const int x0 = static_cast<int>(std::floor(u)), y0 = static_cast<int>(std::floor(v));
  if (x0 < 0 || y0 < 0 || x0 + 1 >= w || y0 + 1 >= h) return false;
  const float fx = u - x0, fy = v - y0;
  const size_t i = static_cast<size_t>(y0) * w + x0;
  const float a = img[i], b = img[i + 1], c = img[i + w], d = img[i + w + 1];
  const float r = (1 - fy) * ((1 - fx) * a + fx * b) + fy * ((1 - fx) * c + fx * d);
  if (std::isnan(r)) return false;
  *out = r;
  return true;
}

// Four-channel bilinear sample (the packed light, gradients and variance); false when a corner
// has no light.
inline bool Bilinear4(const std::vector<Eigen::Vector4f>& img, int w, int h, float u, float v,
                      Eigen::Vector4f* out) {
  const int x0 = static_cast<int>(std::floor(u)), y0 = static_cast<int>(std::floor(v));
  if (x0 < 0 || y0 < 0 || x0 + 1 >= w || y0 + 1 >= h) return false;
  const float fx = u - x0, fy = v - y0;
  const size_t i = static_cast<size_t>(y0) * w + x0;
  const Eigen::Vector4f r = (1 - fy) * ((1 - fx) * img[i] + fx * img[i + 1]) +
                            fy * ((1 - fx) * img[i + w] + fx * img[i + w + 1]);
  if (std::isnan(r.x()) || std::isnan(r.y()) || std::isnan(r.z())) return false;
  *out = r;
  return true;
}

// The normal equations: summed in float over blocks of residuals (fast), the blocks in double.
struct System {
  double h[28] = {};  // upper triangle of the 7 x 7 J^T W J, row by row
  double g[7] = {};
  size_t geometric = 0, photometric = 0;
  double geometric_sq = 0, photometric_sq = 0;
  float fh[28] = {}, fg[7] = {};
  int pending = 0;

  void Add(const float* j, float r, float w) {
    int k = 0;
    for (int a = 0; a < 7; ++a) {
      const float wa = w * j[a];
      for (int b = a; b < 7; ++b) fh[k++] += wa * j[b];
      fg[a] += wa * r;
    }
    if (++pending == 256) Flush();
  }
  void Flush() {
    for (int k = 0; k < 28; ++k) h[k] += fh[k], fh[k] = 0;
    for (int a = 0; a < 7; ++a) g[a] += fg[a], fg[a] = 0;
    pending = 0;
  }
  double H(int a, int b) const {  // a <= b
    return h[a * 7 - a * (a - 1) / 2 + (b - a)];
  }
};

struct Projection {
  float fx, fy, cx, cy, skew;
  explicit Projection(const Eigen::Matrix3d& k)
      : fx(static_cast<float>(k(0, 0))),
        fy(static_cast<float>(k(1, 1))),
        cx(static_cast<float>(k(0, 2))),
        cy(static_cast<float>(k(1, 2))),
        skew(static_cast<float>(k(0, 1))) {}
};

System Accumulate(const OdometryFrame::Level& target, const std::vector<SourcePoint>& points,
                  const Pose& colour_from_depth, const Pose& t_from_s, double log_gain,
                  const OdometryOptions& o) {
  System s;
  const Eigen::Matrix3f R = t_from_s.rotation.cast<float>();
  const Eigen::Vector3f t = t_from_s.translation.cast<float>();
  const Eigen::Matrix3f Rc = colour_from_depth.rotation.cast<float>();
  const Eigen::Vector3f tc = colour_from_depth.translation.cast<float>();
  const Projection pd(target.depth_k), pc(target.colour_k);
  const float max_distance = static_cast<float>(o.max_distance_m);
  const float max_d2 = max_distance * max_distance;
  const float cos_normal = static_cast<float>(std::cos(o.max_normal_angle_deg * M_PI / 180.0));
  const float sig1 = static_cast<float>(o.depth_sigma_at_1m_m);
  const float floor2 = static_cast<float>(o.depth_sigma_floor_m * o.depth_sigma_floor_m);
  const float lfloor2 = static_cast<float>(o.light_sigma_floor * o.light_sigma_floor);
  const float huber = static_cast<float>(o.huber_sigmas);
  const float b = static_cast<float>(log_gain);
  const bool geometric = o.geometric;
  const bool photometric = o.photometric && !target.light.empty();
  float j[7];
  for (const SourcePoint& p : points) {
    const Eigen::Vector3f y = R * p.x + t;
    if (!(y.z() > 0)) continue;
    // The target's surface along the point's ray: the geometric partner, and the visibility
    // test of the photometric term (a point behind the target's surface is hidden there).
    bool hidden = false;
    {
      const float iz = 1.0f / y.z();
      const int u =
          static_cast<int>(std::lround(pd.fx * y.x() * iz + pd.skew * y.y() * iz + pd.cx));
      const int v = static_cast<int>(std::lround(pd.fy * y.y() * iz + pd.cy));
      if (u >= 0 && v >= 0 && u < target.depth_w && v < target.depth_h) {
        const Eigen::Matrix<float, 6, 1>& sf =
            target.surface[static_cast<size_t>(v) * target.depth_w + u];
        const Eigen::Vector3f vt = sf.head<3>(), nt = sf.tail<3>();
        hidden = Valid(vt) && y.z() > vt.z() + max_distance;
        if (geometric && Valid(nt) && Valid(p.n)) {
          const Eigen::Vector3f d = y - vt;
          if (d.squaredNorm() < max_d2 && nt.dot(R * p.n) > cos_normal) {
            const float r = nt.dot(d);
            const float ss = sig1 * p.x.z() * p.x.z(), st = sig1 * vt.z() * vt.z();
            const float var = ss * ss + st * st + floor2;
            const float e = std::abs(r) / std::sqrt(var);
            const float w = (e <= huber ? 1.0f : huber / e) / var;
            const Eigen::Vector3f jr = y.cross(nt);
            j[0] = jr.x();
            j[1] = jr.y();
            j[2] = jr.z();
            j[3] = nt.x();
            j[4] = nt.y();
            j[5] = nt.z();
            j[6] = 0;
            s.Add(j, r, w);
            ++s.geometric;
            s.geometric_sq += double(r) * r;
          }
        }
      }
    }
    if (photometric && !hidden && !std::isnan(p.light)) {
      const Eigen::Vector3f yc = Rc * y + tc;
      if (!(yc.z() > 0)) continue;
      const float iz = 1.0f / yc.z();
      const float u = pc.fx * yc.x() * iz + pc.skew * yc.y() * iz + pc.cx;
      const float v = pc.fy * yc.y() * iz + pc.cy;
      Eigen::Vector4f t4;
      if (!Bilinear4(target.packed, target.colour_w, target.colour_h, u, v, &t4)) continue;
      const float lt = t4.x(), gx = t4.y(), gy = t4.z(), vt = t4.w();
      const float r = lt - p.light - b;
      const float var = p.light_var + vt + lfloor2;
      const float e = std::abs(r) / std::sqrt(var);
      const float w = (e <= huber ? 1.0f : huber / e) / var;
      // d r / d yc, then through the colour sensor's rotation to d r / d y.
      const float a0 = gx * pc.fx * iz, a1 = gx * pc.skew * iz + gy * pc.fy * iz;
      const float a2 = -(a0 * yc.x() + a1 * yc.y()) * iz;
      const Eigen::Vector3f jy = Rc.transpose() * Eigen::Vector3f(a0, a1, a2);
      const Eigen::Vector3f jr = y.cross(jy);
      j[0] = jr.x();
      j[1] = jr.y();
      j[2] = jr.z();
      j[3] = jy.x();
      j[4] = jy.y();
      j[5] = jy.z();
      j[6] = -1;
      s.Add(j, r, w);
      ++s.photometric;
      s.photometric_sq += double(r) * r;
    }
  }
  s.Flush();
  return s;
}

std::vector<SourcePoint> SourcePoints(const OdometryFrame::Level& l, const Pose& colour_from_depth,
                                      int stride, bool light) {
  std::vector<SourcePoint> out;
  out.reserve(l.vertex.size() / (stride * stride) + 1);
  const Eigen::Matrix3f Rc = colour_from_depth.rotation.cast<float>();
  const Eigen::Vector3f tc = colour_from_depth.translation.cast<float>();
  const Projection pc(l.colour_k);
  for (int y = 0; y < l.depth_h; y += stride) {
    for (int x = 0; x < l.depth_w; x += stride) {
      const size_t i = static_cast<size_t>(y) * l.depth_w + x;
      if (!Valid(l.vertex[i])) continue;
      SourcePoint p{l.vertex[i], l.normal[i], kNaN, 0};
      // Light only off depth edges (where the normal exists): an edge point's colour pixel
      // may show the background, which moves differently.
      if (light && Valid(p.n)) {
        const Eigen::Vector3f yc = Rc * p.x + tc;
        if (yc.z() > 0) {
          const float u = pc.fx * yc.x() / yc.z() + pc.skew * yc.y() / yc.z() + pc.cx;
          const float v = pc.fy * yc.y() / yc.z() + pc.cy;
          float L;
          if (Bilinear(l.light, l.colour_w, l.colour_h, u, v, &L)) {
            p.light = L;
            const int ui = static_cast<int>(u + 0.5f), vi = static_cast<int>(v + 0.5f);
            p.light_var = l.light_var[static_cast<size_t>(vi) * l.colour_w + ui];
          }
        }
      }
      out.push_back(p);
    }
  }
  return out;
}

}  // namespace

namespace {

OdometryResult Align(const OdometryFrame& target, const OdometryFrame& source, const Pose& initial,
                     const OdometryOptions& options);

}  // namespace

OdometryResult EstimateOdometry(const OdometryFrame& target, const OdometryFrame& source,
                                const Pose& initial, const OdometryOptions& options) {
  CheckOptions(options);
  // The points come from the source: take them from the frame with more depth (a short
  // exposure loses the far, dark surfaces that a long one measures) and invert the result.
  if (target.valid_depth() > source.valid_depth()) {
    OdometryResult r = Align(source, target, initial.Inverse(), options);
    r.target_from_source = r.target_from_source.Inverse();
    r.log_gain = -r.log_gain;
    // The information of the inverse pose: the twist maps through the adjoint.
    Eigen::Matrix<double, 6, 6> adj = Eigen::Matrix<double, 6, 6>::Zero();
    const Eigen::Matrix3d& R = r.target_from_source.rotation;
    Eigen::Matrix3d tx;
    const Eigen::Vector3d& t = r.target_from_source.translation;
    tx << 0, -t.z(), t.y(), t.z(), 0, -t.x(), -t.y(), t.x(), 0;
    // A left twist d on T^-1 is the left twist -Ad(T) d on T.
    adj.topLeftCorner<3, 3>() = R;
    adj.bottomRightCorner<3, 3>() = R;
    adj.bottomLeftCorner<3, 3>() = tx * R;
    const Eigen::Matrix<double, 6, 6> inv = adj.inverse();
    r.information = inv.transpose() * r.information * inv;
    return r;
  }
  return Align(target, source, initial, options);
}

namespace {

OdometryResult Align(const OdometryFrame& target, const OdometryFrame& source, const Pose& initial,
                     const OdometryOptions& options) {
  const int n_levels = static_cast<int>(options.iterations.size());
  if (static_cast<int>(target.levels().size()) != n_levels ||
      static_cast<int>(source.levels().size()) != n_levels) {
    throw InputError("odometry", "iterations",
                     "the frames were prepared with another number of pyramid levels");
  }
  const auto& t0 = target.levels()[0];
  const auto& s0 = source.levels()[0];
  if (t0.depth_w != s0.depth_w || t0.depth_h != s0.depth_h || t0.colour_w != s0.colour_w ||
      t0.colour_h != s0.colour_h || !t0.depth_k.isApprox(s0.depth_k)) {
    throw InputError("odometry", "target and source are frames of different cameras");
  }
  const bool light = options.photometric && target.has_light() && source.has_light();
  OdometryOptions o = options;
  o.photometric = light;
  if (!o.photometric && !o.geometric) {
    throw InputError("odometry", "terms", "the photometric term alone needs colour in both frames");
  }
  OdometryResult result;
  Pose T = initial;
  double b = 0;
  const double prior = 1.0 / (options.gain_prior_sigma * options.gain_prior_sigma);
  for (int li = n_levels - 1; li >= 0; --li) {
    const auto& tl = target.levels()[li];
    const std::vector<SourcePoint> points =
        SourcePoints(source.levels()[li], source.colour_from_depth(),
                     li <= 1 ? options.finest_stride : 1, light);
    const int steps = options.iterations[n_levels - 1 - li];
    for (int it = 0; it < steps; ++it) {
      const System s = Accumulate(tl, points, target.colour_from_depth(), T, b, o);
      const bool enough = (o.geometric && s.geometric >= size_t(options.min_pairs)) ||
                          (o.photometric && s.photometric >= size_t(options.min_pairs));
      if (!enough) break;
      Eigen::Matrix<double, 7, 7> H;
      Eigen::Matrix<double, 7, 1> g;
      for (int a = 0; a < 7; ++a) {
        g(a) = s.g[a];
        for (int c = a; c < 7; ++c) H(a, c) = H(c, a) = s.H(a, c);
      }
      if (options.estimate_gain && o.photometric) {
        H(6, 6) += prior;
        g(6) += prior * b;
      } else {
        H.row(6).setZero();
        H.col(6).setZero();
        H(6, 6) = 1;
        g(6) = 0;
      }
      const Eigen::Matrix<double, 7, 1> delta = H.ldlt().solve(-g);
      if (!delta.allFinite()) break;
      const Eigen::Vector3d w = delta.head<3>(), v = delta.segment<3>(3);
      Pose inc;
      const double angle = w.norm();
      if (angle > 0) inc.rotation = Eigen::AngleAxisd(angle, w / angle).toRotationMatrix();
      inc.translation = v;
      T = inc * T;
      b += delta(6);
      ++result.iterations;
      if (angle < 1e-5 && v.norm() < 1e-5) break;
    }
  }
  // Re-orthonormalise against float drift of many small updates.
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(T.rotation,
                                              Eigen::ComputeFullU | Eigen::ComputeFullV);
  T.rotation = svd.matrixU() * svd.matrixV().transpose();
  // The final pose's statistics at the finest level.
  const std::vector<SourcePoint> points =
      SourcePoints(source.levels()[0], source.colour_from_depth(), options.finest_stride, light);
  const System s = Accumulate(target.levels()[0], points, target.colour_from_depth(), T, b, o);
  result.target_from_source = T;
  result.log_gain = b;
  result.geometric_pairs = s.geometric;
  result.photometric_pairs = s.photometric;
  result.success = (o.geometric && s.geometric >= size_t(options.min_pairs)) ||
                   (o.photometric && s.photometric >= size_t(options.min_pairs));
  // Of the smaller of the two depth sets (a short exposure measures less): 1 = all paired.
  size_t target_points = 0;
  const auto& tl0 = target.levels()[0];
  for (int y = 0; y < tl0.depth_h; y += options.finest_stride) {
    for (int x = 0; x < tl0.depth_w; x += options.finest_stride) {
      target_points += Valid(tl0.vertex[static_cast<size_t>(y) * tl0.depth_w + x]);
    }
  }
  const size_t fewer = std::min(points.size(), target_points);
  result.fitness = fewer == 0 ? 0 : std::min(1.0, double(s.geometric) / double(fewer));
  result.geometric_rmse_m = s.geometric ? std::sqrt(s.geometric_sq / double(s.geometric)) : 0;
  result.photometric_rmse = s.photometric ? std::sqrt(s.photometric_sq / double(s.photometric)) : 0;
  for (int a = 0; a < 6; ++a) {
    for (int c = a; c < 6; ++c) result.information(a, c) = result.information(c, a) = s.H(a, c);
  }
  return result;
}

}  // namespace

OdometryTracker::Step OdometryTracker::Track(OdometryFrame frame) {
  Step step;
  if (frames_ == 0) {
    keyframe_ = std::move(frame);
    step.result.success = true;
    step.result.fitness = 1;
    ++frames_;
    return step;
  }
  const Pose predicted = world_from_previous_ * previous_motion_;
  const Pose initial = world_from_keyframe_.Inverse() * predicted;
  step.result = EstimateOdometry(keyframe_, frame, initial, options_.odometry);
  step.keyframe = keyframe_index_;
  const Pose kf_from_frame = step.result.success ? step.result.target_from_source : initial;
  step.world_from_frame = world_from_keyframe_ * kf_from_frame;
  previous_motion_ = world_from_previous_.Inverse() * step.world_from_frame;
  world_from_previous_ = step.world_from_frame;
  const double angle = Eigen::AngleAxisd(kf_from_frame.rotation).angle() * 180.0 / M_PI;
  const bool new_keyframe = options_.keyframe_distance_m <= 0 ||
                            kf_from_frame.translation.norm() > options_.keyframe_distance_m ||
                            angle > options_.keyframe_angle_deg ||
                            step.result.fitness < options_.keyframe_fitness;
  if (new_keyframe) {
    keyframe_ = std::move(frame);
    world_from_keyframe_ = step.world_from_frame;
    keyframe_index_ = frames_;
  }
  ++frames_;
  return step;
}

}  // namespace hdr3d

#include "hdr3d/synth/simulate.h"

#include <cmath>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <random>

#include "hdr3d/core/error.h"

namespace hdr3d::synth {
namespace {

constexpr double kPi = 3.14159265358979323846;

cv::Mat3f CentreRays(const CameraModel& model) {
  cv::Mat3f rays(model.height(), model.width());
  cv::parallel_for_(cv::Range(0, model.height()), [&](const cv::Range& r) {
    for (int v = r.start; v < r.end; ++v) {
      for (int u = 0; u < model.width(); ++u) {
        Eigen::Vector3d ray;
        if (!model.Unproject({double(u), double(v)}, &ray)) ray = Eigen::Vector3d(0, 0, 0);
        rays(v, u) = cv::Vec3f(float(ray.x()), float(ray.y()), float(ray.z()));
      }
    }
  });
  return rays;
}

cv::Mat2d CornerRays(const CameraModel& model) {
  cv::Mat2d corners(model.height() + 1, model.width() + 1);
  cv::parallel_for_(cv::Range(0, model.height() + 1), [&](const cv::Range& r) {
    for (int v = r.start; v < r.end; ++v) {
      for (int u = 0; u <= model.width(); ++u) {
        Eigen::Vector3d ray;
        if (!model.Unproject({u - 0.5, v - 0.5}, &ray)) ray = Eigen::Vector3d(0, 0, 0);
        corners(v, u) = cv::Vec2d(ray.x(), ray.y());
      }
    }
  });
  return corners;
}

// Normalised coordinates of sample (i, j) of n x n inside pixel (u, v), interpolated between the
// pixel's corners (the distortion is smooth: the error is ~1e-3 px at the corners of a strongly
// distorted lens).
Eigen::Vector3d SampleRay(const cv::Mat2d& corners, int u, int v, int i, int j, int n) {
  const double a = (i + 0.5) / n, b = (j + 0.5) / n;
  const cv::Vec2d c00 = corners(v, u), c10 = corners(v, u + 1), c01 = corners(v + 1, u),
                  c11 = corners(v + 1, u + 1);
  const cv::Vec2d p = (1 - a) * (1 - b) * c00 + a * (1 - b) * c10 + (1 - a) * b * c01 + a * b * c11;
  return {p[0], p[1], 1.0};
}

struct IrSample {
  double pattern = 0, ambient = 0;
};

IrSample IrAt(const Scene& scene, const Hit& hit, const Eigen::Vector3d& projector) {
  IrSample s;
  s.ambient = scene.AmbientIr(hit);
  const Eigen::Vector3d to_p = projector - hit.point;
  const double d2 = to_p.squaredNorm();
  const double cos_p = hit.normal.dot(to_p) / std::sqrt(d2);
  if (cos_p > 0 && !scene.Occluded(hit.point + 1e-7 * hit.normal, projector)) {
    s.pattern = scene.sensor.projector_power * scene.IrAlbedo(hit) * cos_p / d2;
  }
  return s;
}

double Gaussian(std::mt19937_64& rng) {
  // Box-Muller on the engine's raw output: the same numbers on every platform and library.
  const double u1 = (static_cast<double>(rng() >> 11) + 0.5) * (1.0 / 9007199254740992.0);
  const double u2 = static_cast<double>(rng() >> 11) * (1.0 / 9007199254740992.0);
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * kPi * u2);
}

// A photo-electron count with shot and read noise, as a fraction of the full well.
double Noisy(double fraction, double full_well_e, double read_noise_e, std::mt19937_64& rng) {
  const double electrons = std::max(0.0, fraction) * full_well_e;
  const double noisy =
      electrons + std::sqrt(electrons) * Gaussian(rng) + read_noise_e * Gaussian(rng);
  return noisy / full_well_e;
}

}  // namespace

uint64_t MixSeed(uint64_t a, uint64_t b, uint64_t c) {
  uint64_t z = a * 0x9E3779B97F4A7C15ull ^ (b + 0x632BE59BD9B4E019ull) * 0xBF58476D1CE4E5B9ull ^
               (c + 0x94D049BB133111EBull) * 0x94D049BB133111EBull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

RigRays::RigRays(const Rig& rig) {
  for (const RigCamera& c : rig.cameras) {
    colour_centres_.push_back(CentreRays(c.colour));
    depth_centres_.push_back(CentreRays(c.depth));
    colour_corners_.push_back(CornerRays(c.colour));
    depth_corners_.push_back(CornerRays(c.depth));
  }
}

CameraTruth RenderTruth(const Scene& scene, const Rig& rig, const RigRays& rays, int camera,
                        int supersampling) {
  if (camera < 0 || camera >= static_cast<int>(rig.cameras.size())) {
    throw InputError("--camera", "the rig has no camera " + std::to_string(camera));
  }
  const int n = std::max(1, supersampling);
  const RigCamera& cam = rig.cameras[camera];
  const SensorModel& sensor = scene.sensor;
  CameraTruth truth;

  // Colour sensor: radiance towards the colour camera's centre, averaged over n x n samples.
  const Pose ref_from_colour = cam.ref_from_colour();
  const Eigen::Vector3d colour_origin = ref_from_colour.translation;
  truth.radiance.create(cam.colour.height(), cam.colour.width());
  cv::parallel_for_(cv::Range(0, cam.colour.height()), [&](const cv::Range& r) {
    for (int v = r.start; v < r.end; ++v) {
      for (int u = 0; u < cam.colour.width(); ++u) {
        Eigen::Vector3d sum = Eigen::Vector3d::Zero();
        for (int j = 0; j < n; ++j) {
          for (int i = 0; i < n; ++i) {
            Eigen::Vector3d ray;
            if (n == 1) {
              const cv::Vec3f c = rays.ColourCentres(camera)(v, u);
              ray = Eigen::Vector3d(c[0], c[1], c[2]);
            } else {
              ray = SampleRay(rays.ColourCorners(camera), u, v, i, j, n);
            }
            if (ray.z() <= 0) continue;  // outside the lens model's invertible region
            const Eigen::Vector3d dir = (ref_from_colour.rotation * ray).normalized();
            Hit hit;
            if (scene.Intersect(colour_origin, dir, 1e-6, 1e6, &hit)) {
              sum += scene.Radiance(hit, colour_origin);
            }
          }
        }
        sum /= double(n * n);
        truth.radiance(v, u) = cv::Vec3f(float(sum.z()), float(sum.y()), float(sum.x()));  // BGR
      }
    }
  });

  // Depth sensor: Z at pixel centres; IR pattern and ambient averaged over n x n samples.
  const Pose& ref_from_depth = cam.ref_from_depth;
  const Eigen::Vector3d depth_origin = ref_from_depth.translation;
  const Eigen::Vector3d projector = ref_from_depth * sensor.projector_offset_m;
  const double cos_grazing = std::cos(sensor.grazing_limit_deg * kPi / 180.0);
  const int h = cam.depth.height(), w = cam.depth.width();
  truth.depth_m.create(h, w);
  truth.pattern.create(h, w);
  truth.ambient_ir.create(h, w);
  truth.measurable.create(h, w);
  cv::parallel_for_(cv::Range(0, h), [&](const cv::Range& r) {
    for (int v = r.start; v < r.end; ++v) {
      for (int u = 0; u < w; ++u) {
        const cv::Vec3f c = rays.DepthCentres(camera)(v, u);
        const Eigen::Vector3d ray(c[0], c[1], c[2]);
        const Eigen::Vector3d dir = (ref_from_depth.rotation * ray).normalized();
        Hit hit;
        float z = 0;
        bool measurable = false;
        IrSample centre;
        if (ray.z() > 0 && scene.Intersect(depth_origin, dir, 1e-6, 1e6, &hit)) {
          // Z in the depth frame: the hit lies on the ray Z * (x, y, 1).
          z = static_cast<float>(hit.t / ray.norm());
          centre = IrAt(scene, hit, projector);
          const double cos_view = -hit.normal.dot(dir);
          measurable = z >= sensor.depth_model.r_min_m && z <= sensor.depth_model.r_max_m &&
                       cos_view >= cos_grazing && centre.pattern > 0;
        }
        IrSample mean = centre;
        if (n > 1) {
          mean = IrSample{};
          for (int j = 0; j < n; ++j) {
            for (int i = 0; i < n; ++i) {
              const Eigen::Vector3d sray = SampleRay(rays.DepthCorners(camera), u, v, i, j, n);
              const Eigen::Vector3d sdir = (ref_from_depth.rotation * sray).normalized();
              Hit sh;
              if (scene.Intersect(depth_origin, sdir, 1e-6, 1e6, &sh)) {
                const IrSample s = IrAt(scene, sh, projector);
                mean.pattern += s.pattern;
                mean.ambient += s.ambient;
              }
            }
          }
          mean.pattern /= n * n;
          mean.ambient /= n * n;
        }
        truth.depth_m(v, u) = z;
        truth.pattern(v, u) = static_cast<float>(mean.pattern);
        truth.ambient_ir(v, u) = static_cast<float>(mean.ambient);
        truth.measurable(v, u) = measurable ? 255 : 0;
      }
    }
  });
  if (sensor.ir_glare > 0) {
    // Veiling glare of the IR optics: a Gaussian halo around bright sources (deterministic).
    cv::Mat1f halo;
    cv::GaussianBlur(truth.ambient_ir, halo, cv::Size(0, 0), sensor.ir_glare_sigma_px);
    truth.ambient_ir += sensor.ir_glare * halo;
  }
  return truth;
}

Frame SimulateCapture(const SensorModel& sensor, const CameraTruth& truth, const Exposure& exposure,
                      uint64_t seed) {
  if (!(exposure.colour_k > 0) || !(exposure.ir_k > 0) || !std::isfinite(exposure.colour_k) ||
      !std::isfinite(exposure.ir_k)) {
    throw InputError("--exposures", "exposures must be finite and > 0");
  }
  Frame frame;
  const int levels = (1 << sensor.colour_bits) - 1;
  const bool wide = sensor.colour_bits > 8;
  frame.colour.create(truth.radiance.size(), wide ? CV_16UC3 : CV_8UC3);
  const ColourCurve& curve = sensor.colour_curve;
  const bool gamma = curve.model == ColourCurve::Model::kGamma;
  const Eigen::Vector3d inv_gamma = curve.gamma.cwiseInverse();
  cv::parallel_for_(cv::Range(0, truth.radiance.rows), [&](const cv::Range& r) {
    for (int v = r.start; v < r.end; ++v) {
      std::mt19937_64 rng(MixSeed(seed, 1, v));
      for (int u = 0; u < truth.radiance.cols; ++u) {
        const cv::Vec3f q = truth.radiance(v, u);
        for (int ch = 0; ch < 3; ++ch) {  // B G R
          const double x =
              Noisy(exposure.colour_k * q[ch], sensor.full_well_e, sensor.read_noise_e, rng);
          const double value =
              gamma ? std::pow(std::clamp(x, 0.0, 1.0), inv_gamma[2 - ch]) : curve.Apply(2 - ch, x);
          const int code = static_cast<int>(std::lround(value * levels));
          if (wide) {
            frame.colour.ptr<uint16_t>(v)[3 * u + ch] = static_cast<uint16_t>(code);
          } else {
            frame.colour.ptr<uint8_t>(v)[3 * u + ch] = static_cast<uint8_t>(code);
          }
        }
      }
    }
  });

  const DepthModel& model = sensor.depth_model;
  const bool disparity = model.encoding == DepthModel::Encoding::kDisparity;
  frame.depth_raw.create(truth.depth_m.size());
  frame.ir.create(truth.depth_m.size());
  cv::parallel_for_(cv::Range(0, truth.depth_m.rows), [&](const cv::Range& r) {
    for (int v = r.start; v < r.end; ++v) {
      std::mt19937_64 rng(MixSeed(seed, 2, v));
      for (int u = 0; u < truth.depth_m.cols; ++u) {
        const double pattern = exposure.projector_on ? exposure.ir_k * truth.pattern(v, u) : 0.0;
        const double ambient = exposure.ir_k * truth.ambient_ir(v, u);
        const double total =
            Noisy(pattern + ambient, sensor.ir_full_well_e, sensor.ir_read_noise_e, rng);
        frame.ir(v, u) = static_cast<uint16_t>(std::lround(std::clamp(total, 0.0, 1.0) * 1023));
        const bool valid = exposure.projector_on && truth.measurable(v, u) && total < 1.0 &&
                           pattern >= sensor.ir_dark_threshold &&
                           pattern >= sensor.ir_min_contrast * (pattern + ambient);
        const double noise = Gaussian(rng);  // drawn for every pixel: keeps the stream aligned
        uint16_t code = static_cast<uint16_t>(model.invalid_code);
        if (valid) {
          const double z = truth.depth_m(v, u);
          if (disparity) {
            const double d =
                std::round(model.DisparityForDistance(z) + sensor.disparity_noise * noise);
            // Kinect disparity is 11-bit: 2047 is its "no depth" code.
            if (d >= 0 && d < 2047 && d != model.invalid_code &&
                model.DistanceM(static_cast<uint32_t>(d)) > 0) {
              code = static_cast<uint16_t>(d);
            }
          } else {
            const double zn = z + sensor.metric_noise_at_1m_m * z * z * noise;
            const double c = std::round(zn * model.units_per_metre);
            if (c > 0 && c < 65535 && model.DistanceM(static_cast<uint32_t>(c)) > 0) {
              code = static_cast<uint16_t>(c);
            }
          }
        }
        frame.depth_raw(v, u) = code;
      }
    }
  });
  return frame;
}

PointCloud7 TruePoints(const Scene& scene, const Rig& rig, const RigRays& rays, int camera) {
  const RigCamera& cam = rig.cameras[camera];
  const Pose& ref_from_depth = cam.ref_from_depth;
  const Eigen::Vector3d origin = ref_from_depth.translation;
  const Eigen::Vector3d colour_origin = cam.ref_from_colour().translation;
  const Pose colour_from_ref = cam.ref_from_colour().Inverse();
  const int h = cam.depth.height(), w = cam.depth.width();
  std::vector<std::vector<Point7>> rows(h);
  cv::parallel_for_(cv::Range(0, h), [&](const cv::Range& r) {
    for (int v = r.start; v < r.end; ++v) {
      for (int u = 0; u < w; ++u) {
        const cv::Vec3f c = rays.DepthCentres(camera)(v, u);
        const Eigen::Vector3d ray(c[0], c[1], c[2]);
        Hit hit;
        if (ray.z() <= 0 || !scene.Intersect(origin, (ref_from_depth.rotation * ray).normalized(),
                                             1e-6, 1e6, &hit)) {
          continue;
        }
        const Eigen::Vector3d q = scene.Radiance(hit, colour_origin);
        // The light is known where the colour camera sees the point (in its image, unoccluded).
        Eigen::Vector2d px;
        const Eigen::Vector3d to_point = hit.point - colour_origin;
        synth::Hit seen;
        const bool visible =
            cam.colour.Project(colour_from_ref * hit.point, &px) && cam.colour.InImage(px) &&
            scene.Intersect(colour_origin, to_point.normalized(), 1e-6, 1e6, &seen) &&
            seen.t >= to_point.norm() - 1e-4;
        Point7 p;
        p.x = static_cast<float>(hit.point.x());
        p.y = static_cast<float>(hit.point.y());
        p.z = static_cast<float>(hit.point.z());
        p.light_r = static_cast<float>(q.x());
        p.light_g = static_cast<float>(q.y());
        p.light_b = static_cast<float>(q.z());
        p.exposure_k = 1;
        p.certainty = 1;
        p.light_certainty = visible ? 1.0f : 0.0f;
        p.camera_id = static_cast<uint16_t>(camera);
        rows[v].push_back(p);
      }
    }
  });
  PointCloud7 cloud;
  for (const auto& row : rows) cloud.points.insert(cloud.points.end(), row.begin(), row.end());
  return cloud;
}

Response TrueResponse(const SensorModel& sensor) {
  Response r;
  r.bits = sensor.colour_bits;
  const ColourCurve& curve = sensor.colour_curve;
  const bool gamma = curve.model == ColourCurve::Model::kGamma;
  r.method = gamma ? "synthetic ground truth: f(x) = x^(1/gamma)"
                   : std::string("synthetic ground truth: ") + ToString(curve.model) + " curve";
  const int levels = r.levels();
  r.inverse.assign(3, std::vector<float>(levels));
  r.certainty.assign(3, std::vector<float>(levels));
  for (int c = 0; c < 3; ++c) {
    std::vector<double> slope(levels, 0.0);
    double peak = 0;
    for (int p = 0; p < levels; ++p) {
      const double v = double(p) / (levels - 1);
      const double x = gamma ? std::pow(v, curve.gamma[c]) : curve.Invert(c, v);
      r.inverse[c][p] = static_cast<float>(x);
      if (p > 0 && p < levels - 1) slope[p] = curve.LogSlope(c, x);
      peak = std::max(peak, slope[p]);
    }
    for (int p = 0; p < levels; ++p) {
      // dp / d(ln q), scaled to peak 1 (for a gamma: p / (levels - 1)); 0 where clipped.
      r.certainty[c][p] =
          (p == 0 || p == levels - 1 || !(peak > 0))
              ? 0.0f
              : static_cast<float>(gamma ? double(p) / (levels - 1) : slope[p] / peak);
    }
  }
  // The sensor's noise in f^-1 units (fractions of the full well): Poisson electrons and read
  // noise; quantisation follows from the table.
  r.noise.shot = 1 / sensor.full_well_e;
  r.noise.read =
      (sensor.read_noise_e / sensor.full_well_e) * (sensor.read_noise_e / sensor.full_well_e);
  r.noise.source = "synthetic ground truth";
  r.normalisation = "full well: f^-1 = 1 at the top code in every channel";
  return r;
}

}  // namespace hdr3d::synth

// The voxel downsample (hdr3d-convert-cloud --voxel-m) is a fusion: the certainty-weighted mean
// must beat the naive baselines, the plain mean of the same voxels and not merging at all, on
// every scene and noise model where the points' certainties differ; and equal the plain mean
// where they do not. The error is that of each input point once replaced by its voxel's point
// (voxels weighted by their point counts): a grid also makes a few stray voxels out of noise
// that crosses a cell face, few points each, whose bias (~ sigma) no weighting removes.

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cmath>
#include <functional>
#include <random>

#include "hdr3d/cloud/cloud_ops.h"
#include "hdr3d/cloud/point_cloud7.h"

namespace hdr3d {
namespace {

struct Scene {
  const char* name;
  // Where the ray from `origin` along `dir` meets the surface (t > 0), or -1.
  std::function<double(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir)> hit;
  std::function<double(const Eigen::Vector3d& p)> distance;  // to the true surface, metres
};

std::vector<Scene> Scenes() {
  const Eigen::Vector3d n = Eigen::Vector3d(0.3, -0.2, -1).normalized();
  const double d = n.dot(Eigen::Vector3d(0, 0, 2));
  const Eigen::Vector3d c(0.1, 0, 2.2);
  const double r = 0.6;
  return {
      {"tilted plane",
       [=](const Eigen::Vector3d& o, const Eigen::Vector3d& v) {
         const double den = n.dot(v);
         return std::abs(den) < 1e-9 ? -1.0 : (d - n.dot(o)) / den;
       },
       [=](const Eigen::Vector3d& p) { return std::abs(n.dot(p) - d); }},
      {"sphere",
       [=](const Eigen::Vector3d& o, const Eigen::Vector3d& v) {
         const Eigen::Vector3d oc = o - c;
         const double b = oc.dot(v), q = oc.squaredNorm() - r * r, disc = b * b - q;
         return disc < 0 ? -1.0 : -b - std::sqrt(disc);
       },
       [=](const Eigen::Vector3d& p) { return std::abs((p - c).norm() - r); }},
      {"ripples",  // the height field z = 2 + 0.04 sin(9 x) cos(7 y)
       [](const Eigen::Vector3d& o, const Eigen::Vector3d& v) {
         auto f = [&](double t) {
           const Eigen::Vector3d p = o + t * v;
           return p.z() - (2 + 0.04 * std::sin(9 * p.x()) * std::cos(7 * p.y()));
         };
         double a = 0.5, b = 6;  // f(a) < 0 < f(b): bisection
         if (f(a) >= 0 || f(b) <= 0) return -1.0;
         for (int k = 0; k < 60; ++k) (f(0.5 * (a + b)) < 0 ? a : b) = 0.5 * (a + b);
         return 0.5 * (a + b);
       },
       [](const Eigen::Vector3d& p) {  // first order: |z - h| / |grad(z - h)|
         const double h = 2 + 0.04 * std::sin(9 * p.x()) * std::cos(7 * p.y());
         const double hx = 0.36 * std::cos(9 * p.x()) * std::cos(7 * p.y());
         const double hy = -0.28 * std::sin(9 * p.x()) * std::sin(7 * p.y());
         return std::abs(p.z() - h) / std::sqrt(1 + hx * hx + hy * hy);
       }},
  };
}

// A camera's noise: sigma along the ray at range r.
struct Noise {
  const char* name;
  std::function<double(int camera, double r)> sigma;
};

std::vector<Noise> Noises() {
  return {
      {"two cameras 0.5 mm and 4 mm", [](int cam, double) { return cam == 0 ? 0.0005 : 0.004; }},
      {"quadratic in range, near and far camera",
       [](int, double r) { return 0.0004 * r * r; }},  // cameras at different distances
      {"per point, log-uniform 0.3-4 mm", [](int, double) { return -1.0; }},
  };
}

// The RMS distance to the surface, each point counted `weight` times (null: once).
double Rms(const PointCloud7& cloud, const Scene& s, const PointCloud7* weights = nullptr) {
  double sum = 0, total = 0;
  for (size_t i = 0; i < cloud.size(); ++i) {
    const Point7& p = cloud.points[i];
    const double e = s.distance({p.x, p.y, p.z});
    const double w = weights ? weights->points[i].certainty : 1.0;
    sum += w * e * e;
    total += w;
  }
  return std::sqrt(sum / total);
}

TEST(VoxelDownsample, CertaintyWeightingBeatsThePlainMeanAndNotMerging) {
  const double kSide = 0.03;
  const Eigen::Vector3d origins[2] = {{0, 0, 0}, {0.4, -0.1, -1.2}};  // the second 1.2 m back
  for (const Scene& scene : Scenes()) {
    for (const Noise& noise : Noises()) {
      std::mt19937 rng(11);
      std::normal_distribution<double> gauss(0, 1);
      std::uniform_real_distribution<double> uniform(0, 1);
      PointCloud7 cloud;
      for (int cam = 0; cam < 2; ++cam) {
        for (int i = 0; i < 60000; ++i) {
          const Eigen::Vector3d target(uniform(rng) * 1.2 - 0.6, uniform(rng) * 0.9 - 0.45, 2);
          const Eigen::Vector3d v = (target - origins[cam]).normalized();
          const double t = scene.hit(origins[cam], v);
          if (t <= 0) continue;
          double sigma = noise.sigma(cam, t);
          if (sigma < 0) sigma = 0.0003 * std::pow(4.0 / 0.3, uniform(rng));
          const Eigen::Vector3d p = origins[cam] + (t + sigma * gauss(rng)) * v;
          Point7 q;
          q.x = float(p.x());
          q.y = float(p.y());
          q.z = float(p.z());
          q.certainty = float(1 / (sigma * sigma));
          q.camera_id = uint16_t(cam);
          cloud.points.push_back(q);
        }
      }
      PointCloud7 flat = cloud;
      for (Point7& p : flat.points) p.certainty = 1;
      const PointCloud7 weighted = VoxelDownsample(cloud, kSide);
      const PointCloud7 plain = VoxelDownsample(flat, kSide);
      ASSERT_EQ(weighted.size(), plain.size());
      // Each input point replaced by its voxel's point: the voxels weighted by their point
      // counts (the plain run's certainty sums), the same cells in the same order in both runs.
      const double e_weighted = Rms(weighted, scene, &plain), e_plain = Rms(plain, scene, &plain),
                   e_none = Rms(cloud, scene);
      EXPECT_LT(e_weighted, 0.85 * e_plain)
          << scene.name << ", " << noise.name << ": " << e_weighted << " vs plain " << e_plain;
      EXPECT_LT(e_weighted, 0.5 * e_none)
          << scene.name << ", " << noise.name << ": " << e_weighted << " vs not merged " << e_none;
      ::testing::Test::RecordProperty(std::string(scene.name) + " / " + noise.name,
                                      std::to_string(e_weighted * 1e3) + " mm vs plain " +
                                          std::to_string(e_plain * 1e3) + " mm, unmerged " +
                                          std::to_string(e_none * 1e3) + " mm");
    }
  }
}

TEST(VoxelDownsample, EqualCertaintiesGiveThePlainMean) {
  PointCloud7 cloud;
  for (int i = 0; i < 10; ++i) {
    Point7 p;
    p.x = 0.001f * i;
    p.y = 0.002f;
    p.z = 1.0f + 0.0005f * i;
    p.certainty = 4;
    cloud.points.push_back(p);
  }
  const PointCloud7 v = VoxelDownsample(cloud, 0.05);
  ASSERT_EQ(v.size(), 1u);
  EXPECT_NEAR(v.points[0].x, 0.0045, 1e-6);
  EXPECT_NEAR(v.points[0].z, 1.00225, 1e-6);
  EXPECT_FLOAT_EQ(v.points[0].certainty, 40.0f);  // summed
}

}  // namespace
}  // namespace hdr3d

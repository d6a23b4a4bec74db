// EstimateNormals against surfaces with known normals: a plane and a sphere seen from the
// origin, noise-free and noisy, turned to face the camera; unknown where too few neighbours.

#include "hdr3d/cloud/normals.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace hdr3d {
namespace {

constexpr double kPi = 3.14159265358979323846;

double AngleDeg(const Normal& n, const Eigen::Vector3d& truth) {
  const Eigen::Vector3d v(n.x, n.y, n.z);
  return std::acos(std::clamp(v.dot(truth.normalized()), -1.0, 1.0)) * 180 / kPi;
}

// Points on the front of a sphere (centre (0, 0, 3), radius 1) on a regular grid of rays from
// the origin, with Gaussian noise along the ray.
PointCloud7 Sphere(double noise_m, std::vector<Eigen::Vector3d>* outward) {
  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0, noise_m > 0 ? noise_m : 1);
  const Eigen::Vector3d c(0, 0, 3);
  PointCloud7 cloud;
  for (int v = -60; v <= 60; ++v) {
    for (int u = -60; u <= 60; ++u) {
      const Eigen::Vector3d d = Eigen::Vector3d(u / 200.0, v / 200.0, 1).normalized();
      const double b = d.dot(c), disc = b * b - (c.squaredNorm() - 1);
      if (disc < 0.01) continue;  // stay off the silhouette
      const double t = b - std::sqrt(disc) + (noise_m > 0 ? noise(rng) : 0);
      const Eigen::Vector3d p = t * d;
      Point7 pt;
      pt.x = static_cast<float>(p.x());
      pt.y = static_cast<float>(p.y());
      pt.z = static_cast<float>(p.z());
      cloud.points.push_back(pt);
      outward->push_back((b - std::sqrt(disc)) * d - c);
    }
  }
  return cloud;
}

TEST(Normals, PlaneFacesTheCamera) {
  PointCloud7 cloud;
  for (int v = 0; v < 40; ++v) {
    for (int u = 0; u < 40; ++u) {
      Point7 p;
      p.x = 0.01f * u - 0.2f;
      p.y = 0.01f * v - 0.2f;
      p.z = 2.0f + 0.5f * p.x;  // tilted: normal (-0.5, 0, 1), turned to the origin: (0.5, 0, -1)
      cloud.points.push_back(p);
    }
  }
  const std::vector<Normal> normals = EstimateNormals(cloud);
  ASSERT_EQ(normals.size(), cloud.size());
  double worst = 0;
  for (const Normal& n : normals) worst = std::max(worst, AngleDeg(n, {0.5, 0, -1}));
  EXPECT_LT(worst, 0.05);  // float positions
  // A second camera behind the plane (camera 1 at z = 4) gets the other side.
  for (Point7& p : cloud.points) p.camera_id = 1;
  NormalOptions options;
  options.viewpoints = {Eigen::Vector3d::Zero(), Eigen::Vector3d(0, 0, 4)};
  worst = 0;
  for (const Normal& n : EstimateNormals(cloud, options)) {
    worst = std::max(worst, AngleDeg(n, {-0.5, 0, 1}));
  }
  EXPECT_LT(worst, 0.05);
}

TEST(Normals, SphereNoiseFreeAndNoisy) {
  for (double noise : {0.0, 0.002}) {
    std::vector<Eigen::Vector3d> outward;
    const PointCloud7 cloud = Sphere(noise, &outward);
    ASSERT_GT(cloud.size(), 5000u);
    NormalOptions options;
    options.neighbours = noise > 0 ? 30 : 8;
    const std::vector<Normal> normals = EstimateNormals(cloud, options);
    std::vector<double> errors;
    for (size_t i = 0; i < cloud.size(); ++i) errors.push_back(AngleDeg(normals[i], outward[i]));
    std::sort(errors.begin(), errors.end());
    const double median = errors[errors.size() / 2];
    std::cout << "sphere, noise " << noise * 1000 << " mm: median error " << median << " deg, 95% "
              << errors[errors.size() * 95 / 100] << " deg\n";
    // Noise-free: the fit's only error is the sphere's curvature over the neighbourhood.
    EXPECT_LT(median, noise > 0 ? 2.0 : 0.5);
    EXPECT_LT(errors[errors.size() * 95 / 100], noise > 0 ? 5.0 : 1.0);
  }
}

TEST(Normals, UnknownWithTooFewNeighboursOrCollinear) {
  PointCloud7 cloud;
  for (int i = 0; i < 10; ++i) {
    Point7 p;
    p.x = 0.1f * i;
    p.z = 1;
    cloud.points.push_back(p);  // a line: no plane
  }
  Point7 far;
  far.x = 100;
  far.z = 1;
  cloud.points.push_back(far);
  NormalOptions options;
  options.max_radius_m = 1;
  const std::vector<Normal> normals = EstimateNormals(cloud, options);
  for (const Normal& n : normals) EXPECT_TRUE(n.x == 0 && n.y == 0 && n.z == 0);
  options.neighbours = 2;
  EXPECT_ANY_THROW(EstimateNormals(cloud, options));
}

}  // namespace
}  // namespace hdr3d

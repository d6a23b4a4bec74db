// A program outside the hdr3d tree, built against an installed hdr3d (tests/install/
// install_test.sh): through find_package(hdr3d) and through pkg-config. It back-projects a
// synthetic plane with the public API, checks the points against the geometry, and writes and
// reads a PLY. Exit 0 when every check holds.
#include <cmath>
#include <cstdio>
#include <string>

#include "hdr3d/cloud/backproject.h"
#include "hdr3d/core/error.h"
#include "hdr3d/core/version.h"
#include "hdr3d/io/ply_io.h"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: consumer OUT.ply\n");
    return 2;
  }
  hdr3d::Intrinsics k;
  k.fx = k.fy = 60;
  k.cx = 31.5;
  k.cy = 23.5;
  k.width = 64;
  k.height = 48;
  const hdr3d::CameraModel camera(k, hdr3d::Distortion{});
  hdr3d::DepthMap depth;
  depth.depth_m = cv::Mat1f(48, 64, 2.0f);  // a fronto-parallel plane 2 m away
  depth.certainty = cv::Mat1f(48, 64, 1.0f);
  depth.count = cv::Mat1b(48, 64, uchar{1});
  const hdr3d::PointCloud7 cloud =
      hdr3d::BackProject(depth, hdr3d::PixelRays(camera), hdr3d::Pose::Identity(), 0);
  if (cloud.size() != 64 * 48) {
    std::fprintf(stderr, "consumer: %zu points, expected %d\n", cloud.size(), 64 * 48);
    return 1;
  }
  // Pixel (0, 0): X = (0 - cx) / fx * Z.
  const auto& p = cloud.points.front();
  if (std::abs(p.z - 2.0f) > 1e-6f || std::abs(p.x - (-31.5f / 60.0f * 2.0f)) > 1e-5f) {
    std::fprintf(stderr, "consumer: first point (%g, %g, %g) is off the plane\n", p.x, p.y, p.z);
    return 1;
  }
  try {
    hdr3d::WritePly(argv[1], cloud);
    if (hdr3d::ReadPly(argv[1]).size() != cloud.size()) {
      std::fprintf(stderr, "consumer: PLY read back with another point count\n");
      return 1;
    }
  } catch (const hdr3d::Error& e) {
    std::fprintf(stderr, "consumer: %s\n", e.what());
    return 1;
  }
  std::printf("hdr3d %s: %zu points\n", hdr3d::kVersion, cloud.size());
  return 0;
}

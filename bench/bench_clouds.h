#pragma once
// The two real-size clouds of the cloud benchmarks (cloud_bench.cc), shared with the PCL
// reference (pcl_reference_bench.cc): both cameras of the shipped rig look at the bulb room at
// k = 1, ~235k and ~218k points, coloured by their own colour cameras.

#include <vector>

#include "hdr3d/camera/rig.h"
#include "hdr3d/cloud/backproject.h"
#include "hdr3d/cloud/point_cloud7.h"
#include "hdr3d/depth/depth_map.h"
#include "hdr3d/photometric/radiance_image.h"

namespace hdr3d::bench {

struct Clouds {
  Rig rig;
  std::vector<PixelRays> rays;
  DepthMap depth[2];
  RadianceImage radiance[2];
  PointCloud7 cloud[2];
};

// Built on first use (a few seconds), then shared by every benchmark.
const Clouds& SharedClouds();

}  // namespace hdr3d::bench

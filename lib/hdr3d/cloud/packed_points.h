#pragma once
// Internal to lib/ and its benchmarks (includes nanoflann): a cloud's positions packed x y z, as
// nanoflann's dataset adaptor, and the k-d tree over them (ICP, cloud scoring, and the
// benchmarks' references; merge-cloud has its own tree, morton_kdtree.h).

#include <cstdint>
#include <nanoflann.hpp>
#include <vector>

#include "hdr3d/cloud/point_cloud7.h"

namespace hdr3d {

struct PackedPoints {
  std::vector<float> xyz;

  PackedPoints() = default;
  explicit PackedPoints(const PointCloud7& cloud) { Assign(cloud); }
  // Reuses the memory (a live loop should not fault in fresh pages each frame).
  void Assign(const PointCloud7& cloud) {
    xyz.resize(3 * cloud.size());
    for (size_t i = 0; i < cloud.size(); ++i) {
      xyz[3 * i] = cloud.points[i].x;
      xyz[3 * i + 1] = cloud.points[i].y;
      xyz[3 * i + 2] = cloud.points[i].z;
    }
  }
  size_t size() const { return xyz.size() / 3; }
  const float* at(size_t i) const { return &xyz[3 * i]; }

  // nanoflann's dataset adaptor interface.
  size_t kdtree_get_point_count() const { return size(); }
  float kdtree_get_pt(uint32_t i, size_t dim) const { return xyz[3 * size_t{i} + dim]; }
  template <class BoundingBox>
  bool kdtree_get_bbox(BoundingBox&) const {
    return false;
  }
};

using PackedKdTree =
    nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, PackedPoints, float>,
                                        PackedPoints, 3, uint32_t>;

}  // namespace hdr3d

// The merge's k-d tree (cloud/morton_kdtree.h) against a brute-force search over every point:
// the same indices in the same order and the same squared distances, bit for bit.

#include "hdr3d/cloud/morton_kdtree.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <utility>
#include <vector>

namespace hdr3d {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

// The k points nearest to q with d2 < radius2, by (d2, index): every point, sorted. d2 is
// computed with the tree's operations (the difference of each coordinate, then the sum of the
// squares, x first; no contraction into FMA: baseline x86-64).
std::vector<std::pair<float, uint32_t>> BruteForce(const PointCloud7& cloud, float x, float y,
                                                   float z, float radius2, int k) {
  std::vector<std::pair<float, uint32_t>> found;
  if (!(std::isfinite(x) && std::isfinite(y) && std::isfinite(z))) return found;
  for (size_t i = 0; i < cloud.size(); ++i) {
    const Point7& p = cloud.points[i];
    const float dx = p.x - x, dy = p.y - y, dz = p.z - z;
    const float dx2 = dx * dx, dy2 = dy * dy, dz2 = dz * dz;
    const float d2 = dx2 + dy2 + dz2;
    if (d2 < radius2) found.push_back({d2, uint32_t(i)});
  }
  std::sort(found.begin(), found.end());
  if (found.size() > size_t(k)) found.resize(k);
  return found;
}

Point7 At(float x, float y, float z) {
  Point7 p;
  p.x = x, p.y = y, p.z = z;
  return p;
}

// What a merge searches: a depth camera's surface (a slanted wall, 1.5-5 mm apart, with a step),
// plus duplicated points (exact ties), points on a small lattice (ties of equal distance but
// different positions), a dense clump of identical points bigger than a leaf, far outliers
// (cells the Morton code cannot split: the median splits), and non-finite points.
PointCloud7 TestCloud(std::mt19937* rng) {
  PointCloud7 cloud;
  std::uniform_real_distribution<float> jitter(-0.0005f, 0.0005f);
  for (int v = 0; v < 90; ++v) {
    for (int u = 0; u < 120; ++u) {
      const float z = 1.5f + 0.004f * u + (u > 70 ? 0.05f : 0.f);
      cloud.points.push_back(At((u - 60) * 0.0025f * z, (v - 45) * 0.0025f * z, z + jitter(*rng)));
    }
  }
  for (int i = 0; i < 300; ++i) cloud.points.push_back(cloud.points[(i * 7919) % 10800]);
  for (int i = 0; i < 5; ++i)
    for (int j = 0; j < 5; ++j)
      for (int l = 0; l < 5; ++l)
        cloud.points.push_back(At(0.01f * i, 0.01f * j, 1.0f + 0.01f * l));
  for (int i = 0; i < 100; ++i) cloud.points.push_back(At(0.1f, -0.1f, 2.0f));
  cloud.points.push_back(At(1e6f, 0, 0));
  cloud.points.push_back(At(0, -3e7f, 0));
  cloud.points.push_back(At(kNaN, 0, 1));
  cloud.points.push_back(At(0, kInf, 1));
  std::shuffle(cloud.points.begin() + 10800, cloud.points.end(), *rng);
  return cloud;
}

TEST(MortonKdTree, NearestEqualsABruteForceSearch) {
  std::mt19937 rng(5);
  const PointCloud7 cloud = TestCloud(&rng);
  MortonKdTree tree;
  tree.Build(cloud);
  EXPECT_EQ(tree.size(), cloud.size() - 2);  // the two non-finite points are left out
  // Queries: the cloud's own points (d2 = 0 and duplicates), points near them, lattice centres
  // (equal distances), the clump, far outside the cloud, and non-finite.
  std::vector<Point7> queries;
  std::uniform_real_distribution<float> near(-0.01f, 0.01f);
  for (size_t i = 0; i < cloud.size(); i += 37) {
    const Point7& p = cloud.points[i];
    queries.push_back(p);
    queries.push_back(At(p.x + near(rng), p.y + near(rng), p.z + near(rng)));
  }
  queries.push_back(At(0.005f, 0.005f, 1.005f));
  queries.push_back(At(0.02f, 0.02f, 1.02f));
  queries.push_back(At(0.1f, -0.1f, 2.0f));
  queries.push_back(At(0.1f, -0.1f, 2.001f));
  queries.push_back(At(-50, 20, 300));
  queries.push_back(At(1e6f, 1, 0));
  queries.push_back(At(kNaN, 0, 1));
  queries.push_back(At(0, 0, -kInf));
  const float radii2[] = {0, 1e-6f, 4e-4f, 0.01f, 1.f, 1e16f, kInf, kNaN, -1};
  size_t checked = 0, found_total = 0, full = 0;
  for (int k : {1, 4, 8, 64, 65}) {  // (65: at most 64 results, at a stride of 65)
    std::vector<uint32_t> index(MortonKdTree::kPacket * k);
    std::vector<float> d2(MortonKdTree::kPacket * k);
    std::vector<uint32_t> slot(MortonKdTree::kPacket * k);
    int count[MortonKdTree::kPacket];
    for (size_t q0 = 0; q0 < queries.size(); q0 += 5) {
      // Packets of 1 to 8 consecutive queries (neighbours, as the merge makes them), each with
      // its own radius.
      const int m =
          std::min<int>(1 + int(q0 / 5) % MortonKdTree::kPacket, int(queries.size() - q0));
      float x[MortonKdTree::kPacket], y[MortonKdTree::kPacket], z[MortonKdTree::kPacket],
          r2[MortonKdTree::kPacket];
      for (int q = 0; q < m; ++q) {
        const Point7& p = queries[q0 + q];
        x[q] = p.x, y[q] = p.y, z[q] = p.z;
        r2[q] = radii2[(q0 + 3 * q + k) % std::size(radii2)];
      }
      tree.NearestPacket(x, y, z, r2, m, k, index.data(), d2.data(), count, slot.data());
      for (int q = 0; q < m; ++q) {
        const auto expected = BruteForce(cloud, x[q], y[q], z[q], r2[q], std::min(k, 64));
        ASSERT_EQ(size_t(count[q]), expected.size())
            << "query " << q0 + q << " (" << x[q] << ", " << y[q] << ", " << z[q] << "), radius2 "
            << r2[q] << ", k " << k << ", packet of " << m;
        for (int c = 0; c < count[q]; ++c) {
          ASSERT_EQ(index[q * k + c], expected[c].second) << "query " << q0 + q << " #" << c;
          ASSERT_EQ(d2[q * k + c], expected[c].first) << "query " << q0 + q << " #" << c;
          ASSERT_EQ(tree.slot_index()[slot[q * k + c]], expected[c].second);  // (the merge's)
        }
        // The single query gives the same.
        std::vector<uint32_t> one_index(k);
        std::vector<float> one_d2(k);
        ASSERT_EQ(tree.Nearest(x[q], y[q], z[q], r2[q], k, one_index.data(), one_d2.data()),
                  count[q]);
        for (int c = 0; c < count[q]; ++c) ASSERT_EQ(one_index[c], index[q * k + c]);
        ++checked;
        found_total += expected.size();
        full += expected.size() == size_t(std::min(k, 64));
      }
    }
  }
  std::printf("%zu queries, %zu points found, %zu with all k\n", checked, found_total, full);
  EXPECT_GT(full, checked / 3);  // the k limit is exercised, not only the radius
}

// Rebuilding reuses the tree: a second, different cloud, then an empty one.
TEST(MortonKdTree, RebuildsAndHandlesEmptyAndDegenerateClouds) {
  std::mt19937 rng(9);
  MortonKdTree tree;
  PointCloud7 first = TestCloud(&rng), second;
  tree.Build(first);
  for (int i = 0; i < 1000; ++i) second.points.push_back(At(0.3f, 0.3f, 0.3f));  // one spot
  tree.Build(second);
  uint32_t index[64];
  float d2[64];
  ASSERT_EQ(tree.Nearest(0.3f, 0.3f, 0.31f, 1, 64, index, d2), 64);
  for (int c = 0; c < 64; ++c) {
    EXPECT_EQ(index[c], uint32_t(c));  // all equally near: the lowest indices, in order
    EXPECT_EQ(d2[c], d2[0]);
  }
  tree.Build(PointCloud7{});
  EXPECT_EQ(tree.size(), 0u);
  EXPECT_EQ(tree.Nearest(0, 0, 0, kInf, 4, index, d2), 0);
  PointCloud7 only_nan;
  only_nan.points.push_back(At(kNaN, kNaN, kNaN));
  tree.Build(only_nan);
  EXPECT_EQ(tree.Nearest(0, 0, 0, kInf, 4, index, d2), 0);
}

// Order: a permutation, sorted by cell (consecutive queries close in space).
TEST(MortonKdTree, OrderIsAPermutationThatKeepsPacketsCompact) {
  std::mt19937 rng(3);
  const PointCloud7 cloud = TestCloud(&rng);
  MortonKdTree tree;
  tree.Build(cloud);
  PointCloud7 queries;
  for (size_t i = 0; i < 10800; ++i) queries.points.push_back(cloud.points[(i * 4271) % 10800]);
  queries.points.push_back(At(kNaN, 0, 0));
  std::vector<uint32_t> order;
  tree.Order(queries, &order);
  ASSERT_EQ(order.size(), queries.size());
  std::vector<uint32_t> sorted = order;
  std::sort(sorted.begin(), sorted.end());
  for (size_t i = 0; i < sorted.size(); ++i) ASSERT_EQ(sorted[i], i);
  // Mean extent of packets of 8: in the given (scrambled) order ~ the wall's size, in the
  // tree's order a few millimetres.
  auto mean_extent = [&](auto index_of) {
    double sum = 0;
    size_t packets = 0;
    for (size_t j0 = 1; j0 + 8 <= queries.size(); j0 += 8, ++packets) {
      float lo[3] = {kInf, kInf, kInf}, hi[3] = {-kInf, -kInf, -kInf};
      for (size_t j = j0; j < j0 + 8; ++j) {
        const Point7& p = queries.points[index_of(j)];
        const float c[3] = {p.x, p.y, p.z};
        for (int a = 0; a < 3; ++a) lo[a] = std::min(lo[a], c[a]), hi[a] = std::max(hi[a], c[a]);
      }
      sum += std::max({hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]});
    }
    return sum / double(packets);
  };
  const double scrambled = mean_extent([](size_t j) { return j; });
  const double ordered = mean_extent([&](size_t j) { return order[j]; });
  std::printf("mean packet extent: %.1f mm scrambled, %.1f mm in Morton order\n", 1e3 * scrambled,
              1e3 * ordered);
  EXPECT_LT(ordered, 0.04);
  EXPECT_LT(ordered * 10, scrambled);
}

}  // namespace
}  // namespace hdr3d

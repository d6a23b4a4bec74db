#pragma once
// Internal to lib/ and its tests and benchmarks: the k-d tree of merge-cloud's k-d association.
//
// A 3-D k-d tree built from the points' Morton order: the positions are quantised to 16 bits per
// axis over a cube around the cloud, sorted by their interleaved code (radix sort), and split at
// the code's bits, i.e. at the midpoint of x, then y, then z of each cell, as deep as a node holds
// more than kLeafSize points (cells that cannot be split further are split at the median of their
// longest axis). Every node keeps the tight box of its points; leaves hold their points
// contiguously, in structure-of-arrays form. A search takes a packet of up to kPacket queries
// (best neighbours in space: consecutive in Order) and walks the tree once for all of them, from
// the deepest node whose cell holds them all, then up through the other children on the way
// there; a node's box is tested against every query at once and each point inserted into every
// query's k best at once (vectorised, branch-free); it visits the nearer child first and skips a
// node whose box is beyond every query's current bound.
//
// Written by hand, though nanoflann (also used here, by ICP and the cloud scores) has a k-d tree:
// on the benchmark's clouds (bench/cloud_bench.cc: 235k points, the 4 nearest within 2 cm of
// each of 218k) nanoflann 1.4.2 takes 36 ms to build and 79 ms to search, this 6.2 and 37; and
// its results do not depend on the traversal order (equal distances: the lower index first).

#include <cstdint>
#include <vector>

#include "hdr3d/cloud/point_cloud7.h"

namespace hdr3d {

struct MortonKdNode {
  float lo[3], hi[3];  // tight box of the node's points
  // Leaf: its points are [begin, end) of the tree's arrays (end < kInner). Inner node
  // (end >= kInner): its children are the next node and node `second`; end - kInner is the bit
  // of the Morton code that splits them (0..47: those of the second child have it set), or
  // kMedian for a split at a median.
  uint32_t begin_or_second, end;
  static constexpr uint32_t kInner = 0x80000000u, kMedian = 0xff;
};

class MortonKdTree {
 public:
  static constexpr int kLeafSize = 32;
  static constexpr int kPacket = 8;

  // (Re)builds the tree over the positions of `cloud`, reusing the memory of an earlier build
  // (a 30 FPS loop should not fault in fresh pages each frame). Points with a non-finite
  // coordinate are left out: no finite search radius reaches them.
  void Build(const PointCloud7& cloud);

  // The at most `k` points nearest to (x, y, z) with squared distance d2 < radius2, ordered by
  // (d2, index) ascending: indices into the cloud given to Build in index[], their squared
  // distances in d2[]. Returns how many (0 for a non-finite query or radius2 <= 0). k >= 1.
  int Nearest(float x, float y, float z, float radius2, int k, uint32_t* index, float* d2) const;

  // The same for the m <= kPacket queries (x[q], y[q], z[q]) with radius2[q], in one walk: query
  // q's results are d2[q * k + c] for c < count[q], with index[q * k + c] unless `index` is null,
  // and slot[q * k + c], their places in the tree's order (see slot_index), when `slot` is given.
  // At most 64 results per query (a larger k keeps its stride).
  void NearestPacket(const float* x, const float* y, const float* z, const float* radius2, int m,
                     int k, uint32_t* index, float* d2, int* count, uint32_t* slot = nullptr) const;

  // The cloud index of the point in each slot, in the tree's order (a leaf's points are
  // consecutive slots): per-point data gathered in this order is read contiguously by a search.
  const std::vector<uint32_t>& slot_index() const { return index_; }

  // The indices of `queries` in the Morton order of this tree's cells (stable; a point with a
  // non-finite coordinate counts as in the first cell): packets of consecutive queries in this
  // order are compact.
  void Order(const PointCloud7& queries, std::vector<uint32_t>* order) const;

  size_t size() const { return index_.size(); }

 private:
  using Node = MortonKdNode;
  struct Entry {
    float x, y, z;
    uint32_t index;
  };

  uint64_t CodeOf(float x, float y, float z) const;
  void BoxOf(uint32_t begin, uint32_t end, float* lo, float* hi) const;
  uint32_t BuildNode(uint32_t begin, uint32_t end, int bit);
  uint32_t SplitAtMedian(uint32_t begin, uint32_t end);

  float origin_[3] = {0, 0, 0}, scale_ = 0;  // cell = (position - origin) * scale
  std::vector<uint64_t> code_, code_tmp_;    // sorted; the code of the points' cells
  std::vector<Entry> entry_, entry_tmp_;
  std::vector<float> x_, y_, z_;
  std::vector<uint32_t> index_;
  std::vector<Node> nodes_;
};

}  // namespace hdr3d

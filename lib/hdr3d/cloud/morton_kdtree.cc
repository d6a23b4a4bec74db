#include "hdr3d/cloud/morton_kdtree.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>

#include "hdr3d/core/target_clones.h"

#if defined(__SSE2__)
#include <immintrin.h>
#endif

namespace hdr3d {

namespace {

constexpr int kBitsPerAxis = 16;
constexpr int kCodeBits = 3 * kBitsPerAxis;

// The bits of a byte spread to every third bit, for each byte value.
struct SpreadTable {
  uint64_t bits[256];
  constexpr SpreadTable() : bits() {
    for (int v = 0; v < 256; ++v) {
      for (int b = 0; b < 8; ++b) bits[v] |= uint64_t((v >> b) & 1) << (3 * b);
    }
  }
};
constexpr SpreadTable kSpread;

// The bits of v (16 of them) spread to every third bit.
inline uint64_t Spread(uint32_t v) {
  return kSpread.bits[v & 0xff] | kSpread.bits[(v >> 8) & 0xff] << 24;
}

// LSD radix sort of (code, payload) pairs by code, kDigitBits at a time, the histograms of all
// digits counted in one pass; a digit that every code shares is skipped. Stable, so that equal
// codes keep their order.
constexpr int kDigitBits = 8, kDigits = (kCodeBits + kDigitBits - 1) / kDigitBits;
constexpr uint32_t kDigitMask = (1u << kDigitBits) - 1;

template <class T>
void RadixSort(std::vector<uint64_t>* code, std::vector<T>* payload,
               std::vector<uint64_t>* code_tmp, std::vector<T>* payload_tmp) {
  const size_t n = code->size();
  if (n == 0) return;
  code_tmp->resize(n);
  payload_tmp->resize(n);
  thread_local std::vector<uint32_t> counts;
  counts.assign(size_t(kDigits) << kDigitBits, 0);
  const uint64_t* c = code->data();
  for (size_t i = 0; i < n; ++i) {
    for (int d = 0; d < kDigits; ++d)
      ++counts[(size_t(d) << kDigitBits) + ((c[i] >> (d * kDigitBits)) & kDigitMask)];
  }
  for (int d = 0; d < kDigits; ++d) {
    uint32_t* count = counts.data() + (size_t(d) << kDigitBits);
    const int shift = d * kDigitBits;
    c = code->data();
    if (count[(c[0] >> shift) & kDigitMask] == n) continue;
    uint32_t sum = 0;
    for (uint32_t v = 0; v <= kDigitMask; ++v) {
      const uint32_t here = count[v];
      count[v] = sum;
      sum += here;
    }
    uint64_t* to_code = code_tmp->data();
    T* to_payload = payload_tmp->data();
    const T* from_payload = payload->data();
    for (size_t i = 0; i < n; ++i) {
      const uint32_t to = count[(c[i] >> shift) & kDigitMask]++;
      to_code[to] = c[i];
      to_payload[to] = from_payload[i];
    }
    code->swap(*code_tmp);
    payload->swap(*payload_tmp);
  }
}

}  // namespace

// The Morton code of the cell of a finite position (clamped to the grid: a query may lie outside).
inline uint64_t MortonKdTree::CodeOf(float x, float y, float z) const {
  auto cell = [this](float v, int axis) {
    const float c = (v - origin_[axis]) * scale_;  // (an overflow, or inf * 0, clamps too)
    return static_cast<uint32_t>(c > 0 ? std::min(c, float((1 << kBitsPerAxis) - 1)) : 0.f);
  };
  return Spread(cell(x, 0)) | Spread(cell(y, 1)) << 1 | Spread(cell(z, 2)) << 2;
}

void MortonKdTree::Order(const PointCloud7& queries, std::vector<uint32_t>* order) const {
  thread_local std::vector<uint64_t> code, code_tmp;
  thread_local std::vector<uint32_t> order_tmp;
  const size_t n = queries.size();
  code.resize(n);
  order->resize(n);
  for (size_t i = 0; i < n; ++i) {
    const Point7& p = queries.points[i];
    const bool finite = std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z);
    code[i] = finite ? CodeOf(p.x, p.y, p.z) : 0;
    (*order)[i] = static_cast<uint32_t>(i);
  }
  RadixSort(&code, order, &code_tmp, &order_tmp);
}

void MortonKdTree::Build(const PointCloud7& cloud) {
  entry_.clear();
  nodes_.clear();
  std::fill(origin_, origin_ + 3, 0.f);
  scale_ = 0;
  float lo[3] = {std::numeric_limits<float>::infinity(), std::numeric_limits<float>::infinity(),
                 std::numeric_limits<float>::infinity()};
  float hi[3] = {-lo[0], -lo[1], -lo[2]};
  entry_.resize(cloud.size());
  Entry* entry = entry_.data();
  size_t n = 0;
  for (size_t i = 0; i < cloud.size(); ++i) {
    const Point7& p = cloud.points[i];
    if (!(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z))) continue;
    entry[n++] = {p.x, p.y, p.z, static_cast<uint32_t>(i)};
    lo[0] = std::min(lo[0], p.x), hi[0] = std::max(hi[0], p.x);
    lo[1] = std::min(lo[1], p.y), hi[1] = std::max(hi[1], p.y);
    lo[2] = std::min(lo[2], p.z), hi[2] = std::max(hi[2], p.z);
  }
  entry_.resize(n);
  if (n >= Node::kInner) throw std::length_error("MortonKdTree: more than 2^31 points");
  x_.resize(n), y_.resize(n), z_.resize(n), index_.resize(n);
  if (n == 0) return;

  // Quantise over a cube (so that a bit splits a cell at its midpoint, in all three axes alike)
  // around the bulk of the points: the 0.1 and 99.9 percentiles of a sample of them, widened by
  // half their range, within the bounding box. A few far outliers would otherwise make the cells
  // so large that the codes no longer order the cloud; beyond the cube they fall in its edge
  // cells (still found: the code only shapes the tree, the nodes' boxes are exact). In double:
  // the extent of floats may overflow a float.
  const size_t stride = std::max<size_t>(1, n / 4096);
  thread_local std::vector<float> sample;
  double origin[3], extent = 0;
  for (int axis = 0; axis < 3; ++axis) {
    sample.clear();
    for (size_t i = 0; i < n; i += stride) {
      const Entry& e = entry_[i];
      sample.push_back(axis == 0 ? e.x : axis == 1 ? e.y : e.z);
    }
    const size_t tail = sample.size() / 1000;
    std::nth_element(sample.begin(), sample.begin() + tail, sample.end());
    const double low = sample[tail];
    std::nth_element(sample.begin(), sample.end() - 1 - tail, sample.end());
    const double high = sample[sample.size() - 1 - tail];
    const double widen = 0.5 * (high - low);
    origin[axis] = std::max<double>(lo[axis], low - widen);
    extent = std::max(extent, std::min<double>(hi[axis], high + widen) - origin[axis]);
  }
  scale_ = float(std::min<double>(extent > 0 ? ((1 << kBitsPerAxis) - 1) / extent : 0,
                                  std::numeric_limits<float>::max()));
  for (int axis = 0; axis < 3; ++axis) origin_[axis] = float(origin[axis]);
  code_.resize(n);
  for (size_t i = 0; i < n; ++i) code_[i] = CodeOf(entry_[i].x, entry_[i].y, entry_[i].z);

  RadixSort(&code_, &entry_, &code_tmp_, &entry_tmp_);

  nodes_.reserve(4 * n / kLeafSize + 16);
  BuildNode(0, static_cast<uint32_t>(n), kCodeBits - 1);
  for (size_t i = 0; i < n; ++i) {
    x_[i] = entry_[i].x, y_[i] = entry_[i].y, z_[i] = entry_[i].z;
    index_[i] = entry_[i].index;
  }
}

// The tight box of entries [begin, end) (not empty).
void MortonKdTree::BoxOf(uint32_t begin, uint32_t end, float* lo, float* hi) const {
  lo[0] = hi[0] = entry_[begin].x, lo[1] = hi[1] = entry_[begin].y, lo[2] = hi[2] = entry_[begin].z;
  for (uint32_t i = begin + 1; i < end; ++i) {
    const Entry& e = entry_[i];
    lo[0] = std::min(lo[0], e.x), hi[0] = std::max(hi[0], e.x);
    lo[1] = std::min(lo[1], e.y), hi[1] = std::max(hi[1], e.y);
    lo[2] = std::min(lo[2], e.z), hi[2] = std::max(hi[2], e.z);
  }
}

uint32_t MortonKdTree::BuildNode(uint32_t begin, uint32_t end, int bit) {
  // The codes of [begin, end) agree above `bit`; those with `bit` set come last. A bit that all
  // or none of them have does not split them: go on to the next.
  uint32_t mid = begin;
  while (end - begin > uint32_t(kLeafSize) && bit >= 0) {
    const uint64_t mask = uint64_t{1} << bit;
    mid =
        static_cast<uint32_t>(std::partition_point(code_.begin() + begin, code_.begin() + end,
                                                   [mask](uint64_t c) { return (c & mask) == 0; }) -
                              code_.begin());
    if (mid != begin && mid != end) break;
    --bit;
  }
  if (end - begin > uint32_t(kLeafSize) && bit < 0) return SplitAtMedian(begin, end);
  const uint32_t node = static_cast<uint32_t>(nodes_.size());
  nodes_.push_back({});
  if (end - begin <= uint32_t(kLeafSize)) {
    Node& leaf = nodes_[node];
    BoxOf(begin, end, leaf.lo, leaf.hi);
    leaf.begin_or_second = begin;
    leaf.end = end;
    return node;
  }
  BuildNode(begin, mid, bit - 1);  // node + 1
  const uint32_t second = BuildNode(mid, end, bit - 1);
  Node& inner = nodes_[node];
  const Node& a = nodes_[node + 1];
  const Node& b = nodes_[second];
  for (int axis = 0; axis < 3; ++axis) {
    inner.lo[axis] = std::min(a.lo[axis], b.lo[axis]);
    inner.hi[axis] = std::max(a.hi[axis], b.hi[axis]);
  }
  inner.begin_or_second = second;
  inner.end = Node::kInner + uint32_t(bit);
  return node;
}

// For a cell of more than kLeafSize points that the code can no longer split (points closer
// than 1/65535 of the cloud's extent, e.g. beside a far outlier): the median of its longest axis.
uint32_t MortonKdTree::SplitAtMedian(uint32_t begin, uint32_t end) {
  float lo[3], hi[3];
  BoxOf(begin, end, lo, hi);
  int axis = 0;
  for (int a = 1; a < 3; ++a) {
    if (hi[a] - lo[a] > hi[axis] - lo[axis]) axis = a;
  }
  const uint32_t mid = begin + (end - begin) / 2;
  auto key = [axis](const Entry& e) { return axis == 0 ? e.x : axis == 1 ? e.y : e.z; };
  std::nth_element(entry_.begin() + begin, entry_.begin() + mid, entry_.begin() + end,
                   [&](const Entry& a, const Entry& b) {
                     return key(a) < key(b) || (key(a) == key(b) && a.index < b.index);
                   });
  const uint32_t node = static_cast<uint32_t>(nodes_.size());
  nodes_.push_back({});
  BuildNode(begin, mid, -1);  // node + 1
  const uint32_t second = BuildNode(mid, end, -1);
  Node& inner = nodes_[node];
  std::copy(lo, lo + 3, inner.lo);
  std::copy(hi, hi + 3, inner.hi);
  inner.begin_or_second = second;
  inner.end = Node::kInner + Node::kMedian;
  return node;
}

namespace {

constexpr int kLanes = MortonKdTree::kPacket;

// The packet search over the tree's arrays (a free function, for target_clones), in GCC's
// vector extensions: one lane per query (two SSE registers in the baseline clone, one AVX
// register in the other), from the nodes start[0, starts) (the last first). bound_in[l] is query
// l's inclusive bound on d2 (-1: it takes nothing); sd, sid and sslot receive each lane's k best
// as k sorted registers of (d2, index, slot), unfilled ones (bound, kNone, 0). A lane's bound is
// its k-th d2 (a point at that d2 is taken only with a lower index).
typedef float Lanes __attribute__((vector_size(4 * kLanes)));
typedef int32_t LaneMask __attribute__((vector_size(4 * kLanes)));

constexpr int kMaxK = 64;
constexpr int32_t kNone = std::numeric_limits<int32_t>::max();  // no point (indices < 2^31)

// Reductions over the lanes by halving (three shuffles for eight lanes).
// (Vectors pass by reference: by value, their ABI would differ between the clones.)
inline float MinLane(const Lanes& v) {
  static_assert(kLanes == 8);
  Lanes m = v, t = __builtin_shufflevector(m, m, 4, 5, 6, 7, 0, 1, 2, 3);
  m = m < t ? m : t;
  t = __builtin_shufflevector(m, m, 2, 3, 0, 1, 6, 7, 4, 5);
  m = m < t ? m : t;
  t = __builtin_shufflevector(m, m, 1, 0, 3, 2, 5, 4, 7, 6);
  m = m < t ? m : t;
  return m[0];
}
// The lanes of a mask as bits: SSE's movemask of each half where there is SSE (the baseline of
// x86-64, so in both clones), else lane by lane.
inline unsigned Bits(const LaneMask& m) {
#if defined(__SSE2__)
  __m128 lo, hi;
  std::memcpy(&lo, &m, sizeof lo);
  std::memcpy(&hi, reinterpret_cast<const char*>(&m) + sizeof lo, sizeof hi);
  return unsigned(_mm_movemask_ps(lo)) | unsigned(_mm_movemask_ps(hi)) << 4;
#else
  unsigned bits = 0;
  for (int l = 0; l < kLanes; ++l) bits |= unsigned(m[l] & 1) << l;
  return bits;
#endif
}

HDR3D_CLONES void SearchPacket(const MortonKdNode* nodes, const float* px, const float* py,
                               const float* pz, const uint32_t* pindex, const float* x,
                               const float* y, const float* z, const float* bound_in, int k,
                               Lanes* sd, LaneMask* sid, LaneMask* sslot, const uint32_t* start,
                               int starts) {
  Lanes qx, qy, qz, bound;
  for (int l = 0; l < kLanes; ++l) qx[l] = x[l], qy[l] = y[l], qz[l] = z[l], bound[l] = bound_in[l];
  const Lanes zero = {};
  // Each lane's k best so far: unfilled ones hold (its bound, kNone), which every point within
  // the bound precedes.
  const LaneMask none = LaneMask{} + kNone;
  for (int c = 0; c < k; ++c) sd[c] = bound, sid[c] = none, sslot[c] = LaneMask{};
  // Whether any lane reaches the node's box, and the smallest distance of a lane that does.
  const Lanes inf = zero + std::numeric_limits<float>::infinity();
  auto reaches = [&](const MortonKdNode& node, float* nearest) {
    Lanes dx = node.lo[0] - qx, dy = node.lo[1] - qy, dz = node.lo[2] - qz;
    const Lanes ex = qx - node.hi[0], ey = qy - node.hi[1], ez = qz - node.hi[2];
    dx = dx > ex ? dx : ex, dy = dy > ey ? dy : ey, dz = dz > ez ? dz : ez;
    dx = dx > zero ? dx : zero, dy = dy > zero ? dy : zero, dz = dz > zero ? dz : zero;
    const Lanes d = dx * dx + dy * dy + dz * dz;
    const Lanes in = d <= bound ? d : inf;
    *nearest = MinLane(in);
    return *nearest < std::numeric_limits<float>::infinity();  // (bounds are finite)
  };
  // The start nodes (at most one per level), then one entry per level at most: the depth is at
  // most 48 bits + 32 median splits.
  uint32_t stack[256];
  int top = 0;
  for (int s = 0; s < starts; ++s) stack[top++] = start[s];
  while (top > 0) {
    uint32_t n = stack[--top];
    float near_a, near_b;
    if (!reaches(nodes[n], &near_a)) continue;
    bool leaf = true;
    while (nodes[n].end >= MortonKdNode::kInner) {
      const uint32_t a = n + 1, b = nodes[n].begin_or_second;
      const bool ra = reaches(nodes[a], &near_a);
      const bool rb = reaches(nodes[b], &near_b);
      if (ra && rb) {
        const bool a_first = near_a <= near_b;
        stack[top++] = a_first ? b : a;  // tested again when taken
        n = a_first ? a : b;
      } else if (ra || rb) {
        n = ra ? a : b;
      } else {
        leaf = false;
        break;
      }
    }
    if (!leaf) continue;
    for (uint32_t i = nodes[n].begin_or_second; i < nodes[n].end; ++i) {
      const Lanes dx = px[i] - qx, dy = py[i] - qy, dz = pz[i] - qz;
      const Lanes dd = dx * dx + dy * dy + dz * dz;
      if (Bits(dd <= bound) == 0) continue;
      // Insert (dd, index, slot) into every lane's sorted registers at once, branch-free (a
      // lane beyond its bound, or tied there with a higher index, passes through unchanged).
      Lanes xd = dd;
      LaneMask xid = LaneMask{} + int32_t(pindex[i]), xslot = LaneMask{} + int32_t(i);
      for (int c = 0; c < k; ++c) {
        const LaneMask before = (xd < sd[c]) | ((xd == sd[c]) & (xid < sid[c]));
        const Lanes d_c = sd[c];
        const LaneMask id_c = sid[c], slot_c = sslot[c];
        sd[c] = before ? xd : d_c, xd = before ? d_c : xd;
        sid[c] = before ? xid : id_c, xid = before ? id_c : xid;
        sslot[c] = before ? xslot : slot_c, xslot = before ? slot_c : xslot;
      }
      bound = sd[k - 1];
    }
  }
}

}  // namespace

void MortonKdTree::NearestPacket(const float* x, const float* y, const float* z,
                                 const float* radius2, int m, int k, uint32_t* index, float* d2,
                                 int* count, uint32_t* slot) const {
  m = std::clamp(m, 0, kPacket);
  for (int q = 0; q < m; ++q) count[q] = 0;
  if (nodes_.empty() || m == 0 || k < 1) return;
  // Lanes beyond m, and queries that can take nothing, copy a query and take nothing (bound -1).
  float qx[kLanes], qy[kLanes], qz[kLanes], bound[kLanes];
  const int kk = std::min(k, kMaxK);  // (k stays the stride of the results)
  for (int l = 0; l < kLanes; ++l) {
    const int q = l < m ? l : 0;
    const bool ok = l < m && radius2[q] > 0 && std::isfinite(x[q]) && std::isfinite(y[q]) &&
                    std::isfinite(z[q]);
    qx[l] = ok ? x[q] : 0.f;
    qy[l] = ok ? y[q] : 0.f;
    qz[l] = ok ? z[q] : 0.f;
    // d2 < radius2 as an inclusive bound: the float just below radius2 (an infinite radius2
    // counts as the largest float: bounds stay finite).
    bound[l] =
        ok ? std::nextafter(std::min(radius2[q], std::numeric_limits<float>::max()), 0.f) : -1.f;
  }
  // Lanes that take nothing sit on an active query, so that they do not widen the packet.
  for (int l = 0; l < kLanes; ++l) {
    if (bound[l] >= 0) {
      for (int o = 0; o < kLanes; ++o) {
        if (bound[o] < 0) qx[o] = qx[l], qy[o] = qy[l], qz[o] = qz[l];
      }
      break;
    }
  }
  // Where to start: from the root, follow the code bits that all the packet's queries share,
  // as deep as they go; the search then takes the node reached first, and after it the other
  // children passed on the way, the deepest first (each skipped when beyond every bound). Every
  // node is under one of them, and the nearest points are mostly under the first: their bounds
  // tighten at once, and the walk does not test both children of each node on the way down.
  uint64_t first = 0, differ = 0;
  bool any = false;
  for (int l = 0; l < kLanes; ++l) {
    if (bound[l] < 0) continue;
    const uint64_t c = CodeOf(qx[l], qy[l], qz[l]);
    differ |= any ? c ^ first : 0;
    if (!any) first = c, any = true;
  }
  if (!any) return;                                                          // (counts are 0)
  const int shared_above = differ == 0 ? -1 : 63 - __builtin_clzll(differ);  // bits > this agree
  uint32_t start[128];
  int starts = 0;
  uint32_t n = 0;
  for (;;) {
    const Node& node = nodes_[n];
    if (node.end < Node::kInner) break;
    const uint32_t bit = node.end - Node::kInner;
    if (bit == Node::kMedian || int(bit) <= shared_above) break;
    const bool second = (first >> bit) & 1;
    start[starts++] = second ? n + 1 : node.begin_or_second;
    n = second ? node.begin_or_second : n + 1;
  }
  start[starts++] = n;
  Lanes sd[kMaxK];
  LaneMask sid[kMaxK], sslot[kMaxK];
  SearchPacket(nodes_.data(), x_.data(), y_.data(), z_.data(), index_.data(), qx, qy, qz, bound, kk,
               sd, sid, sslot, start, starts);
  for (int q = 0; q < m; ++q) {
    int c = 0;
    for (; c < kk && sid[c][q] != kNone; ++c) {
      if (index != nullptr) index[size_t(q) * k + c] = uint32_t(sid[c][q]);
      d2[size_t(q) * k + c] = sd[c][q];
      if (slot != nullptr) slot[size_t(q) * k + c] = uint32_t(sslot[c][q]);
    }
    count[q] = c;
  }
}

int MortonKdTree::Nearest(float x, float y, float z, float radius2, int k, uint32_t* index,
                          float* d2) const {
  int count = 0;
  NearestPacket(&x, &y, &z, &radius2, 1, k, index, d2, &count);
  return count;
}

}  // namespace hdr3d

// Reference for the k-d merge benchmarks (cloud_bench.cc): PCL's KdTreeFLANN alone, tree build
// plus a 2 cm radius search of every point of cloud B in cloud A, as the merge-cloud issue
// quotes it ("PCL's KdTreeFLANN radius search alone takes 231 ms on this machine, nanoflann's
// 51 ms"). Beside BM_NanoflannRadiusSearchOnly in the same run, it tells how this machine
// compares with the one those figures came from. Own file: PCL's headers are heavy.

#include <benchmark/benchmark.h>
#include <pcl/kdtree/kdtree_flann.h>
#include <pcl/point_types.h>

#include "bench_clouds.h"

namespace {

using namespace hdr3d;

pcl::PointCloud<pcl::PointXYZ>::Ptr ToPcl(const PointCloud7& cloud) {
  pcl::PointCloud<pcl::PointXYZ>::Ptr out(new pcl::PointCloud<pcl::PointXYZ>);
  out->reserve(cloud.size());
  for (const Point7& p : cloud.points) out->push_back(pcl::PointXYZ(p.x, p.y, p.z));
  return out;
}

void BM_PclKdTreeFlannRadiusSearchOnly(benchmark::State& state) {
  const bench::Clouds& c = bench::SharedClouds();
  const pcl::PointCloud<pcl::PointXYZ>::Ptr a = ToPcl(c.cloud[0]), b = ToPcl(c.cloud[1]);
  size_t found = 0;
  std::vector<int> indices;
  std::vector<float> d2;
  for (auto _ : state) {
    pcl::KdTreeFLANN<pcl::PointXYZ> tree(false);  // unsorted results, as the nanoflann reference
    tree.setInputCloud(a);
    found = 0;
    for (const pcl::PointXYZ& q : b->points) found += tree.radiusSearch(q, 0.02, indices, d2);
    benchmark::DoNotOptimize(found);
  }
  state.counters["neighbours_per_point"] = double(found) / double(b->size());
}
BENCHMARK(BM_PclKdTreeFlannRadiusSearchOnly)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

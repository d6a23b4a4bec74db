// 7-D point clouds: back-projection with colour registration of a VGA frame, and the 3-D merge
// of two real-size clouds (k-d tree and projective association); the merge's own k-d tree
// (MortonKdTree) alone, beside bare nanoflann searches of the same clouds for reference (and
// PCL's in pcl_reference_bench.cc). One core, in-process.

#include <benchmark/benchmark.h>

#include <algorithm>
#include <opencv2/core/utility.hpp>
#include <random>

#include "bench_clouds.h"
#include "hdr3d/cloud/backproject.h"
#include "hdr3d/cloud/fuse_clouds.h"
#include "hdr3d/cloud/merge_cloud.h"
#include "hdr3d/cloud/morton_kdtree.h"
#include "hdr3d/cloud/packed_points.h"
#include "hdr3d/depth/depth_map.h"
#include "hdr3d/io/image_io.h"
#include "hdr3d/io/scene_io.h"
#include "hdr3d/io/yaml_io.h"
#include "hdr3d/photometric/merge_radiance.h"
#include "hdr3d/synth/simulate.h"

namespace {

using namespace hdr3d;

const std::string kExamples = HDR3D_SOURCE_DIR "/examples";

}  // namespace

namespace hdr3d::bench {

const Clouds& SharedClouds() {
  static const Clouds* shared = [] {
    auto* c = new Clouds();
    c->rig = ReadRigYaml(kExamples + "/rig-two-kinects.yaml");
    const synth::Scene scene = ReadSceneYaml(kExamples + "/scenes/bulb-room.yaml");
    const synth::RigRays synth_rays(c->rig);
    const Response response = synth::TrueResponse(scene.sensor);
    for (int i = 0; i < 2; ++i) {
      const RigCamera& cam = c->rig.cameras[i];
      const synth::CameraTruth truth = synth::RenderTruth(scene, c->rig, synth_rays, i, 1);
      const synth::Frame frame = synth::SimulateCapture(scene.sensor, truth, {}, i + 1);
      c->depth[i] = DecodeDepth(frame.depth_raw, scene.sensor.depth_model);
      c->radiance[i] = MergeRadiance({frame.colour}, {1.0}, response);
      c->rays.emplace_back(cam.depth);
      c->cloud[i] = BackProject(c->depth[i], c->rays[i], cam.ref_from_depth, i);
      RegisterColour(c->radiance[i], 1, cam.colour, cam.ref_from_colour().Inverse(), {},
                     &c->cloud[i]);
    }
    return c;
  }();
  return *shared;
}

}  // namespace hdr3d::bench

namespace {

using bench::Clouds;
const Clouds& Shared() { return bench::SharedClouds(); }

void BM_BackProjectVga(benchmark::State& state) {
  const Clouds& c = Shared();
  PointCloud7 cloud;  // reused, as a live loop would
  for (auto _ : state) {
    BackProject(c.depth[0], c.rays[0], c.rig.cameras[0].ref_from_depth, 0, {}, &cloud);
    benchmark::DoNotOptimize(cloud);
  }
  state.counters["points"] = double(c.cloud[0].size());
}
BENCHMARK(BM_BackProjectVga)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_BackProjectAndColourVga(benchmark::State& state) {
  const Clouds& c = Shared();
  const Pose colour_from_ref = c.rig.cameras[0].ref_from_colour().Inverse();
  PointCloud7 cloud;
  for (auto _ : state) {
    BackProject(c.depth[0], c.rays[0], c.rig.cameras[0].ref_from_depth, 0, {}, &cloud);
    RegisterColour(c.radiance[0], 1, c.rig.cameras[0].colour, colour_from_ref, {}, &cloud);
    benchmark::DoNotOptimize(cloud);
  }
  state.counters["points"] = double(c.cloud[0].size());
}
BENCHMARK(BM_BackProjectAndColourVga)->Unit(benchmark::kMillisecond)->UseRealTime();

// The same result in one pass (BackProjectColoured): what a live loop calls. Open3D's
// create_from_rgbd_image on a frame of as many points, for reference (no distortion, colour
// registration or occlusion test): bench/peers/open3d_create_from_rgbd.py.
void BM_BackProjectColouredVga(benchmark::State& state) {
  const Clouds& c = Shared();
  const std::vector<ColourSource> sources = {
      {&c.radiance[0], 1, &c.rig.cameras[0].colour, c.rig.cameras[0].ref_from_colour().Inverse()}};
  PointCloud7 cloud;
  for (auto _ : state) {
    BackProjectColoured(c.depth[0], c.rays[0], c.rig.cameras[0].ref_from_depth, 0, {}, sources, {},
                        &cloud);
    benchmark::DoNotOptimize(cloud);
  }
  state.counters["points"] = double(c.cloud[0].size());
}
BENCHMARK(BM_BackProjectColouredVga)->Unit(benchmark::kMillisecond)->UseRealTime();

// The one-off cost per sensor that the two above do not pay (undistortion of every pixel).
void BM_PixelRaysVga(benchmark::State& state) {
  const Clouds& c = Shared();
  for (auto _ : state) benchmark::DoNotOptimize(PixelRays(c.rig.cameras[0].depth));
}
BENCHMARK(BM_PixelRaysVga)->Unit(benchmark::kMillisecond)->UseRealTime();

// The default merge (fuse_clouds.h): the order-free fusion of the two clouds with the rig (sensor
// origins, mixed-pixel test), every point kept.
// Arg: OpenCV worker threads (the partner search and the fusion run in parallel).
void BM_FuseCloudsTwo(benchmark::State& state) {
  const Clouds& c = Shared();
  FuseCloudsOptions o;
  FuseCloudsStats stats;
  const int threads = cv::getNumThreads();
  cv::setNumThreads(static_cast<int>(state.range(0)));
  for (auto _ : state) {
    benchmark::DoNotOptimize(FuseClouds({&c.cloud[0], &c.cloud[1]}, o, &c.rig, {}, &stats));
  }
  cv::setNumThreads(threads);
  state.counters["points_in"] = double(stats.points_in);
  state.counters["matched"] = double(stats.matched);
}
BENCHMARK(BM_FuseCloudsTwo)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

// N-way: five clouds of about 250k points (the two cameras' clouds, and three more: camera 1's
// cloud again and camera 0's twice, as other frames of a static rig would give them).
void BM_FuseCloudsFive(benchmark::State& state) {
  const Clouds& c = Shared();
  FuseCloudsOptions o;
  FuseCloudsStats stats;
  const std::vector<const PointCloud7*> five = {&c.cloud[0], &c.cloud[1], &c.cloud[0], &c.cloud[1],
                                                &c.cloud[0]};
  const int threads = cv::getNumThreads();
  cv::setNumThreads(1);
  for (auto _ : state) benchmark::DoNotOptimize(FuseClouds(five, o, &c.rig, {}, &stats));
  cv::setNumThreads(threads);
  state.counters["points_in"] = double(stats.points_in);
}
BENCHMARK(BM_FuseCloudsFive)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(2);

void BM_MergeCloudsKdTree(benchmark::State& state) {
  const Clouds& c = Shared();
  MergeCloudOptions o;
  o.max_candidates = static_cast<int>(state.range(0));
  MergeCloudStats stats;
  PointCloud7 out;
  for (auto _ : state) {
    MergeClouds({&c.cloud[0], &c.cloud[1]}, o, &out, &stats);
    benchmark::DoNotOptimize(out);
  }
  state.counters["points_a"] = double(c.cloud[0].size());
  state.counters["points_b"] = double(c.cloud[1].size());
  state.counters["matched"] = double(stats.matched);
}
BENCHMARK(BM_MergeCloudsKdTree)
    ->Arg(8)
    ->Arg(4)
    ->Arg(1)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// The same clouds with their points in random order (clouds from other tools, e.g. subsampled or
// filtered ones, need not be in image order): the merge takes the queries in its tree's order,
// so it should not slow down much.
void BM_MergeCloudsKdTreeShuffled(benchmark::State& state) {
  const Clouds& c = Shared();
  PointCloud7 a = c.cloud[0], b = c.cloud[1];
  std::mt19937 rng(1);
  std::shuffle(a.points.begin(), a.points.end(), rng);
  std::shuffle(b.points.begin(), b.points.end(), rng);
  MergeCloudOptions o;
  MergeCloudStats stats;
  PointCloud7 out;
  for (auto _ : state) {
    MergeClouds({&a, &b}, o, &out, &stats);
    benchmark::DoNotOptimize(out);
  }
  state.counters["matched"] = double(stats.matched);
}
BENCHMARK(BM_MergeCloudsKdTreeShuffled)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_MergeCloudsProjective(benchmark::State& state) {
  const Clouds& c = Shared();
  MergeCloudOptions o;
  o.association = MergeCloudOptions::Association::kProjective;
  o.projective_window_px = static_cast<int>(state.range(0));
  MergeCloudStats stats;
  PointCloud7 out;
  for (auto _ : state) {
    MergeClouds({&c.cloud[0], &c.cloud[1]}, o, &out, &stats, &c.rig);
    benchmark::DoNotOptimize(out);
  }
  state.counters["matched"] = double(stats.matched);
}
BENCHMARK(BM_MergeCloudsProjective)->Arg(1)->Arg(0)->Unit(benchmark::kMillisecond)->UseRealTime();

// Copying the two inputs, which every merge that returns a new cloud pays.
void BM_MergeCloudsCopyOnly(benchmark::State& state) {
  const Clouds& c = Shared();
  for (auto _ : state) {
    std::vector<PointCloud7> v = {c.cloud[0], c.cloud[1]};
    benchmark::DoNotOptimize(v);
  }
}
BENCHMARK(BM_MergeCloudsCopyOnly)->Unit(benchmark::kMillisecond)->UseRealTime();

// Reference: nanoflann alone, tree build plus a 2 cm radius search of every point of B in A,
// through the library's own dataset adaptor and tree type (cloud/packed_points.h).

void BM_NanoflannRadiusSearchOnly(benchmark::State& state) {
  const Clouds& c = Shared();
  const PackedPoints a(c.cloud[0]);
  size_t found = 0;
  for (auto _ : state) {
    PackedKdTree tree(3, a, nanoflann::KDTreeSingleIndexAdaptorParams(10));
    tree.buildIndex();
    std::vector<std::pair<uint32_t, float>> matches;
    found = 0;
    for (const Point7& p : c.cloud[1].points) {
      const float q[3] = {p.x, p.y, p.z};
      found += tree.radiusSearch(q, 0.02f * 0.02f, matches, nanoflann::SearchParams(32, 0, false));
    }
    benchmark::DoNotOptimize(found);
  }
  state.counters["neighbours_per_point"] = double(found) / double(c.cloud[1].size());
}
BENCHMARK(BM_NanoflannRadiusSearchOnly)->Unit(benchmark::kMillisecond)->UseRealTime();

// nanoflann's build alone (leaf size 16, as the k-d merge used before it had its own tree), and
// its 4-nearest search of every point of B in A within 2 cm, the tree built beforehand.
void BM_NanoflannBuildOnly(benchmark::State& state) {
  const Clouds& c = Shared();
  const PackedPoints a(c.cloud[0]);
  for (auto _ : state) {
    PackedKdTree tree(3, a, nanoflann::KDTreeSingleIndexAdaptorParams(16));
    tree.buildIndex();
    benchmark::DoNotOptimize(tree.vAcc.data());
  }
}
BENCHMARK(BM_NanoflannBuildOnly)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_NanoflannKnn4SearchOnly(benchmark::State& state) {
  const Clouds& c = Shared();
  const PackedPoints a(c.cloud[0]);
  PackedKdTree tree(3, a, nanoflann::KDTreeSingleIndexAdaptorParams(16));
  tree.buildIndex();
  uint32_t idx[4];
  float d2[4];
  size_t found = 0;
  for (auto _ : state) {
    found = 0;
    for (const Point7& p : c.cloud[1].points) {
      const float q[3] = {p.x, p.y, p.z};
      nanoflann::KNNResultSet<float, uint32_t> result(4);
      result.init(idx, d2);
      d2[3] = 0.02f * 0.02f;
      tree.findNeighbors(result, q, nanoflann::SearchParams(32, 0, false));
      found += result.size();
    }
    benchmark::DoNotOptimize(found);
  }
  state.counters["neighbours_per_point"] = double(found) / double(c.cloud[1].size());
}
BENCHMARK(BM_NanoflannKnn4SearchOnly)->Unit(benchmark::kMillisecond)->UseRealTime();

// The same two for the merge's own tree (cloud/morton_kdtree.h): build, and the 4 nearest within
// 2 cm of every point of B.
void BM_MortonKdTreeBuildOnly(benchmark::State& state) {
  const Clouds& c = Shared();
  MortonKdTree tree;
  for (auto _ : state) {
    tree.Build(c.cloud[0]);
    benchmark::DoNotOptimize(tree);
  }
}
BENCHMARK(BM_MortonKdTreeBuildOnly)->Unit(benchmark::kMillisecond)->UseRealTime();

// Arg 0: B in its own (image) order, as nanoflann's search above; arg 1: in the tree's Morton
// order (MortonKdTree::Order, its cost included), as the merge searches.
void BM_MortonKdTreeKnn4SearchOnly(benchmark::State& state) {
  const Clouds& c = Shared();
  MortonKdTree tree;
  tree.Build(c.cloud[0]);
  constexpr int kPacket = MortonKdTree::kPacket;
  uint32_t idx[4 * kPacket];
  float d2[4 * kPacket], x[kPacket], y[kPacket], z[kPacket], r2[kPacket];
  int count[kPacket];
  std::fill_n(r2, kPacket, 0.02f * 0.02f);
  size_t found = 0;
  const std::vector<Point7>& b = c.cloud[1].points;
  std::vector<uint32_t> order(b.size());
  for (size_t j = 0; j < b.size(); ++j) order[j] = static_cast<uint32_t>(j);
  for (auto _ : state) {
    if (state.range(0) == 1) tree.Order(c.cloud[1], &order);
    found = 0;
    for (size_t j0 = 0; j0 < b.size(); j0 += kPacket) {
      const int m = static_cast<int>(std::min<size_t>(kPacket, b.size() - j0));
      for (int q = 0; q < m; ++q) {
        const Point7& p = b[order[j0 + q]];
        x[q] = p.x, y[q] = p.y, z[q] = p.z;
      }
      tree.NearestPacket(x, y, z, r2, m, 4, idx, d2, count);
      for (int q = 0; q < m; ++q) found += count[q];
    }
    benchmark::DoNotOptimize(found);
  }
  state.counters["neighbours_per_point"] = double(found) / double(c.cloud[1].size());
}
BENCHMARK(BM_MortonKdTreeKnn4SearchOnly)
    ->Arg(0)
    ->Arg(1)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace

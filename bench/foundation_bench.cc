// Foundation costs that every later stage pays: projection/unprojection, depth decoding, and
// reading/writing the interchange formats. One core, in-process, VGA frames.

#include <benchmark/benchmark.h>

#include <opencv2/core.hpp>
#include <random>

#include "hdr3d/camera/camera_model.h"
#include "hdr3d/depth/depth_map.h"
#include "hdr3d/io/exr_io.h"
#include "hdr3d/io/image_io.h"
#include "hdr3d/io/ply_io.h"

namespace {

using namespace hdr3d;

const CameraModel kModel({525.1, 524.7, 0, 319.6, 239.2, 640, 480},
                         {0.0331, -0.1237, 0.0011, -0.0007, 0.0912});

void BM_ProjectVga(benchmark::State& state) {
  std::vector<Eigen::Vector3d> points;
  for (int v = 0; v < 480; ++v) {
    for (int u = 0; u < 640; ++u) {
      points.emplace_back((u - 320) / 525.0 * 2.0, (v - 240) / 525.0 * 2.0, 2.0);
    }
  }
  for (auto _ : state) {
    double sum = 0;
    Eigen::Vector2d pixel;
    for (const auto& p : points) {
      kModel.Project(p, &pixel);
      sum += pixel.x();
    }
    benchmark::DoNotOptimize(sum);
  }
  state.SetItemsProcessed(state.iterations() * points.size());
}
BENCHMARK(BM_ProjectVga)->Unit(benchmark::kMillisecond);

void BM_UnprojectVga(benchmark::State& state) {
  for (auto _ : state) {
    double sum = 0;
    Eigen::Vector3d ray;
    for (int v = 0; v < 480; ++v) {
      for (int u = 0; u < 640; ++u) {
        kModel.Unproject({double(u), double(v)}, &ray);
        sum += ray.x();
      }
    }
    benchmark::DoNotOptimize(sum);
  }
  state.SetItemsProcessed(state.iterations() * 640 * 480);
}
BENCHMARK(BM_UnprojectVga)->Unit(benchmark::kMillisecond);

// A Kinect-like raw frame: a slanted floor and wall (integer disparity codes, +-1 code noise)
// with 5% holes (2047), so that compression sees realistic structure.
cv::Mat1w RandomDisparity() {
  cv::Mat1w raw(480, 640);
  cv::RNG rng(1);
  for (int y = 0; y < 480; ++y) {
    for (int x = 0; x < 640; ++x) {
      const int code = y > 300 ? 700 + (y - 300) : 650 + x / 8;
      raw(y, x) =
          rng.uniform(0.0, 1.0) < 0.05 ? 2047 : static_cast<uint16_t>(code + rng.uniform(-1, 2));
    }
  }
  return raw;
}

void BM_DecodeKinectDisparityVga(benchmark::State& state) {
  const cv::Mat1w raw = RandomDisparity();
  const DepthModel model = DepthModel::KinectDisparity();
  for (auto _ : state) benchmark::DoNotOptimize(DecodeDepth(raw, model));
}
BENCHMARK(BM_DecodeKinectDisparityVga)->Unit(benchmark::kMillisecond);

DepthMap VgaDepth() { return DecodeDepth(RandomDisparity(), DepthModel::KinectDisparity()); }

void BM_WriteDepthExrVga(benchmark::State& state) {
  const DepthMap depth = VgaDepth();
  for (auto _ : state) WriteDepthExr("/tmp/hdr3d-bench-depth.exr", depth);
}
BENCHMARK(BM_WriteDepthExrVga)->Unit(benchmark::kMillisecond);

void BM_ReadDepthExrVga(benchmark::State& state) {
  WriteDepthExr("/tmp/hdr3d-bench-depth.exr", VgaDepth());
  for (auto _ : state) benchmark::DoNotOptimize(ReadDepthExr("/tmp/hdr3d-bench-depth.exr"));
}
BENCHMARK(BM_ReadDepthExrVga)->Unit(benchmark::kMillisecond);

PointCloud7 Cloud(size_t n) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(0.f, 1.f);
  PointCloud7 c;
  c.points.resize(n);
  for (Point7& p : c.points) {
    p.x = u(rng);
    p.y = u(rng);
    p.z = 1 + u(rng);
    p.light_r = p.light_g = p.light_b = u(rng);
    p.certainty = p.light_certainty = 1;
  }
  return c;
}

void BM_FormatPlyBinary300k(benchmark::State& state) {
  const PointCloud7 cloud = Cloud(300000);
  for (auto _ : state) benchmark::DoNotOptimize(FormatPly(cloud));
  state.SetBytesProcessed(state.iterations() * 300000 * 40);  // 40-byte records
}
BENCHMARK(BM_FormatPlyBinary300k)->Unit(benchmark::kMillisecond);

void BM_ParsePlyBinary300k(benchmark::State& state) {
  const std::string bytes = FormatPly(Cloud(300000));
  for (auto _ : state) benchmark::DoNotOptimize(ParsePly(bytes, "bench"));
  state.SetBytesProcessed(state.iterations() * bytes.size());
}
BENCHMARK(BM_ParsePlyBinary300k)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();

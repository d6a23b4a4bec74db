// hdr3d-render's cost (one core, in-process): 600k points of the synthetic bulb room (the true
// points of both Kinects of examples/rig-two-kinects.yaml) rendered into camera 0's VGA colour
// view with its distortion; and, for reference, a bare z-buffer that projects 300k points with
// CameraModel::Project and writes each into a fixed 2x2 block (no footprint, no second pass, no
// light).

#include <benchmark/benchmark.h>

#include <limits>
#include <opencv2/core/utility.hpp>

#include "hdr3d/io/scene_io.h"
#include "hdr3d/io/yaml_io.h"
#include "hdr3d/render/render.h"
#include "hdr3d/synth/simulate.h"

namespace {

using namespace hdr3d;

struct RenderFixture {
  Rig rig;
  PointCloud7 cloud;  // 600k points: camera 0's, then camera 1's
  VirtualCamera view;

  RenderFixture() {
    const std::string ex = std::string(HDR3D_SOURCE_DIR) + "/examples";
    const synth::Scene scene = ReadSceneYaml(ex + "/scenes/bulb-room.yaml");
    rig = ReadRigYaml(ex + "/rig-two-kinects.yaml");
    const synth::RigRays rays(rig);
    for (int c = 0; c < 2; ++c) {
      const PointCloud7 part = synth::TruePoints(scene, rig, rays, c);
      cloud.points.insert(cloud.points.end(), part.points.begin(), part.points.end());
    }
    cloud.points.resize(std::min<size_t>(cloud.points.size(), 600000));
    view = VirtualCameraFromRig(rig, 0, RigSensor::kColour, Pose::Identity());
  }
};

const RenderFixture& Fixture() {
  static const RenderFixture fixture;
  return fixture;
}

void BM_Render600kVga(benchmark::State& state) {
  cv::setNumThreads(1);
  const RenderFixture& f = Fixture();
  CloudRenderer renderer{RenderOptions{}};
  RenderResult result;
  for (auto _ : state) {
    renderer.Render(f.cloud, f.view, &f.rig, &result);
    benchmark::DoNotOptimize(result.depth.depth_m.data);
  }
  state.counters["points"] = static_cast<double>(f.cloud.size());
  state.counters["covered"] = static_cast<double>(result.stats.covered_pixels) / (640 * 480);
  state.counters["px_per_point"] =
      static_cast<double>(result.stats.contributions) / result.stats.drawn;
  state.SetItemsProcessed(state.iterations() * f.cloud.size());
}
BENCHMARK(BM_Render600kVga)->Unit(benchmark::kMillisecond);

// The same through RenderCloud (allocates its buffers and images every call).
void BM_RenderCloud600kVgaFresh(benchmark::State& state) {
  cv::setNumThreads(1);
  const RenderFixture& f = Fixture();
  for (auto _ : state) {
    RenderResult result = RenderCloud(f.cloud, f.view, &f.rig, RenderOptions{});
    benchmark::DoNotOptimize(result.depth.depth_m.data);
  }
  state.SetItemsProcessed(state.iterations() * f.cloud.size());
}
BENCHMARK(BM_RenderCloud600kVgaFresh)->Unit(benchmark::kMillisecond);

void BM_BareZBuffer2x2_300kVga(benchmark::State& state) {
  const RenderFixture& f = Fixture();
  const size_t n = 300000;
  const Pose camera_from_ref = f.view.ref_from_camera.Inverse();
  const CameraModel& model = f.view.model;
  const int w = model.width(), h = model.height();
  std::vector<float> zbuffer(static_cast<size_t>(w) * h);
  for (auto _ : state) {
    std::fill(zbuffer.begin(), zbuffer.end(), std::numeric_limits<float>::infinity());
    for (size_t i = 0; i < n; ++i) {
      const Point7& p = f.cloud.points[i];
      const Eigen::Vector3d q = camera_from_ref * Eigen::Vector3d(p.x, p.y, p.z);
      Eigen::Vector2d px;
      if (!model.Project(q, &px)) continue;
      const int x0 = static_cast<int>(std::floor(px.x())),
                y0 = static_cast<int>(std::floor(px.y()));
      if (x0 < 0 || y0 < 0 || x0 + 1 >= w || y0 + 1 >= h) continue;
      const float z = static_cast<float>(q.z());
      float* a = &zbuffer[static_cast<size_t>(y0) * w + x0];
      a[0] = std::min(a[0], z);
      a[1] = std::min(a[1], z);
      a[w] = std::min(a[w], z);
      a[w + 1] = std::min(a[w + 1], z);
    }
    benchmark::DoNotOptimize(zbuffer.data());
  }
  state.SetItemsProcessed(state.iterations() * n);
}
BENCHMARK(BM_BareZBuffer2x2_300kVga)->Unit(benchmark::kMillisecond);

}  // namespace

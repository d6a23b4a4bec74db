// hdr3d-synth costs: a VGA two-camera capture of a scene (render the truth of both cameras, then
// simulate one exposure each), and the cloud score used to judge merged clouds.

#include <benchmark/benchmark.h>

#include <random>

#include "hdr3d/eval/score.h"
#include "hdr3d/io/scene_io.h"
#include "hdr3d/io/yaml_io.h"
#include "hdr3d/synth/simulate.h"

namespace {

using namespace hdr3d;

const std::string kExamples = HDR3D_SOURCE_DIR "/examples";

void BM_SynthTwoCameraVgaCapture(benchmark::State& state) {
  const synth::Scene scene = ReadSceneYaml(kExamples + "/scenes/bulb-room.yaml");
  const Rig rig = ReadRigYaml(kExamples + "/rig-two-kinects.yaml");
  const synth::RigRays rays(rig);  // once per rig, not per capture
  for (auto _ : state) {
    for (int c = 0; c < 2; ++c) {
      const synth::CameraTruth truth = synth::RenderTruth(scene, rig, rays, c, 1);
      benchmark::DoNotOptimize(synth::SimulateCapture(scene.sensor, truth, {}, c));
    }
  }
}
BENCHMARK(BM_SynthTwoCameraVgaCapture)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_SynthRigRays(benchmark::State& state) {
  const Rig rig = ReadRigYaml(kExamples + "/rig-two-kinects.yaml");
  for (auto _ : state) benchmark::DoNotOptimize(synth::RigRays(rig));
}
BENCHMARK(BM_SynthRigRays)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_SynthSimulateExposureOnly(benchmark::State& state) {
  const synth::Scene scene = ReadSceneYaml(kExamples + "/scenes/bulb-room.yaml");
  const Rig rig = ReadRigYaml(kExamples + "/rig-two-kinects.yaml");
  const synth::RigRays rays(rig);
  const synth::CameraTruth truth = synth::RenderTruth(scene, rig, rays, 0, 1);
  uint64_t seed = 0;
  for (auto _ : state)
    benchmark::DoNotOptimize(synth::SimulateCapture(scene.sensor, truth, {}, ++seed));
}
BENCHMARK(BM_SynthSimulateExposureOnly)->Unit(benchmark::kMillisecond)->UseRealTime();

PointCloud7 RandomCloud(size_t n, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0.f, 2.f);
  PointCloud7 c;
  c.points.resize(n);
  for (Point7& p : c.points) {
    p.x = u(rng);
    p.y = u(rng);
    p.z = u(rng);
    p.certainty = 1;
  }
  return c;
}

void BM_ScoreCloud300k(benchmark::State& state) {
  const PointCloud7 estimate = RandomCloud(300000, 3), truth = RandomCloud(300000, 4);
  for (auto _ : state) benchmark::DoNotOptimize(ScoreCloud(estimate, truth));
}
BENCHMARK(BM_ScoreCloud300k)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

#include "hdr3d/depth/depth_map.h"
#include "hdr3d/depth/merge_depth.h"
#include "hdr3d/io/image_io.h"

namespace {

// Merge of two VGA depth maps (eq. 8 with the surface guard) and the first-valid rule.
void BM_MergeDepthTwoVga(benchmark::State& state) {
  const synth::Scene scene = ReadSceneYaml(kExamples + "/scenes/bulb-room.yaml");
  const Rig rig = ReadRigYaml(kExamples + "/rig-two-kinects.yaml");
  const synth::RigRays rays(rig);
  const synth::CameraTruth truth = synth::RenderTruth(scene, rig, rays, 0, 1);
  std::vector<DepthMap> maps;
  for (double k : {1.0, 0.25}) {
    synth::Exposure e;
    e.colour_k = e.ir_k = k;
    maps.push_back(DecodeDepth(synth::SimulateCapture(scene.sensor, truth, e, 1).depth_raw,
                               scene.sensor.depth_model));
  }
  MergeDepthOptions o;
  o.rule = state.range(0) ? MergeDepthOptions::Rule::kFirstValid
                          : MergeDepthOptions::Rule::kCertaintyWeighted;
  for (auto _ : state) benchmark::DoNotOptimize(MergeDepth(maps, scene.sensor.depth_model, o));
}
BENCHMARK(BM_MergeDepthTwoVga)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

}  // namespace

// hdr3d-capture's writing rate: VGA colour + depth frame sets (bulb room, simulated by
// hdr3d-synth's code, so PNG sizes are realistic) through RecordingWriter into the capture
// layout, with 1 and 2 writer threads. The 30 fps goal needs >= 30 frame sets per second here,
// with headroom for the capture thread and the device.

#include <benchmark/benchmark.h>
#include <unistd.h>

#include <filesystem>

#include "hdr3d/capture/recording_writer.h"
#include "hdr3d/io/scene_io.h"
#include "hdr3d/io/yaml_io.h"
#include "hdr3d/synth/simulate.h"

namespace {

using namespace hdr3d;
using namespace hdr3d::capture;
namespace fs = std::filesystem;

const std::string kExamples = HDR3D_SOURCE_DIR "/examples";

std::vector<FrameSet> VgaSets() {
  synth::Scene scene = ReadSceneYaml(kExamples + "/scenes/bulb-room.yaml");
  scene.sensor.depth_model = DepthModel::MetricMillimetres();
  const Rig rig = ReadRigYaml(kExamples + "/rig-two-kinects.yaml");
  const synth::RigRays rays(rig);
  const synth::CameraTruth truth = synth::RenderTruth(scene, rig, rays, 0, 1);
  std::vector<FrameSet> sets;
  for (int i = 0; i < 4; ++i) {
    synth::Exposure e;
    e.colour_k = e.ir_k = i % 2 ? 0.25 : 1;
    const synth::Frame f = synth::SimulateCapture(scene.sensor, truth, e, i);
    FrameSet s;
    s.camera = "kinect0";
    s.colour_known = s.ir_known = true;
    s.colour_setting = s.ir_setting = {16 * e.colour_k, 100};
    s.colour_k = s.ir_k = e.colour_k;
    RawFrame c, d;
    c.stream = StreamKind::kColour;
    c.image = f.colour;
    d.stream = StreamKind::kDepth;
    d.image = f.depth_raw;
    s.colour = c;
    s.depth = d;
    sets.push_back(s);
  }
  return sets;
}

void BM_CaptureWriteVgaColourDepth(benchmark::State& state) {
  static const std::vector<FrameSet> sets = VgaSets();
  const fs::path dir =
      fs::temp_directory_path() / ("hdr3d-capture-bench-" + std::to_string(getpid()));
  const int per_run = 60;
  int run = 0;
  for (auto _ : state) {
    state.PauseTiming();
    fs::remove_all(dir);
    RecordingIndex index;
    RecordingCameraIndex cam;
    cam.name = "kinect0";
    cam.streams = {"colour", "depth"};
    index.cameras.push_back(cam);
    WriterOptions o;
    o.out = (dir / std::to_string(run++)).string();
    o.threads = static_cast<int>(state.range(0));
    o.block_when_full = true;  // measure throughput, not drops
    state.ResumeTiming();
    RecordingWriter w(o, index);
    for (int i = 0; i < per_run; ++i) {
      FrameSet s = sets[i % sets.size()];
      s.index = i;
      s.timestamp_s = i / 30.0;
      w.Submit(std::move(s));
    }
    w.Finish("frames", false);
  }
  fs::remove_all(dir);
  state.SetItemsProcessed(state.iterations() * per_run);
  state.counters["frame_sets_per_s"] =
      benchmark::Counter(state.iterations() * per_run, benchmark::Counter::kIsRate);
}
BENCHMARK(BM_CaptureWriteVgaColourDepth)
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace

// hdr3d-calibrate costs on a 2-camera rig with 20 views (80 images: colour and IR of each
// Kinect): board detection, and the calibration from the detections (Zhang per sensor, then the
// joint Ceres refinement with covariance; chained pairwise stereo for comparison). The views
// are rendered by hdr3d-synth once per process (supersampling 2, ~10 s before the first
// benchmark; the detector's cost hardly depends on it).

#include <benchmark/benchmark.h>

#include "hdr3d/calib/checkerboard.h"
#include "hdr3d/calib/rig_calibration.h"
#include "hdr3d/io/yaml_io.h"
#include "hdr3d/synth/boards.h"
#include "hdr3d/synth/simulate.h"

namespace {

using namespace hdr3d;

const std::string kExamples = HDR3D_SOURCE_DIR "/examples";

struct Views {
  calib::Checkerboard board{11, 8, 0.035};
  std::vector<cv::Mat> images;  // [view][camera][colour, IR], flattened
  calib::RigObservations observations;
};

const Views& RenderedViews() {
  static const Views* views = [] {
    auto* v = new Views;
    const Rig rig = ReadRigYaml(kExamples + "/rig-two-kinects.yaml");
    const synth::RigRays rays(rig);
    const synth::Board board{v->board.cols, v->board.rows, v->board.square_m};
    synth::Scene wall;
    wall.materials.emplace_back();
    wall.objects.emplace_back();
    wall.objects.back().centre = {0, 0, 3};
    const int n_views = 20;
    const std::vector<Pose> poses = synth::SampleBoardPoses(rig, board, n_views, 2);
    for (int i = 0; i < n_views; ++i) {
      const synth::Scene scene = synth::BoardScene(wall, board, poses[i], 0.35);
      for (int c = 0; c < 2; ++c) {
        const synth::CameraTruth truth = synth::RenderTruth(scene, rig, rays, c, 2);
        synth::Exposure e;
        e.projector_on = false;
        const synth::Frame frame =
            synth::SimulateCapture(scene.sensor, truth, e, synth::MixSeed(2, c, i));
        v->images.push_back(frame.colour);
        v->images.push_back(frame.ir);
      }
    }
    const std::vector<calib::Detection> found = calib::DetectCornersMany(v->images, v->board, {});
    v->observations.board = v->board;
    for (int c = 0; c < 2; ++c) {
      calib::RigCameraObservations cam;
      cam.name = rig.cameras[c].name;
      cam.colour = {640, 480, {}};
      cam.depth = {640, 480, {}};
      for (int i = 0; i < n_views; ++i) {
        cam.colour.views.push_back(found[(i * 2 + c) * 2].corners);
        cam.depth.views.push_back(found[(i * 2 + c) * 2 + 1].corners);
      }
      v->observations.cameras.push_back(cam);
    }
    return v;
  }();
  return *views;
}

// All 80 images, in parallel on OpenCV's thread pool.
void BM_CalibDetect80Images(benchmark::State& state) {
  const Views& v = RenderedViews();
  for (auto _ : state) {
    benchmark::DoNotOptimize(calib::DetectCornersMany(v.images, v.board, {}));
  }
}
BENCHMARK(BM_CalibDetect80Images)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_CalibJointSolve2Cameras20Views(benchmark::State& state) {
  const Views& v = RenderedViews();
  calib::SolveOptions options;
  options.covariance = state.range(0) != 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(calib::CalibrateRig(v.observations, calib::Method::kJoint, options));
  }
}
BENCHMARK(BM_CalibJointSolve2Cameras20Views)
    ->Arg(1)
    ->Arg(0)
    ->ArgName("covariance")
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// The start of both methods: cv::calibrateCamera on one sensor's 20 views.
void BM_CalibZhangOneSensor20Views(benchmark::State& state) {
  const Views& v = RenderedViews();
  const calib::SensorObservations& s = v.observations.cameras[0].colour;
  for (auto _ : state) {
    benchmark::DoNotOptimize(
        calib::CalibrateIntrinsicsOpenCV("colour", v.board, s.width, s.height, s.views, {}));
  }
}
BENCHMARK(BM_CalibZhangOneSensor20Views)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_CalibPairwise2Cameras20Views(benchmark::State& state) {
  const Views& v = RenderedViews();
  for (auto _ : state) {
    benchmark::DoNotOptimize(calib::CalibrateRig(v.observations, calib::Method::kPairwise, {}));
  }
}
BENCHMARK(BM_CalibPairwise2Cameras20Views)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

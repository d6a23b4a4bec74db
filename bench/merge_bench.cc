// HDR merging and display at VGA, one core, side by side with OpenCV's photo module on the same
// input: the radiance merge of two exposures (general method, comparametric table with and
// without building it, cv::MergeDebevec, cv::MergeRobertson, cv::MergeMertens), tonemapping
// (ours and OpenCV's operators), and the optional depth filters (hole filling, temporal).

#include <benchmark/benchmark.h>

#include <opencv2/core.hpp>
#include <opencv2/photo.hpp>

#include "hdr3d/depth/depth_filter.h"
#include "hdr3d/depth/depth_map.h"
#include "hdr3d/depth/merge_depth.h"
#include "hdr3d/io/image_io.h"
#include "hdr3d/io/scene_io.h"
#include "hdr3d/io/yaml_io.h"
#include "hdr3d/photometric/merge_radiance.h"
#include "hdr3d/photometric/tonemap.h"
#include "hdr3d/synth/simulate.h"

namespace {

using namespace hdr3d;

// The bulb room seen by camera 0 (640 x 480) at k = 1 and k = 0.25, colour and depth.
struct Input {
  Response response;
  std::vector<cv::Mat> colour;
  std::vector<double> exposures = {1.0, 0.25};
  std::vector<DepthMap> depth;
  DepthModel model;
  RadianceImage radiance;
};

const Input& Vga() {
  static const Input* input = [] {
    auto* in = new Input;
    const std::string ex = HDR3D_SOURCE_DIR "/examples";
    const synth::Scene scene = ReadSceneYaml(ex + "/scenes/bulb-room.yaml");
    const Rig rig = ReadRigYaml(ex + "/rig-two-kinects.yaml");
    const synth::CameraTruth truth = synth::RenderTruth(scene, rig, synth::RigRays(rig), 0, 1);
    in->response = synth::TrueResponse(scene.sensor);
    in->model = scene.sensor.depth_model;
    for (size_t i = 0; i < in->exposures.size(); ++i) {
      synth::Exposure e;
      e.colour_k = e.ir_k = in->exposures[i];
      const synth::Frame f = synth::SimulateCapture(scene.sensor, truth, e, 1 + i);
      in->colour.push_back(f.colour);
      in->depth.push_back(DecodeDepth(f.depth_raw, in->model));
    }
    in->radiance = MergeRadiance(in->colour, in->exposures, in->response);
    return in;
  }();
  return *input;
}

// OpenCV's merges take f^-1 as a 256 x 1 CV_32FC3 table (B G R) and exposure times in float.
cv::Mat OpenCvResponse(const Response& r) {
  cv::Mat table(256, 1, CV_32FC3);
  for (int p = 0; p < 256; ++p) {
    for (int c = 0; c < 3; ++c) {
      // Code 0 as code 1, as OpenCV does for its own linear response (it takes logarithms).
      table.at<cv::Vec3f>(p)[c] = r.inverse[r.ChannelForBgrIndex(c)][std::max(p, 1)];
    }
  }
  return table;
}

class OneOpenCvThread {
 public:
  OneOpenCvThread() : threads_(cv::getNumThreads()) { cv::setNumThreads(1); }
  ~OneOpenCvThread() { cv::setNumThreads(threads_); }

 private:
  int threads_;
};

void BM_MergeRadianceTwoVga(benchmark::State& state) {
  const Input& in = Vga();
  MergeRadianceOptions o;
  o.method = state.range(0) ? MergeRadianceOptions::Method::kComparametricTable
                            : MergeRadianceOptions::Method::kGeneral;
  for (auto _ : state)
    benchmark::DoNotOptimize(MergeRadiance(in.colour, in.exposures, in.response, o));
  state.SetLabel(state.range(0) ? "comparametric table, built per call" : "general");
}
BENCHMARK(BM_MergeRadianceTwoVga)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_MergeRadianceTablePrebuiltTwoVga(benchmark::State& state) {
  const Input& in = Vga();
  const ComparametricMergeTable table(in.exposures[0], in.exposures[1], in.response);
  for (auto _ : state) benchmark::DoNotOptimize(table.Merge(in.colour[0], in.colour[1]));
}
BENCHMARK(BM_MergeRadianceTablePrebuiltTwoVga)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_ComparametricTableBuild8Bit(benchmark::State& state) {
  const Input& in = Vga();
  for (auto _ : state) {
    benchmark::DoNotOptimize(
        ComparametricMergeTable(in.exposures[0], in.exposures[1], in.response));
  }
}
BENCHMARK(BM_ComparametricTableBuild8Bit)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_OpenCvMergeDebevecTwoVga(benchmark::State& state) {
  const Input& in = Vga();
  const OneOpenCvThread one;
  const cv::Mat response = OpenCvResponse(in.response);
  const std::vector<float> times(in.exposures.begin(), in.exposures.end());
  const cv::Ptr<cv::MergeDebevec> merge = cv::createMergeDebevec();
  for (auto _ : state) {
    cv::Mat hdr;
    merge->process(in.colour, hdr, times, response);
    benchmark::DoNotOptimize(hdr.data);
  }
}
BENCHMARK(BM_OpenCvMergeDebevecTwoVga)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_OpenCvMergeRobertsonTwoVga(benchmark::State& state) {
  const Input& in = Vga();
  const OneOpenCvThread one;
  const cv::Mat response = OpenCvResponse(in.response);
  const std::vector<float> times(in.exposures.begin(), in.exposures.end());
  const cv::Ptr<cv::MergeRobertson> merge = cv::createMergeRobertson();
  for (auto _ : state) {
    cv::Mat hdr;
    merge->process(in.colour, hdr, times, response);
    benchmark::DoNotOptimize(hdr.data);
  }
}
BENCHMARK(BM_OpenCvMergeRobertsonTwoVga)->Unit(benchmark::kMillisecond)->UseRealTime();

// Exposure fusion (no radiance, display values directly): a different output, for scale.
void BM_OpenCvMergeMertensTwoVga(benchmark::State& state) {
  const Input& in = Vga();
  const OneOpenCvThread one;
  const cv::Ptr<cv::MergeMertens> merge = cv::createMergeMertens();
  for (auto _ : state) {
    cv::Mat fused;
    merge->process(in.colour, fused);
    benchmark::DoNotOptimize(fused.data);
  }
}
BENCHMARK(BM_OpenCvMergeMertensTwoVga)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_TonemapVga(benchmark::State& state) {
  const Input& in = Vga();
  const OneOpenCvThread one;
  TonemapOptions o;
  o.op = static_cast<TonemapOptions::Operator>(state.range(0));
  for (auto _ : state) benchmark::DoNotOptimize(Tonemap(in.radiance, o));
  state.SetLabel(ToString(o.op));
}
BENCHMARK(BM_TonemapVga)->DenseRange(0, 5)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_FillHolesVga(benchmark::State& state) {
  const Input& in = Vga();
  const DepthMap merged = MergeDepth(in.depth, in.model, {});
  FillHolesOptions o;
  o.radius_px = static_cast<int>(state.range(0));
  for (auto _ : state) benchmark::DoNotOptimize(FillHoles(merged, in.model, o));
}
BENCHMARK(BM_FillHolesVga)->Arg(2)->Arg(4)->Arg(8)->Unit(benchmark::kMillisecond)->UseRealTime();

// One Add() with a full window of N merged maps.
void BM_TemporalFilterVga(benchmark::State& state) {
  const Input& in = Vga();
  const DepthMap merged = MergeDepth(in.depth, in.model, {});
  TemporalFilterOptions o;
  o.window_frames = static_cast<int>(state.range(0));
  TemporalDepthFilter filter(in.model, o);
  for (int i = 0; i < o.window_frames; ++i) filter.Add(merged);
  for (auto _ : state) benchmark::DoNotOptimize(filter.Add(merged));
}
BENCHMARK(BM_TemporalFilterVga)->Arg(4)->Arg(8)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

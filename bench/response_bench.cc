// Response estimation on Debevec's memorial set (16 x 512x768, from ../shared/data/dev), ours
// side by side with OpenCV's CalibrateRobertson and CalibrateDebevec on the same input.

#include <benchmark/benchmark.h>

#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/photo.hpp>

#include "hdr3d/photometric/response_estimation.h"

namespace {

using namespace hdr3d;

const WyckoffSet* Memorial() {
  static const WyckoffSet* set = [] {
    auto* s = new WyckoffSet;
    const std::string d = HDR3D_SOURCE_DIR "/../shared/data/dev/hdr_debevec_memorial/";
    for (int i = 0; i < 16; ++i) {
      char name[32];
      std::snprintf(name, sizeof(name), "memorial%04d.png", 61 + i);
      cv::Mat im = cv::imread(d + name);
      if (im.empty()) return s;
      s->images.push_back(im);
      s->exposures.push_back(32.0 / std::pow(2.0, i));
    }
    return s;
  }();
  return set;
}

void BM_OursRobertson(benchmark::State& state) {
  const WyckoffSet* set = Memorial();
  if (set->images.size() != 16) return state.SkipWithError("memorial set absent");
  RobertsonOptions o;
  o.sample_stride = static_cast<int>(state.range(0));
  for (auto _ : state) benchmark::DoNotOptimize(EstimateResponseRobertson(*set, o));
}
BENCHMARK(BM_OursRobertson)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_OpenCvRobertson(benchmark::State& state) {
  const WyckoffSet* set = Memorial();
  if (set->images.size() != 16) return state.SkipWithError("memorial set absent");
  std::vector<float> times(set->exposures.begin(), set->exposures.end());
  cv::setNumThreads(1);
  for (auto _ : state) {
    cv::Mat response;
    cv::createCalibrateRobertson()->process(set->images, response, times);
  }
  cv::setNumThreads(-1);
}
BENCHMARK(BM_OpenCvRobertson)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(1);

void BM_OpenCvDebevec(benchmark::State& state) {
  const WyckoffSet* set = Memorial();
  if (set->images.size() != 16) return state.SkipWithError("memorial set absent");
  std::vector<float> times(set->exposures.begin(), set->exposures.end());
  cv::setNumThreads(1);
  for (auto _ : state) {
    cv::Mat response;
    cv::createCalibrateDebevec()->process(set->images, response, times);
  }
  cv::setNumThreads(-1);
}
BENCHMARK(BM_OpenCvDebevec)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

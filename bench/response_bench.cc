// Response estimation on Debevec's memorial set (16 x 512x768, from ../shared/data/dev), ours
// (the default noise-wls, and Robertson) side by side with OpenCV's CalibrateRobertson and
// CalibrateDebevec on the same input, one thread each. Goal (issue 20): noise-wls <= 0.1x
// CalibrateRobertson and <= 1.5x CalibrateDebevec, measured interleaved in one process.

#include <benchmark/benchmark.h>

#include <filesystem>
#include <opencv2/core.hpp>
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

// hdr3d's default estimate (noise-wls) at default settings.
void BM_OursNoiseWls(benchmark::State& state) {
  const WyckoffSet* set = Memorial();
  if (set->images.size() != 16) return state.SkipWithError("memorial set absent");
  for (auto _ : state) benchmark::DoNotOptimize(EstimateResponseNoiseWls(*set, {}));
}
BENCHMARK(BM_OursNoiseWls)->Unit(benchmark::kMillisecond)->UseRealTime();

// The same with the set's pure-blue registration border masked (as hdr3d-estimate-response
// --mask-colour 0,0,255 does; OpenCV has no mask).
void BM_OursNoiseWlsMasked(benchmark::State& state) {
  static const WyckoffSet masked = [] {
    WyckoffSet s = *Memorial();
    if (s.images.empty()) return s;
    s.mask = cv::Mat1b(s.images[0].size(), 255);
    for (const cv::Mat& im : s.images) {
      cv::Mat hit;
      cv::inRange(im, cv::Scalar(0, 0, 255), cv::Scalar(0, 0, 255), hit);
      s.mask.setTo(0, hit);
    }
    return s;
  }();
  if (masked.images.size() != 16) return state.SkipWithError("memorial set absent");
  for (auto _ : state) benchmark::DoNotOptimize(EstimateResponseNoiseWls(masked, {}));
}
BENCHMARK(BM_OursNoiseWlsMasked)->Unit(benchmark::kMillisecond)->UseRealTime();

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

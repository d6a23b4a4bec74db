#include "hdr3d/photometric/response_pipeline.h"

#include <cmath>
#include <opencv2/core.hpp>

#include "hdr3d/core/enum_names.h"
#include "hdr3d/core/error.h"
#include "hdr3d/photometric/merge_radiance.h"

namespace hdr3d {

namespace {

// Only the ratios of the exposures matter to a response (normalised at the middle code), but the
// methods work in float (OpenCV's Robertson and Debevec) and with products of exposures and
// codes: exposures far from 1 (times scaled by 1e300, say) overflow or underflow there. When any
// lies outside [2^-60, 2^60] they are divided by the power of two nearest their geometric mean
// (exact: the ratios are unchanged); 1 otherwise (the set is used as it is).
double ExposureUnit(const std::vector<double>& exposures) {
  double sum_log2 = 0;
  bool extreme = false;
  for (double k : exposures) {
    sum_log2 += std::log2(k);
    extreme |= !(k >= 0x1p-60 && k <= 0x1p60);
  }
  if (!extreme || exposures.empty()) return 1;
  return std::exp2(std::round(sum_log2 / static_cast<double>(exposures.size())));
}

ResponsePipelineResult RunOnSet(const WyckoffSet& set, const ResponsePipelineOptions& options) {
  using Method = ResponsePipelineOptions::Method;
  ResponsePipelineResult result;
  result.exposures = set.exposures;
  ResponseEstimate& estimate = result.estimate;
  if (options.method == Method::kNoiseWls) {
    estimate = EstimateResponseNoiseWls(set, options.noise_wls);
  } else if (options.method == Method::kDebevec) {
    estimate = EstimateResponseDebevec(set, options.debevec);
  } else if (options.refine_exposure_rounds > 0) {
    estimate = RefineExposuresRobertson(set, options.robertson, options.refine_exposure_rounds,
                                        &result.exposures);
  } else {
    estimate = EstimateResponseRobertson(set, options.robertson);
  }
  std::vector<std::string>& warnings = result.warnings;
  warnings = AssessEstimate(estimate);
  if (!estimate.response.noise.known()) {
    // Robertson and Debevec fit no noise model: fit it to the same set with their curve.
    WyckoffSet refined = set;
    refined.exposures = result.exposures;
    try {
      estimate.response.noise = EstimateNoise(refined, estimate.response);
    } catch (const InputError& e) {
      warnings.push_back("no noise model fitted (" + e.reason() +
                         "): merges will assume a nominal sensor");
    }
  }
  for (size_t c = 0; c < estimate.clip_measured.size(); ++c) {
    if (!estimate.clip_measured[c]) {
      warnings.push_back(std::string("channel ") +
                         (estimate.response.channels() == 3 ? "RGB"[c] : 'Y') +
                         ": too few pixels near the clip to measure the full well; the "
                         "normalisation (colour balance) is extrapolated");
    }
  }
  const Response& r = estimate.response;
  for (int c = 0; c < r.channels(); ++c) {
    if (!estimate.unobserved[c].empty()) {
      result.notes.push_back(std::to_string(estimate.unobserved[c].size()) +
                             " code(s) never observed in channel " + std::to_string(c) +
                             ": filled by interpolation (listed in the report)");
    }
  }
  if (options.white_balance != ResponsePipelineOptions::WhiteBalance::kNone) {
    if (estimate.response.channels() != 3) {
      throw InputError("white balance", "needs 3-channel images");
    }
    const cv::Rect patch =
        options.white_balance == ResponsePipelineOptions::WhiteBalance::kGreyPatch
            ? options.grey_patch
            : cv::Rect();
    const RadianceImage merged = MergeRadiance(set.images, result.exposures, estimate.response);
    result.white_balance_gains = WhiteBalanceGains(merged.light, merged.certainty, patch);
    ApplyWhiteBalance(&estimate.response, result.white_balance_gains, options.white_balance_method);
  }
  return result;
}

}  // namespace

ResponsePipelineResult RunResponsePipeline(const WyckoffSet& given,
                                           const ResponsePipelineOptions& options) {
  const double unit = ExposureUnit(given.exposures);
  WyckoffSet normalised;
  if (unit != 1) {
    normalised = given;
    for (double& k : normalised.exposures) k /= unit;
  }
  const WyckoffSet& set = unit != 1 ? normalised : given;
  ResponsePipelineResult result = RunOnSet(set, options);
  for (double& k : result.exposures) k *= unit;  // (refined ones in the caller's units)
  return result;
}

ResponsePipelineOptions::Method ParseResponseMethod(const std::string& name,
                                                    const std::string& source) {
  using Method = ResponsePipelineOptions::Method;
  static const std::pair<Method, const char*> kNames[] = {{Method::kNoiseWls, "noise-wls"},
                                                          {Method::kRobertson, "robertson"},
                                                          {Method::kDebevec, "debevec"}};
  return EnumFromName(kNames, name, "method", source);
}

ResponsePipelineOptions::WhiteBalance ParseWhiteBalance(const std::string& name,
                                                        const std::string& source) {
  using WhiteBalance = ResponsePipelineOptions::WhiteBalance;
  static const std::pair<WhiteBalance, const char*> kNames[] = {
      {WhiteBalance::kNone, "none"},
      {WhiteBalance::kGreyWorld, "grey-world"},
      {WhiteBalance::kGreyPatch, "grey-patch"}};
  return EnumFromName(kNames, name, "white balance", source);
}

cv::Mat1b FillColourMask(const std::vector<cv::Mat>& images, const cv::Scalar& bgr,
                         const std::string& source) {
  cv::Mat1b mask(images.at(0).size(), 255);
  for (const cv::Mat& im : images) {
    if (im.channels() != 3) throw InputError(source, "needs 3-channel images");
    cv::Mat hit;
    cv::inRange(im, bgr, bgr, hit);
    mask.setTo(0, hit);
  }
  return mask;
}

}  // namespace hdr3d

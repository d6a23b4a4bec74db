#pragma once
// A camera's response from a Wyckoff set as hdr3d-estimate-response makes it: the chosen method
// (response_estimation.h), the checks of AssessEstimate, a noise model for the methods that fit
// none, and optionally a white balance. Each step is the call of response_estimation.h; this file
// only chooses and sequences them from options.

#include <opencv2/core/types.hpp>
#include <string>
#include <vector>

#include "hdr3d/photometric/response_estimation.h"

namespace hdr3d {

struct ResponsePipelineOptions {
  enum class Method { kNoiseWls, kRobertson, kDebevec };
  Method method = Method::kNoiseWls;
  NoiseWlsOptions noise_wls;
  RobertsonOptions robertson;
  DebevecOptions debevec;
  // kRobertson: > 0 treats the exposures as approximate and refines them over this many rounds
  // (RefineExposuresRobertson). Ignored by the other methods.
  int refine_exposure_rounds = 0;
  // White balance of the result (WhiteBalanceGains over the set's radiance merge, then
  // ApplyWhiteBalance): none, grey-world (the whole image), or grey-patch (`grey_patch`).
  enum class WhiteBalance { kNone, kGreyWorld, kGreyPatch };
  WhiteBalance white_balance = WhiteBalance::kNone;
  cv::Rect grey_patch;
  std::string white_balance_method;  // recorded in the response with the gains
};

struct ResponsePipelineResult {
  ResponseEstimate estimate;          // the response, white balanced and with its noise model
  std::vector<double> exposures;      // the set's, or as refined
  std::vector<std::string> warnings;  // AssessEstimate's, a missing noise fit, unmeasured clips
  std::vector<std::string> notes;     // lesser news: codes never observed, filled
  std::vector<double> white_balance_gains;  // R G B; empty without white balance
};

// Runs the method on a valid set (WyckoffSet::Validate). Throws InputError when the white
// balance needs 3-channel images or finds no usable pixel, or the method rejects the set.
ResponsePipelineResult RunResponsePipeline(const WyckoffSet& set,
                                           const ResponsePipelineOptions& options);

// The names of the methods and white balances ("noise-wls", "robertson", "debevec"; "none",
// "grey-world", "grey-patch"). Throw InputError naming `source` for any other name.
ResponsePipelineOptions::Method ParseResponseMethod(const std::string& name,
                                                    const std::string& source);
ResponsePipelineOptions::WhiteBalance ParseWhiteBalance(const std::string& name,
                                                        const std::string& source);

// The mask of a Wyckoff set with a fill colour (e.g. a border): 0 wherever any image shows
// exactly B,G,R `bgr`, 255 elsewhere. Throws InputError naming `source` for images without 3
// channels.
cv::Mat1b FillColourMask(const std::vector<cv::Mat>& images, const cv::Scalar& bgr,
                         const std::string& source);

}  // namespace hdr3d

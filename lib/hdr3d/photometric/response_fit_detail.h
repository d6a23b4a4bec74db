#pragma once
// Internal to lib/hdr3d/photometric (response_fit.cc, full_well.cc, noise_fit.cc): the pieces of
// the default response estimate that the full-well normalisation and the noise fit share with it.
// Not part of the public API.

#include <cstddef>
#include <cstdint>
#include <opencv2/core/mat.hpp>
#include <vector>

#include "hdr3d/photometric/response.h"
#include "hdr3d/photometric/response_estimation.h"

namespace hdr3d::response_detail {

// The code at value index `value_index` (pixel * channels + channel) of an 8- or 16-bit image.
inline int CodeAt(const cv::Mat& im, size_t value_index) {
  return im.depth() == CV_8U ? im.ptr<uint8_t>()[value_index] : im.ptr<uint16_t>()[value_index];
}

// The pairs of samples that say where one channel clips: a sample at or near the top code in
// exposure i and the same pixel's next darker well-exposed sample (code zj in exposure j),
// whose light predicts the first: x_i = f^-1(zj) k_i / k_j. Collected once per set and channel
// (they do not depend on the curve).
struct ClipPairs {
  std::vector<uint16_t> dark_code;
  std::vector<float> log_ratio;  // ln(k_i / k_j)
  std::vector<uint8_t> clipped;  // the brighter sample reads the top code
};

// The pairs of one channel (`bgr`: OpenCV channel index) of the set, for codes 0..levels-1.
ClipPairs CollectClipPairs(const WyckoffSet& set, int bgr, int levels);

// The clip level of a log table: ln f^-1 extrapolated one code beyond the last unclipped code
// by the mean slope over the last levels / 32 codes.
double ClipLogLevel(const std::vector<double>& g);

// The clip level of one channel measured from its clip pairs (ln f^-1 in the units of `g`, at
// the centre of the top code; see full_well.cc). Returns false, leaving *clip_log alone, when too
// few pairs lie near the extrapolated level (then the caller extrapolates).
bool MeasureClipLogLevel(const ClipPairs& pairs, const std::vector<double>& g, double* clip_log);

// EstimateNoise (response_estimation.h) for a set the caller has validated.
ResponseNoise FitNoise(const WyckoffSet& set, const Response& response, int max_pixels);

}  // namespace hdr3d::response_detail

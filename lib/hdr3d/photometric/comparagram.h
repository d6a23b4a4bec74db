#pragma once
// Comparagrams (paper §III-A): the joint histogram of two differently exposed images of one
// scene. Cell (a, b) counts the pixels whose value is a in image 1 and b in image 2; its ridge
// is the comparametric function g with f(k q) = g(f(q)).

#include <opencv2/core/mat.hpp>
#include <vector>

#include "hdr3d/photometric/response.h"

namespace hdr3d {

struct Comparagram {
  int bins = 256;          // bins per axis
  double max_value = 255;  // value range [0, max_value] of both images, split into `bins`
  std::vector<cv::Mat1d>
      counts;  // per channel, each its own buffer (R G B order, or one): rows = image-2 bin b,
               // cols = image-1 bin a (so a picture has a along x)
  // The ridge: for each image-1 bin with at least `min_count` pixels, the median image-2 value
  // (in the images' units), NaN where there are too few pixels. Per channel.
  std::vector<std::vector<double>> ridge;
  long long pixels_used = 0;  // jointly valid pixels (all channels of a pixel count once)

  double BinCentre(int bin) const { return (bin + 0.5) * max_value / bins; }
};

struct ComparagramOptions {
  int bins = 0;          // 0: 256 for 8-bit, 1024 for 16-bit or float (depth) images
  double max_value = 0;  // 0: 255 for 8-bit, 65535 for 16-bit, the data maximum for float
  int min_count = 20;    // ridge: bins with fewer pixels are left NaN
  // Pixels excluded in either image: value 0 (invalid depth) and the top code (saturated) when
  // these are set, and any pixel whose colour equals `fill_colour` (B G R, e.g. the pure-blue
  // border of the memorial set) in either image.
  bool exclude_zero = false;
  bool exclude_saturated = false;
  bool use_fill_colour = false;
  cv::Scalar fill_colour;
};

// Both images: same size and type, 8U, 16U or 32F, 1 or 3 channels. `mask` (optional) marks
// pixels to use. Throws InputError on mismatched inputs or when no pixel is jointly valid.
Comparagram ComputeComparagram(const cv::Mat& image1, const cv::Mat& image2, const cv::Mat1b& mask,
                               const ComparagramOptions& options);

// Exposure ratio k2 / k1 between the two images through a known response, unbiased when one
// image is dark: samples are chosen by the brighter image alone (its code unclipped, its noise
// band below the clip level: clip_sigmas standard deviations of the response's noise model,
// Response::EffectiveNoise), keeping those whose darker light, predicted through the current
// ratio, lies clip_sigmas standard deviations above zero and below the clip; the ratio is the
// ratio of the two images' sums of light f^-1(p) over those samples, iterated from the ratio of
// the whole images' sums; samples more than 5 standard deviations off the fit (moving objects,
// misregistered edges) are dropped. Integer images only; the response's bits must cover the
// codes. Throws InputError when no sample qualifies.
struct RatioEstimate {
  double ratio = 0;      // k2 / k1
  double spread = 0;     // median absolute deviation of log(ratio) over the samples, natural log
  long long pixels = 0;  // (pixel, channel) samples used
};
RatioEstimate EstimateExposureRatio(const cv::Mat& image1, const cv::Mat& image2,
                                    const cv::Mat1b& mask, const Response& response,
                                    double clip_sigmas = 3);

// The comparametric function a response and an exposure ratio predict: for each image-1 bin
// centre a, the value b with f^-1(b) = ratio * f^-1(a) (NaN where that falls outside the
// response's range). In the comparagram's bins, channel `channel` (R G B order).
std::vector<double> PredictedComparametric(const Comparagram& c, const Response& response,
                                           int channel, double ratio);

// For depth maps (CV_32F, metres, 0 = no depth): over pixels valid in both, the fraction whose
// depths differ by more than `tolerance_m` + `relative_tolerance` * depth (the paper's finding,
// Fig. 7-8: g(d) = d where both are valid).
struct DepthAgreement {
  long long joint_pixels = 0;
  double off_diagonal_fraction = 0;
  double median_abs_difference_m = 0;
};
DepthAgreement CompareDepths(const cv::Mat1f& depth1, const cv::Mat1f& depth2, double tolerance_m,
                             double relative_tolerance);

// A picture of a comparagram channel: log-scaled counts (white = many), image 1 along x, image
// 2 along y (up), with `curve` (image-2 values per image-1 bin, NaN = none; the ridge) drawn in
// red, `predicted` (optional, e.g. PredictedComparametric) in light blue, the diagonal in green.
cv::Mat DrawComparagram(const Comparagram& c, int channel, const std::vector<double>& curve,
                        const std::vector<double>& predicted = {});

}  // namespace hdr3d

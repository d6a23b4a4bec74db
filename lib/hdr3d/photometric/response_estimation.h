#pragma once
// Camera response estimation from a Wyckoff set (paper §II-C.2, §IV-A): several images of one
// static scene at known exposures k_i. Every method returns f^-1 per channel as a table over all
// codes, monotonic and finite everywhere, with the codes it never observed filled and listed.

#include <opencv2/core/mat.hpp>
#include <string>
#include <vector>

#include "hdr3d/photometric/response.h"

namespace hdr3d {

struct WyckoffSet {
  std::vector<cv::Mat> images;    // same size, CV_8U or CV_16U, 1 or 3 channels (B G R)
  std::vector<double> exposures;  // k_i > 0, relative (exposure time x gain x ND)
  cv::Mat1b mask;                 // optional: 0 = ignore the pixel (e.g. a fill border)
  int bits = 0;                   // code range 0..2^bits-1; 0 = from the image depth (8 or 16)

  // Throws InputError: fewer than 2 images, size/type mismatches, exposures not finite and > 0,
  // duplicate exposures, codes at or above 2^bits.
  void Validate() const;
  int Bits() const;
};

struct ResponseEstimate {
  Response response;  // f^-1 normalised to 1 at the middle code
  // The method's own table before unobserved codes were filled and the curve made monotonic
  // (0 at unobserved codes), per channel in R G B order: for diagnostics and comparisons.
  std::vector<std::vector<float>> raw_inverse;
  std::vector<std::vector<int>> unobserved;  // per channel (R G B order), codes never seen
  int iterations = 0;                        // iterative methods
  double final_change = 0;                   // Robertson: mean |change| of f^-1 in the last step
};

struct RobertsonOptions {
  int max_iterations = 30;  // OpenCV's defaults
  double threshold = 0.01;  // stop a channel when the sum over codes of |change| of f^-1
                            // (normalised at the middle code) falls below this (OpenCV's test)
  int sample_stride = 1;    // use every n-th row and column (1 = every pixel, as OpenCV)
};

// Robertson, Borman & Stevenson (2003): alternate the maximum-likelihood radiance of every pixel
// and the mean of k_i * radiance over the pixels showing each code. Follows OpenCV's
// CalibrateRobertson exactly (its weights, initialisation and normalisation) for 8-bit input,
// and extends it to 16-bit codes.
ResponseEstimate EstimateResponseRobertson(const WyckoffSet& set, const RobertsonOptions& options);

struct DebevecOptions {
  int samples = 70;    // pixels sampled on a regular grid (OpenCV's default count); at least
                       // 2 * 2^bits / (images - 1) are used so every code can be constrained
  double lambda = 10;  // smoothness weight (OpenCV's default)
};

// Debevec & Malik (1997): least squares for g = ln f^-1 at every code and the log radiance of
// the sampled pixels, with hat weights and a second-difference smoothness term; solved as a
// sparse normal-equation system (any bit depth). Normalised to f^-1 = 1 at the middle code.
ResponseEstimate EstimateResponseDebevec(const WyckoffSet& set, const DebevecOptions& options);

// Refines approximately known exposures with the response: alternately Robertson's update of
// f^-1 and, per image, the least-squares exposure k_i = sum w f^-1(z) E / sum w E^2 over its
// pixels. Images and exposures can only be recovered jointly up to one exponent (Grossberg &
// Nayar 2003: f^-1 -> (f^-1)^s, k -> k^s explain the same images), so the span
// log(k_max / k_min) is held at the given one; the first image keeps its exposure. Returns the
// response and writes the refined exposures to `exposures`.
ResponseEstimate RefineExposuresRobertson(const WyckoffSet& set, const RobertsonOptions& options,
                                          int rounds, std::vector<double>* exposures);

// Fills unobserved codes by linear interpolation between observed neighbours (constant beyond
// the ends), makes every channel non-decreasing (pool-adjacent-violators weighted by each
// code's pixel count) and strictly positive above code 0, and sets the certainty of each code
// to the slope of the response in the log domain, dp/d(ln q) = f^-1(p) / (df^-1/dp), normalised
// to peak 1 and 0 at the first and last code (Mann & Picard). `counts[c][p]` is how many pixels
// showed code p in channel c.
void FinishResponse(const std::vector<std::vector<double>>& counts, Response* response,
                    std::vector<std::vector<int>>* unobserved);

}  // namespace hdr3d

namespace hdr3d {

// A picture of a response for people who would rather look than read: f^-1 (log scale, left
// axis) and certainty (right, dashed) per channel against the code, 640 x 400, deterministic.
cv::Mat DrawResponse(const Response& response);

// Reads exposures as written in shutter-time lists: one per line, a decimal number or a
// fraction "1/32"; blank lines and '#' comments skipped. Throws InputError naming `source`.
std::vector<double> ParseExposureList(const std::string& text, const std::string& source);

}  // namespace hdr3d

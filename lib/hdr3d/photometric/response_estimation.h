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
  double final_change = 0;  // Robertson: sum over codes of |change| of f^-1 in the last step;
                            // noise-wls: largest |change| of ln f^-1 over well-observed codes
  bool converged = true;    // iterative methods: the change fell below the tolerance
  // Per channel (R G B order): the lowest and highest code any pixel showed (-1: none).
  std::vector<int> lowest_observed, highest_observed;
  // Per channel: the full-well normalisation measured the clip level (NormaliseAtClip with the
  // set) rather than extrapolating it.
  std::vector<bool> clip_measured;
};

// The checks an estimate is judged by before it is used: one line per problem (empty when none),
// for the report and stderr: a fit that did not converge; a channel whose observed codes stop
// well short of the clip (the top 1/16 of the codes unseen: the bright codes and the full-well
// normalisation are extrapolated) or of the dark end (no code in the lowest 1/8 seen), or that
// never saw a quarter of its codes.
std::vector<std::string> AssessEstimate(const ResponseEstimate& estimate);

// Fills estimate->unobserved, lowest/highest_observed and the response's observed_runs from the
// per-channel (R G B) code counts of every pixel of the set.
void RecordObservedCodes(const std::vector<std::vector<double>>& counts,
                         ResponseEstimate* estimate);

struct NoiseWlsOptions {
  int samples_per_code = 64;  // pixels showing each code (in any image) at most, spread over
                              // the image
  double smoothness = 500;    // weight of the second-difference term, relative to the mean data
                              // weight per code (8-bit spacing; scaled for other bit depths)
  int max_iterations = 8;     // reweighting rounds at most (the first has hat weights)
  double tolerance = 0.002;   // converged when no well-observed code's ln f^-1 moves more
  int min_count = 20;         // a code is well observed with this many pixels showing it
  int noise_pixels = 60000;   // pixels for the noise fit, over all exposure pairs together
};

// hdr3d's default (chosen by measurement on glare, dark and few-exposure scenes with gamma,
// sigmoid and EMoR-like cameras, and the memorial set: docs/tools.md): Debevec & Malik's
// least squares for ln f^-1 in the log domain, with
//   - samples stratified so that every code has up to samples_per_code pixels
//     (a grid of 70 pixels, OpenCV's default, leaves whole code ranges unseen);
//   - reweighting: after a first round with Debevec's hat weights, each sample is weighted by
//     its signal-to-noise ratio x / sigma(x) under the noise model fitted to the set itself
//     (EstimateNoise), until the curve stops moving;
//   - every round made monotonic and normalised at the full well (NormaliseAtClip).
// More than 10 bits are fitted on 1024 knots with linear interpolation between them. The
// response carries the fitted noise and the observed codes. Check AssessEstimate before use.
ResponseEstimate EstimateResponseNoiseWls(const WyckoffSet& set, const NoiseWlsOptions& options);

// The sensor noise (ResponseNoise: shot and read, in f^-1 units) from a Wyckoff set and its
// response: for pixels unclipped in two consecutive exposures k_b > k_d, the variance of
// f^-1(p_b) / k_b - f^-1(p_d) / k_d is (shot x_b + read + width_b^2/12) / k_b^2 + (the same for
// d); robust variances over bins of light, then a least-squares fit of shot and read (>= 0).
// `max_pixels` pixels over all pairs together at most (a regular subsample, at least 10000 per
// pair). Throws InputError when too few
// pixels qualify.
ResponseNoise EstimateNoise(const WyckoffSet& set, const Response& response,
                            int max_pixels = 600000);

// One normalisation for every channel (a grey surface stays grey when the sensor's channels
// share a full well): f^-1 of each channel scaled so that its clip level is 1, the top code's
// value. The clip level is measured when `set` is given and shows enough pixels near it: the
// light, predicted from darker well-exposed samples, at which a brighter exposure starts to
// read the top code, plus half a code; otherwise ln f^-1 extrapolated one code beyond the last
// unclipped code. Returns, per channel, whether the clip level was measured.
std::vector<bool> NormaliseAtClip(Response* response, const WyckoffSet* set = nullptr);

// White-balance gains (R G B, green = 1) that make the geometric mean light of `patch` (a grey
// card; an empty rectangle = the whole image: grey-world) equal in every channel, over pixels
// with certainty > 0 (certainty may be empty) and light > 0 in every channel. `light` is B G R
// float, as a RadianceImage's. Throws InputError when no pixel qualifies.
std::vector<double> WhiteBalanceGains(const cv::Mat& light, const cv::Mat1f& certainty,
                                      const cv::Rect& patch);
// Multiplies each channel's f^-1 by its gain and records the gains (composed with any earlier
// ones) and `method` in the response.
void ApplyWhiteBalance(Response* response, const std::vector<double>& gains,
                       const std::string& method);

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

// Building blocks shared by the methods. MakeNonDecreasing: the weighted least-squares
// non-decreasing fit of v (pool adjacent violators; weights below 1e-12 count as 1e-12).
// LogSlopeCertainty: Mann & Picard's certainty dp / d(ln f^-1) of a table f^-1, by a central
// difference over h = max(2, levels / 32) codes kept off the end codes, divided by its 95th
// percentile and capped at 1; 0 at the first and last code.
void MakeNonDecreasing(std::vector<double>* v, const std::vector<double>& weights);
std::vector<float> LogSlopeCertainty(const std::vector<double>& inverse);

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

// One line of an exposure list: the image it names (empty when the line gives only a value) and
// its exposure k.
struct ExposureEntry {
  std::string image;
  double exposure = 0;
};

// Reads an exposure list in any of the layouts people keep next to their images:
//  - one exposure per line (as ParseExposureList);
//  - "IMAGE EXPOSURE" per line (an image name, then its exposure time or k);
//  - Debevec's HDRShop image_list.txt: "IMAGE exposure 1/shutter_speed f/stop gain(db)
//    ND_filters", where k = exposure x (N1 / N)^2 x 10^(gain/20), N the line's f-number and
//    N1 the first line's (so k is the time in seconds when the aperture and gain stay fixed).
//    A non-zero ND_filters column is refused: the layout does not say what one filter passes.
// Either every line names an image or none does. Blank lines and '#' comments are skipped.
// Throws InputError naming `source` and the line.
std::vector<ExposureEntry> ParseExposureEntries(const std::string& text, const std::string& source);

}  // namespace hdr3d

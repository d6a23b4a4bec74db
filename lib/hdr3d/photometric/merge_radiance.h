#pragma once
// HDR radiance (paper §IV-B): differently exposed images of one colour sensor become one
// radiance image, each pixel the certainty-weighted mean of the per-exposure estimates
// q_i = f^-1(p_i) / k_i (Mann & Picard; Robertson's maximum-likelihood weights).

#include <cstddef>
#include <opencv2/core/mat.hpp>
#include <vector>

#include "hdr3d/photometric/radiance_image.h"
#include "hdr3d/photometric/response.h"

namespace hdr3d {

struct MergeRadianceOptions {
  // How the samples of one pixel are weighted.
  enum class Weighting {
    // The default (Granados et al. 2010, Hasinoff et al. 2010): each sample's weight is the
    // inverse variance of its estimate q_i = f^-1(p_i) / k_i under the response's noise model
    // (Response::EffectiveNoise: shot, read and quantisation noise, divided by k_i^2), evaluated
    // at the pixel's pooled light rather than at the sample's own noisy value (two passes), so
    // that a low reading does not pull the weights its way. Hard cut: a code whose noise band,
    // x + clip_sigmas * sigma(x), reaches the clip level (f^-1 of the top code), and code 0,
    // count as clipped. Output certainty: the inverse variance of q (1 / q-units^2).
    kNoiseOptimal,
    // hdr3d's former weights, kept for comparison: certainty(p) * k^2 (the response's certainty
    // table); output certainty sum_i certainty(p_i) (k_i / k_max)^2.
    kCertainty,
    // The plain baseline, Debevec & Malik's merge (OpenCV's MergeDebevec): the hat on the code,
    // min(p, top - p), weighting ln q_i (a weighted geometric mean); output certainty
    // sum_i hat(p_i) / (top / 2).
    kHat,
  };
  Weighting weighting = Weighting::kNoiseOptimal;
  double clip_sigmas = 3;  // kNoiseOptimal: the hard cut's width, in standard deviations
  enum class Method {
    kAuto,     // the comparametric table when it applies and pays (see MergeRadiance), else general
    kGeneral,  // per pixel, per exposure: two lookups and a sum (any number of exposures)
    kComparametricTable,  // two exposures only: one lookup per pixel and channel
  };
  Method method = Method::kAuto;
  // MergeRadianceMasked, kNoiseOptimal only (0 = off): image 0 is the reference (the frame being
  // merged into) and a sample of another image that contradicts its sample is dropped: when
  // |q_i - q_0| > this many standard deviations of their difference (sqrt(var_i + var_0), each
  // from its code's noise), or, where image 0 is clipped bright, when q_i lies this many of its
  // own standard deviations below image 0's bound. A warped neighbour whose pose, depth or
  // resampling put another surface or a blurred edge there (HDR deghosting's reference test).
  double reference_consistency_sigmas = 0;
};

// images: same size and type, 8- or 16-bit, 1 or 3 channels (B G R), codes within the
// response's bits; exposures k_i in [1e-12, 1e12] (the float range of the light and weights;
// only their ratios matter, so any set can be scaled into it). Each channel of each pixel is the
// weighted mean of its samples' q_i = f^-1(p_i) / k_i (weights: options.weighting). A pixel clipped
// in every exposure keeps the bound its least-clipped sample gives (darkest image if bright,
// brightest if dark) with certainty 0. The output certainty of a pixel is the mean over its
// channels of the weighting's certainty. Throws InputError (source "exposures") on an exposure
// outside that range, and on mismatched inputs.
//
// Both methods give bit-identical results. kAuto takes the comparametric table for two
// exposures of a response of at most 8 bits when the table (levels^2 entries per channel) is no
// larger than the image; kComparametricTable throws InputError for more than two images or a
// response of more than 10 bits.
RadianceImage MergeRadiance(const std::vector<cv::Mat>& images,
                            const std::vector<double>& exposures, const Response& response,
                            const MergeRadianceOptions& options = {});

// MergeRadiance with a mask per image (CV_8UC1 of the image's size; an empty mask: every pixel
// present): a sample whose mask is 0 takes no part, as if that image did not exist at that pixel
// (e.g. a neighbouring exposure warped into a moving camera's frame that did not see the
// surface there, motion/warp.h). A pixel with no sample present has light 0 and certainty 0.
// With every mask empty or all non-zero, the result is bit-identical to MergeRadiance's
// (general method). With options.reference_consistency_sigmas > 0, samples that contradict
// image 0's are dropped too; *inconsistent (when given) counts them (per pixel and channel).
// Throws InputError as MergeRadiance, on masks of another size or count, and for
// Method::kComparametricTable.
RadianceImage MergeRadianceMasked(const std::vector<cv::Mat>& images,
                                  const std::vector<cv::Mat1b>& present,
                                  const std::vector<double>& exposures, const Response& response,
                                  const MergeRadianceOptions& options = {},
                                  size_t* inconsistent = nullptr);

// True when MergeRadiance with Method::kAuto takes the comparametric table for these inputs.
bool MergeRadianceUsesTable(const std::vector<cv::Mat>& images, const Response& response);

// Ali & Mann's comparametric lookup for a pair of exposures: for every code pair (p1, p2) of
// each channel, the merged light q and certainty that MergeRadiance's general method computes,
// precomputed (8-bit: 256 x 256 entries per channel, 0.5 MiB), so that merging is one lookup per
// pixel and channel. Build it once per exposure pair and response, and merge many frames with it
// (a light/dark video). The result is bit-identical to MergeRadiance({image_1, image_2},
// {exposure_1, exposure_2}, response, options) with Method::kGeneral.
class ComparametricMergeTable {
 public:
  // Throws InputError for a response of more than 10 bits (16 MiB per channel) or exposures
  // that are not finite and > 0.
  ComparametricMergeTable(double exposure_1, double exposure_2, const Response& response,
                          const MergeRadianceOptions& options = {});

  // Images as for MergeRadiance, with the response's channel count. Throws InputError on
  // mismatched sizes or types, or codes beyond the response's bits.
  RadianceImage Merge(const cv::Mat& image_1, const cv::Mat& image_2) const;

  int levels() const { return levels_; }
  int channels() const { return channels_; }

 private:
  struct Entry {
    float light;
    float certainty;  // this channel's certainty (MergeRadianceOptions::Weighting)
  };
  int levels_ = 0;
  int channels_ = 0;
  std::vector<Entry> entries_;  // [OpenCV channel][p1][p2]
};

}  // namespace hdr3d

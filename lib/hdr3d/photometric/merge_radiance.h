#pragma once
// HDR radiance (paper §IV-B): differently exposed images of one colour sensor become one
// radiance image, each pixel the certainty-weighted mean of the per-exposure estimates
// q_i = f^-1(p_i) / k_i (Mann & Picard; Robertson's maximum-likelihood weights).

#include <opencv2/core/mat.hpp>
#include <vector>

#include "hdr3d/photometric/radiance_image.h"
#include "hdr3d/photometric/response.h"

namespace hdr3d {

// images: same size and type, 8- or 16-bit, 1 or 3 channels (B G R), codes within the
// response's bits; exposures k_i > 0. Weight of a sample: certainty(p) * k^2 (Robertson's
// inverse-variance weighting of q = f^-1(p)/k). A pixel clipped in every exposure keeps the
// bound its least-clipped sample gives (darkest image if bright, brightest if dark) with
// certainty 0. The output certainty is sum_i certainty(p_i) (k_i / k_max)^2. Throws InputError
// on mismatched inputs.
RadianceImage MergeRadiance(const std::vector<cv::Mat>& images,
                            const std::vector<double>& exposures, const Response& response);

// A deterministic global tonemap to 8-bit sRGB for display (Reinhard's global operator): the
// log-average luminance maps to `key`, L' = L s / (1 + L s), colour scaled by L'/L, sRGB curve.
cv::Mat Tonemap(const RadianceImage& radiance, double key = 0.18);

}  // namespace hdr3d

#pragma once
// An HDR radiance image: light quantity q per pixel and channel, with certainty.

#include <opencv2/core/mat.hpp>
#include <string>

namespace hdr3d {

// `light` holds q = f^-1(p) / k per pixel, linear and relative (one global scale is unknown), as
// CV_32FC3 in OpenCV's B, G, R channel order (CV_32FC1 for grey/IR). `certainty` (CV_32FC1, same
// size) is the joint certainty of the estimate, 0 where no exposure saw the pixel unclipped.
struct RadianceImage {
  cv::Mat light;
  cv::Mat1f certainty;

  // Throws InputError naming `source`: empty, wrong type, size mismatch, non-finite or negative
  // light or certainty.
  void Validate(const std::string& source) const;
};

}  // namespace hdr3d

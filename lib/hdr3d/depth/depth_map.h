#pragma once
// A depth map with per-pixel certainty.

#include <opencv2/core/mat.hpp>
#include <string>

#include "hdr3d/depth/depth_model.h"

namespace hdr3d {

// Z in metres in the depth sensor's frame, one value per depth pixel; 0 means no depth.
// `certainty` has the same size: 0 exactly where depth is 0, > 0 elsewhere, in the units of the
// depth model that produced it (see DepthModel; compare certainties only within one model).
// `count` (optional, empty when unknown) is how many exposures contributed to each pixel.
struct DepthMap {
  cv::Mat1f depth_m;
  cv::Mat1f certainty;
  cv::Mat1b count;
  std::string model;  // DepthModel::Describe() of the model that produced it, for provenance

  int width() const { return depth_m.cols; }
  int height() const { return depth_m.rows; }

  // Throws InputError naming `source`: empty map, size mismatch between planes, non-finite or
  // negative depth, non-finite or negative certainty, certainty > 0 where depth is 0.
  void Validate(const std::string& source) const;
};

// Raw depth codes -> Z in metres and certainty through `model` (eq. 6-7, or metric scaling):
// the map of DepthModel::DistanceM and DepthModel::Certainty over the image, 0 where either is.
DepthMap DecodeDepth(const cv::Mat1w& raw, const DepthModel& model);

// Z in metres -> 16-bit millimetres (the TUM/Open3D/OpenNI convention: round(1000 Z), 0 = no
// depth), what every image reader opens. Throws InputError naming `source` for a depth beyond
// 65.535 m; depths below 0.5 mm become 0 (no depth) and are counted in `*lost` when given.
cv::Mat1w EncodeMillimetres(const cv::Mat1f& depth_m, const std::string& source,
                            size_t* lost = nullptr);

}  // namespace hdr3d

#pragma once
// HDR depth (paper §III-B, eq. 8): several depth maps of one scene at different exposures become
// one map with fewer holes, each pixel the certainty-weighted mean of the estimates that agree.

#include <vector>

#include "hdr3d/depth/depth_map.h"
#include "hdr3d/depth/depth_model.h"

namespace hdr3d {

struct MergeDepthOptions {
  enum class Rule {
    kCertaintyWeighted,  // eq. 8 over the estimates consistent with the most certain one
    kFirstValid,         // librealsense's rule: the first map with depth at a pixel wins
  };
  Rule rule = Rule::kCertaintyWeighted;
  // Surface guard: an estimate joins the mean only if it is within `consistency_sigmas` combined
  // standard deviations of the most certain estimate at that pixel; otherwise the pixel sees two
  // surfaces (a depth edge, a reflection) and averaging would invent a depth between them.
  double consistency_sigmas = 3.0;
  // Standard deviation of one estimate: the model's sigma(r) (DepthModel::DistanceSigmaM; for
  // disparity models disparity_sigma_codes * |alpha| r^2, eq. 6).
  double disparity_sigma_codes = 0.5;
};

// All maps: same size, depth in metres with certainty (as DecodeDepth or ReadDepthExr give), of
// the same sensor and `model`. The result's certainty is the sum of the joined certainties and
// `count` how many joined. Throws InputError on no maps or mismatched sizes.
DepthMap MergeDepth(const std::vector<DepthMap>& maps, const DepthModel& model,
                    const MergeDepthOptions& options);

}  // namespace hdr3d

#include "hdr3d/depth/depth_map.h"

#include <cmath>

#include "hdr3d/core/error.h"

namespace hdr3d {

void DepthMap::Validate(const std::string& source) const {
  if (depth_m.empty()) throw InputError(source, "Z", "depth map is empty");
  if (certainty.size() != depth_m.size()) {
    throw InputError(source, "certainty", "size differs from the depth plane");
  }
  if (!count.empty() && count.size() != depth_m.size()) {
    throw InputError(source, "count", "size differs from the depth plane");
  }
  for (int y = 0; y < depth_m.rows; ++y) {
    const float* z = depth_m[y];
    const float* c = certainty[y];
    for (int x = 0; x < depth_m.cols; ++x) {
      if (!std::isfinite(z[x]) || z[x] < 0) {
        throw InputError(source, "Z",
                         "pixel (" + std::to_string(x) + "," + std::to_string(y) +
                             ") is negative or not finite; use 0 for no depth");
      }
      if (!std::isfinite(c[x]) || c[x] < 0) {
        throw InputError(source, "certainty",
                         "pixel (" + std::to_string(x) + "," + std::to_string(y) +
                             ") is negative or not finite");
      }
      if (z[x] == 0 && c[x] != 0) {
        throw InputError(source, "certainty",
                         "pixel (" + std::to_string(x) + "," + std::to_string(y) +
                             ") has certainty but no depth");
      }
    }
  }
}

}  // namespace hdr3d

#include "hdr3d/photometric/radiance_image.h"

#include <cmath>

#include "hdr3d/core/error.h"

namespace hdr3d {

void RadianceImage::Validate(const std::string& source) const {
  if (light.empty()) throw InputError(source, "light", "radiance image is empty");
  if (light.type() != CV_32FC3 && light.type() != CV_32FC1) {
    throw InputError(source, "light", "must be 32-bit float with 1 or 3 channels");
  }
  if (certainty.size() != light.size()) {
    throw InputError(source, "certainty", "size differs from the light planes");
  }
  const int n = light.cols * light.channels();
  for (int y = 0; y < light.rows; ++y) {
    const float* q = light.ptr<float>(y);
    for (int i = 0; i < n; ++i) {
      if (!std::isfinite(q[i]) || q[i] < 0) {
        throw InputError(source, "light",
                         "pixel (" + std::to_string(i / light.channels()) + "," +
                             std::to_string(y) + ") is negative or not finite");
      }
    }
    const float* c = certainty[y];
    for (int x = 0; x < light.cols; ++x) {
      if (!std::isfinite(c[x]) || c[x] < 0) {
        throw InputError(source, "certainty",
                         "pixel (" + std::to_string(x) + "," + std::to_string(y) +
                             ") is negative or not finite");
      }
    }
  }
}

}  // namespace hdr3d

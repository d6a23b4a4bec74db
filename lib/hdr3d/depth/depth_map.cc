#include "hdr3d/depth/depth_map.h"

#include <cmath>
#include <cstdint>
#include <vector>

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

DepthMap DecodeDepth(const cv::Mat1w& raw, const DepthModel& model) {
  // One table lookup per pixel: distance and certainty of every possible code.
  std::vector<float> distance(65536), certainty(65536);
  for (uint32_t code = 0; code < 65536; ++code) {
    distance[code] = model.DistanceM(code);
    certainty[code] = distance[code] > 0 ? model.Certainty(distance[code]) : 0.0f;
    if (!(certainty[code] > 0)) distance[code] = certainty[code] = 0;
  }
  DepthMap depth;
  depth.depth_m.create(raw.size());
  depth.certainty.create(raw.size());
  depth.model = model.Describe();
  for (int y = 0; y < raw.rows; ++y) {
    const uint16_t* in = raw[y];
    float* z = depth.depth_m[y];
    float* c = depth.certainty[y];
    for (int x = 0; x < raw.cols; ++x) {
      z[x] = distance[in[x]];
      c[x] = certainty[in[x]];
    }
  }
  return depth;
}

cv::Mat1w EncodeMillimetres(const cv::Mat1f& depth_m, const std::string& source, size_t* lost) {
  cv::Mat1w mm(depth_m.size(), uint16_t{0});
  size_t below = 0;
  for (int y = 0; y < depth_m.rows; ++y) {
    const float* z = depth_m.ptr<float>(y);
    uint16_t* out = mm.ptr<uint16_t>(y);
    for (int x = 0; x < depth_m.cols; ++x) {
      if (!(z[x] > 0)) continue;  // no depth (and NaN, which Validate refuses anyway)
      const double code = std::round(double(z[x]) * 1000.0);
      if (code > 65535) {
        throw InputError(source, "a depth of " + std::to_string(z[x]) + " m at pixel (" +
                                     std::to_string(x) + ", " + std::to_string(y) +
                                     ") is beyond what 16-bit millimetres hold (65.535 m)");
      }
      if (code < 1) {
        ++below;
        continue;
      }
      out[x] = static_cast<uint16_t>(code);
    }
  }
  if (lost != nullptr) *lost = below;
  return mm;
}

}  // namespace hdr3d

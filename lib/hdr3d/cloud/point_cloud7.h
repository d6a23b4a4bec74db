#pragma once
// The paper's 7-D points M = [X, Y, Z, r, g, b, k] (§II-D), with certainties and provenance.

#include <cstdint>
#include <string>
#include <vector>

namespace hdr3d {

// One point. Position in metres in the rig's reference frame (camera 0's depth sensor frame,
// X right, Y down, Z forward). Light is the linear light quantity q = f^-1(p) / k per channel
// (relative radiance, comparable across exposures); `exposure_k` is the exposure of the colour
// sample it came from (for a fused point: the certainty-weighted mean). red/green/blue are an
// 8-bit display colour for ordinary viewers only; no computation reads them.
struct Point7 {
  float x = 0, y = 0, z = 0;
  float light_r = 0, light_g = 0, light_b = 0;
  float exposure_k = 1;
  float certainty = 0;        // certainty of the position (depth model units); >= 0
  float light_certainty = 0;  // certainty of the light; 0 = no colour sample (off-image, occluded)
  uint16_t camera_id = 0;     // rig camera index the point came from (for fused points: the more
                              // certain one)
  uint8_t red = 0, green = 0, blue = 0;
};

struct PointCloud7 {
  std::vector<Point7> points;

  size_t size() const { return points.size(); }

  // Throws InputError naming `source` when a position, light, exposure or certainty is not finite,
  // or light / exposure / certainty are negative.
  void Validate(const std::string& source) const;
};

// Linear light of an 8-bit sRGB-encoded display value (inverse of the curve that
// AssignDisplayColours applies), in [0, 1].
float SrgbByteToLinear(uint8_t value);

// Fills red/green/blue of every point from its light by one deterministic global operator:
// scale so that the 99th percentile of luminance maps to 1, clip, then the sRGB transfer curve.
// Points with light_certainty == 0 get mid grey.
void AssignDisplayColours(PointCloud7* cloud);

}  // namespace hdr3d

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

// How red/green/blue are made from the light.
enum class DisplayColours {
  // The camera's colour: the sRGB encoding of the light q, clipped to [0, 1] (the colour an sRGB
  // camera records at exposure k = 1; an 8-bit image decoded with the srgb response gives back
  // its own RGB), also where the light is uncertain (a clipped pixel's bound: white; a code-0
  // pixel: black). A point no colour camera saw has light 0: black.
  kCamera,
  // One deterministic global operator for looking at HDR light: scale so that the 99th
  // percentile of luminance maps to 1, clip, then the sRGB transfer curve. Points with
  // light_certainty == 0 get mid grey.
  kNormalised,
};

// Parses "camera" / "normalised". Throws InputError naming `option` otherwise.
DisplayColours ParseDisplayColours(const std::string& name, const std::string& option);

// Fills red/green/blue of every point from its light.
void AssignDisplayColours(PointCloud7* cloud, DisplayColours mode);

}  // namespace hdr3d

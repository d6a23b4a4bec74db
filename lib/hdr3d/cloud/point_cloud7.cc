#include "hdr3d/cloud/point_cloud7.h"

#include <algorithm>
#include <cmath>

#include "hdr3d/core/error.h"

namespace hdr3d {

void PointCloud7::Validate(const std::string& source) const {
  for (size_t i = 0; i < points.size(); ++i) {
    const Point7& p = points[i];
    const std::string where = "point " + std::to_string(i);
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) {
      throw InputError(source, "x/y/z", where + " has a non-finite position");
    }
    for (float v : {p.light_r, p.light_g, p.light_b}) {
      if (!std::isfinite(v) || v < 0) {
        throw InputError(source, "light", where + " has negative or non-finite light");
      }
    }
    if (!std::isfinite(p.exposure_k) || !(p.exposure_k > 0)) {
      throw InputError(source, "exposure", where + " has an exposure that is not > 0");
    }
    if (!std::isfinite(p.certainty) || p.certainty < 0 || !std::isfinite(p.light_certainty) ||
        p.light_certainty < 0) {
      throw InputError(source, "certainty", where + " has negative or non-finite certainty");
    }
  }
}

namespace {

uint8_t SrgbByte(double linear) {
  linear = std::clamp(linear, 0.0, 1.0);
  const double v = linear <= 0.0031308 ? 12.92 * linear : 1.055 * std::pow(linear, 1 / 2.4) - 0.055;
  return static_cast<uint8_t>(std::lround(v * 255.0));
}

}  // namespace

float SrgbByteToLinear(uint8_t value) {
  const double v = value / 255.0;
  return static_cast<float>(v <= 0.04045 ? v / 12.92 : std::pow((v + 0.055) / 1.055, 2.4));
}

DisplayColours ParseDisplayColours(const std::string& name, const std::string& option) {
  if (name == "camera") return DisplayColours::kCamera;
  if (name == "normalised") return DisplayColours::kNormalised;
  throw InputError(option, "unknown display colours '" + name + "' (expected camera, normalised)");
}

void AssignDisplayColours(PointCloud7* cloud, DisplayColours mode) {
  if (mode == DisplayColours::kCamera) {
    // Also where the light is uncertain: a pixel clipped in every exposure keeps its bound
    // (white), a code-0 pixel its 0 (black), as the camera recorded them.
    for (Point7& p : cloud->points) {
      p.red = SrgbByte(p.light_r);
      p.green = SrgbByte(p.light_g);
      p.blue = SrgbByte(p.light_b);
    }
    return;
  }
  std::vector<float> luminance;
  luminance.reserve(cloud->points.size());
  for (const Point7& p : cloud->points) {
    if (p.light_certainty > 0) {
      luminance.push_back(0.2126f * p.light_r + 0.7152f * p.light_g + 0.0722f * p.light_b);
    }
  }
  double scale = 1.0;
  if (!luminance.empty()) {
    const size_t k = std::min(luminance.size() - 1, luminance.size() * 99 / 100);
    std::nth_element(luminance.begin(), luminance.begin() + k, luminance.end());
    if (luminance[k] > 0) scale = 1.0 / luminance[k];
  }
  for (Point7& p : cloud->points) {
    if (p.light_certainty > 0) {
      p.red = SrgbByte(p.light_r * scale);
      p.green = SrgbByte(p.light_g * scale);
      p.blue = SrgbByte(p.light_b * scale);
    } else {
      p.red = p.green = p.blue = 128;
    }
  }
}

}  // namespace hdr3d

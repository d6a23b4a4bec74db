#pragma once
// Depth and radiance images as OpenEXR files (channel layout in docs/formats.md).

#include <string>

#include "hdr3d/depth/depth_map.h"
#include "hdr3d/photometric/radiance_image.h"

namespace hdr3d {

inline constexpr int kExrFormatVersion = 1;
// Largest image a reader accepts (refused from the header, before any allocation).
inline constexpr long long kMaxExrPixels = 1LL << 28;

// Depth EXR: FLOAT channels "Z" (metres, 0 = no depth) and "certainty", optional UINT "count".
void WriteDepthExr(const std::string& path, const DepthMap& depth);
DepthMap ReadDepthExr(const std::string& path);
DepthMap ParseDepthExr(const std::string& bytes, const std::string& source);

// Radiance EXR: FLOAT channels "R" "G" "B" (or "Y" for one channel) and "certainty".
void WriteRadianceExr(const std::string& path, const RadianceImage& radiance);
RadianceImage ReadRadianceExr(const std::string& path);
RadianceImage ParseRadianceExr(const std::string& bytes, const std::string& source);

}  // namespace hdr3d

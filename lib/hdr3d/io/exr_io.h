#pragma once
// Depth and radiance images as OpenEXR files (channel layout in docs/formats.md).

#include <string>

#include "hdr3d/depth/depth_map.h"
#include "hdr3d/photometric/radiance_image.h"

namespace hdr3d {

inline constexpr int kExrFormatVersion = 1;
// Largest image a reader accepts (refused from the header, before any allocation).
inline constexpr long long kMaxExrPixels = 1LL << 28;

// How the pixels are stored: lossless ZIP at zlib level 1 (the default: read by every EXR reader)
// or uncompressed (for intermediates no person reads: a VGA radiance image writes in ~10 ms
// instead of ~140 ms and reads ~5x faster, for ~15% more bytes; depth maps grow ~7x). The
// pixels read back are identical either way.
enum class ExrCompression { kZip, kNone };
// "zip" or "none" (the --exr-compression values); throws InputError naming `option` otherwise.
ExrCompression ParseExrCompression(const std::string& name, const std::string& option);

// Depth EXR: FLOAT channels "Z" (metres, 0 = no depth) and "certainty", optional UINT "count".
void WriteDepthExr(const std::string& path, const DepthMap& depth,
                   ExrCompression compression = ExrCompression::kZip);
DepthMap ReadDepthExr(const std::string& path);
DepthMap ParseDepthExr(const std::string& bytes, const std::string& source);

// Radiance EXR: FLOAT channels "R" "G" "B" (or "Y" for one channel) and "certainty".
void WriteRadianceExr(const std::string& path, const RadianceImage& radiance,
                      ExrCompression compression = ExrCompression::kZip);
RadianceImage ReadRadianceExr(const std::string& path);
RadianceImage ParseRadianceExr(const std::string& bytes, const std::string& source);

// "depth" or "radiance" for an EXR hdr3d would read as such (by its hdr3d_format attribute, else
// by its channels), "" otherwise (not an EXR, or neither). Never throws.
std::string SniffExrKind(const std::string& bytes);

}  // namespace hdr3d

#pragma once
// 7-D point clouds as PLY files (property layout in docs/formats.md).

#include <string>
#include <vector>

#include "hdr3d/cloud/normals.h"
#include "hdr3d/cloud/point_cloud7.h"

namespace hdr3d {

enum class PlyEncoding { kBinaryLittleEndian, kAscii };

// A per-point value another tool wrote (a PCD's curvature, label, intensity...), carried into the
// PLY as a float property after hdr3d's own. No hdr3d computation reads it.
struct PlyExtraProperty {
  std::string name;
  std::vector<float> values;  // one per point
};

// Writes x y z light_r light_g light_b exposure certainty light_certainty camera red green blue
// (camera as uchar, or int when an id exceeds 255), then nx ny nz when `normals` is given (one per
// point; EstimateNormals), then each of `extras` as a float property. Validates the cloud first;
// atomic (temporary file + rename).
void WritePly(const std::string& path, const PointCloud7& cloud,
              PlyEncoding encoding = PlyEncoding::kBinaryLittleEndian,
              const std::vector<Normal>* normals = nullptr,
              const std::vector<PlyExtraProperty>* extras = nullptr);
std::string FormatPly(const PointCloud7& cloud,
                      PlyEncoding encoding = PlyEncoding::kBinaryLittleEndian,
                      const std::vector<Normal>* normals = nullptr,
                      const std::vector<PlyExtraProperty>* extras = nullptr);

// Reads ASCII, binary little- and big-endian PLY with any property order and types. Needs x y z;
// missing hdr3d properties get defaults (see docs/formats.md: a plain coloured PLY from another
// tool is read with its display colour, sRGB curve undone, as light). Faces and other elements are
// skipped, and so are normals (nx ny nz). Throws InputError naming the file: bad magic, malformed
// header, unknown types, a declared size larger than the file (checked before allocating),
// truncated data, NaN/Inf or out-of-range values.
PointCloud7 ReadPly(const std::string& path);
PointCloud7 ParsePly(const std::string& bytes, const std::string& source);

}  // namespace hdr3d

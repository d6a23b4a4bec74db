// The PCD target: ReadPcd takes a path (PCL reads files), so the input goes to a scratch file.

#include <cmath>
#include <stdexcept>

#include "hdr3d/core/error.h"
#include "hdr3d/io/pcd_io.h"
#include "parsers.h"

namespace hdr3d::fuzz {

void ParsePcdInput(const std::string& bytes) {
  const std::string path = ScratchPath(".pcd");
  WriteScratch(path, bytes);
  try {
    const PointCloud7 cloud = ReadPcd(path);
    for (const Point7& p : cloud.points) {
      if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) {
        throw std::logic_error("fuzz: ReadPcd kept a non-finite point");
      }
    }
  } catch (const InputError&) {
  }
}

}  // namespace hdr3d::fuzz

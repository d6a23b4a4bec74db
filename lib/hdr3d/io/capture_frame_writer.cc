// WriteFrame of capture_layout.h, in a file of its own: it is the layout's only function that
// encodes images, so a program that only reads a capture's layout (hdr3d-groups) does not link
// OpenCV's image codecs (which load GDAL and ~100 other libraries at every start).

#include <cstdio>
#include <filesystem>

#include "hdr3d/io/capture_layout.h"
#include "hdr3d/io/image_io.h"

namespace hdr3d {
namespace fs = std::filesystem;

uint64_t WriteFrame(const std::string& camera_dir, FrameInfo info, const FrameImages& images) {
  const fs::path dir(camera_dir);
  const std::string stem = FrameStem(info.index);
  std::vector<std::string> done;
  uint64_t bytes = 0;
  auto write = [&](const cv::Mat* image, const char* suffix, std::string* file) {
    if (image == nullptr) return;
    *file = stem + suffix;
    const std::string path = (dir / *file).string();
    WriteImage(path, *image);
    done.push_back(path);
    std::error_code ec;
    const auto size = fs::file_size(path, ec);
    if (!ec) bytes += size;
  };
  try {
    write(images.colour, kColourSuffix, &info.colour_file);
    write(images.depth, kDepthSuffix, &info.depth_file);
    write(images.ir, kIrSuffix, &info.ir_file);
    WriteFrameYaml((dir / (stem + kFrameYamlSuffix)).string(), info);
  } catch (...) {
    for (const std::string& p : done) std::remove(p.c_str());
    throw;
  }
  return bytes;
}

}  // namespace hdr3d

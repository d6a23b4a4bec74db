// The depth image format names of image_io.h, in a file of their own: frame_io.cc needs them, and
// a program that reads only a capture's YAML files (hdr3d-groups) then does not link OpenCV's
// image codecs (which load GDAL and ~100 other libraries at every start).

#include "hdr3d/core/error.h"
#include "hdr3d/io/image_io.h"

namespace hdr3d {

DepthImageFormat ParseDepthImageFormat(const std::string& name, const std::string& option) {
  if (name == "png16") return DepthImageFormat::kPng16;
  if (name == "kinect-pgm-le") return DepthImageFormat::kKinectPgmLE;
  if (name == "kinect-pgm") return DepthImageFormat::kKinectPgm;
  if (name == "sun-rgbd") return DepthImageFormat::kSunRgbd;
  throw InputError(option, "unknown depth image format '" + name +
                               "' (expected png16, kinect-pgm-le, kinect-pgm or sun-rgbd)");
}

const char* ToString(DepthImageFormat format) {
  switch (format) {
    case DepthImageFormat::kPng16:
      return "png16";
    case DepthImageFormat::kKinectPgmLE:
      return "kinect-pgm-le";
    case DepthImageFormat::kKinectPgm:
      return "kinect-pgm";
    case DepthImageFormat::kSunRgbd:
      return "sun-rgbd";
  }
  return "?";
}

}  // namespace hdr3d

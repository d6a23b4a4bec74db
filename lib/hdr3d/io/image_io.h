#pragma once
// Decoders for what real cameras and datasets write: colour images and raw depth images.

#include <opencv2/core/mat.hpp>
#include <string>

namespace hdr3d {

// How a depth image stores its raw codes.
enum class DepthImageFormat {
  kPng16,        // 16-bit PNG/TIFF/PGM of codes as stored (OpenNI mm, TUM x5000, ...)
  kKinectPgmLE,  // Kinect v1 raw 11-bit disparity in a P5 PGM, little-endian (NYU Depth v2)
  kKinectPgm,    // Kinect v1 raw 11-bit disparity in a standard (big-endian) 16-bit PGM
  kSunRgbd,      // SUN RGB-D: 16-bit with bits rotated, mm = (v >> 3) | (v << 13)
};

// Parses a format name as used on command lines: png16, kinect-pgm-le, kinect-pgm, sun-rgbd.
// Throws InputError naming `option` otherwise.
DepthImageFormat ParseDepthImageFormat(const std::string& name, const std::string& option);
const char* ToString(DepthImageFormat format);

// Colour (or grey) image, 8- or 16-bit, 1 or 3 channels in OpenCV's B, G, R order (an alpha
// channel is dropped). PNG, JPEG, TIFF, PPM/PGM and the other formats OpenCV decodes.
cv::Mat ReadColourImage(const std::string& path);
cv::Mat DecodeColourImage(const std::string& bytes, const std::string& source);

// Raw 16-bit depth codes, byte order and bit layout undone per `format`. For the Kinect
// formats, codes above 2047 are refused (with a hint about the byte order).
cv::Mat1w ReadRawDepthImage(const std::string& path, DepthImageFormat format);
cv::Mat1w DecodeRawDepthImage(const std::string& bytes, DepthImageFormat format,
                              const std::string& source);

// Checks, before any work, that `path` names a format WriteImage can encode (by its extension:
// .png, .tif, .jpg, .ppm, ...). Throws InputError naming `path` otherwise, and for "-": an image's
// format is chosen by its file name, which standard output does not have.
void CheckImageOutputName(const std::string& path);

// Writes any image cv::imwrite can encode, atomically, in the format its extension names.
// Throws RuntimeError on failure (an extension no encoder takes included: tools check names
// first, with CheckImageOutputName).
void WriteImage(const std::string& path, const cv::Mat& image);

}  // namespace hdr3d

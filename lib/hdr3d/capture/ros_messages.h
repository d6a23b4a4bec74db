#pragma once
// The ROS 1 messages an RGB-D recording holds, deserialised from their wire format (ROS
// serialisation: little-endian, strings and variable arrays prefixed by a uint32 length; no file
// I/O): sensor_msgs/Image, sensor_msgs/CompressedImage, sensor_msgs/CameraInfo, and
// diagnostic_msgs/KeyValue (how RealSense recordings carry per-frame metadata such as
// "Actual Exposure"). Each Decode* checks the message's md5sum against the type's when given one
// and throws InputError naming `source` for a message that is short, long or malformed.

#include <array>
#include <cstdint>
#include <opencv2/core/mat.hpp>
#include <string>
#include <vector>

#include "hdr3d/camera/camera_model.h"

namespace hdr3d::ros {

// The md5sums of the message definitions (as rosmsg md5 prints them).
inline constexpr char kImageType[] = "sensor_msgs/Image";
inline constexpr char kImageMd5[] = "060021388200f6f0f447d0fcd9c64743";
inline constexpr char kCompressedImageType[] = "sensor_msgs/CompressedImage";
inline constexpr char kCompressedImageMd5[] = "8f7a12909da2c9d3332d540a0977563f";
inline constexpr char kCameraInfoType[] = "sensor_msgs/CameraInfo";
inline constexpr char kCameraInfoMd5[] = "c9a58c1b0b154e0e6da7578cb991d214";
inline constexpr char kKeyValueType[] = "diagnostic_msgs/KeyValue";
inline constexpr char kKeyValueMd5[] = "cf57fdc6617a881a88c16e768132149c";

struct Header {
  uint32_t seq = 0;
  uint64_t stamp_ns = 0;
  std::string frame_id;
};

struct Image {
  Header header;
  uint32_t height = 0, width = 0;
  std::string encoding;  // "rgb8", "bgr8", "mono16", "16UC1", "32FC1", ...
  bool big_endian = false;
  uint32_t step = 0;  // bytes per row
  std::string data;
};

struct CompressedImage {
  Header header;
  std::string format;  // "jpeg", "png", "rgb8; jpeg compressed bgr8", "16UC1; compressedDepth"
  std::string data;
};

struct CameraInfo {
  Header header;
  uint32_t height = 0, width = 0;
  std::string distortion_model;
  std::vector<double> d;
  std::array<double, 9> k{}, r{};
  std::array<double, 12> p{};
  uint32_t binning_x = 0, binning_y = 0;
  uint32_t roi_x = 0, roi_y = 0, roi_height = 0, roi_width = 0;
  bool roi_do_rectify = false;
};

struct KeyValue {
  std::string key, value;
};

Image DecodeImage(const std::string& bytes, const std::string& source);
CompressedImage DecodeCompressedImage(const std::string& bytes, const std::string& source);
CameraInfo DecodeCameraInfo(const std::string& bytes, const std::string& source);
KeyValue DecodeKeyValue(const std::string& bytes, const std::string& source);

// What an image encoding holds: colour (8 or 16 bits per channel), or one channel (mono, depth).
enum class ImageKind { kColour, kOneChannel, kUnsupported };
ImageKind KindOfEncoding(const std::string& encoding);

// The image as OpenCV holds it: colour as BGR (CV_8UC3 / CV_16UC3; alpha dropped, Bayer
// demosaiced), one channel as CV_8UC1 / CV_16UC1 / CV_32FC1, host byte order. Throws InputError
// for an encoding it does not know or data that does not fill height x step.
cv::Mat ImageToMat(const Image& image, const std::string& source);

// The camera model of a CameraInfo (K, and D for plumb_bob / rational_polynomial with k4..k6 = 0;
// ROS's binning and ROI must be the full image). Validated.
CameraModel CameraModelOf(const CameraInfo& info, const std::string& source);

}  // namespace hdr3d::ros

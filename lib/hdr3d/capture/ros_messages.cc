#include "hdr3d/capture/ros_messages.h"

#include <algorithm>
#include <cstring>
#include <opencv2/imgproc.hpp>

#include "hdr3d/core/error.h"
#include "hdr3d/io/camera_formats.h"

namespace hdr3d::ros {
namespace {

// Reads the ROS wire format from a message's bytes.
class Wire {
 public:
  Wire(const std::string& bytes, const std::string& source, const char* type)
      : bytes_(bytes), source_(source), type_(type) {}

  void Need(size_t n, const char* field) {
    if (n > bytes_.size() - pos_) {
      throw InputError(source_, field,
                       std::string("a ") + type_ + " message that ends inside this field");
    }
  }
  template <typename T>
  T Pod(const char* field) {
    Need(sizeof(T), field);
    T v;
    std::memcpy(&v, bytes_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
    return v;
  }
  std::string Bytes(const char* field) {
    const uint32_t n = Pod<uint32_t>(field);
    Need(n, field);
    std::string s = bytes_.substr(pos_, n);
    pos_ += n;
    return s;
  }
  std::vector<double> Doubles(const char* field) {
    const uint32_t n = Pod<uint32_t>(field);
    if (n > (bytes_.size() - pos_) / 8) Need(size_t{n} * 8, field);
    std::vector<double> v(n);
    for (uint32_t i = 0; i < n; ++i) v[i] = Pod<double>(field);
    return v;
  }
  Header ReadHeader() {
    Header h;
    h.seq = Pod<uint32_t>("header.seq");
    const uint32_t sec = Pod<uint32_t>("header.stamp"), nsec = Pod<uint32_t>("header.stamp");
    h.stamp_ns = uint64_t{sec} * 1000000000u + nsec;
    h.frame_id = Bytes("header.frame_id");
    return h;
  }
  void End() {
    if (pos_ != bytes_.size()) {
      throw InputError(source_, std::string("a ") + type_ + " message with " +
                                    std::to_string(bytes_.size() - pos_) +
                                    " bytes after its last field (another message type?)");
    }
  }

 private:
  const std::string& bytes_;
  const std::string& source_;
  const char* type_;
  size_t pos_ = 0;
};

}  // namespace

Image DecodeImage(const std::string& bytes, const std::string& source) {
  Wire w(bytes, source, kImageType);
  Image m;
  m.header = w.ReadHeader();
  m.height = w.Pod<uint32_t>("height");
  m.width = w.Pod<uint32_t>("width");
  m.encoding = w.Bytes("encoding");
  m.big_endian = w.Pod<uint8_t>("is_bigendian") != 0;
  m.step = w.Pod<uint32_t>("step");
  m.data = w.Bytes("data");
  w.End();
  return m;
}

CompressedImage DecodeCompressedImage(const std::string& bytes, const std::string& source) {
  Wire w(bytes, source, kCompressedImageType);
  CompressedImage m;
  m.header = w.ReadHeader();
  m.format = w.Bytes("format");
  m.data = w.Bytes("data");
  w.End();
  return m;
}

CameraInfo DecodeCameraInfo(const std::string& bytes, const std::string& source) {
  Wire w(bytes, source, kCameraInfoType);
  CameraInfo m;
  m.header = w.ReadHeader();
  m.height = w.Pod<uint32_t>("height");
  m.width = w.Pod<uint32_t>("width");
  m.distortion_model = w.Bytes("distortion_model");
  m.d = w.Doubles("D");
  for (double& v : m.k) v = w.Pod<double>("K");
  for (double& v : m.r) v = w.Pod<double>("R");
  for (double& v : m.p) v = w.Pod<double>("P");
  m.binning_x = w.Pod<uint32_t>("binning_x");
  m.binning_y = w.Pod<uint32_t>("binning_y");
  m.roi_x = w.Pod<uint32_t>("roi.x_offset");
  m.roi_y = w.Pod<uint32_t>("roi.y_offset");
  m.roi_height = w.Pod<uint32_t>("roi.height");
  m.roi_width = w.Pod<uint32_t>("roi.width");
  m.roi_do_rectify = w.Pod<uint8_t>("roi.do_rectify") != 0;
  w.End();
  return m;
}

KeyValue DecodeKeyValue(const std::string& bytes, const std::string& source) {
  Wire w(bytes, source, kKeyValueType);
  KeyValue m;
  m.key = w.Bytes("key");
  m.value = w.Bytes("value");
  w.End();
  return m;
}

namespace {

struct EncodingInfo {
  const char* name;
  int type;    // OpenCV type of the data as stored
  int to_bgr;  // cv::cvtColor code to BGR, or -1 (already BGR or one channel)
  bool colour;
};

// sensor_msgs/image_encodings.h's names hdr3d reads.
constexpr EncodingInfo kEncodings[] = {
    {"rgb8", CV_8UC3, cv::COLOR_RGB2BGR, true},
    {"bgr8", CV_8UC3, -1, true},
    {"rgba8", CV_8UC4, cv::COLOR_RGBA2BGR, true},
    {"bgra8", CV_8UC4, cv::COLOR_BGRA2BGR, true},
    {"rgb16", CV_16UC3, cv::COLOR_RGB2BGR, true},
    {"bgr16", CV_16UC3, -1, true},
    {"rgba16", CV_16UC4, cv::COLOR_RGBA2BGR, true},
    {"bgra16", CV_16UC4, cv::COLOR_BGRA2BGR, true},
    {"bayer_rggb8", CV_8UC1, cv::COLOR_BayerBG2BGR, true},  // OpenCV names the 2x2 block by its
    {"bayer_bggr8", CV_8UC1, cv::COLOR_BayerRG2BGR, true},  // second row's middle pixels
    {"bayer_gbrg8", CV_8UC1, cv::COLOR_BayerGR2BGR, true},
    {"bayer_grbg8", CV_8UC1, cv::COLOR_BayerGB2BGR, true},
    {"8UC3", CV_8UC3, -1, true},
    {"mono8", CV_8UC1, -1, false},
    {"8UC1", CV_8UC1, -1, false},
    {"mono16", CV_16UC1, -1, false},
    {"16UC1", CV_16UC1, -1, false},
    {"32FC1", CV_32FC1, -1, false},
};

const EncodingInfo* FindEncoding(const std::string& name) {
  for (const EncodingInfo& e : kEncodings) {
    if (name == e.name) return &e;
  }
  return nullptr;
}

}  // namespace

ImageKind KindOfEncoding(const std::string& encoding) {
  const EncodingInfo* e = FindEncoding(encoding);
  if (e == nullptr) return ImageKind::kUnsupported;
  return e->colour ? ImageKind::kColour : ImageKind::kOneChannel;
}

cv::Mat ImageToMat(const Image& image, const std::string& source) {
  const EncodingInfo* e = FindEncoding(image.encoding);
  if (e == nullptr) {
    std::string names;
    for (const EncodingInfo& k : kEncodings)
      names += std::string(names.empty() ? "" : ", ") + k.name;
    throw InputError(source, "encoding",
                     "'" + image.encoding + "' is not an encoding hdr3d reads (" + names + ")");
  }
  if (image.width == 0 || image.height == 0 || image.width > 100000 || image.height > 100000) {
    throw InputError(source, "width",
                     "an image of " + std::to_string(image.width) + "x" +
                         std::to_string(image.height) + " pixels");
  }
  const size_t row_bytes = size_t{image.width} * CV_ELEM_SIZE(e->type);
  if (image.step < row_bytes || image.data.size() / image.step < image.height) {
    throw InputError(source, "data",
                     std::to_string(image.data.size()) + " bytes for " +
                         std::to_string(image.height) + " rows of step " +
                         std::to_string(image.step) + " (" + image.encoding + ", " +
                         std::to_string(image.width) + " pixels wide)");
  }
  cv::Mat stored(static_cast<int>(image.height), static_cast<int>(image.width), e->type);
  for (uint32_t y = 0; y < image.height; ++y) {
    std::memcpy(stored.ptr(static_cast<int>(y)), image.data.data() + size_t{y} * image.step,
                row_bytes);
  }
  const size_t channel_bytes = CV_ELEM_SIZE1(e->type);
  if (image.big_endian && channel_bytes > 1) {  // hosts are little-endian
    const size_t n = stored.total() * stored.channels();
    uint8_t* p = stored.data;
    for (size_t i = 0; i < n; ++i, p += channel_bytes) std::reverse(p, p + channel_bytes);
  }
  if (e->to_bgr < 0) return stored;
  cv::Mat bgr;
  cv::cvtColor(stored, bgr, e->to_bgr);
  return bgr;
}

CameraModel CameraModelOf(const CameraInfo& info, const std::string& source) {
  if ((info.binning_x > 1 || info.binning_y > 1) ||
      (info.roi_width != 0 && (info.roi_width != info.width || info.roi_height != info.height))) {
    throw InputError(source, "binning_x",
                     "a camera_info with binning or a region of interest (hdr3d takes the full "
                     "image)");
  }
  if (!info.distortion_model.empty() && info.distortion_model != "plumb_bob" &&
      info.distortion_model != "rational_polynomial") {
    throw InputError(
        source, "distortion_model",
        "'" + info.distortion_model + "' is not supported (plumb_bob: k1 k2 p1 p2 k3)");
  }
  return CameraModelFromMatrix(static_cast<int>(info.width), static_cast<int>(info.height),
                               info.k.data(), info.d, source);
}

}  // namespace hdr3d::ros

#include "hdr3d/io/image_io.h"

#include <cstdint>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "hdr3d/core/error.h"
#include "hdr3d/io/atomic_file.h"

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

namespace {

// A PNG must be a signature and a chain of complete chunks ending in IEND. libpng, inside
// OpenCV, prints its own "libpng error: ..." line on stderr for a truncated file before OpenCV
// gives up; checking the chunk chain first keeps the tool's error the only line.
void CheckPngChunks(const std::string& bytes, const std::string& source) {
  static const char kSignature[8] = {'\x89', 'P', 'N', 'G', '\r', '\n', '\x1a', '\n'};
  if (bytes.size() < 8 || bytes.compare(0, 8, kSignature, 8) != 0) return;  // not a PNG
  size_t at = 8;
  while (true) {
    if (bytes.size() - at < 12) {
      throw InputError(source,
                       "cannot decode image (truncated PNG: the file ends before its IEND chunk)");
    }
    const auto* u = reinterpret_cast<const unsigned char*>(bytes.data() + at);
    const uint64_t length =
        (uint64_t{u[0]} << 24) | (uint64_t{u[1]} << 16) | (uint64_t{u[2]} << 8) | uint64_t{u[3]};
    if (length > bytes.size() - at - 12) {
      throw InputError(source,
                       "cannot decode image (truncated PNG: the file ends before its IEND chunk)");
    }
    if (bytes.compare(at + 4, 4, "IEND") == 0) return;
    at += 12 + length;
  }
}

cv::Mat Decode(const std::string& bytes, int flags, const std::string& source) {
  if (bytes.empty()) throw InputError(source, "file is empty");
  CheckPngChunks(bytes, source);
  cv::Mat image;
  try {
    image = cv::imdecode(
        cv::Mat(1, static_cast<int>(bytes.size()), CV_8U, const_cast<char*>(bytes.data())), flags);
  } catch (const cv::Exception& e) {
    throw InputError(source, "cannot decode image: " + e.err);
  }
  if (image.empty()) throw InputError(source, "cannot decode image (unknown format or corrupt)");
  return image;
}

}  // namespace

cv::Mat DecodeColourImage(const std::string& bytes, const std::string& source) {
  // EXIF orientation is ignored: a calibrated camera's pixels must stay where the sensor put them.
  cv::Mat image = Decode(
      bytes, cv::IMREAD_ANYDEPTH | cv::IMREAD_ANYCOLOR | cv::IMREAD_IGNORE_ORIENTATION, source);
  if (image.depth() != CV_8U && image.depth() != CV_16U) {
    throw InputError(source, "colour images must be 8- or 16-bit integer");
  }
  if (image.channels() == 4) cv::cvtColor(image, image, cv::COLOR_BGRA2BGR);
  if (image.channels() != 1 && image.channels() != 3) {
    throw InputError(source, "colour images must have 1 or 3 channels");
  }
  return image;
}

cv::Mat ReadColourImage(const std::string& path) {
  return DecodeColourImage(ReadFileBytes(path), path);
}

cv::Mat1w DecodeRawDepthImage(const std::string& bytes, DepthImageFormat format,
                              const std::string& source) {
  cv::Mat image = Decode(bytes, cv::IMREAD_UNCHANGED, source);
  if (image.type() != CV_16UC1) {
    throw InputError(source, "depth images must be single-channel 16-bit (got " +
                                 std::to_string(image.channels()) + " channel(s), " +
                                 std::to_string(8 * image.elemSize1()) + "-bit)");
  }
  cv::Mat1w raw = image;
  switch (format) {
    case DepthImageFormat::kPng16:
      break;
    case DepthImageFormat::kKinectPgmLE:
    case DepthImageFormat::kKinectPgm: {
      if (format == DepthImageFormat::kKinectPgmLE) {
        // OpenCV decodes 16-bit PGM as big-endian (the PGM standard); NYU wrote little-endian.
        for (int y = 0; y < raw.rows; ++y) {
          uint16_t* row = raw[y];
          for (int x = 0; x < raw.cols; ++x)
            row[x] = static_cast<uint16_t>((row[x] << 8) | (row[x] >> 8));
        }
      }
      double lo, hi;
      cv::minMaxLoc(raw, &lo, &hi);
      if (hi > 2047) {
        throw InputError(source, "raw Kinect disparity must be 0..2047, found " +
                                     std::to_string(static_cast<int>(hi)) +
                                     " (wrong byte order? try the other kinect-pgm format)");
      }
      break;
    }
    case DepthImageFormat::kSunRgbd:
      for (int y = 0; y < raw.rows; ++y) {
        uint16_t* row = raw[y];
        for (int x = 0; x < raw.cols; ++x)
          row[x] = static_cast<uint16_t>((row[x] >> 3) | (row[x] << 13));
      }
      break;
  }
  return raw;
}

cv::Mat1w ReadRawDepthImage(const std::string& path, DepthImageFormat format) {
  return DecodeRawDepthImage(ReadFileBytes(path), format, path);
}

DepthMap DecodeDepth(const cv::Mat1w& raw, const DepthModel& model) {
  // One table lookup per pixel: distance and certainty of every possible code.
  std::vector<float> distance(65536), certainty(65536);
  for (uint32_t code = 0; code < 65536; ++code) {
    distance[code] = model.DistanceM(code);
    certainty[code] = distance[code] > 0 ? model.Certainty(distance[code]) : 0.0f;
    if (!(certainty[code] > 0)) distance[code] = certainty[code] = 0;
  }
  DepthMap depth;
  depth.depth_m.create(raw.size());
  depth.certainty.create(raw.size());
  depth.model = model.Describe();
  for (int y = 0; y < raw.rows; ++y) {
    const uint16_t* in = raw[y];
    float* z = depth.depth_m[y];
    float* c = depth.certainty[y];
    for (int x = 0; x < raw.cols; ++x) {
      z[x] = distance[in[x]];
      c[x] = certainty[in[x]];
    }
  }
  return depth;
}

void WriteImage(const std::string& path, const cv::Mat& image) {
  AtomicOutput out(path);
  bool ok = false;
  try {
    ok = cv::imwrite(out.temp_path(), image);
  } catch (const cv::Exception& e) {
    throw RuntimeError(path, "cannot write image: " + e.err);
  }
  if (!ok) throw RuntimeError(path, "cannot write image (unsupported extension or disk full)");
  out.Commit();
}

}  // namespace hdr3d

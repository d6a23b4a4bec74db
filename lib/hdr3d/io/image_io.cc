#include "hdr3d/io/image_io.h"

#include <array>
#include <cctype>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <mutex>
#include <new>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <vector>

#include "hdr3d/core/error.h"
#include "hdr3d/io/atomic_file.h"

namespace hdr3d {

namespace {

constexpr char kPngSignature[8] = {'\x89', 'P', 'N', 'G', '\r', '\n', '\x1a', '\n'};

// Images larger than any depth or colour camera makes (and than hdr3d's tools need); OpenCV's own
// limit is 2^30 pixels.
constexpr uint64_t kMaxImagePixels = uint64_t{1} << 26;  // 67 M pixels, e.g. 8192 x 8192

// `len` bytes from `p` as a big-endian unsigned number.
uint64_t BigEndian(const unsigned char* p, int len) {
  uint64_t v = 0;
  for (int i = 0; i < len; ++i) v = (v << 8) | p[i];
  return v;
}

uint32_t Crc32(const unsigned char* data, size_t n) {
  static const auto table = [] {
    std::array<uint32_t, 256> t{};
    for (uint32_t i = 0; i < 256; ++i) {
      uint32_t c = i;
      for (int k = 0; k < 8; ++k) c = (c & 1) != 0 ? 0xEDB88320u ^ (c >> 1) : c >> 1;
      t[i] = c;
    }
    return t;
  }();
  uint32_t crc = 0xFFFFFFFFu;
  for (size_t i = 0; i < n; ++i) crc = table[(crc ^ data[i]) & 0xFFu] ^ (crc >> 8);
  return crc ^ 0xFFFFFFFFu;
}

// A PNG must be a signature and a chain of complete chunks ending in IEND. libpng, inside
// OpenCV, prints its own "libpng error: ..." line on stderr for a truncated file before OpenCV
// gives up; checking the chunk chain first keeps the tool's error the only line.
void CheckPngChunks(const std::string& bytes, const std::string& source) {
  if (bytes.size() < 8 || bytes.compare(0, 8, kPngSignature, 8) != 0) return;  // not a PNG
  size_t at = 8;
  while (true) {
    if (bytes.size() - at < 12) {
      throw InputError(source,
                       "cannot decode image (truncated PNG: the file ends before its IEND chunk)");
    }
    const auto* u = reinterpret_cast<const unsigned char*>(bytes.data() + at);
    const uint64_t length = BigEndian(u, 4);
    if (length > bytes.size() - at - 12) {
      throw InputError(source,
                       "cannot decode image (truncated PNG: the file ends before its IEND chunk)");
    }
    // A damaged chunk makes libpng print "libpng error: ...: CRC error" too (found by fuzzing).
    if (Crc32(u + 4, 4 + static_cast<size_t>(length)) != BigEndian(u + 8 + length, 4)) {
      throw InputError(source, "cannot decode image (corrupt PNG: chunk '" +
                                   bytes.substr(at + 4, 4) + "' fails its CRC)");
    }
    if (bytes.compare(at + 4, 4, "IEND") == 0) return;
    at += 12 + length;
  }
}

// OpenCV's PNM reader prints its own "imdecode_(''): can't read ..." line on stderr for a bad
// header or short data (found by fuzzing): check a PBM/PGM/PPM's header and size first (a plain,
// ASCII one needs at least one character per sample).
void CheckPnm(const std::string& bytes, const std::string& source) {
  if (bytes.size() < 3 || bytes[0] != 'P' || bytes[1] < '1' || bytes[1] > '6') return;
  const int kind = bytes[1] - '0';
  size_t at = 2;
  auto fail = [&](const std::string& why) {
    throw InputError(source, "cannot decode image (PNM " + why + ")");
  };
  auto number = [&]() {
    for (;;) {  // white space and comments
      while (at < bytes.size() && std::isspace(static_cast<unsigned char>(bytes[at]))) ++at;
      if (at < bytes.size() && bytes[at] == '#') {
        while (at < bytes.size() && bytes[at] != '\n' && bytes[at] != '\r') ++at;
      } else {
        break;
      }
    }
    uint64_t v = 0;
    const size_t start = at;
    while (at < bytes.size() && std::isdigit(static_cast<unsigned char>(bytes[at])) &&
           at - start < 10) {
      v = v * 10 + static_cast<uint64_t>(bytes[at++] - '0');
    }
    if (at == start || v == 0) fail("header: expected a positive number");
    return v;
  };
  const uint64_t w = number(), h = number(), maxval = kind == 1 || kind == 4 ? 1 : number();
  if (maxval > 65535) fail("maximum value above 65535");
  if (w > kMaxImagePixels || h > kMaxImagePixels || w * h > kMaxImagePixels) {
    fail("header declares " + std::to_string(w) + " x " + std::to_string(h) + " pixels");
  }
  if (at >= bytes.size() || !std::isspace(static_cast<unsigned char>(bytes[at]))) {
    fail("header: no white space before the pixels");
  }
  ++at;
  const uint64_t channels = kind == 3 || kind == 6 ? 3 : 1;
  const uint64_t depth = kind <= 3 ? 1 : maxval > 255 ? 2 : 1;
  const uint64_t need = kind == 4 ? (w + 7) / 8 * h : w * h * channels * depth;
  if (need > bytes.size() - at) fail("data is truncated");
}

// The formats hdr3d reads images in, by their first bytes. Anything else OpenCV would hand to
// GDAL through a temporary file in /tmp, whose hundreds of drivers print on stderr and may abort
// (GDAL's DICOM driver asserted on 100 bytes beginning "\x89P"; found by fuzzing). A JPEG must
// also end: libjpeg decodes a truncated one "successfully", its missing rows grey, and only
// prints a warning.
void CheckImageFormat(const std::string& bytes, const std::string& source) {
  auto starts = [&](const char* magic, size_t n) {
    return bytes.size() >= n && bytes.compare(0, n, magic, n) == 0;
  };
  const bool pnm = bytes.size() >= 3 && bytes[0] == 'P' && bytes[1] >= '1' && bytes[1] <= '7' &&
                   std::isspace(static_cast<unsigned char>(bytes[2]));
  const bool webp = starts("RIFF", 4) && bytes.size() >= 12 && bytes.compare(8, 4, "WEBP") == 0;
  if (starts("\xFF\xD8\xFF", 3)) {
    const size_t scan = bytes.rfind("\xFF\xDA");
    if (scan == std::string::npos || bytes.find("\xFF\xD9", scan) == std::string::npos) {
      throw InputError(source, "cannot decode image (truncated JPEG: no end-of-image marker)");
    }
  } else if (!starts(kPngSignature, 8) && !starts("II*\0", 4) && !starts("MM\0*", 4) &&
             !starts("BM", 2) && !pnm && !webp) {
    throw InputError(source, "cannot decode image (not a PNG, JPEG, TIFF, PNM, BMP or WebP file)");
  }
}

// The size a PNG, BMP, JPEG, WebP or TIFF header declares, checked against kMaxImagePixels
// before OpenCV allocates for it (a 50-byte BMP declaring 12808 x 44288 pixels made it allocate
// 1.7 GB; found by fuzzing); an uncompressed BMP must also hold the pixels it declares. PNM sizes
// are checked by CheckPnm. A TIFF's compressed strips may all be one small strip (a 6.6 MB TIFF
// decoded to 400 M pixels, 3.9 GB), and OpenCV 4.6 holds TIFF only to its own 2^30 pixels
// (OPENCV_IO_MAX_IMAGE_PIXELS is read once as the library loads, before a tool could set it):
// the ImageWidth and ImageLength of its first directory, the one cv::imdecode reads, are checked
// here.
void CheckImageSize(const std::string& bytes, const std::string& source) {
  const auto* u = reinterpret_cast<const unsigned char*>(bytes.data());
  const size_t n = bytes.size();
  auto be = [&](size_t at, int len) { return BigEndian(u + at, len); };
  auto le = [&](size_t at, int len) {
    uint64_t v = 0;
    for (int i = len - 1; i >= 0; --i) v = (v << 8) | u[at + i];
    return v;
  };
  uint64_t w = 0, h = 0;
  if (n >= 24 && bytes.compare(0, 8, kPngSignature, 8) == 0) {
    w = be(16, 4), h = be(20, 4);
  } else if (n >= 34 && u[0] == 'B' && u[1] == 'M') {
    const uint64_t header = le(14, 4);
    if (header == 12) {  // OS/2 BITMAPCOREHEADER: 16-bit sizes
      w = le(18, 2), h = le(20, 2);
    } else {
      const auto sw = static_cast<int32_t>(le(18, 4)), sh = static_cast<int32_t>(le(22, 4));
      w = static_cast<uint64_t>(std::abs(int64_t{sw})),
      h = static_cast<uint64_t>(std::abs(int64_t{sh}));
      const uint64_t bpp = le(28, 2), compression = le(30, 4), offset = le(10, 4);
      if (compression == 0 && w <= kMaxImagePixels && h <= kMaxImagePixels) {
        const uint64_t row = (w * bpp + 31) / 32 * 4;
        if (offset > n || row * h > n - offset) {
          throw InputError(source, "cannot decode image (truncated BMP: " + std::to_string(w) +
                                       " x " + std::to_string(h) + " pixels need " +
                                       std::to_string(row * h) + " bytes)");
        }
      }
    }
  } else if (n >= 4 && u[0] == 0xFF && u[1] == 0xD8) {
    // The first start-of-frame marker (SOF0..SOF15 but DHT, JPG, DAC) carries the size.
    size_t at = 2;
    while (at + 9 <= n) {
      if (u[at] != 0xFF) {  // bytes between segments, which libjpeg skips (with a warning)
        ++at;
        continue;
      }
      const int marker = u[at + 1];
      if (marker == 0xFF) {
        ++at;
        continue;
      }
      if (marker >= 0xC0 && marker <= 0xCF && marker != 0xC4 && marker != 0xC8 && marker != 0xCC) {
        h = be(at + 5, 2), w = be(at + 7, 2);
        break;
      }
      if (marker == 0xD8 || (marker >= 0xD0 && marker <= 0xD7) || marker == 0x01) {
        at += 2;
        continue;
      }
      at += 2 + be(at + 2, 2);
    }
  } else if (n >= 8 &&
             (bytes.compare(0, 4, "II*\0", 4) == 0 || bytes.compare(0, 4, "MM\0*", 4) == 0)) {
    const bool little = u[0] == 'I';
    auto get = [&](size_t at, int len) { return little ? le(at, len) : be(at, len); };
    const uint64_t ifd = get(4, 4);
    if (ifd < 8 || ifd > n - 2) {
      throw InputError(source, "cannot decode image (truncated TIFF: its first directory at byte " +
                                   std::to_string(ifd) + " is not in the file)");
    }
    const uint64_t entries = get(ifd, 2);
    if (entries * 12 > n - ifd - 2) {
      throw InputError(source, "cannot decode image (truncated TIFF: its first directory of " +
                                   std::to_string(entries) + " entries ends after the file)");
    }
    for (uint64_t e = 0; e < entries; ++e) {
      const size_t at = static_cast<size_t>(ifd + 2 + 12 * e);
      const uint64_t tag = get(at, 2), type = get(at + 2, 2);
      if (tag != 256 && tag != 257) continue;  // ImageWidth, ImageLength
      // SHORT or LONG (the TIFF 6.0 types of both tags); libtiff refuses any other.
      const uint64_t value = type == 3 ? get(at + 8, 2) : type == 4 ? get(at + 8, 4) : 0;
      (tag == 256 ? w : h) = value;
    }
  } else if (n >= 30 && bytes.compare(0, 4, "RIFF") == 0 && bytes.compare(8, 4, "WEBP") == 0) {
    if (bytes.compare(12, 4, "VP8 ") == 0) {
      w = le(26, 2) & 0x3FFF, h = le(28, 2) & 0x3FFF;
    } else if (bytes.compare(12, 4, "VP8L") == 0 && n >= 25) {
      const uint64_t b = le(21, 4);
      w = (b & 0x3FFF) + 1, h = ((b >> 14) & 0x3FFF) + 1;
    } else if (bytes.compare(12, 4, "VP8X") == 0) {
      w = le(24, 3) + 1, h = le(27, 3) + 1;
    }
  }
  if (w > kMaxImagePixels || h > kMaxImagePixels || w * h > kMaxImagePixels) {
    throw InputError(source, "cannot decode image (its header declares " + std::to_string(w) +
                                 " x " + std::to_string(h) + " pixels; at most " +
                                 std::to_string(kMaxImagePixels) + " are read)");
  }
}

cv::Mat Decode(const std::string& bytes, int flags, const std::string& source) {
  if (bytes.empty()) throw InputError(source, "file is empty");
  CheckImageFormat(bytes, source);
  CheckImageSize(bytes, source);
  CheckPngChunks(bytes, source);
  CheckPnm(bytes, source);
  cv::Mat image;
  // cv::imdecode prints "imdecode_(''): can't read data: <OpenCV's exception text>" on std::cerr
  // when a decoder fails inside (libtiff on a corrupt strip, an allocation), then returns an
  // empty image: that line is taken off stderr here (the error below names the file instead).
  static std::mutex cerr_mutex;
  std::lock_guard<std::mutex> lock(cerr_mutex);
  std::ostringstream opencv_said;
  struct Restore {
    std::streambuf* old;
    ~Restore() { std::cerr.rdbuf(old); }
  } restore{std::cerr.rdbuf(opencv_said.rdbuf())};
  try {
    image = cv::imdecode(
        cv::Mat(1, static_cast<int>(bytes.size()), CV_8U, const_cast<char*>(bytes.data())), flags);
  } catch (const cv::Exception& e) {
    if (e.code == cv::Error::StsNoMem) throw RuntimeError(source, "out of memory decoding image");
    throw InputError(source, "cannot decode image: " + e.err);
  } catch (const std::bad_alloc&) {
    throw RuntimeError(source, "out of memory decoding image");
  }
  if (image.empty()) {
    const std::string said = opencv_said.str();
    if (said.find("Failed to allocate") != std::string::npos ||
        said.find("Insufficient memory") != std::string::npos ||
        said.find("bad_alloc") != std::string::npos) {
      throw RuntimeError(source, "out of memory decoding image");
    }
    throw InputError(source, "cannot decode image (unknown format or corrupt)");
  }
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

void CheckImageOutputName(const std::string& path) {
  if (path == "-") {
    throw InputError(path,
                     "an image's format is chosen by the extension of its file name, which "
                     "standard output has not: name a file (e.g. out.png)");
  }
  const std::string ext = std::filesystem::path(path).extension().string();
  bool ok = false;
  try {
    ok = !ext.empty() && cv::haveImageWriter("x" + ext);
  } catch (const cv::Exception&) {
  }
  if (!ok) {
    throw InputError(path, ext.empty() ? "no extension to choose the image format by (e.g. .png)"
                                       : "no image encoder for extension '" + ext + "'");
  }
}

void WriteImage(const std::string& path, const cv::Mat& image) {
  // Encoded in memory, then written by WriteFileAtomically, which checks every write: the
  // encoders inside cv::imwrite do not see a full disk (libpng's buffered fwrite fails at
  // fclose, unchecked), so imwrite reported success and an empty PNG was renamed into place
  // (found by the full-disk cases of tool_robustness_test).
  const std::string ext = std::filesystem::path(path).extension().string();
  std::vector<uchar> encoded;
  bool ok = false;
  try {
    ok = !ext.empty() && cv::imencode(ext, image, encoded);
  } catch (const cv::Exception& e) {
    throw RuntimeError(path, "cannot write image: " + e.err);
  }
  if (!ok) throw RuntimeError(path, "cannot write image (unsupported extension)");
  WriteFileAtomically(path, std::string(encoded.begin(), encoded.end()));
}

}  // namespace hdr3d

#include "hdr3d/io/exr_io.h"

#include <OpenEXR/IexBaseExc.h>
#include <OpenEXR/ImfAttribute.h>
#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfIO.h>
#include <OpenEXR/ImfInputFile.h>
#include <OpenEXR/ImfIntAttribute.h>
#include <OpenEXR/ImfOutputFile.h>
#include <OpenEXR/ImfStringAttribute.h>
#include <OpenEXR/ImfTileDescriptionAttribute.h>

#include <algorithm>
#include <cstring>
#include <map>
#include <memory>
#include <new>
#include <opencv2/core.hpp>
#include <optional>

#include "hdr3d/core/error.h"
#include "hdr3d/io/atomic_file.h"

namespace hdr3d {
namespace {

constexpr const char* kFormatAttribute = "hdr3d_format";
constexpr const char* kVersionAttribute = "hdr3d_version";
constexpr const char* kModelAttribute = "hdr3d_depth_model";

// Reads an EXR held in memory (the file readers load the bytes first so that the same code path
// serves files, fuzzers and tests).
class MemoryIStream : public Imf::IStream {
 public:
  MemoryIStream(const std::string& bytes, const std::string& name)
      : Imf::IStream(name.c_str()), bytes_(bytes) {}
  bool read(char c[], int n) override {
    if (n < 0 || position_ > bytes_.size() ||
        static_cast<uint64_t>(n) > bytes_.size() - position_) {
      throw IEX_NAMESPACE::InputExc("unexpected end of file");
    }
    std::memcpy(c, bytes_.data() + position_, static_cast<size_t>(n));
    position_ += static_cast<uint64_t>(n);
    return position_ < bytes_.size();
  }
  uint64_t tellg() override { return position_; }
  void seekg(uint64_t position) override { position_ = position; }
  void clear() override {}

 private:
  const std::string& bytes_;
  uint64_t position_ = 0;
};

Imf::Header MakeHeader(int width, int height, const char* format, ExrCompression compression) {
  Imf::Header header(width, height);
  // Lossless ZIP at zlib level 1 (read by every EXR reader). On a Kinect-like VGA depth frame
  // (bench/foundation_bench.cc): 30 ms to write, 0.9 MB; PIZ 21 ms, 1.1 MB; none 5 ms, 2.5 MB.
  header.compression() =
      compression == ExrCompression::kNone ? Imf::NO_COMPRESSION : Imf::ZIP_COMPRESSION;
  header.zipCompressionLevel() = 1;
  header.insert(kFormatAttribute, Imf::StringAttribute(format));
  header.insert(kVersionAttribute, Imf::IntAttribute(kExrFormatVersion));
  return header;
}

// Collects an EXR in memory (OpenEXR seeks back to fill in its offset table).
class MemoryOStream : public Imf::OStream {
 public:
  MemoryOStream() : Imf::OStream("memory") {}
  void write(const char c[], int n) override {
    if (position_ + static_cast<uint64_t>(n) > bytes_.size()) bytes_.resize(position_ + n);
    std::memcpy(bytes_.data() + position_, c, static_cast<size_t>(n));
    position_ += static_cast<uint64_t>(n);
  }
  uint64_t tellp() override { return position_; }
  void seekp(uint64_t position) override { position_ = position; }
  const std::string& bytes() const { return bytes_; }

 private:
  std::string bytes_;
  uint64_t position_ = 0;
};

// Encoded in memory, then written by WriteFileAtomically, which checks every write: OpenEXR's
// file stream leaves an error of its last buffered write (a full disk) to a close it does not
// check, and a truncated EXR would have been renamed into place.
void WriteExr(const std::string& path, const Imf::Header& header, const Imf::FrameBuffer& fb,
              int height) {
  MemoryOStream stream;
  try {
    Imf::OutputFile file(stream, header);
    file.setFrameBuffer(fb);
    file.writePixels(height);
  } catch (const std::bad_alloc&) {
    throw RuntimeError(path, "out of memory encoding EXR");
  } catch (const std::exception& e) {
    throw RuntimeError(path, std::string("cannot write EXR: ") + e.what());
  }
  WriteFileAtomically(path, stream.bytes());
}

// OpenEXR parses each header attribute by its type, not by its declared size, and allocates
// what the bytes it reads say: an attribute of unknown type declaring 1.7 GB allocates 1.7 GB, a
// channel list or string vector that does not fit its declared size throws the reader out of
// step so that it takes later bytes for such a size, a preview allocates width x height x 4
// (found by fuzzing). So walk the attribute lists of every part first, the way OpenEXR 3.1 reads
// them, and refuse any attribute whose value does not fill exactly its declared size within the
// file, or whose type OpenEXR knows but this check does not.
void CheckExrAttributes(const std::string& bytes, const std::string& source) {
  int32_t version = 0;
  std::memcpy(&version, bytes.data() + 4, sizeof(version));
  const bool multipart = (version & 0x1000) != 0;  // Imf::MULTI_PART_FILE_FLAG
  auto fail = [&](const std::string& field, const std::string& reason) {
    throw InputError(source, field, "malformed EXR header: " + reason);
  };
  size_t pos = 8;
  auto read_name = [&](size_t end, const char* what) {
    const size_t nul = bytes.find('\0', pos);
    if (nul == std::string::npos || nul >= end || nul - pos > 255) fail("", what);
    std::string name = bytes.substr(pos, nul - pos);
    pos = nul + 1;
    return name;
  };
  auto read_int = [&](size_t end) {
    int32_t v = 0;
    if (pos + sizeof(v) > end) return int32_t{-1};
    std::memcpy(&v, bytes.data() + pos, sizeof(v));
    pos += sizeof(v);
    return v;
  };
  static const std::map<std::string, int32_t> kFixedSize = {
      {"box2i", 16},      {"box2f", 16},   {"chromaticities", 32},
      {"compression", 1}, {"double", 8},   {"envmap", 1},
      {"float", 4},       {"int", 4},      {"keycode", 28},
      {"lineOrder", 1},   {"m33f", 36},    {"m33d", 72},
      {"m44f", 64},       {"m44d", 128},   {"rational", 8},
      {"tiledesc", 9},    {"timecode", 8}, {"v2i", 8},
      {"v2f", 8},         {"v2d", 16},     {"v3i", 12},
      {"v3f", 12},        {"v3d", 24},     {"deepImageState", 1}};
  for (int part = 0;; ++part) {
    if (part > 1000) fail("", "too many parts");
    int attributes = 0;
    for (std::string name = read_name(bytes.size(), "attribute name"); !name.empty();
         name = read_name(bytes.size(), "attribute name")) {
      const std::string type = read_name(bytes.size(), "attribute type");
      const int32_t size = read_int(bytes.size());
      if (type.empty() || size < 0 || static_cast<size_t>(size) > bytes.size() - pos) {
        fail(name, "attribute larger than the file (truncated or corrupt)");
      }
      const size_t end = pos + static_cast<size_t>(size);
      auto it = kFixedSize.find(type);
      if (it != kFixedSize.end()) {
        if (size != it->second) fail(name, "'" + type + "' of the wrong size");
      } else if (type == "chlist") {
        // Channels: name, then type, pLinear + reserved, xSampling, ySampling; an empty name ends.
        for (std::string c = read_name(end, "channel name"); !c.empty();
             c = read_name(end, "channel name")) {
          if (end - pos < 16) fail(name, "channel list larger than its size");
          pos += 16;
        }
        if (pos != end) fail(name, "channel list does not fill its size");
      } else if (type == "stringvector") {
        while (pos < end) {
          const int32_t length = read_int(end);
          if (length < 0 || static_cast<size_t>(length) > end - pos) {
            fail(name, "string vector larger than its size");
          }
          pos += static_cast<size_t>(length);
        }
      } else if (type == "preview") {
        const int32_t w = read_int(end), h = read_int(end);
        if (w < 0 || h < 0 ||
            8 + 4 * static_cast<uint64_t>(w) * static_cast<uint64_t>(h) !=
                static_cast<uint64_t>(size)) {
          fail(name, "preview image does not fill its size");
        }
      } else if (type == "floatvector") {
        if (size % 4 != 0) fail(name, "'floatvector' of the wrong size");
      } else if (type != "string" && Imf::Attribute::knownType(type.c_str())) {
        fail(name, "attribute type '" + type + "' is not supported");
      }
      pos = end;  // strings and unknown types (opaque) are read as `size` bytes
      ++attributes;
    }
    if (!multipart || attributes == 0) break;  // a multi-part list ends with an empty header
  }
}

struct OpenedExr {
  std::unique_ptr<MemoryIStream> stream;
  std::unique_ptr<Imf::InputFile> file;
  int width = 0, height = 0, min_x = 0, min_y = 0;
};

// Opens an EXR from memory with every check that keeps OpenEXR from over-allocating: magic,
// attribute sizes, image size, tile count (what sniffing needs too).
OpenedExr ProbeExr(const std::string& bytes, const std::string& source) {
  if (bytes.size() < 8 || static_cast<unsigned char>(bytes[0]) != 0x76 ||
      static_cast<unsigned char>(bytes[1]) != 0x2f ||
      static_cast<unsigned char>(bytes[2]) != 0x31 ||
      static_cast<unsigned char>(bytes[3]) != 0x01) {
    throw InputError(source, "not an OpenEXR file (wrong magic number)");
  }
  CheckExrAttributes(bytes, source);
  // Read the header alone first: Imf::InputFile allocates a chunk offset table sized by the
  // declared data window, so an absurd window must be refused before it is constructed.
  Imath::Box2i window;
  std::optional<Imf::TileDescription> tile;
  try {
    MemoryIStream header_stream(bytes, source);
    header_stream.seekg(8);  // past the magic number and the version field
    int version = 0;
    std::memcpy(&version, bytes.data() + 4, sizeof(version));
    Imf::Header probe;
    probe.readFrom(header_stream, version);
    window = probe.dataWindow();
    if (probe.hasTileDescription()) tile = probe.tileDescription();
  } catch (const std::bad_alloc&) {
    throw RuntimeError(source, "out of memory reading EXR");
  } catch (const std::exception& e) {
    throw InputError(source, std::string("malformed EXR header: ") + e.what());
  }
  const long long width = static_cast<long long>(window.max.x) - window.min.x + 1;
  const long long height = static_cast<long long>(window.max.y) - window.min.y + 1;
  if (width <= 0 || height <= 0 || width > 65536 || height > 65536 ||
      width * height > kMaxExrPixels) {
    throw InputError(source, "dataWindow",
                     "image size " + std::to_string(width) + "x" + std::to_string(height) +
                         " is empty or too large");
  }
  if (tile) {
    if (tile->xSize == 0 || tile->ySize == 0) {
      throw InputError(source, "tiles", "tile size is zero");
    }
    const uint64_t w = static_cast<uint64_t>(width), h = static_cast<uint64_t>(height);
    // OpenEXR allocates a buffer per tile as it opens the file, sized by the declared tile: a
    // tile may exceed the image (small images, fixed tile sizes) but not absurdly (a tile of
    // 6.9 M x 16 pixels on an 8 x 6 image allocated 1.7 GB; found by fuzzing).
    const uint64_t tile_area = uint64_t{tile->xSize} * tile->ySize;
    if (tile->xSize > 65536 || tile->ySize > 65536 ||
        tile_area > std::max<uint64_t>(w * h, 65536)) {
      throw InputError(source, "tiles",
                       "tile size " + std::to_string(tile->xSize) + "x" +
                           std::to_string(tile->ySize) + " is too large for a " +
                           std::to_string(w) + "x" + std::to_string(h) + " image");
    }
    // Every tile of the first level has an 8-byte entry in the file's offset table, which
    // OpenEXR allocates (for all levels) as it opens the file.
    const uint64_t tiles =
        ((w + tile->xSize - 1) / tile->xSize) * ((h + tile->ySize - 1) / tile->ySize);
    if (tiles > bytes.size() / 8) {
      throw InputError(
          source, "tiles",
          "declares " + std::to_string(tiles) + " tiles, more than the file can index");
    }
  }
  OpenedExr exr;
  exr.stream = std::make_unique<MemoryIStream>(bytes, source);
  try {
    exr.file = std::make_unique<Imf::InputFile>(*exr.stream);
  } catch (const std::bad_alloc&) {
    throw RuntimeError(source, "out of memory reading EXR");
  } catch (const std::exception& e) {
    throw InputError(source, std::string("malformed EXR: ") + e.what());
  }
  if (exr.file->header().dataWindow() != window) {
    throw InputError(source, "dataWindow", "inconsistent header");
  }
  exr.width = static_cast<int>(width);
  exr.height = static_cast<int>(height);
  exr.min_x = window.min.x;
  exr.min_y = window.min.y;
  return exr;
}

// ProbeExr, then what a reader needs: all chunks present, no crop, the hdr3d format attribute
// (when present) naming `format`.
OpenedExr OpenExr(const std::string& bytes, const std::string& source, const char* format) {
  OpenedExr exr = ProbeExr(bytes, source);
  const Imf::Header& header = exr.file->header();
  // Missing chunks (a truncated file) are found before the pixel buffers are allocated.
  if (!exr.file->isComplete()) {
    throw InputError(source, "EXR is truncated or corrupt (chunks missing from its offset table)");
  }
  if (header.dataWindow() != header.displayWindow()) {
    throw InputError(source, "dataWindow", "must equal displayWindow (cropped EXR not supported)");
  }
  if (const auto* f = header.findTypedAttribute<Imf::StringAttribute>(kFormatAttribute)) {
    if (f->value() != format) {
      throw InputError(source, kFormatAttribute,
                       "is '" + f->value() + "', expected '" + std::string(format) + "'");
    }
    const auto* v = header.findTypedAttribute<Imf::IntAttribute>(kVersionAttribute);
    if (v == nullptr || v->value() != kExrFormatVersion) {
      throw InputError(
          source, kVersionAttribute,
          "unknown format version (this build reads " + std::to_string(kExrFormatVersion) + ")");
    }
  }
  return exr;
}

bool HasChannel(const OpenedExr& exr, const char* name, bool float_like) {
  const Imf::Channel* c = exr.file->header().channels().findChannel(name);
  if (c == nullptr) return false;
  if (c->xSampling != 1 || c->ySampling != 1) return false;
  if (float_like) return c->type == Imf::FLOAT || c->type == Imf::HALF;
  return true;
}

// Slice whose (min_x, min_y) sample lands at `base`.
Imf::Slice SliceAt(const OpenedExr& exr, Imf::PixelType type, char* base, size_t x_stride,
                   size_t y_stride) {
  char* origin = base - static_cast<ptrdiff_t>(exr.min_x) * static_cast<ptrdiff_t>(x_stride) -
                 static_cast<ptrdiff_t>(exr.min_y) * static_cast<ptrdiff_t>(y_stride);
  return Imf::Slice(type, origin, x_stride, y_stride);
}

void ReadPixels(OpenedExr& exr, const Imf::FrameBuffer& fb, const std::string& source) {
  try {
    exr.file->setFrameBuffer(fb);
    exr.file->readPixels(exr.min_y, exr.min_y + exr.height - 1);
  } catch (const std::bad_alloc&) {
    throw RuntimeError(source, "out of memory reading EXR");
  } catch (const std::exception& e) {
    throw InputError(source, std::string("malformed or truncated EXR: ") + e.what());
  }
}

}  // namespace

ExrCompression ParseExrCompression(const std::string& name, const std::string& option) {
  if (name == "zip") return ExrCompression::kZip;
  if (name == "none") return ExrCompression::kNone;
  throw InputError(option, "unknown EXR compression '" + name + "' (zip or none)");
}

void WriteDepthExr(const std::string& path, const DepthMap& depth, ExrCompression compression) {
  depth.Validate(path);
  Imf::Header header = MakeHeader(depth.width(), depth.height(), "depth", compression);
  header.insert(kModelAttribute, Imf::StringAttribute(depth.model));
  header.channels().insert("Z", Imf::Channel(Imf::FLOAT));
  header.channels().insert("certainty", Imf::Channel(Imf::FLOAT));
  cv::Mat1f z = depth.depth_m.isContinuous() ? depth.depth_m : depth.depth_m.clone();
  cv::Mat1f c = depth.certainty.isContinuous() ? depth.certainty : depth.certainty.clone();
  Imf::FrameBuffer fb;
  fb.insert("Z", Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(z.ptr<float>()), sizeof(float),
                            sizeof(float) * z.cols));
  fb.insert("certainty", Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(c.ptr<float>()),
                                    sizeof(float), sizeof(float) * c.cols));
  cv::Mat count32;
  if (!depth.count.empty()) {
    header.channels().insert("count", Imf::Channel(Imf::UINT));
    depth.count.convertTo(count32, CV_32S);
    fb.insert("count", Imf::Slice(Imf::UINT, reinterpret_cast<char*>(count32.ptr<int32_t>()),
                                  sizeof(uint32_t), sizeof(uint32_t) * count32.cols));
  }
  WriteExr(path, header, fb, depth.height());
}

DepthMap ParseDepthExr(const std::string& bytes, const std::string& source) {
  OpenedExr exr = OpenExr(bytes, source, "depth");
  // A single-channel EXR of another program (OpenCV writes a one-channel float image as 'Y') is
  // read as a plain depth map: its one channel is Z in metres.
  const char* z = "Z";
  if (!HasChannel(exr, "Z", true)) {
    const Imf::ChannelList& channels = exr.file->header().channels();
    const bool one_channel =
        channels.begin() != channels.end() && ++channels.begin() == channels.end();
    if (one_channel && HasChannel(exr, "Y", true)) {
      z = "Y";
    } else {
      throw InputError(source, "Z",
                       "missing FLOAT or HALF channel 'Z' (depth in metres; a single-channel "
                       "EXR's 'Y' is read as Z)");
    }
  }
  const bool has_certainty = HasChannel(exr, "certainty", true);
  const bool has_count = HasChannel(exr, "count", false);
  DepthMap depth;
  depth.depth_m.create(exr.height, exr.width);
  depth.certainty.create(exr.height, exr.width);
  Imf::FrameBuffer fb;
  const size_t row = sizeof(float) * exr.width;
  fb.insert(z, SliceAt(exr, Imf::FLOAT, reinterpret_cast<char*>(depth.depth_m.ptr<float>()),
                       sizeof(float), row));
  if (has_certainty) {
    fb.insert("certainty",
              SliceAt(exr, Imf::FLOAT, reinterpret_cast<char*>(depth.certainty.ptr<float>()),
                      sizeof(float), row));
  }
  cv::Mat1i count32;
  if (has_count) {
    count32.create(exr.height, exr.width);
    fb.insert("count", SliceAt(exr, Imf::UINT, reinterpret_cast<char*>(count32.ptr<int32_t>()),
                               sizeof(uint32_t), sizeof(uint32_t) * exr.width));
  }
  ReadPixels(exr, fb, source);
  if (!has_certainty) {
    // A foreign depth EXR (no certainty channel): every valid depth is equally certain.
    cv::Mat valid = depth.depth_m > 0;
    valid.convertTo(depth.certainty, CV_32F, 1.0 / 255.0);
  }
  if (has_count) {
    double lo, hi;
    cv::minMaxLoc(count32, &lo, &hi);
    if (lo < 0 || hi > 255) throw InputError(source, "count", "values must be 0..255");
    count32.convertTo(depth.count, CV_8U);
  }
  const Imf::Header& header = exr.file->header();
  if (const auto* m = header.findTypedAttribute<Imf::StringAttribute>(kModelAttribute)) {
    depth.model = m->value();
  }
  depth.Validate(source);
  return depth;
}

DepthMap ReadDepthExr(const std::string& path) { return ParseDepthExr(ReadFileBytes(path), path); }

void WriteRadianceExr(const std::string& path, const RadianceImage& radiance,
                      ExrCompression compression) {
  radiance.Validate(path);
  const int w = radiance.light.cols, h = radiance.light.rows;
  Imf::Header header = MakeHeader(w, h, "radiance", compression);
  cv::Mat light = radiance.light.isContinuous() ? radiance.light : radiance.light.clone();
  cv::Mat1f c = radiance.certainty.isContinuous() ? radiance.certainty : radiance.certainty.clone();
  Imf::FrameBuffer fb;
  char* base = reinterpret_cast<char*>(light.ptr<float>());
  const size_t px = sizeof(float) * light.channels();
  if (light.channels() == 3) {
    // OpenCV's memory order is B, G, R.
    const char* names[] = {"B", "G", "R"};
    for (int i = 0; i < 3; ++i) {
      header.channels().insert(names[i], Imf::Channel(Imf::FLOAT));
      fb.insert(names[i], Imf::Slice(Imf::FLOAT, base + i * sizeof(float), px, px * w));
    }
  } else {
    header.channels().insert("Y", Imf::Channel(Imf::FLOAT));
    fb.insert("Y", Imf::Slice(Imf::FLOAT, base, px, px * w));
  }
  header.channels().insert("certainty", Imf::Channel(Imf::FLOAT));
  fb.insert("certainty", Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(c.ptr<float>()),
                                    sizeof(float), sizeof(float) * w));
  WriteExr(path, header, fb, h);
}

RadianceImage ParseRadianceExr(const std::string& bytes, const std::string& source) {
  OpenedExr exr = OpenExr(bytes, source, "radiance");
  const bool rgb =
      HasChannel(exr, "R", true) && HasChannel(exr, "G", true) && HasChannel(exr, "B", true);
  const bool grey = HasChannel(exr, "Y", true);
  if (!rgb && !grey) {
    throw InputError(source, "R/G/B", "missing FLOAT or HALF channels 'R' 'G' 'B' (or 'Y')");
  }
  RadianceImage radiance;
  radiance.light.create(exr.height, exr.width, rgb ? CV_32FC3 : CV_32FC1);
  radiance.certainty.create(exr.height, exr.width);
  const int channels = radiance.light.channels();
  const size_t px = sizeof(float) * channels;
  char* base = reinterpret_cast<char*>(radiance.light.ptr<float>());
  Imf::FrameBuffer fb;
  if (rgb) {
    const char* names[] = {"B", "G", "R"};
    for (int i = 0; i < 3; ++i) {
      fb.insert(names[i], SliceAt(exr, Imf::FLOAT, base + i * sizeof(float), px, px * exr.width));
    }
  } else {
    fb.insert("Y", SliceAt(exr, Imf::FLOAT, base, px, px * exr.width));
  }
  const bool has_certainty = HasChannel(exr, "certainty", true);
  if (has_certainty) {
    fb.insert("certainty",
              SliceAt(exr, Imf::FLOAT, reinterpret_cast<char*>(radiance.certainty.ptr<float>()),
                      sizeof(float), sizeof(float) * exr.width));
  }
  ReadPixels(exr, fb, source);
  if (!has_certainty) radiance.certainty.setTo(1.0f);  // a foreign HDR image: uniform certainty
  radiance.Validate(source);
  return radiance;
}

RadianceImage ReadRadianceExr(const std::string& path) {
  return ParseRadianceExr(ReadFileBytes(path), path);
}

std::string SniffExrKind(const std::string& bytes) {
  try {
    // The same checks as the readers: sniffing a hostile file must not over-allocate either.
    const OpenedExr exr = ProbeExr(bytes, "");
    const Imf::Header& header = exr.file->header();
    if (const auto* f = header.findTypedAttribute<Imf::StringAttribute>(kFormatAttribute)) {
      return f->value() == "depth" || f->value() == "radiance" ? f->value() : "";
    }
    if (header.channels().findChannel("Z") != nullptr) return "depth";
    if (header.channels().findChannel("R") != nullptr ||
        header.channels().findChannel("Y") != nullptr) {
      return "radiance";
    }
  } catch (...) {
  }
  return "";
}

}  // namespace hdr3d

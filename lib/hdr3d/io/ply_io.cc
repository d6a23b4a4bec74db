#include "hdr3d/io/ply_io.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>
#include <sstream>

#include "hdr3d/core/error.h"
#include "hdr3d/io/atomic_file.h"

namespace hdr3d {
namespace {

constexpr int kPlyFormatVersion = 1;
// The vertex properties FormatPly writes, in order, with their PLY types. Header() writes them
// and OwnLayoutCameraBytes() recognises them; FormatPly's record packing must follow the same
// order. `camera` is written as uchar when every id fits (always for clouds of a rig, <= 64
// cameras) and as int otherwise: the two integer types Open3D's tensor reader keeps (it drops
// ushort, which versions before 0.2 wrote; still read, by the fast path too). Optional normals
// nx ny nz (float) follow blue.
struct OwnProperty {
  const char* name;
  const char* type;
};
constexpr OwnProperty kOwnProperties[] = {
    {"x", "float"},        {"y", "float"},         {"z", "float"},
    {"light_r", "float"},  {"light_g", "float"},   {"light_b", "float"},
    {"exposure", "float"}, {"certainty", "float"}, {"light_certainty", "float"},
    {"camera", "uchar"},   {"red", "uchar"},       {"green", "uchar"},
    {"blue", "uchar"}};
constexpr size_t kOwnPropertyCount = sizeof(kOwnProperties) / sizeof(kOwnProperties[0]);
constexpr size_t kCameraProperty = 9;
constexpr const char* kNormalNames[] = {"nx", "ny", "nz"};
// Bytes of one binary record as written (see FormatPly): 9 floats, camera, 3 uchar, normals.
size_t RecordBytes(size_t camera_bytes, bool normals, size_t extras) {
  return 9 * 4 + camera_bytes + 3 + (normals ? 12 : 0) + 4 * extras;
}

std::string Header(size_t count, PlyEncoding encoding, const char* camera_type, bool normals,
                   const std::vector<PlyExtraProperty>& extras) {
  std::ostringstream h;
  h << "ply\n"
    << "format " << (encoding == PlyEncoding::kAscii ? "ascii" : "binary_little_endian") << " 1.0\n"
    << "comment hdr3d point cloud, format version " << kPlyFormatVersion << "\n"
    << "comment frame: rig reference (camera 0 depth sensor), x right, y down, z forward, metres\n"
    << "comment light_*: linear light q = f^-1(p)/k; red green blue: display colour only\n"
    << "element vertex " << count << "\n";
  for (size_t i = 0; i < kOwnPropertyCount; ++i) {
    const OwnProperty& p = kOwnProperties[i];
    h << "property " << (i == kCameraProperty ? camera_type : p.type) << " " << p.name << "\n";
  }
  if (normals) {
    for (const char* n : kNormalNames) h << "property float " << n << "\n";
  }
  for (const PlyExtraProperty& e : extras) h << "property float " << e.name << "\n";
  h << "end_header\n";
  return h.str();
}

template <typename T>
char* Put(char* out, T value) {
  std::memcpy(out, &value, sizeof(T));  // hosts are little-endian (checked below)
  return out + sizeof(T);
}

void AppendFloat(std::string* s, float v) {
  char buf[32];
  auto r = std::to_chars(buf, buf + sizeof(buf), v);  // shortest exact round-trip form
  s->append(buf, r.ptr);
}

enum class Type { kInt8, kUint8, kInt16, kUint16, kInt32, kUint32, kFloat32, kFloat64 };

bool ParseType(const std::string& name, Type* type) {
  static const struct {
    const char* name;
    Type type;
  } kTypes[] = {{"char", Type::kInt8},      {"int8", Type::kInt8},       {"uchar", Type::kUint8},
                {"uint8", Type::kUint8},    {"short", Type::kInt16},     {"int16", Type::kInt16},
                {"ushort", Type::kUint16},  {"uint16", Type::kUint16},   {"int", Type::kInt32},
                {"int32", Type::kInt32},    {"uint", Type::kUint32},     {"uint32", Type::kUint32},
                {"float", Type::kFloat32},  {"float32", Type::kFloat32}, {"double", Type::kFloat64},
                {"float64", Type::kFloat64}};
  for (const auto& t : kTypes) {
    if (name == t.name) {
      *type = t.type;
      return true;
    }
  }
  return false;
}

size_t SizeOf(Type t) {
  switch (t) {
    case Type::kInt8:
    case Type::kUint8:
      return 1;
    case Type::kInt16:
    case Type::kUint16:
      return 2;
    case Type::kInt32:
    case Type::kUint32:
    case Type::kFloat32:
      return 4;
    case Type::kFloat64:
      return 8;
  }
  return 0;
}

bool IsInteger(Type t) { return t != Type::kFloat32 && t != Type::kFloat64; }

struct Property {
  std::string name;
  Type type = Type::kFloat32;
  bool is_list = false;
  Type count_type = Type::kUint8;
};

struct Element {
  std::string name;
  uint64_t count = 0;
  std::vector<Property> properties;
};

enum class Format { kAscii, kBinaryLittle, kBinaryBig };

// Decodes values of the body, binary or ASCII, with bounds checks on every read.
class BodyReader {
 public:
  BodyReader(const std::string& bytes, size_t offset, Format format, const std::string& source)
      : bytes_(bytes), pos_(offset), format_(format), source_(source) {}

  size_t remaining() const { return bytes_.size() - pos_; }

  double Read(Type type, const std::string& what) {
    if (format_ == Format::kAscii) return ReadAscii(type, what);
    const size_t n = SizeOf(type);
    if (remaining() < n) throw InputError(source_, "file is truncated (in " + what + ")");
    unsigned char raw[8];
    std::memcpy(raw, bytes_.data() + pos_, n);
    pos_ += n;
    if (format_ == Format::kBinaryBig) {
      for (size_t i = 0; i < n / 2; ++i) std::swap(raw[i], raw[n - 1 - i]);
    }
    switch (type) {
      case Type::kInt8:
        return static_cast<int8_t>(raw[0]);
      case Type::kUint8:
        return raw[0];
      case Type::kInt16: {
        int16_t v;
        std::memcpy(&v, raw, 2);
        return v;
      }
      case Type::kUint16: {
        uint16_t v;
        std::memcpy(&v, raw, 2);
        return v;
      }
      case Type::kInt32: {
        int32_t v;
        std::memcpy(&v, raw, 4);
        return v;
      }
      case Type::kUint32: {
        uint32_t v;
        std::memcpy(&v, raw, 4);
        return v;
      }
      case Type::kFloat32: {
        float v;
        std::memcpy(&v, raw, 4);
        return v;
      }
      case Type::kFloat64: {
        double v;
        std::memcpy(&v, raw, 8);
        return v;
      }
    }
    return 0;
  }

  // The next `n` bytes of a binary body.
  const char* Take(size_t n, const std::string& what) {
    Advance(n, what);
    return bytes_.data() + pos_ - n;
  }

  void Skip(const Property& p, const std::string& what) {
    if (!p.is_list) {
      if (format_ == Format::kAscii) {
        Read(p.type, what);
      } else {
        Advance(SizeOf(p.type), what);
      }
      return;
    }
    const double n = Read(p.count_type, what);
    if (!(n >= 0) || n != std::floor(n)) throw InputError(source_, what, "bad list length");
    if (format_ == Format::kAscii) {
      for (uint64_t i = 0; i < static_cast<uint64_t>(n); ++i) Read(p.type, what);
    } else {
      Advance(static_cast<size_t>(n) * SizeOf(p.type), what);
    }
  }

 private:
  void Advance(size_t n, const std::string& what) {
    if (remaining() < n) throw InputError(source_, "file is truncated (in " + what + ")");
    pos_ += n;
  }

  double ReadAscii(Type type, const std::string& what) {
    while (pos_ < bytes_.size() && std::isspace(static_cast<unsigned char>(bytes_[pos_]))) ++pos_;
    if (pos_ >= bytes_.size()) throw InputError(source_, "file is truncated (in " + what + ")");
    const char* begin = bytes_.data() + pos_;
    const char* end = bytes_.data() + bytes_.size();
    const char* token_end = begin;
    while (token_end < end && !std::isspace(static_cast<unsigned char>(*token_end))) ++token_end;
    double v = 0;
    bool ok;
    if (IsInteger(type)) {
      long long i = 0;
      auto r = std::from_chars(begin, token_end, i);
      ok = r.ec == std::errc() && r.ptr == token_end;
      v = static_cast<double>(i);
    } else {
      // std::from_chars for double is not in GCC 12's libstdc++ for all inputs; strtod on a copy.
      std::string token(begin, token_end);
      char* parsed_end = nullptr;
      v = std::strtod(token.c_str(), &parsed_end);
      ok = parsed_end == token.c_str() + token.size();
    }
    if (!ok) {
      throw InputError(source_, what, "'" + std::string(begin, token_end) + "' is not a number");
    }
    pos_ = static_cast<size_t>(token_end - bytes_.data());
    return v;
  }

  const std::string& bytes_;
  size_t pos_;
  Format format_;
  const std::string& source_;
};

// True when `e` has exactly the properties FormatPly writes, in its order and types.
// The layout FormatPly writes (any camera type it writes or wrote, with or without normals):
// the camera's size in bytes (1, 2 or 4), else 0.
size_t OwnLayoutCameraBytes(const Element& e, bool* normals) {
  *normals = e.properties.size() == kOwnPropertyCount + 3;
  if (e.properties.size() != kOwnPropertyCount && !*normals) return 0;
  size_t camera_bytes = 0;
  for (size_t i = 0; i < e.properties.size(); ++i) {
    const Property& p = e.properties[i];
    const char* name =
        i < kOwnPropertyCount ? kOwnProperties[i].name : kNormalNames[i - kOwnPropertyCount];
    if (p.is_list || p.name != name) return 0;
    if (i == kCameraProperty) {
      if (p.type == Type::kUint8)
        camera_bytes = 1;
      else if (p.type == Type::kUint16)
        camera_bytes = 2;
      else if (p.type == Type::kInt32)
        camera_bytes = 4;
      else
        return 0;
      continue;
    }
    Type want = Type::kFloat32;
    if (i < kOwnPropertyCount) ParseType(kOwnProperties[i].type, &want);
    if (p.type != want) return 0;
  }
  return camera_bytes;
}

std::vector<std::string> Split(const std::string& line) {
  std::vector<std::string> out;
  std::istringstream s(line);
  std::string word;
  while (s >> word) out.push_back(word);
  return out;
}

}  // namespace

std::string FormatPly(const PointCloud7& cloud, PlyEncoding encoding,
                      const std::vector<Normal>* normals,
                      const std::vector<PlyExtraProperty>* extras_in) {
  static const std::vector<PlyExtraProperty> kNone;
  const std::vector<PlyExtraProperty>& extras = extras_in != nullptr ? *extras_in : kNone;
  for (const PlyExtraProperty& e : extras) {
    if (e.values.size() != cloud.size()) {
      throw RuntimeError("", "PLY: " + std::to_string(e.values.size()) + " values of '" + e.name +
                                 "' for " + std::to_string(cloud.size()) + " points");
    }
    const bool name_ok =
        !e.name.empty() && e.name.find_first_not_of(
                               "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ"
                               "0123456789_.-") == std::string::npos;
    if (!name_ok) throw RuntimeError("", "PLY: property name '" + e.name + "'");
  }
  static_assert(sizeof(float) == 4, "PLY float is 32-bit");
  const uint16_t probe = 1;
  unsigned char first_byte;
  std::memcpy(&first_byte, &probe, 1);
  if (first_byte != 1) throw RuntimeError("", "big-endian hosts are not supported");
  if (normals != nullptr && normals->size() != cloud.size()) {
    throw RuntimeError("", "PLY: " + std::to_string(normals->size()) + " normals for " +
                               std::to_string(cloud.size()) + " points");
  }
  uint16_t max_camera = 0;
  for (const Point7& p : cloud.points) max_camera = std::max(max_camera, p.camera_id);
  const bool camera_byte = max_camera <= 255;
  const bool with_normals = normals != nullptr;

  std::string out =
      Header(cloud.size(), encoding, camera_byte ? "uchar" : "int", with_normals, extras);
  if (encoding == PlyEncoding::kBinaryLittleEndian) {
    const size_t header_size = out.size();
    const size_t record = RecordBytes(camera_byte ? 1 : 4, with_normals, extras.size());
    out.resize(header_size + cloud.size() * record);
    char* w = out.data() + header_size;
    for (size_t i = 0; i < cloud.size(); ++i) {
      const Point7& p = cloud.points[i];
      w = Put(w, p.x);
      w = Put(w, p.y);
      w = Put(w, p.z);
      w = Put(w, p.light_r);
      w = Put(w, p.light_g);
      w = Put(w, p.light_b);
      w = Put(w, p.exposure_k);
      w = Put(w, p.certainty);
      w = Put(w, p.light_certainty);
      w = camera_byte ? Put(w, static_cast<uint8_t>(p.camera_id))
                      : Put(w, static_cast<int32_t>(p.camera_id));
      w = Put(w, p.red);
      w = Put(w, p.green);
      w = Put(w, p.blue);
      if (with_normals) {
        const Normal& n = (*normals)[i];
        w = Put(w, n.x);
        w = Put(w, n.y);
        w = Put(w, n.z);
      }
      for (const PlyExtraProperty& e : extras) w = Put(w, e.values[i]);
    }
  } else {
    out.reserve(out.size() + cloud.size() * (with_normals ? 130 : 100));
    for (size_t i = 0; i < cloud.size(); ++i) {
      const Point7& p = cloud.points[i];
      for (float v : {p.x, p.y, p.z, p.light_r, p.light_g, p.light_b, p.exposure_k, p.certainty,
                      p.light_certainty}) {
        AppendFloat(&out, v);
        out += ' ';
      }
      out += std::to_string(p.camera_id) + ' ' + std::to_string(p.red) + ' ' +
             std::to_string(p.green) + ' ' + std::to_string(p.blue);
      if (with_normals) {
        const Normal& n = (*normals)[i];
        for (float v : {n.x, n.y, n.z}) {
          out += ' ';
          AppendFloat(&out, v);
        }
      }
      for (const PlyExtraProperty& e : extras) {
        out += ' ';
        AppendFloat(&out, e.values[i]);
      }
      out += '\n';
    }
  }
  return out;
}

void WritePly(const std::string& path, const PointCloud7& cloud, PlyEncoding encoding,
              const std::vector<Normal>* normals, const std::vector<PlyExtraProperty>* extras) {
  cloud.Validate(path);
  WriteFileAtomically(path, FormatPly(cloud, encoding, normals, extras));
}

PointCloud7 ParsePly(const std::string& bytes, const std::string& source) {
  // --- header ---
  size_t pos = 0;
  auto next_line = [&](std::string* line) {
    if (pos >= bytes.size()) return false;
    size_t end = bytes.find('\n', pos);
    if (end == std::string::npos) return false;  // the header must end with a newline
    *line = bytes.substr(pos, end - pos);
    if (!line->empty() && line->back() == '\r') line->pop_back();
    pos = end + 1;
    return true;
  };
  std::string line;
  if (bytes.compare(0, 3, "ply") != 0 || !next_line(&line) || line != "ply") {
    throw InputError(source, "not a PLY file (first line must be 'ply')");
  }
  Format format = Format::kAscii;
  bool have_format = false, have_end = false;
  std::vector<Element> elements;
  int line_number = 1;
  while (next_line(&line)) {
    ++line_number;
    if (line.size() > 4096) throw InputError(source, "header line too long");
    const std::vector<std::string> w = Split(line);
    const std::string where = "header line " + std::to_string(line_number);
    if (w.empty()) continue;
    if (w[0] == "comment" || w[0] == "obj_info") continue;
    if (w[0] == "end_header") {
      have_end = true;
      break;
    }
    if (w[0] == "format") {
      if (w.size() != 3 || w[2] != "1.0") throw InputError(source, where, "bad format line");
      if (w[1] == "ascii") {
        format = Format::kAscii;
      } else if (w[1] == "binary_little_endian") {
        format = Format::kBinaryLittle;
      } else if (w[1] == "binary_big_endian") {
        format = Format::kBinaryBig;
      } else {
        throw InputError(source, where, "unknown format '" + w[1] + "'");
      }
      have_format = true;
    } else if (w[0] == "element") {
      if (w.size() != 3) throw InputError(source, where, "expected 'element NAME COUNT'");
      Element e;
      e.name = w[1];
      auto r = std::from_chars(w[2].data(), w[2].data() + w[2].size(), e.count);
      if (r.ec != std::errc() || r.ptr != w[2].data() + w[2].size() || e.count > (1ull << 32)) {
        throw InputError(source, where, "bad element count '" + w[2] + "'");
      }
      elements.push_back(e);
    } else if (w[0] == "property") {
      if (elements.empty()) throw InputError(source, where, "property before any element");
      Property p;
      if (w.size() == 5 && w[1] == "list") {
        p.is_list = true;
        if (!ParseType(w[2], &p.count_type) || !ParseType(w[3], &p.type) ||
            !IsInteger(p.count_type)) {
          throw InputError(source, where, "bad list property types");
        }
        p.name = w[4];
      } else if (w.size() == 3) {
        if (!ParseType(w[1], &p.type)) {
          throw InputError(source, where, "unknown property type '" + w[1] + "'");
        }
        p.name = w[2];
      } else {
        throw InputError(source, where, "malformed property line");
      }
      elements.back().properties.push_back(p);
    } else {
      throw InputError(source, where, "unknown header keyword '" + w[0] + "'");
    }
  }
  if (!have_end) throw InputError(source, "header has no end_header line (truncated?)");
  if (!have_format) throw InputError(source, "header has no format line");

  int vertex_index = -1;
  for (size_t i = 0; i < elements.size(); ++i) {
    if (elements[i].name == "vertex") vertex_index = static_cast<int>(i);
  }
  if (vertex_index < 0) throw InputError(source, "vertex", "no vertex element");
  const Element& vertex = elements[vertex_index];

  // Map property names to Point7 slots.
  enum Slot { kX, kY, kZ, kLr, kLg, kLb, kExp, kCert, kLCert, kCam, kRed, kGreen, kBlue, kNone };
  static_assert(kNone == kOwnPropertyCount, "slots follow kOwnProperties");
  std::vector<Slot> slots;
  bool present[kNone] = {};
  size_t record_bytes = 0;
  bool fixed_size = true;
  for (const Property& p : vertex.properties) {
    Slot s = kNone;
    for (int i = 0; i < kNone; ++i) {
      if (p.name == kOwnProperties[i].name) s = static_cast<Slot>(i);
    }
    if (s != kNone && p.is_list) throw InputError(source, p.name, "must not be a list");
    if (s != kNone && present[s]) throw InputError(source, p.name, "property appears twice");
    if (s != kNone) present[s] = true;
    slots.push_back(s);
    if (p.is_list) fixed_size = false;
    record_bytes += SizeOf(p.type);
  }
  if (!present[kX] || !present[kY] || !present[kZ]) {
    throw InputError(source, "x/y/z", "vertex element lacks x, y or z");
  }

  // --- body ---
  BodyReader body(bytes, pos, format, source);
  PointCloud7 cloud;
  for (size_t ei = 0; ei < elements.size(); ++ei) {
    const Element& e = elements[ei];
    if (static_cast<int>(ei) != vertex_index) {
      // An element without properties takes no bytes: skipping 2^32 of them one by one would
      // hang the reader on a ten-line header.
      if (e.properties.empty()) continue;
      for (uint64_t i = 0; i < e.count; ++i) {
        for (const Property& p : e.properties) body.Skip(p, e.name + "." + p.name);
      }
      continue;
    }
    // Refuse a declared size the file cannot hold before allocating for it.
    // ASCII: every value takes at least one character and one separator (but the last).
    const uint64_t min_bytes_per_record =
        format == Format::kAscii ? 2 * e.properties.size() : (fixed_size ? record_bytes : 1);
    const uint64_t slack = format == Format::kAscii ? 1 : 0;
    if (min_bytes_per_record > 0 && e.count > (body.remaining() + slack) / min_bytes_per_record) {
      throw InputError(source, "vertex",
                       "header declares " + std::to_string(e.count) +
                           " points but the file is too short to hold them (truncated?)");
    }
    cloud.points.resize(e.count);
    bool own_normals = false;
    const size_t camera_bytes =
        format == Format::kBinaryLittle ? OwnLayoutCameraBytes(e, &own_normals) : 0;
    if (camera_bytes != 0) {
      // Fast path for the layouts FormatPly writes: fixed offsets, no per-value dispatch.
      const size_t record = RecordBytes(camera_bytes, own_normals, 0);
      const char* r = body.Take(e.count * record, "vertex");
      for (uint64_t i = 0; i < e.count; ++i, r += record) {
        Point7& pt = cloud.points[i];
        std::memcpy(&pt.x, r, 4);
        std::memcpy(&pt.y, r + 4, 4);
        std::memcpy(&pt.z, r + 8, 4);
        std::memcpy(&pt.light_r, r + 12, 4);
        std::memcpy(&pt.light_g, r + 16, 4);
        std::memcpy(&pt.light_b, r + 20, 4);
        std::memcpy(&pt.exposure_k, r + 24, 4);
        std::memcpy(&pt.certainty, r + 28, 4);
        std::memcpy(&pt.light_certainty, r + 32, 4);
        const char* c = r + 36 + camera_bytes;
        if (camera_bytes == 1) {
          pt.camera_id = static_cast<uint8_t>(r[36]);
        } else if (camera_bytes == 2) {
          std::memcpy(&pt.camera_id, r + 36, 2);
        } else {
          int32_t id;
          std::memcpy(&id, r + 36, 4);
          if (id < 0 || id > 65535) {
            throw InputError(source, "camera", "point " + std::to_string(i) + " is not 0..65535");
          }
          pt.camera_id = static_cast<uint16_t>(id);
        }
        pt.red = static_cast<uint8_t>(c[0]);
        pt.green = static_cast<uint8_t>(c[1]);
        pt.blue = static_cast<uint8_t>(c[2]);
      }
      continue;
    }
    double v[kNone];
    for (uint64_t i = 0; i < e.count; ++i) {
      v[kLr] = v[kLg] = v[kLb] = 0;
      v[kExp] = 1;
      v[kCert] = 1;
      v[kLCert] = 1;
      v[kCam] = 0;
      v[kRed] = v[kGreen] = v[kBlue] = 0;
      for (size_t j = 0; j < e.properties.size(); ++j) {
        const Property& p = e.properties[j];
        if (slots[j] == kNone) {
          body.Skip(p, "vertex." + p.name);
        } else {
          v[slots[j]] = body.Read(p.type, "vertex." + p.name);
        }
      }
      Point7& pt = cloud.points[i];
      for (int s : {kX, kY, kZ, kLr, kLg, kLb, kExp, kCert, kLCert}) {
        // Refuse exactly what does not round to a finite float: 2^128 - 2^103 and beyond (the
        // binary fast path accepts every finite float, and FormatPly writes FLT_MAX as
        // 3.4028235e+38, which is above FLT_MAX as a double).
        if (!std::isfinite(v[s]) || std::abs(v[s]) >= 0x1.ffffffp+127) {
          throw InputError(source, kOwnProperties[s].name,
                           "point " + std::to_string(i) + " is not a finite float");
        }
      }
      if (v[kCam] < 0 || v[kCam] > 65535 || v[kCam] != std::floor(v[kCam])) {
        throw InputError(source, "camera", "point " + std::to_string(i) + " is not 0..65535");
      }
      for (int s : {kRed, kGreen, kBlue}) {
        if (v[s] < 0 || v[s] > 255 || v[s] != std::floor(v[s])) {
          throw InputError(source, kOwnProperties[s].name,
                           "point " + std::to_string(i) + " is not 0..255");
        }
      }
      pt.x = static_cast<float>(v[kX]);
      pt.y = static_cast<float>(v[kY]);
      pt.z = static_cast<float>(v[kZ]);
      pt.red = static_cast<uint8_t>(v[kRed]);
      pt.green = static_cast<uint8_t>(v[kGreen]);
      pt.blue = static_cast<uint8_t>(v[kBlue]);
      if (!present[kLr] && !present[kLg] && !present[kLb] && present[kRed]) {
        // A plain coloured cloud from another tool: its display colour is the only light known.
        pt.light_r = SrgbByteToLinear(pt.red);
        pt.light_g = SrgbByteToLinear(pt.green);
        pt.light_b = SrgbByteToLinear(pt.blue);
      } else {
        pt.light_r = static_cast<float>(v[kLr]);
        pt.light_g = static_cast<float>(v[kLg]);
        pt.light_b = static_cast<float>(v[kLb]);
      }
      pt.exposure_k = static_cast<float>(v[kExp]);
      pt.certainty = static_cast<float>(v[kCert]);
      const bool has_light = present[kLr] || present[kLg] || present[kLb] || present[kRed];
      pt.light_certainty = has_light ? static_cast<float>(v[kLCert]) : 0.0f;
      pt.camera_id = static_cast<uint16_t>(v[kCam]);
    }
  }
  cloud.Validate(source);
  return cloud;
}

PointCloud7 ReadPly(const std::string& path) { return ParsePly(ReadFileBytes(path), path); }

}  // namespace hdr3d

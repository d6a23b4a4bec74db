#include "hdr3d/io/pcd_io.h"

#include <pcl/PCLPointCloud2.h>
#include <pcl/console/print.h>
#include <pcl/io/pcd_io.h>

#include <charconv>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <vector>

#include "hdr3d/cloud/point_cloud7.h"
#include "hdr3d/core/error.h"
#include "hdr3d/io/atomic_file.h"

namespace hdr3d {
namespace {

const pcl::PCLPointField* FindField(const pcl::PCLPointCloud2& cloud, const std::string& name) {
  for (const auto& f : cloud.fields) {
    if (f.name == name) return &f;
  }
  return nullptr;
}

// Any PCL scalar type as double (NaN for a type PCL does not define).
double ReadScalar(const uint8_t* p, uint8_t datatype) {
  switch (datatype) {
    case pcl::PCLPointField::INT8: {
      int8_t v;
      std::memcpy(&v, p, 1);
      return v;
    }
    case pcl::PCLPointField::UINT8:
      return *p;
    case pcl::PCLPointField::INT16: {
      int16_t v;
      std::memcpy(&v, p, 2);
      return v;
    }
    case pcl::PCLPointField::UINT16: {
      uint16_t v;
      std::memcpy(&v, p, 2);
      return v;
    }
    case pcl::PCLPointField::INT32: {
      int32_t v;
      std::memcpy(&v, p, 4);
      return v;
    }
    case pcl::PCLPointField::UINT32: {
      uint32_t v;
      std::memcpy(&v, p, 4);
      return v;
    }

    case pcl::PCLPointField::FLOAT32: {
      float v;
      std::memcpy(&v, p, 4);
      return v;
    }
    case pcl::PCLPointField::FLOAT64: {
      double v;
      std::memcpy(&v, p, 8);
      return v;
    }
    default:
      return std::nan("");
  }
}

// Parses the PCD header (the lines up to and including DATA) and refuses what PCL would crash
// on or over-allocate for: no fields, inconsistent SIZE/COUNT/WIDTH/HEIGHT/POINTS, or data the
// file is too short to hold.
void CheckPcdHeader(const std::string& path, uintmax_t file_size) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, "cannot open for reading");
  std::string line, data;
  uint64_t width = 0, height = 1, points = 0, header_bytes = 0;
  bool have_points = false;
  size_t fields = 0;
  std::vector<uint64_t> sizes, counts;
  int line_number = 0, last_rank = -1;
  std::vector<std::string> types;
  while (header_bytes < 65536 && std::getline(in, line)) {
    ++line_number;
    header_bytes += line.size() + 1;
    if (line.empty()) continue;  // PCL skips empty lines, and only those
    // PCL matches keywords by prefix, in this order, and ends the header at the first line it
    // does not know (a line of spaces, "\r" alone, a misspelt keyword), leaving a cloud without
    // fields that it then dereferences (found by fuzzing): refuse every such line. PCL splits on
    // spaces, tabs and "\r" only, so other white space is refused too.
    if (line.find_first_of("\v\f") != std::string::npos) {
      throw InputError(path, "header line " + std::to_string(line_number) +
                                 " contains a vertical tab or form feed");
    }
    std::istringstream words(line);
    std::string key;
    words >> key;
    auto is = [&](const char* keyword) { return key.rfind(keyword, 0) == 0; };
    if (!key.empty() && key[0] == '#') continue;
    if (is("VERSION")) continue;
    std::vector<std::string> values;
    for (std::string w; words >> w;) values.push_back(w);
    auto number = [&](const std::string& w) {
      uint64_t v = 0;
      auto r = std::from_chars(w.data(), w.data() + w.size(), v);
      if (r.ec != std::errc() || r.ptr != w.data() + w.size()) {
        throw InputError(path, key, "'" + w + "' is not a whole number");
      }
      return v;
    };
    auto single = [&]() {
      if (values.size() != 1) throw InputError(path, key, "expected one number");
      return number(values[0]);
    };
    // PCL sizes the data at POINTS with the record size known then, and later keywords change
    // the record size it writes with (an ASCII body overran the buffer; found by fuzzing): the
    // keywords must come in the order the PCD format prescribes, each once.
    static const char* const kOrder[] = {"FIELDS", "SIZE",      "TYPE",   "COUNT", "WIDTH",
                                         "HEIGHT", "VIEWPOINT", "POINTS", "DATA"};
    int rank = 0;
    while (rank < 9 && !is(kOrder[rank]) && !(rank == 0 && is("COLUMNS"))) ++rank;
    if (rank < 9) {
      if (rank <= last_rank) {
        throw InputError(path, "header line " + std::to_string(line_number) + ": " + kOrder[rank] +
                                   " repeated or out of order");
      }
      last_rank = rank;
    }
    if (is("FIELDS") || is("COLUMNS")) {
      fields = values.size();
    } else if (is("SIZE")) {
      for (const auto& w : values) sizes.push_back(number(w));
    } else if (is("TYPE")) {
      types = values;
    } else if (is("COUNT")) {
      for (const auto& w : values) counts.push_back(number(w));
    } else if (is("WIDTH")) {
      width = single();
    } else if (is("HEIGHT")) {
      height = single();
    } else if (is("VIEWPOINT")) {
      continue;
    } else if (is("POINTS")) {
      points = single();
      have_points = true;
    } else if (is("DATA")) {
      data = values.empty() ? "" : values[0];
      break;
    } else {
      throw InputError(path, "header line " + std::to_string(line_number) +
                                 " is not a PCD header line (expected VERSION, FIELDS, SIZE, "
                                 "TYPE, COUNT, WIDTH, HEIGHT, VIEWPOINT, POINTS or DATA)");
    }
  }
  if (data.empty()) throw InputError(path, "not a PCD file (no DATA line in the header)");
  if (fields == 0 || sizes.size() != fields || (!counts.empty() && counts.size() != fields)) {
    throw InputError(path, "FIELDS", "FIELDS, SIZE and COUNT must list the same fields");
  }
  // Without TYPE, PCL takes every field for a 4-byte float whatever its SIZE, and writes 4 bytes
  // into a 1-byte field: TYPE is required and must agree with SIZE.
  if (types.size() != fields) {
    throw InputError(path, "TYPE", "must give one type (F, U or I) per field");
  }
  uint64_t step = 0;
  for (size_t f = 0; f < fields; ++f) {
    const uint64_t count = counts.empty() ? 1 : counts[f];
    if (sizes[f] != 1 && sizes[f] != 2 && sizes[f] != 4 && sizes[f] != 8) {
      throw InputError(path, "SIZE", "field sizes must be 1, 2, 4 or 8 bytes");
    }
    if ((types[f] != "F" && types[f] != "U" && types[f] != "I") ||
        (types[f] == "F" && sizes[f] != 4 && sizes[f] != 8)) {
      throw InputError(path, "TYPE",
                       "'" + types[f] + "' with SIZE " + std::to_string(sizes[f]) +
                           " (expected F of 4 or 8 bytes, U or I of 1, 2, 4 or 8)");
    }
    if (count == 0 || count > 65536) throw InputError(path, "COUNT", "must be 1..65536");
    step += sizes[f] * count;
  }
  if (width > (uint64_t{1} << 32) || height > (uint64_t{1} << 32) ||
      width * height > (uint64_t{1} << 32) || step > (uint64_t{1} << 20)) {
    throw InputError(path, "WIDTH/HEIGHT", "header declares an implausibly large cloud");
  }
  if (!have_points) points = width * height;
  if (points != width * height) throw InputError(path, "POINTS", "differs from WIDTH x HEIGHT");
  const uint64_t available = file_size > header_bytes ? file_size - header_bytes : 0;
  if (data == "binary" && points * step > available) {
    throw InputError(path, "header declares " + std::to_string(points) +
                               " points but the file is too short (truncated?)");
  }
  if (data == "ascii" && points * (2 * fields) > available + 1) {
    throw InputError(path, "header declares " + std::to_string(points) +
                               " points but the file is too short (truncated?)");
  }
  if (data == "binary_compressed") {
    uint32_t sizes_in_file[2] = {0, 0};  // compressed, uncompressed
    if (available < 8 || !in.read(reinterpret_cast<char*>(sizes_in_file), 8)) {
      throw InputError(path, "compressed PCD data is truncated");
    }
    if (sizes_in_file[1] != points * step || sizes_in_file[0] > available - 8) {
      throw InputError(path, "compressed PCD sizes disagree with the header or the file size");
    }
  } else if (data != "binary" && data != "ascii") {
    throw InputError(path, "DATA", "must be ascii, binary or binary_compressed");
  }
  // PCL goes on reading header lines after DATA, until it meets one it does not know: data
  // that begins with a header keyword (after empty or '#' lines) would redefine the cloud, e.g.
  // "POINTS 1000000000" allocating for it or a bare "DATA" throwing std::out_of_range from PCL
  // (found by fuzzing). Refuse data that PCL would read as header.
  in.clear();
  in.seekg(static_cast<std::streamoff>(header_bytes));
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    std::istringstream words(line);
    std::string key;
    words >> key;
    if (!key.empty() && key[0] == '#') continue;
    for (const char* keyword : {"VERSION", "FIELDS", "COLUMNS", "SIZE", "TYPE", "COUNT", "WIDTH",
                                "HEIGHT", "VIEWPOINT", "POINTS", "DATA"}) {
      if (key.rfind(keyword, 0) == 0) {
        throw InputError(path, "DATA",
                         "the data begins with a header keyword (" + std::string(keyword) +
                             "), which PCL would read as part of the header");
      }
    }
    break;
  }
}

}  // namespace

namespace {

uint32_t TypeBytes(uint8_t datatype) {
  switch (datatype) {
    case pcl::PCLPointField::INT8:
    case pcl::PCLPointField::UINT8:
      return 1;
    case pcl::PCLPointField::INT16:
    case pcl::PCLPointField::UINT16:
      return 2;
    case pcl::PCLPointField::FLOAT64:
      return 8;
    default:
      return 4;
  }
}

}  // namespace

PcdCloud ReadPcdFields(const std::string& path, const DepthModel* depth_model) {
  namespace fs = std::filesystem;
  std::error_code ec;
  CheckRegularInputFile(path);  // missing, a folder, a FIFO or a device: refused, never waited on
  const uintmax_t file_size = fs::file_size(path, ec);
  if (ec) throw InputError(path, "cannot determine file size");

  pcl::console::setVerbosityLevel(pcl::console::L_ALWAYS);  // errors are reported by us
  // PCL trusts the header: it segfaults on a header without fields and allocates whatever size
  // the header declares. Check the header here first, against the file's real size.
  CheckPcdHeader(path, file_size);
  pcl::PCDReader reader;
  pcl::PCLPointCloud2 cloud;
  if (reader.read(path, cloud) < 0) throw InputError(path, "cannot read PCD data (corrupt?)");
  const pcl::PCLPointField* fx = FindField(cloud, "x");
  const pcl::PCLPointField* fy = FindField(cloud, "y");
  const pcl::PCLPointField* fz = FindField(cloud, "z");
  if (!fx || !fy || !fz) throw InputError(path, "x/y/z", "PCD lacks x, y or z");
  const pcl::PCLPointField* frgb = FindField(cloud, "rgb");
  if (!frgb) frgb = FindField(cloud, "rgba");
  for (const pcl::PCLPointField& f : cloud.fields) {
    const uint64_t count = std::max<uint32_t>(f.count, 1);
    if (static_cast<uint64_t>(f.offset) + TypeBytes(f.datatype) * count > cloud.point_step) {
      throw InputError(path, f.name, "field lies outside the point record");
    }
  }
  for (const pcl::PCLPointField* f : {fx, fy, fz}) {
    if (f->datatype != pcl::PCLPointField::FLOAT32 && f->datatype != pcl::PCLPointField::FLOAT64) {
      throw InputError(path, f->name, "must be float or double");
    }
  }
  if (frgb && frgb->datatype != pcl::PCLPointField::FLOAT32 &&
      frgb->datatype != pcl::PCLPointField::UINT32 && frgb->datatype != pcl::PCLPointField::INT32) {
    throw InputError(path, frgb->name, "must be a 4-byte packed colour");
  }
  const uint64_t n = static_cast<uint64_t>(cloud.width) * cloud.height;
  if (cloud.data.size() < n * cloud.point_step) throw InputError(path, "PCD data is truncated");

  // The fields hdr3d reads, and the rest.
  const pcl::PCLPointField* fintensity = FindField(cloud, "intensity");
  const char* const kOwn[] = {"light_r",   "light_g",         "light_b", "exposure",
                              "certainty", "light_certainty", "camera"};
  const pcl::PCLPointField* own[7];
  for (int i = 0; i < 7; ++i) own[i] = FindField(cloud, kOwn[i]);
  const pcl::PCLPointField* fnormal[3] = {
      FindField(cloud, "normal_x"), FindField(cloud, "normal_y"), FindField(cloud, "normal_z")};
  const bool have_normals = fnormal[0] && fnormal[1] && fnormal[2];
  const bool light_fields = own[0] && own[1] && own[2];
  if (fintensity && frgb) fintensity = nullptr;  // intensity is light only without colour
  struct Extra {
    const pcl::PCLPointField* field;
    uint32_t element;
  };
  std::vector<Extra> extra_fields;
  PcdCloud out;
  for (const pcl::PCLPointField& f : cloud.fields) {
    if (&f == fx || &f == fy || &f == fz || &f == frgb || &f == fintensity || f.name == "_" ||
        f.name.empty()) {
      continue;
    }
    bool known = have_normals && (&f == fnormal[0] || &f == fnormal[1] || &f == fnormal[2]);
    for (int i = 0; i < 7; ++i) known = known || (&f == own[i] && (i >= 3 || light_fields));
    if (known) continue;
    const uint32_t count = std::max<uint32_t>(f.count, 1);
    for (uint32_t e = 0; e < count; ++e) {
      std::string name = count == 1 ? f.name : f.name + "_" + std::to_string(e);
      for (char& c : name) {
        if (!std::isalnum(static_cast<unsigned char>(c)) && c != '_' && c != '.' && c != '-')
          c = '_';
      }
      extra_fields.push_back({&f, e});
      out.extras.push_back({name, {}});
    }
  }

  out.cloud.points.reserve(n);
  for (uint64_t i = 0; i < n; ++i) {
    const uint8_t* rec = cloud.data.data() + i * cloud.point_step;
    const double x = ReadScalar(rec + fx->offset, fx->datatype);
    const double y = ReadScalar(rec + fy->offset, fy->datatype);
    const double z = ReadScalar(rec + fz->offset, fz->datatype);
    if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z)) continue;
    Point7 p;
    p.x = static_cast<float>(x);
    p.y = static_cast<float>(y);
    p.z = static_cast<float>(z);
    p.certainty = depth_model != nullptr ? depth_model->Certainty(p.z) : 1.0f;
    if (frgb) {
      uint32_t packed;
      std::memcpy(&packed, rec + frgb->offset, 4);
      p.red = static_cast<uint8_t>((packed >> 16) & 0xff);
      p.green = static_cast<uint8_t>((packed >> 8) & 0xff);
      p.blue = static_cast<uint8_t>(packed & 0xff);
      p.light_r = SrgbByteToLinear(p.red);
      p.light_g = SrgbByteToLinear(p.green);
      p.light_b = SrgbByteToLinear(p.blue);
      p.light_certainty = 1;
    } else if (fintensity) {
      const float v =
          static_cast<float>(ReadScalar(rec + fintensity->offset, fintensity->datatype));
      p.light_r = p.light_g = p.light_b = v;
      p.light_certainty = 1;
    }
    auto value = [&](const pcl::PCLPointField* f) {
      return static_cast<float>(ReadScalar(rec + f->offset, f->datatype));
    };
    if (light_fields) {
      p.light_r = value(own[0]);
      p.light_g = value(own[1]);
      p.light_b = value(own[2]);
    }
    if (own[3]) p.exposure_k = value(own[3]);
    if (own[4]) p.certainty = value(own[4]);
    if (own[5]) p.light_certainty = value(own[5]);
    if (own[6]) {
      const double c = ReadScalar(rec + own[6]->offset, own[6]->datatype);
      if (!(c >= 0 && c <= 65535) || c != std::floor(c)) {
        throw InputError(path, "camera", "point " + std::to_string(i) + ": not a camera index");
      }
      p.camera_id = static_cast<uint16_t>(c);
    }
    out.cloud.points.push_back(p);
    if (have_normals) {  // PCL's NaN normal ("not computed") is hdr3d's unknown 0 0 0
      Normal nv{value(fnormal[0]), value(fnormal[1]), value(fnormal[2])};
      if (!std::isfinite(nv.x) || !std::isfinite(nv.y) || !std::isfinite(nv.z)) nv = Normal{};
      out.normals.push_back(nv);
    }
    for (size_t e = 0; e < extra_fields.size(); ++e) {
      const pcl::PCLPointField* f = extra_fields[e].field;
      const double v = ReadScalar(
          rec + f->offset + extra_fields[e].element * TypeBytes(f->datatype), f->datatype);
      out.extras[e].values.push_back(static_cast<float>(v));
    }
  }
  // A display colour from the light where the file has none.
  if (!frgb && (light_fields || fintensity))
    AssignDisplayColours(&out.cloud, DisplayColours::kCamera);
  out.cloud.Validate(path);
  return out;
}

PointCloud7 ReadPcd(const std::string& path) { return ReadPcdFields(path).cloud; }

}  // namespace hdr3d

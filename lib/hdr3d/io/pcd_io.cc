#include "hdr3d/io/pcd_io.h"

#include <pcl/PCLPointCloud2.h>
#include <pcl/console/print.h>
#include <pcl/io/pcd_io.h>

#include <cmath>
#include <cstring>
#include <filesystem>

#include "hdr3d/cloud/point_cloud7.h"
#include "hdr3d/core/error.h"

namespace hdr3d {
namespace {

const pcl::PCLPointField* FindField(const pcl::PCLPointCloud2& cloud, const std::string& name) {
  for (const auto& f : cloud.fields) {
    if (f.name == name) return &f;
  }
  return nullptr;
}

double ReadScalar(const uint8_t* p, uint8_t datatype) {
  switch (datatype) {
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

}  // namespace

PointCloud7 ReadPcd(const std::string& path) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::exists(path, ec)) throw InputError(path, "no such file");
  if (fs::is_directory(path, ec)) throw InputError(path, "is a directory, expected a file");
  const uintmax_t file_size = fs::file_size(path, ec);
  if (ec) throw InputError(path, "cannot determine file size");

  pcl::console::setVerbosityLevel(pcl::console::L_ALWAYS);  // errors are reported by us
  pcl::PCDReader reader;
  pcl::PCLPointCloud2 header;
  Eigen::Vector4f origin;
  Eigen::Quaternionf orientation;
  int version = 0, data_type = 0;
  unsigned int data_index = 0;
  if (reader.readHeader(path, header, origin, orientation, version, data_type, data_index) < 0) {
    throw InputError(path, "not a readable PCD file (malformed header)");
  }
  // PCL's reader trusts the header; it crashes on a file that declares no fields.
  if (header.fields.empty() || header.point_step == 0) {
    throw InputError(path, "not a PCD file (no FIELDS/SIZE/TYPE declared)");
  }
  const uint64_t points = static_cast<uint64_t>(header.width) * header.height;
  if (points > (uint64_t{1} << 32) || header.point_step > (1u << 16)) {
    throw InputError(path, "header declares an implausibly large cloud");
  }
  const uint64_t available = file_size > data_index ? file_size - data_index : 0;
  if (data_type == 1 && points * header.point_step > available) {  // binary
    throw InputError(path, "header declares " + std::to_string(points) +
                               " points but the file is too short (truncated?)");
  }
  if (data_type == 0 && points * 2 * std::max<size_t>(1, header.fields.size()) > available + 1) {
    throw InputError(path, "header declares " + std::to_string(points) +
                               " points but the file is too short (truncated?)");
  }

  pcl::PCLPointCloud2 cloud;
  if (reader.read(path, cloud) < 0) throw InputError(path, "cannot read PCD data (corrupt?)");
  const pcl::PCLPointField* fx = FindField(cloud, "x");
  const pcl::PCLPointField* fy = FindField(cloud, "y");
  const pcl::PCLPointField* fz = FindField(cloud, "z");
  if (!fx || !fy || !fz) throw InputError(path, "x/y/z", "PCD lacks x, y or z");
  const pcl::PCLPointField* frgb = FindField(cloud, "rgb");
  if (!frgb) frgb = FindField(cloud, "rgba");
  for (const pcl::PCLPointField* f : {fx, fy, fz, frgb}) {
    if (f == nullptr) continue;
    const bool is_float =
        f->datatype == pcl::PCLPointField::FLOAT32 || f->datatype == pcl::PCLPointField::FLOAT64;
    const uint32_t size = f->datatype == pcl::PCLPointField::FLOAT64 ? 8 : 4;
    if (f != frgb && !is_float) throw InputError(path, f->name, "must be float or double");
    if (f == frgb && f->datatype != pcl::PCLPointField::FLOAT32 &&
        f->datatype != pcl::PCLPointField::UINT32 && f->datatype != pcl::PCLPointField::INT32) {
      throw InputError(path, f->name, "must be a 4-byte packed colour");
    }
    if (static_cast<uint64_t>(f->offset) + size > cloud.point_step) {
      throw InputError(path, f->name, "field lies outside the point record");
    }
  }
  const uint64_t n = static_cast<uint64_t>(cloud.width) * cloud.height;
  if (cloud.data.size() < n * cloud.point_step) throw InputError(path, "PCD data is truncated");

  PointCloud7 out;
  out.points.reserve(n);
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
    p.certainty = 1;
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
    }
    out.points.push_back(p);
  }
  out.Validate(path);
  return out;
}

}  // namespace hdr3d

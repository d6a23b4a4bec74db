#include "hdr3d/cloud/cloud_ops.h"

#include <algorithm>
#include <cmath>
#include <unordered_map>

#include "hdr3d/core/error.h"

namespace hdr3d {

void TransformCloud(const Pose& target_from_source, PointCloud7* cloud) {
  for (Point7& p : cloud->points) {
    const Eigen::Vector3d q = target_from_source * Eigen::Vector3d(p.x, p.y, p.z);
    p.x = static_cast<float>(q.x());
    p.y = static_cast<float>(q.y());
    p.z = static_cast<float>(q.z());
  }
}

void CropCloud(const Eigen::Vector3d& min_m, const Eigen::Vector3d& max_m, PointCloud7* cloud) {
  auto outside = [&](const Point7& p) {
    return !(p.x >= min_m.x() && p.x <= max_m.x() && p.y >= min_m.y() && p.y <= max_m.y() &&
             p.z >= min_m.z() && p.z <= max_m.z());
  };
  cloud->points.erase(std::remove_if(cloud->points.begin(), cloud->points.end(), outside),
                      cloud->points.end());
}

PointCloud7 VoxelDownsample(const PointCloud7& cloud, double side_m) {
  if (!(side_m > 0) || !std::isfinite(side_m)) {
    throw InputError("voxel side", "must be a finite length > 0");
  }
  struct Acc {
    double w = 0, x = 0, y = 0, z = 0, sx = 0, sy = 0, sz = 0;  // weighted and plain sums
    double lw = 0, r = 0, g = 0, b = 0, k = 0;
    float br = 0, bg = 0, bb = 0, bk = 1;  // brightest bound without certainty
    size_t n = 0;
    float best_certainty = -1;
    uint16_t camera = 0;
    uint8_t red = 0, green = 0, blue = 0;
  };
  struct Key {
    int64_t x, y, z;
    bool operator==(const Key& o) const { return x == o.x && y == o.y && z == o.z; }
  };
  struct KeyHash {
    size_t operator()(const Key& k) const {
      return size_t(k.x * 73856093) ^ size_t(k.y * 19349663) ^ size_t(k.z * 83492791);
    }
  };
  std::unordered_map<Key, size_t, KeyHash> index;
  std::vector<Acc> acc;
  index.reserve(cloud.size());
  // Voxel indices must fit int64 (a tiny side and a far point would overflow): bounded.
  auto cell = [&](float v, const char* axis) {
    const double c = std::floor(double(v) / side_m);
    if (!(std::abs(c) < 4.0e18)) {
      throw InputError("voxel side", std::string("too small for the cloud's ") + axis +
                                         " coordinates (more than 4e18 voxels from 0)");
    }
    return static_cast<int64_t>(c);
  };
  for (const Point7& p : cloud.points) {
    const Key key{cell(p.x, "x"), cell(p.y, "y"), cell(p.z, "z")};
    auto [it, fresh] = index.try_emplace(key, acc.size());
    if (fresh) acc.emplace_back();
    Acc& a = acc[it->second];
    a.w += p.certainty;
    a.x += double(p.certainty) * p.x;
    a.y += double(p.certainty) * p.y;
    a.z += double(p.certainty) * p.z;
    a.sx += p.x;
    a.sy += p.y;
    a.sz += p.z;
    ++a.n;
    if (p.light_certainty > 0) {
      a.lw += p.light_certainty;
      a.r += double(p.light_certainty) * p.light_r;
      a.g += double(p.light_certainty) * p.light_g;
      a.b += double(p.light_certainty) * p.light_b;
      a.k += double(p.light_certainty) * p.exposure_k;
    } else if (p.light_r + p.light_g + p.light_b > a.br + a.bg + a.bb) {
      a.br = p.light_r, a.bg = p.light_g, a.bb = p.light_b, a.bk = p.exposure_k;
    }
    if (p.certainty > a.best_certainty) {
      a.best_certainty = p.certainty;
      a.camera = p.camera_id;
      a.red = p.red, a.green = p.green, a.blue = p.blue;
    }
  }
  PointCloud7 out;
  out.points.reserve(acc.size());
  for (const Acc& a : acc) {
    Point7 q;
    if (a.w > 0) {
      q.x = float(a.x / a.w), q.y = float(a.y / a.w), q.z = float(a.z / a.w);
    } else {
      q.x = float(a.sx / a.n), q.y = float(a.sy / a.n), q.z = float(a.sz / a.n);
    }
    q.certainty = float(a.w);
    if (a.lw > 0) {
      q.light_r = float(a.r / a.lw), q.light_g = float(a.g / a.lw), q.light_b = float(a.b / a.lw);
      q.exposure_k = float(a.k / a.lw);
      q.light_certainty = float(a.lw);
    } else {
      q.light_r = a.br, q.light_g = a.bg, q.light_b = a.bb, q.exposure_k = a.bk;
      q.light_certainty = 0;
    }
    q.camera_id = a.camera;
    q.red = a.red, q.green = a.green, q.blue = a.blue;
    out.points.push_back(q);
  }
  return out;
}

}  // namespace hdr3d

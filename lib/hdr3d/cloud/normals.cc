#include "hdr3d/cloud/normals.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/core/utility.hpp>

#include "hdr3d/cloud/packed_points.h"
#include "hdr3d/core/error.h"

namespace hdr3d {

// Written here rather than through PCL's NormalEstimation: the library does not link PCL (only
// the PCD reader does), and the k-d tree (nanoflann) and the 3x3 eigen solve (Eigen) are what
// PCL would use too.
std::vector<Normal> EstimateNormals(const PointCloud7& cloud, const NormalOptions& options) {
  if (options.neighbours < 3) throw InputError("", "normals: need at least 3 neighbours");
  std::vector<Normal> normals(cloud.size());
  if (cloud.size() < 3) return normals;
  const PackedPoints packed(cloud);
  PackedKdTree tree(3, packed, nanoflann::KDTreeSingleIndexAdaptorParams(16));
  tree.buildIndex();
  const size_t k = std::min<size_t>(static_cast<size_t>(options.neighbours), cloud.size());
  const double max_sq = options.max_radius_m > 0 ? options.max_radius_m * options.max_radius_m
                                                 : std::numeric_limits<double>::infinity();
  cv::parallel_for_(cv::Range(0, static_cast<int>(cloud.size())), [&](const cv::Range& range) {
    std::vector<uint32_t> index(k);
    std::vector<float> dist_sq(k);
    for (int i = range.start; i < range.end; ++i) {
      const float* q = packed.at(static_cast<size_t>(i));
      const size_t found = tree.knnSearch(q, k, index.data(), dist_sq.data());
      // Mean and covariance in double, about the query point (small numbers, no cancellation).
      Eigen::Vector3d sum = Eigen::Vector3d::Zero();
      Eigen::Matrix3d outer = Eigen::Matrix3d::Zero();
      int n = 0;
      for (size_t j = 0; j < found; ++j) {
        if (dist_sq[j] > max_sq) continue;
        const float* p = packed.at(index[j]);
        const Eigen::Vector3d d(double{p[0]} - q[0], double{p[1]} - q[1], double{p[2]} - q[2]);
        sum += d;
        outer += d * d.transpose();
        ++n;
      }
      if (n < 3) continue;
      const Eigen::Vector3d mean = sum / n;
      const Eigen::Matrix3d covariance = outer / n - mean * mean.transpose();
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(covariance);
      const Eigen::Vector3d values = solver.eigenvalues();               // ascending
      if (!(values(1) > 1e-12 * std::max(values(2), 1e-300))) continue;  // collinear or one spot
      Eigen::Vector3d normal = solver.eigenvectors().col(0).normalized();
      const Point7& pt = cloud.points[static_cast<size_t>(i)];
      const Eigen::Vector3d viewpoint = pt.camera_id < options.viewpoints.size()
                                            ? options.viewpoints[pt.camera_id]
                                            : Eigen::Vector3d::Zero();
      if (normal.dot(viewpoint - Eigen::Vector3d(pt.x, pt.y, pt.z)) < 0) normal = -normal;
      normals[static_cast<size_t>(i)] = {static_cast<float>(normal.x()),
                                         static_cast<float>(normal.y()),
                                         static_cast<float>(normal.z())};
    }
  });
  return normals;
}

}  // namespace hdr3d

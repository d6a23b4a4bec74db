#include "hdr3d/cloud/icp.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "hdr3d/cloud/packed_points.h"
#include "hdr3d/core/error.h"

namespace hdr3d {
namespace {

// I = ln(luminance) / ln(1000), or NaN without certain light.
double Intensity(const Point7& p) {
  const double l = 0.0722 * p.light_b + 0.7152 * p.light_g + 0.2126 * p.light_r;
  if (!(p.light_certainty > 0) || !(l > 0)) return std::numeric_limits<double>::quiet_NaN();
  return std::log(l) / std::log(1000.0);
}

// Per target point, computed when first needed: the unit normal (NaN when the neighbourhood is
// degenerate) and the light gradient on the tangent plane (NaN without light).
struct Surface {
  Eigen::Vector3d normal, gradient;
  double intensity;
};

class TargetSurfaces {
 public:
  TargetSurfaces(const PointCloud7& target, const PackedKdTree& tree, int k)
      : target_(target), tree_(tree), k_(k), done_(target.size(), 0), surface_(target.size()) {}

  const Surface& At(uint32_t i) {
    if (!done_[i]) {
      Compute(i);
      done_[i] = 1;
    }
    return surface_[i];
  }

 private:
  void Compute(uint32_t i) {
    const Point7& p = target_.points[i];
    const float query[3] = {p.x, p.y, p.z};
    std::vector<uint32_t> idx(k_);
    std::vector<float> d2(k_);
    const size_t found = tree_.knnSearch(query, k_, idx.data(), d2.data());
    Surface& s = surface_[i];
    const double nan = std::numeric_limits<double>::quiet_NaN();
    s.normal = s.gradient = Eigen::Vector3d::Constant(nan);
    s.intensity = Intensity(p);
    if (found < 3) return;
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (size_t j = 0; j < found; ++j) mean += Position(idx[j]);
    mean /= double(found);
    Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
    for (size_t j = 0; j < found; ++j) {
      const Eigen::Vector3d d = Position(idx[j]) - mean;
      cov += d * d.transpose();
    }
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
    if (eig.info() != Eigen::Success || !(eig.eigenvalues()(1) > 0)) return;
    const Eigen::Vector3d n = eig.eigenvectors().col(0);  // smallest eigenvalue
    s.normal = n;
    if (std::isnan(s.intensity)) return;
    // Least squares on the tangent plane: I_j - I_p = d . (p'_j - p), with d . n = 0 as one more
    // equation (weighted by the neighbour count), as Open3D does.
    const Eigen::Vector3d x = Position(i);
    Eigen::Matrix3d ata = Eigen::Matrix3d::Zero();
    Eigen::Vector3d atb = Eigen::Vector3d::Zero();
    int used = 0;
    for (size_t j = 0; j < found; ++j) {
      if (idx[j] == i) continue;
      const double ij = Intensity(target_.points[idx[j]]);
      if (std::isnan(ij)) continue;
      const Eigen::Vector3d q = Position(idx[j]);
      const Eigen::Vector3d on_plane = q - (q - x).dot(n) * n;
      const Eigen::Vector3d a = on_plane - x;
      ata += a * a.transpose();
      atb += a * (ij - s.intensity);
      ++used;
    }
    if (used < 3) return;
    ata += double(used) * n * n.transpose();
    const Eigen::LDLT<Eigen::Matrix3d> solve(ata);
    if (solve.info() != Eigen::Success) return;
    const Eigen::Vector3d g = solve.solve(atb);
    if (g.allFinite()) s.gradient = g - g.dot(n) * n;
  }

  Eigen::Vector3d Position(uint32_t i) const {
    const Point7& p = target_.points[i];
    return Eigen::Vector3d(p.x, p.y, p.z);
  }

  const PointCloud7& target_;
  const PackedKdTree& tree_;
  int k_;
  std::vector<uint8_t> done_;
  std::vector<Surface> surface_;
};

// The rotation exp([w]x) and the translation v of a twist (w, v) applied as X <- R X + v.
Pose TwistToPose(const Eigen::Matrix<double, 6, 1>& xi) {
  Pose p;
  const Eigen::Vector3d w = xi.head<3>();
  const double angle = w.norm();
  if (angle > 0) p.rotation = Eigen::AngleAxisd(angle, w / angle).toRotationMatrix();
  p.translation = xi.tail<3>();
  return p;
}

}  // namespace

IcpResult RefineColouredIcp(const PointCloud7& target, const PointCloud7& source,
                            const IcpOptions& o) {
  if (!(std::isfinite(o.max_distance_m) && o.max_distance_m > 0)) {
    throw InputError("icp options", "max_distance_m", "must be > 0");
  }
  if (o.iterations < 0) throw InputError("icp options", "iterations", "must be >= 0");
  if (!(o.lambda_geometric > 0 && o.lambda_geometric <= 1)) {
    throw InputError("icp options", "lambda_geometric", "must be in (0, 1]");
  }
  if (o.neighbours < 3 || o.neighbours > 100) {
    throw InputError("icp options", "neighbours", "must be in 3..100");
  }
  if (o.subsample < 1) throw InputError("icp options", "subsample", "must be >= 1");
  if (target.size() < size_t(o.neighbours)) {
    throw InputError("icp", "target", "has fewer points than the neighbours of a normal");
  }
  const PackedPoints positions(target);
  PackedKdTree tree(3, positions, nanoflann::KDTreeSingleIndexAdaptorParams(16));
  tree.buildIndex();
  TargetSurfaces surfaces(target, tree, o.neighbours);

  std::vector<uint32_t> sample;
  for (size_t i = 0; i < source.size(); i += size_t(o.subsample)) sample.push_back(uint32_t(i));
  const double wg = std::sqrt(o.lambda_geometric), wc = std::sqrt(1 - o.lambda_geometric);
  const float max_d2 = float(o.max_distance_m * o.max_distance_m);

  IcpResult result;
  Pose pose;
  // One pass at `pose`: the normal equations, and the count and RMS of the geometric residuals.
  // The light residuals are taken relative to their median, which absorbs a difference of gain
  // between the two cameras' light (an offset in I) that would otherwise pull the pose along
  // the light gradients.
  struct LightTerm {
    Eigen::Matrix<double, 6, 1> j;
    double r;
  };
  std::vector<LightTerm> light;
  std::vector<double> residuals;
  auto accumulate = [&](Eigen::Matrix<double, 6, 6>* jtj, Eigen::Matrix<double, 6, 1>* jtr,
                        size_t* count, double* rmse) {
    jtj->setZero();
    jtr->setZero();
    light.clear();
    double sum2 = 0;
    size_t n = 0;
    for (uint32_t i : sample) {
      const Point7& p = source.points[i];
      const Eigen::Vector3d s = pose * Eigen::Vector3d(p.x, p.y, p.z);
      const float query[3] = {float(s.x()), float(s.y()), float(s.z())};
      uint32_t nearest;
      float d2;
      if (tree.knnSearch(query, 1, &nearest, &d2) != 1 || !(d2 <= max_d2)) continue;
      const Surface& t = surfaces.At(nearest);
      if (!t.normal.allFinite()) continue;
      const Point7& q = target.points[nearest];
      const Eigen::Vector3d qx(q.x, q.y, q.z);
      const double rg = (s - qx).dot(t.normal);
      Eigen::Matrix<double, 6, 1> jg;
      jg << s.cross(t.normal), t.normal;
      double w = 1;
      if (o.depth_model) {
        const double es = o.depth_model->SigmaFromCertaintyM(p.certainty, o.disparity_sigma_codes);
        const double et = o.depth_model->SigmaFromCertaintyM(q.certainty, o.disparity_sigma_codes);
        w = std::isfinite(es) && std::isfinite(et) && es + et > 0
                ? 1 / (es * es + et * et) * (2e-3 * 2e-3)  // 1 for two points of 2 mm each
                : 0;
      }
      *jtj += (w * wg * wg) * jg * jg.transpose();
      *jtr += (w * wg * wg) * jg * rg;
      sum2 += rg * rg;
      ++n;
      const double is = Intensity(p);
      if (wc > 0 && t.gradient.allFinite() && !std::isnan(is)) {
        LightTerm term;
        term.j << s.cross(t.gradient), t.gradient;
        term.r = t.intensity + t.gradient.dot(s - qx) - is;
        light.push_back(term);
      }
    }
    if (!light.empty()) {
      residuals.resize(light.size());
      for (size_t k = 0; k < light.size(); ++k) residuals[k] = light[k].r;
      std::nth_element(residuals.begin(), residuals.begin() + residuals.size() / 2,
                       residuals.end());
      const double offset = residuals[residuals.size() / 2];
      for (const LightTerm& term : light) {
        const double rc = term.r - offset;
        // Huber weight: a light that differs between the views (highlights, a sample across an
        // edge, a clipped neighbour) must not pull the pose.
        const double huber = std::abs(rc) <= o.light_huber ? 1 : o.light_huber / std::abs(rc);
        *jtj += (huber * wc * wc) * term.j * term.j.transpose();
        *jtr += (huber * wc * wc) * term.j * rc;
      }
    }
    *count = n;
    *rmse = n ? std::sqrt(sum2 / double(n)) : std::numeric_limits<double>::quiet_NaN();
  };
  Eigen::Matrix<double, 6, 6> jtj;
  Eigen::Matrix<double, 6, 1> jtr;
  size_t count = 0;
  double rmse = 0;
  accumulate(&jtj, &jtr, &count, &rmse);
  result.initial_rmse_m = rmse;
  for (int it = 0; it < o.iterations && count >= 6; ++it) {
    const Eigen::LDLT<Eigen::Matrix<double, 6, 6>> solve(jtj);
    if (solve.info() != Eigen::Success) break;
    const Eigen::Matrix<double, 6, 1> xi = -solve.solve(jtr);
    if (!xi.allFinite()) break;
    pose = TwistToPose(xi) * pose;
    ++result.iterations;
    accumulate(&jtj, &jtr, &count, &rmse);
    if (xi.head<3>().norm() < o.converged_rad && xi.tail<3>().norm() < o.converged_m) {
      result.converged = true;
      break;
    }
  }
  result.target_from_source = pose;
  result.information = jtj;
  result.correspondences = count;
  result.fitness = sample.empty() ? 0 : double(count) / double(sample.size());
  result.rmse_m = rmse;
  return result;
}

}  // namespace hdr3d

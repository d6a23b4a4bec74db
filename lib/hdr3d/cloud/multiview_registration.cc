#include "hdr3d/cloud/multiview_registration.h"

#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include <Eigen/Cholesky>
#include <cmath>

#include "hdr3d/core/error.h"

namespace hdr3d {
namespace {

// One edge of the pose graph: ICP measured, in the frame the clouds were in at the start of the
// round, target ~ delta * source. With per-cloud updates D (angle-axis, translation), the error
// e = log(D_i^-1 D_j delta^-1) (rotation vector, translation), whitened by the Cholesky factor of
// ICP's information: r = L^T e, so that r^T r = e^T Omega e.
struct EdgeCost {
  EdgeCost(const Pose& delta, const Eigen::Matrix<double, 6, 6>& sqrt_information)
      : delta_(delta), l_(sqrt_information) {}

  template <typename T>
  bool operator()(const T* di, const T* dj, T* residual) const {
    T ri[9], rj[9];
    ceres::AngleAxisToRotationMatrix(di, ceres::ColumnMajorAdapter3x3(ri));
    ceres::AngleAxisToRotationMatrix(dj, ceres::ColumnMajorAdapter3x3(rj));
    using M3 = Eigen::Matrix<T, 3, 3>;
    using V3 = Eigen::Matrix<T, 3, 1>;
    const Eigen::Map<const Eigen::Matrix<T, 3, 3, Eigen::ColMajor>> Ri(ri), Rj(rj);
    const V3 ti(di[3], di[4], di[5]), tj(dj[3], dj[4], dj[5]);
    const M3 rd = delta_.rotation.cast<T>();
    const V3 td = delta_.translation.cast<T>();
    // D_i^-1 D_j: (Ri^T Rj, Ri^T (tj - ti)); then * delta^-1 = (Rd^T, -Rd^T td).
    const M3 re = Ri.transpose() * Rj * rd.transpose();
    const V3 te = Ri.transpose() * (Rj * (-(rd.transpose() * td)) + tj - ti);
    T re_col[9];
    for (int c = 0; c < 3; ++c) {
      for (int r = 0; r < 3; ++r) re_col[c * 3 + r] = re(r, c);
    }
    T e[6];
    ceres::RotationMatrixToAngleAxis(re_col, e);  // column-major
    e[3] = te(0);
    e[4] = te(1);
    e[5] = te(2);
    for (int r = 0; r < 6; ++r) {
      residual[r] = T(0);
      for (int c = 0; c < 6; ++c) residual[r] += T(l_(c, r)) * e[c];  // (L^T e)_r
    }
    return true;
  }

  Pose delta_;
  Eigen::Matrix<double, 6, 6> l_;
};

Pose FromParameters(const double* d) {
  Pose p;
  const Eigen::Vector3d w(d[0], d[1], d[2]);
  const double angle = w.norm();
  if (angle > 0) p.rotation = Eigen::AngleAxisd(angle, w / angle).toRotationMatrix();
  p.translation = Eigen::Vector3d(d[3], d[4], d[5]);
  return p;
}

}  // namespace

void MultiviewOptions::Validate() const {
  if (max_distance_m.empty())
    throw InputError("multiview options", "max_distance_m", "needs one value per round");
  for (double d : max_distance_m) {
    if (!(std::isfinite(d) && d > 0)) {
      throw InputError("multiview options", "max_distance_m", "must be > 0 metres");
    }
  }
  if (!(min_fitness >= 0 && min_fitness <= 1)) {
    throw InputError("multiview options", "min_fitness", "must be in [0, 1]");
  }
  if (max_index_gap < 0) throw InputError("multiview options", "max_index_gap", "must be >= 0");
  if (max_graph_iterations < 1) {
    throw InputError("multiview options", "max_graph_iterations", "must be >= 1");
  }
}

MultiviewResult RegisterMultiview(const std::vector<const PointCloud7*>& clouds,
                                  const MultiviewOptions& o) {
  o.Validate();
  const int n = static_cast<int>(clouds.size());
  if (n < 2) throw InputError("registration", "clouds", "needs at least 2 clouds");
  if (o.fixed < 0 || o.fixed >= n) throw InputError("registration", "fixed", "out of range");
  const auto name = [&](int i) {
    return i < static_cast<int>(o.cloud_names.size()) ? QuoteName(o.cloud_names[i])
                                                      : "cloud " + std::to_string(i);
  };
  MultiviewResult result;
  result.corrections.assign(n, Pose());
  std::vector<PointCloud7> moved(n);
  for (int i = 0; i < n; ++i) moved[i] = *clouds[i];
  for (double max_distance : o.max_distance_m) {
    ++result.rounds;
    result.pairs.clear();
    result.warnings.clear();
    IcpOptions icp = o.icp;
    icp.max_distance_m = max_distance;
    std::vector<int> edges_of(n, 0);
    for (int i = 0; i < n; ++i) {
      for (int j = i + 1; j < n; ++j) {
        if (o.max_index_gap > 0 && j - i > o.max_index_gap) continue;
        if (moved[i].size() < size_t(icp.neighbours) || moved[j].size() == 0) continue;
        PairEdge e;
        e.target = i;
        e.source = j;
        try {
          e.icp = RefineColouredIcp(moved[i], moved[j], icp);
        } catch (const Error& error) {
          // The file that failed to register, and the one it was registered onto.
          const std::string source =
              j < static_cast<int>(o.cloud_names.size()) ? o.cloud_names[j] : name(j);
          throw InputError(source, error.field(),
                           "cannot register onto " + name(i) + ": " + error.reason());
        }
        e.used = e.icp.fitness >= o.min_fitness && e.icp.correspondences >= o.min_correspondences &&
                 e.icp.information.allFinite();
        if (e.used && !e.icp.converged) {
          result.warnings.push_back("ICP of " + name(j) + " onto " + name(i) +
                                    " stopped at its cap of " + std::to_string(icp.iterations) +
                                    " iterations");
        }
        if (e.used) ++edges_of[i], ++edges_of[j];
        result.pairs.push_back(e);
      }
    }
    for (int i = 0; i < n; ++i) {
      if (edges_of[i] == 0) {
        result.warnings.push_back(name(i) +
                                  " overlaps no other enough to register: its pose is kept");
      }
    }
    // The pose graph: one update per cloud, the fixed one held.
    std::vector<double> params(6 * size_t(n), 0.0);
    ceres::Problem problem;
    for (int i = 0; i < n; ++i) problem.AddParameterBlock(&params[6 * i], 6);
    for (const PairEdge& e : result.pairs) {
      if (!e.used) continue;
      Eigen::Matrix<double, 6, 6> info = e.icp.information;
      info = 0.5 * (info + info.transpose());
      info += 1e-9 * std::max(info.trace(), 1e-12) * Eigen::Matrix<double, 6, 6>::Identity();
      const Eigen::LLT<Eigen::Matrix<double, 6, 6>> llt(info);
      if (llt.info() != Eigen::Success) continue;
      const Eigen::Matrix<double, 6, 6> l = llt.matrixL();
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<EdgeCost, 6, 6, 6>(
                                   new EdgeCost(e.icp.target_from_source, l)),
                               nullptr, &params[6 * e.target], &params[6 * e.source]);
    }
    problem.SetParameterBlockConstant(&params[6 * o.fixed]);
    ceres::Solver::Options solver;
    solver.linear_solver_type = ceres::DENSE_QR;
    solver.max_num_iterations = o.max_graph_iterations;
    solver.num_threads = 1;
    solver.logging_type = ceres::SILENT;
    ceres::Solver::Summary summary;
    ceres::Solve(solver, &problem, &summary);
    result.graph_converged =
        result.graph_converged && summary.termination_type == ceres::CONVERGENCE;
    result.final_cost = summary.final_cost;
    for (int i = 0; i < n; ++i) {
      const Pose d = FromParameters(&params[6 * i]);
      if (i == o.fixed) continue;
      TransformCloud(d, &moved[i]);
      result.corrections[i] = d * result.corrections[i];
    }
  }
  return result;
}

}  // namespace hdr3d

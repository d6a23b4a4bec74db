#include "hdr3d/calib/bundle_adjust.h"

#include <ceres/ceres.h>
#include <ceres/product_manifold.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <memory>

#include "hdr3d/camera/distortion.h"
#include "hdr3d/core/error.h"

namespace hdr3d::calib {
namespace {

constexpr double kRadToDeg = 180.0 / 3.14159265358979323846;

// Parameter block layouts.
constexpr int kIntrinsicsSize = 9;  // fx fy cx cy k1 k2 p1 p2 k3
constexpr int kPoseSize = 7;        // quaternion (Eigen order x y z w), then translation, m
using PoseManifold =
    ceres::ProductManifold<ceres::EigenQuaternionManifold, ceres::EuclideanManifold<3>>;

// Reprojection error of one board corner in one sensor. The sensor sees the board through
//   p_sensor = step0 * step1 * ref_from_board * p_board,
// each step a link pose or its inverse (an unused step is a constant identity).
struct CornerCost {
  CornerCost(const Eigen::Vector3d& board_point, const Eigen::Vector2d& observed, bool inverse0,
             bool inverse1, double fixed_aspect)
      : board_point(board_point),
        observed(observed),
        inverse0(inverse0),
        inverse1(inverse1),
        fixed_aspect(fixed_aspect) {}

  template <typename T>
  static Eigen::Matrix<T, 3, 1> Apply(const T* pose, bool inverse,
                                      const Eigen::Matrix<T, 3, 1>& p) {
    const Eigen::Map<const Eigen::Quaternion<T>> rotation(pose);
    const Eigen::Map<const Eigen::Matrix<T, 3, 1>> translation(pose + 4);
    if (inverse) return rotation.conjugate() * (p - translation);
    return rotation * p + translation;
  }

  template <typename T>
  bool operator()(const T* intrinsics, const T* step0, const T* step1, const T* ref_from_board,
                  T* residual) const {
    Eigen::Matrix<T, 3, 1> p = Apply(ref_from_board, false, board_point.cast<T>().eval());
    p = Apply(step1, inverse1, p);
    p = Apply(step0, inverse0, p);
    const T x = p.x() / p.z(), y = p.y() / p.z();
    const T& fx = intrinsics[0];
    const T fy = fixed_aspect > 0 ? T(fixed_aspect) * fx : intrinsics[1];
    const T &cx = intrinsics[2], &cy = intrinsics[3];
    const T &k1 = intrinsics[4], &k2 = intrinsics[5], &p1 = intrinsics[6], &p2 = intrinsics[7],
            &k3 = intrinsics[8];
    // OpenCV's distortion model (docs/formats.md), as CameraModel::Distort.
    T xd, yd;
    BrownDistort(x, y, k1, k2, p1, p2, k3, &xd, &yd);
    residual[0] = fx * xd + cx - T(observed.x());
    residual[1] = fy * yd + cy - T(observed.y());
    return true;
  }

  Eigen::Vector3d board_point;
  Eigen::Vector2d observed;
  bool inverse0, inverse1;
  double fixed_aspect;  // > 0: fy = fixed_aspect * fx
};

// A pose parameter block (quaternion x y z w, translation), held in BundleAdjust's one array.
struct PoseBlock {
  double* x = nullptr;

  void Set(const Pose& pose) {
    const Eigen::Quaterniond quat(pose.rotation);
    x[0] = quat.x();
    x[1] = quat.y();
    x[2] = quat.z();
    x[3] = quat.w();
    for (int i = 0; i < 3; ++i) x[4 + i] = pose.translation(i);
  }
  Pose Get() const {
    Pose pose;
    pose.rotation = Eigen::Quaterniond(x[3], x[0], x[1], x[2]).normalized().toRotationMatrix();
    pose.translation = Eigen::Vector3d(x[4], x[5], x[6]);
    return pose;
  }
};

struct ChainStep {
  int link = -1;  // -1 = identity
  bool inverse = false;
};

// For every sensor, the links from the reference to it: sensor_from_ref = steps[0] * steps[1].
std::vector<std::array<ChainStep, 2>> Chains(const BundleProblem& problem) {
  const int n = static_cast<int>(problem.sensor_names.size());
  if (static_cast<int>(problem.links.size()) != n - 1) {
    throw InputError("calibration", "the links must form a tree over the " + std::to_string(n) +
                                        " sensors (" + std::to_string(n - 1) + " links), got " +
                                        std::to_string(problem.links.size()));
  }
  // Breadth-first from sensor 0; path[s] lists (link, inverse) from the reference outwards.
  std::vector<std::vector<ChainStep>> path(n);
  std::vector<bool> reached(n, false);
  reached[0] = true;
  std::vector<int> queue = {0};
  for (size_t head = 0; head < queue.size(); ++head) {
    const int a = queue[head];
    for (size_t l = 0; l < problem.links.size(); ++l) {
      const Link& link = problem.links[l];
      if (link.target < 0 || link.target >= n || link.source < 0 || link.source >= n) {
        throw InputError("calibration", "link '" + link.name + "' names a sensor out of range");
      }
      int b = -1;
      bool inverse = false;
      if (link.source == a) {
        b = link.target;  // b_from_a = link
      } else if (link.target == a) {
        b = link.source;  // b_from_a = link^-1
        inverse = true;
      }
      if (b < 0 || reached[b]) continue;
      reached[b] = true;
      path[b] = path[a];
      path[b].push_back({static_cast<int>(l), inverse});
      queue.push_back(b);
    }
  }
  std::vector<std::array<ChainStep, 2>> chains(n);
  for (int s = 0; s < n; ++s) {
    if (!reached[s]) {
      throw InputError("calibration", "sensor '" + problem.sensor_names[s] +
                                          "' is not linked to the reference sensor");
    }
    if (path[s].size() > 2) {
      throw InputError("calibration", "sensor '" + problem.sensor_names[s] +
                                          "' is more than two links from the reference");
    }
    // steps[0] is the step nearest the sensor (applied last).
    for (size_t i = 0; i < path[s].size(); ++i) chains[s][i] = path[s][path[s].size() - 1 - i];
  }
  return chains;
}

Pose Compose(const std::array<ChainStep, 2>& chain, const std::vector<Pose>& links) {
  Pose p = Pose::Identity();
  for (const ChainStep& step : chain) {
    if (step.link < 0) continue;
    p = p * (step.inverse ? links[step.link].Inverse() : links[step.link]);
  }
  return p;
}

}  // namespace

RobustLoss ParseRobustLoss(const std::string& name, const std::string& option) {
  if (name == "none") return RobustLoss::kNone;
  if (name == "huber") return RobustLoss::kHuber;
  if (name == "cauchy") return RobustLoss::kCauchy;
  throw InputError(option, "expected none, huber or cauchy, got '" + name + "'");
}

const char* ToString(RobustLoss loss) {
  switch (loss) {
    case RobustLoss::kNone:
      return "none";
    case RobustLoss::kHuber:
      return "huber";
    case RobustLoss::kCauchy:
      return "cauchy";
  }
  return "?";
}

void SolveOptions::Validate() const {
  if (!std::isfinite(loss_scale_px) || !(loss_scale_px > 0)) {
    throw InputError("--robust-loss-px", "must be a finite number of pixels > 0");
  }
  if (max_iterations < 1) throw InputError("--max-iterations", "must be >= 1");
  if (!std::isfinite(outlier_factor) || !(outlier_factor > 0)) {
    throw InputError("--outlier-factor", "must be > 0");
  }
  if (!std::isfinite(outlier_min_px) || outlier_min_px < 0) {
    throw InputError("--outlier-min-px", "must be >= 0 pixels");
  }
}

BundleResult SolveBundle(const BundleProblem& problem, const SolveOptions& options) {
  options.Validate();
  problem.board.Validate("--board");
  const int n_sensors = static_cast<int>(problem.sensor_names.size());
  const int n_views = static_cast<int>(problem.initial_ref_from_board.size());
  if (n_sensors < 1 || static_cast<int>(problem.initial_models.size()) != n_sensors ||
      static_cast<int>(problem.views.size()) != n_sensors ||
      problem.initial_links.size() != problem.links.size()) {
    throw InputError("calibration", "inconsistent problem sizes");
  }
  const std::vector<std::array<ChainStep, 2>> chains = Chains(problem);
  const std::vector<Eigen::Vector3d> object = problem.board.ObjectPoints();

  // Parameters, every block in one array in a fixed order: each sensor's intrinsics, the links,
  // the two identity pads, the board poses. Ceres orders the blocks of an elimination group, and
  // the covariance's rows, by address (ParameterBlockOrdering holds std::set<double*>): blocks in
  // separate allocations came in the order malloc had placed them, which depends on what the
  // detection threads allocated before, so --threads 2 changed the last digits of the
  // calibration from run to run.
  const size_t n_links = problem.links.size();
  std::vector<double> storage(n_sensors * kIntrinsicsSize + (n_links + 2 + n_views) * kPoseSize);
  std::vector<double*> intrinsics(n_sensors);
  for (int s = 0; s < n_sensors; ++s) intrinsics[s] = storage.data() + s * kIntrinsicsSize;
  double* const poses = storage.data() + n_sensors * kIntrinsicsSize;
  std::vector<double> fixed_aspect(n_sensors, 0.0);
  for (int s = 0; s < n_sensors; ++s) {
    const Intrinsics& k = problem.initial_models[s].intrinsics();
    const Distortion& d = problem.initial_models[s].distortion();
    const double initial[kIntrinsicsSize] = {k.fx, k.fy, k.cx, k.cy, d.k1, d.k2, d.p1, d.p2, d.k3};
    std::copy(initial, initial + kIntrinsicsSize, intrinsics[s]);
    if (options.intrinsics.fix_k3) intrinsics[s][8] = 0;
    if (options.intrinsics.zero_tangential) intrinsics[s][6] = intrinsics[s][7] = 0;
    if (options.intrinsics.fix_aspect) fixed_aspect[s] = k.fy / k.fx;
    if (static_cast<int>(problem.views[s].size()) != n_views) {
      throw InputError(problem.sensor_names[s], "has " + std::to_string(problem.views[s].size()) +
                                                    " views, the problem " +
                                                    std::to_string(n_views));
    }
  }
  std::vector<PoseBlock> links(n_links), boards(n_views);
  PoseBlock pad[2];
  for (size_t l = 0; l < n_links; ++l) {
    links[l].x = poses + l * kPoseSize;
    links[l].Set(problem.initial_links[l]);
  }
  for (int i = 0; i < 2; ++i) {
    pad[i].x = poses + (n_links + i) * kPoseSize;
    pad[i].x[3] = 1;  // the identity: quaternion (0, 0, 0, 1), no translation
  }
  for (int v = 0; v < n_views; ++v) {
    boards[v].x = poses + (n_links + 2 + v) * kPoseSize;
    boards[v].Set(problem.initial_ref_from_board[v]);
  }

  ceres::Problem::Options problem_options;
  problem_options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  problem_options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem ceres_problem(problem_options);
  PoseManifold pose_manifold;
  std::unique_ptr<ceres::LossFunction> loss;
  if (options.loss == RobustLoss::kHuber) {
    loss = std::make_unique<ceres::HuberLoss>(options.loss_scale_px);
  } else if (options.loss == RobustLoss::kCauchy) {
    loss = std::make_unique<ceres::CauchyLoss>(options.loss_scale_px);
  }

  std::vector<bool> view_seen(n_views, false);
  std::vector<int> sensor_views(n_sensors, 0);
  int n_corners = 0;
  for (int s = 0; s < n_sensors; ++s) {
    const std::array<ChainStep, 2>& chain = chains[s];
    double* step0 = chain[0].link >= 0 ? links[chain[0].link].x : pad[0].x;
    double* step1 = chain[1].link >= 0 ? links[chain[1].link].x : pad[1].x;
    for (int v = 0; v < n_views; ++v) {
      const Corners& corners = problem.views[s][v];
      if (corners.empty()) continue;
      if (static_cast<int>(corners.size()) != problem.board.CornerCount()) {
        throw InputError(problem.sensor_names[s],
                         "view " + std::to_string(v) + " has " + std::to_string(corners.size()) +
                             " corners, the board " + std::to_string(problem.board.CornerCount()));
      }
      view_seen[v] = true;
      ++sensor_views[s];
      for (size_t i = 0; i < corners.size(); ++i) {
        auto* cost = new ceres::AutoDiffCostFunction<CornerCost, 2, kIntrinsicsSize, kPoseSize,
                                                     kPoseSize, kPoseSize>(new CornerCost(
            object[i], corners[i], chain[0].inverse, chain[1].inverse, fixed_aspect[s]));
        ceres_problem.AddResidualBlock(cost, loss.get(), intrinsics[s], step0, step1, boards[v].x);
        ++n_corners;
      }
    }
    if (sensor_views[s] == 0) {
      throw InputError(problem.sensor_names[s], "saw the board in no view");
    }
  }

  // Manifolds, fixed parameters and the gauge: sensor 0's frame is the reference (no pose).
  int free_parameters = 0;
  std::vector<int> fixed_intrinsics;
  if (options.intrinsics.fix_aspect) fixed_intrinsics.push_back(1);
  if (options.intrinsics.fix_principal_point) {
    fixed_intrinsics.push_back(2);
    fixed_intrinsics.push_back(3);
  }
  if (options.intrinsics.zero_tangential) {
    fixed_intrinsics.push_back(6);
    fixed_intrinsics.push_back(7);
  }
  if (options.intrinsics.fix_k3) fixed_intrinsics.push_back(8);
  std::unique_ptr<ceres::SubsetManifold> intrinsics_manifold;
  if (!fixed_intrinsics.empty()) {
    intrinsics_manifold =
        std::make_unique<ceres::SubsetManifold>(kIntrinsicsSize, fixed_intrinsics);
  }
  auto* ordering = new ceres::ParameterBlockOrdering;
  for (int s = 0; s < n_sensors; ++s) {
    if (intrinsics_manifold) ceres_problem.SetManifold(intrinsics[s], intrinsics_manifold.get());
    ordering->AddElementToGroup(intrinsics[s], 1);
    if (options.fix_sensors) {
      ceres_problem.SetParameterBlockConstant(intrinsics[s]);
    } else {
      free_parameters += kIntrinsicsSize - static_cast<int>(fixed_intrinsics.size());
    }
  }
  auto pose_block = [&](PoseBlock* b, int group, bool constant) {
    if (!ceres_problem.HasParameterBlock(b->x)) return;
    ceres_problem.SetManifold(b->x, &pose_manifold);
    ordering->AddElementToGroup(b->x, group);
    if (constant) {
      ceres_problem.SetParameterBlockConstant(b->x);
    } else {
      free_parameters += 6;
    }
  };
  for (PoseBlock& b : links) pose_block(&b, 1, options.fix_sensors);
  for (PoseBlock& b : pad) pose_block(&b, 1, true);
  for (int v = 0; v < n_views; ++v) {
    if (view_seen[v]) pose_block(&boards[v], 0, false);
  }

  ceres::Solver::Options solver_options;
  solver_options.linear_solver_type = ceres::DENSE_SCHUR;
  solver_options.linear_solver_ordering.reset(ordering);
  solver_options.max_num_iterations = options.max_iterations;
  solver_options.function_tolerance = 1e-12;
  solver_options.gradient_tolerance = 1e-14;
  solver_options.parameter_tolerance = 1e-12;
  solver_options.num_threads = 1;  // results must not depend on the thread count
  solver_options.logging_type = ceres::SILENT;
  solver_options.minimizer_progress_to_stdout = false;
  ceres::Solver::Summary summary;
  ceres::Solve(solver_options, &ceres_problem, &summary);
  if (!summary.IsSolutionUsable()) {
    throw RuntimeError("calibration", "the joint refinement failed: " + summary.message);
  }

  BundleResult result;
  result.iterations = static_cast<int>(summary.iterations.size()) - 1;
  result.initial_cost = summary.initial_cost;
  result.final_cost = summary.final_cost;
  result.termination = summary.BriefReport();
  result.free_parameters = free_parameters;
  for (const PoseBlock& b : links) result.links.push_back(b.Get());
  result.ref_from_board.assign(n_views, Pose::Identity());
  for (int v = 0; v < n_views; ++v) {
    if (view_seen[v]) result.ref_from_board[v] = boards[v].Get();
  }
  double total_sq = 0;
  for (int s = 0; s < n_sensors; ++s) {
    const double* p = intrinsics[s];
    Intrinsics k = problem.initial_models[s].intrinsics();
    k.fx = p[0];
    k.fy = fixed_aspect[s] > 0 ? fixed_aspect[s] * p[0] : p[1];
    k.cx = p[2];
    k.cy = p[3];
    k.skew = 0;
    SensorFit fit;
    fit.name = problem.sensor_names[s];
    fit.model = CameraModel(k, Distortion{p[4], p[5], p[6], p[7], p[8]});
    const Pose sensor_from_ref = Compose(chains[s], result.links);
    fit.sensor_from_board.assign(n_views, Pose::Identity());
    for (int v = 0; v < n_views; ++v) {
      if (!problem.views[s][v].empty()) {
        fit.sensor_from_board[v] = sensor_from_ref * result.ref_from_board[v];
      }
    }
    fit.views = ReprojectionErrors(problem.board, fit.model, fit.sensor_from_board,
                                   problem.views[s], &fit.rms_px, &fit.corners);
    total_sq += fit.rms_px * fit.rms_px * fit.corners;
    result.corners += fit.corners;
    result.sensors.push_back(std::move(fit));
  }
  result.rms_px = result.corners > 0 ? std::sqrt(total_sq / result.corners) : 0;
  const int dof = 2 * result.corners - free_parameters;
  result.sigma0_px = dof > 0 ? std::sqrt(total_sq / dof) : 0;
  FlagOutlierViews(&result.sensors, options.outlier_factor, options.outlier_min_px);
  result.link_sigma.assign(links.size(), PoseSigma{});

  if (options.covariance && !options.fix_sensors && dof > 0) {
    ceres::Covariance::Options covariance_options;
    covariance_options.algorithm_type = ceres::SPARSE_QR;
    covariance_options.num_threads = 1;
    ceres::Covariance covariance(covariance_options);
    std::vector<std::pair<const double*, const double*>> blocks;
    for (int s = 0; s < n_sensors; ++s) blocks.emplace_back(intrinsics[s], intrinsics[s]);
    for (const PoseBlock& b : links) blocks.emplace_back(b.x, b.x);
    const double variance = result.sigma0_px * result.sigma0_px;
    if (covariance.Compute(blocks, &ceres_problem)) {
      result.has_sigma = true;
      for (int s = 0; s < n_sensors; ++s) {
        double c[kIntrinsicsSize * kIntrinsicsSize];
        covariance.GetCovarianceBlock(intrinsics[s], intrinsics[s], c);
        auto sd = [&](int i) {
          return std::sqrt(std::max(0.0, variance * c[i * kIntrinsicsSize + i]));
        };
        IntrinsicsSigma& sigma = result.sensors[s].sigma;
        sigma = {sd(0), sd(1), sd(2), sd(3), sd(4), sd(5), sd(6), sd(7), sd(8)};
        if (fixed_aspect[s] > 0) sigma.fy = fixed_aspect[s] * sigma.fx;
        result.sensors[s].has_sigma = true;
      }
      for (size_t l = 0; l < links.size(); ++l) {
        // Tangent space: 3 rotation (Ceres' quaternion tangent d rotates by 2 |d| radians
        // about d, in the target frame), then 3 translation.
        double c[36];
        covariance.GetCovarianceBlockInTangentSpace(links[l].x, links[l].x, c);
        for (int i = 0; i < 3; ++i) {
          result.link_sigma[l].rotation_deg(i) =
              2 * std::sqrt(std::max(0.0, variance * c[7 * i])) * kRadToDeg;
          result.link_sigma[l].translation_m(i) =
              std::sqrt(std::max(0.0, variance * c[7 * (i + 3)]));
        }
      }
    }
  }
  return result;
}

}  // namespace hdr3d::calib

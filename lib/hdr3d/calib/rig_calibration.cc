#include "hdr3d/calib/rig_calibration.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "hdr3d/core/error.h"

namespace hdr3d::calib {
namespace {

// Sensors linked into a tree rooted at sensor 0, as both methods see them.
struct Setup {
  Checkerboard board;
  std::vector<std::string> names;
  std::vector<SensorObservations> sensors;
  std::vector<Link> links;
};

struct GenericResult {
  std::vector<SensorFit> sensors;
  std::vector<ExtrinsicFit> links;
  double rms_px = 0, rig_rms_px = 0, sigma0_px = 0;
  int corners = 0;
  std::string solver;
};

// ref_from_sensor for every sensor, walking the link tree from sensor 0.
std::vector<Pose> RefFromSensor(const Setup& setup, const std::vector<Pose>& links) {
  const size_t n = setup.sensors.size();
  std::vector<Pose> ref_from(n, Pose::Identity());
  std::vector<bool> known(n, false);
  known[0] = true;
  for (size_t pass = 0; pass < n; ++pass) {
    for (size_t l = 0; l < setup.links.size(); ++l) {
      const Link& link = setup.links[l];
      if (known[link.target] && !known[link.source]) {
        ref_from[link.source] = ref_from[link.target] * links[l];
        known[link.source] = true;
      } else if (known[link.source] && !known[link.target]) {
        ref_from[link.target] = ref_from[link.source] * links[l].Inverse();
        known[link.target] = true;
      }
    }
  }
  return ref_from;
}

// The problem for SolveBundle, started from per-sensor fits and link poses: each view's board
// pose from the first sensor (in sensor order) that saw it.
BundleProblem MakeProblem(const Setup& setup, const std::vector<SensorFit>& fits,
                          const std::vector<Pose>& links) {
  BundleProblem problem;
  problem.board = setup.board;
  problem.sensor_names = setup.names;
  problem.links = setup.links;
  problem.initial_links = links;
  size_t n_views = 0;
  for (const SensorObservations& s : setup.sensors) n_views = std::max(n_views, s.views.size());
  const std::vector<Pose> ref_from = RefFromSensor(setup, links);
  problem.initial_ref_from_board.assign(n_views, Pose::Identity());
  std::vector<bool> started(n_views, false);
  for (size_t s = 0; s < setup.sensors.size(); ++s) {
    problem.initial_models.push_back(fits[s].model);
    std::vector<Corners> views = setup.sensors[s].views;
    views.resize(n_views);
    for (size_t v = 0; v < n_views; ++v) {
      if (views[v].empty() || started[v]) continue;
      problem.initial_ref_from_board[v] = ref_from[s] * fits[s].sensor_from_board[v];
      started[v] = true;
    }
    problem.views.push_back(std::move(views));
  }
  return problem;
}

void CheckSetup(const Setup& setup) {
  setup.board.Validate("--board");
  if (setup.sensors.empty()) throw InputError("calibration", "no sensors");
  const size_t n_views = setup.sensors[0].views.size();
  for (size_t s = 0; s < setup.sensors.size(); ++s) {
    const SensorObservations& o = setup.sensors[s];
    if (o.width <= 0 || o.height <= 0) {
      throw InputError(setup.names[s], "image size unknown (no image read)");
    }
    if (o.views.size() != n_views) {
      throw InputError(setup.names[s], "has " + std::to_string(o.views.size()) +
                                           " views, the first sensor " + std::to_string(n_views));
    }
  }
}

GenericResult CalibrateGeneric(const Setup& setup, Method method, const SolveOptions& options) {
  options.Validate();
  CheckSetup(setup);
  GenericResult result;
  // Zhang per sensor: the pairwise answer, and the joint refinement's start.
  std::vector<SensorFit> fits;
  for (size_t s = 0; s < setup.sensors.size(); ++s) {
    const SensorObservations& o = setup.sensors[s];
    fits.push_back(CalibrateIntrinsicsOpenCV(setup.names[s], setup.board, o.width, o.height,
                                             o.views, options.intrinsics));
  }
  std::vector<Pose> links;
  for (const Link& link : setup.links) {
    const SensorObservations &source = setup.sensors[link.source],
                             &target = setup.sensors[link.target];
    ExtrinsicFit fit;
    fit.name = link.name;
    if (method == Method::kPairwise) {
      try {
        fit.pose = StereoCalibrateFixedIntrinsics(
            setup.board, fits[link.source].model, source.views, fits[link.target].model,
            target.views, &fit.pair_rms_px, &fit.common_views);
      } catch (const InputError&) {
        throw InputError(link.name, setup.names[link.source] + " and " + setup.names[link.target] +
                                        " never saw the board in the same view");
      }
    } else {
      fit.pose =
          AverageRelativePose(fits[link.source].sensor_from_board, source.views,
                              fits[link.target].sensor_from_board, target.views, &fit.common_views);
      if (fit.common_views == 0) {
        throw InputError(link.name, setup.names[link.source] + " and " + setup.names[link.target] +
                                        " never saw the board in the same view");
      }
    }
    links.push_back(fit.pose);
    result.links.push_back(fit);
  }

  if (method == Method::kPairwise) {
    double sq = 0;
    for (const SensorFit& f : fits) {
      sq += f.rms_px * f.rms_px * f.corners;
      result.corners += f.corners;
    }
    result.rms_px = result.corners > 0 ? std::sqrt(sq / result.corners) : 0;
    FlagOutlierViews(&fits, options.outlier_factor, options.outlier_min_px);
    result.sensors = std::move(fits);
    // The chained rig as one body: only the board poses move.
    SolveOptions score = options;
    score.fix_sensors = true;
    score.covariance = false;
    result.rig_rms_px = SolveBundle(MakeProblem(setup, result.sensors, links), score).rms_px;
    return result;
  }

  const BundleResult bundle = SolveBundle(MakeProblem(setup, fits, links), options);
  result.sensors = bundle.sensors;
  for (size_t l = 0; l < result.links.size(); ++l) {
    result.links[l].pose = bundle.links[l];
    result.links[l].sigma = bundle.link_sigma[l];
    result.links[l].has_sigma = bundle.has_sigma;
  }
  result.rms_px = result.rig_rms_px = bundle.rms_px;
  result.corners = bundle.corners;
  result.sigma0_px = bundle.sigma0_px;
  result.solver = bundle.termination;
  return result;
}

std::string FixedByOptions(const IntrinsicsOptions& o) {
  std::string s;
  auto add = [&](const char* what) { s += std::string(s.empty() ? "" : ", ") + what; };
  if (o.fix_aspect) add("fy/fx");
  if (o.fix_principal_point) add("cx, cy (image centre)");
  if (o.zero_tangential) add("p1 = p2 = 0");
  if (o.fix_k3) add("k3 = 0");
  return s.empty() ? "" : " Held fixed by option in every sensor: " + s + ".";
}

}  // namespace

Method ParseMethod(const std::string& name, const std::string& option) {
  if (name == "joint") return Method::kJoint;
  if (name == "pairwise") return Method::kPairwise;
  throw InputError(option, "expected joint or pairwise, got '" + name + "'");
}

const char* ToString(Method method) { return method == Method::kJoint ? "joint" : "pairwise"; }

RigCalibration CalibrateRig(const RigObservations& observations, Method method,
                            const SolveOptions& options) {
  if (observations.cameras.empty()) throw InputError("calibration", "the rig has no cameras");
  Setup setup;
  setup.board = observations.board;
  // Sensor 2 i = camera i's depth sensor, 2 i + 1 its colour sensor; sensor 0 is the reference.
  for (size_t i = 0; i < observations.cameras.size(); ++i) {
    const RigCameraObservations& cam = observations.cameras[i];
    const int depth = static_cast<int>(setup.sensors.size());
    setup.names.push_back(cam.name + "/depth");
    setup.sensors.push_back(cam.depth);
    setup.names.push_back(cam.name + "/colour");
    setup.sensors.push_back(cam.colour);
    setup.links.push_back({cam.name + "/colour_from_depth", depth + 1, depth});
    if (i > 0) setup.links.push_back({cam.name + "/ref_from_depth", 0, depth});
  }
  const GenericResult g = CalibrateGeneric(setup, method, options);

  RigCalibration r;
  r.method = method;
  r.sensors = g.sensors;
  r.rms_px = g.rms_px;
  r.rig_rms_px = g.rig_rms_px;
  r.corners = g.corners;
  r.sigma0_px = g.sigma0_px;
  r.solver = g.solver;
  size_t link = 0;
  for (size_t i = 0; i < observations.cameras.size(); ++i) {
    RigCamera cam;
    cam.name = observations.cameras[i].name;
    cam.depth = g.sensors[2 * i].model;
    cam.colour = g.sensors[2 * i + 1].model;
    cam.colour_from_depth = g.links[link].pose;
    r.extrinsics.push_back(g.links[link++]);
    if (i > 0) {
      cam.ref_from_depth = g.links[link].pose;
      r.extrinsics.push_back(g.links[link++]);
    }
    r.rig.cameras.push_back(cam);
  }
  r.rig.Validate("calibrated rig");
  r.gauge = "The reference frame is the depth (IR) sensor of camera '" +
            observations.cameras[0].name +
            "': its ref_from_depth is the identity by definition and is not estimated. Each "
            "view's board pose is a free nuisance parameter; the square size fixes the scale. "
            "Skew is 0." +
            FixedByOptions(options.intrinsics);
  return r;
}

StereoCalibration CalibrateStereo(const Checkerboard& board, const SensorObservations& first,
                                  const SensorObservations& second, Method method,
                                  const SolveOptions& options, const std::string& first_name,
                                  const std::string& second_name) {
  Setup setup;
  setup.board = board;
  setup.names = {first_name, second_name};
  setup.sensors = {first, second};
  setup.links = {{second_name + "_from_" + first_name, 1, 0}};
  const GenericResult g = CalibrateGeneric(setup, method, options);
  StereoCalibration r;
  r.method = method;
  r.first = g.sensors[0];
  r.second = g.sensors[1];
  r.second_from_first = g.links[0];
  r.rms_px = g.rms_px;
  r.rig_rms_px = g.rig_rms_px;
  r.corners = g.corners;
  r.sigma0_px = g.sigma0_px;
  r.solver = g.solver;
  r.gauge = "The reference frame is the " + first_name +
            " sensor's frame (not estimated). Each view's board pose is a free nuisance "
            "parameter; the square size fixes the scale. Skew is 0." +
            FixedByOptions(options.intrinsics);
  return r;
}

SensorFit CalibrateSingle(const Checkerboard& board, const SensorObservations& sensor,
                          Method method, const SolveOptions& options, const std::string& name,
                          std::string* solver, double* sigma0_px) {
  Setup setup;
  setup.board = board;
  setup.names = {name};
  setup.sensors = {sensor};
  GenericResult g = CalibrateGeneric(setup, method, options);
  if (solver) *solver = g.solver;
  if (sigma0_px) *sigma0_px = g.sigma0_px;
  return g.sensors[0];
}

}  // namespace hdr3d::calib

#include "common/calib_report.h"

#include <Eigen/Geometry>

namespace hdr3d::tool {
using json = nlohmann::json;

namespace {

constexpr double kRadToDeg = 180.0 / 3.14159265358979323846;

json Sigma(const calib::SensorFit& fit) {
  if (!fit.has_sigma) return nullptr;
  const calib::IntrinsicsSigma& s = fit.sigma;
  return {{"fx", s.fx}, {"fy", s.fy}, {"cx", s.cx}, {"cy", s.cy}, {"k1", s.k1},
          {"k2", s.k2}, {"p1", s.p1}, {"p2", s.p2}, {"k3", s.k3}};
}

json ExtrinsicsJson(const std::vector<calib::ExtrinsicFit>& fits, calib::Method method) {
  json out = json::array();
  for (const calib::ExtrinsicFit& e : fits) out.push_back(ExtrinsicFitJson(e, method));
  return out;
}

json OutlierJson(const std::vector<calib::SensorFit>& fits,
                 const std::vector<calib::SensorImages>& inputs,
                 const std::vector<int>& frame_of_view) {
  json out = json::array();
  for (size_t s = 0; s < fits.size(); ++s) {
    for (const calib::ViewError& e : fits[s].views) {
      if (!e.outlier) continue;
      out.push_back({{"sensor", fits[s].name},
                     {"view", frame_of_view[e.view]},
                     {"image", inputs[s].images[e.view]},
                     {"rms_px", e.rms_px}});
    }
  }
  return out;
}

}  // namespace

json SensorFitJson(const calib::SensorFit& fit, const calib::SensorImages& input,
                   const std::vector<int>& frame_of_view) {
  const Intrinsics& k = fit.model.intrinsics();
  const Distortion& d = fit.model.distortion();
  json views = json::array();
  for (const calib::ViewError& e : fit.views) {
    views.push_back({{"view", frame_of_view[e.view]},
                     {"image", input.images[e.view]},
                     {"rms_px", e.rms_px},
                     {"max_px", e.max_px},
                     {"outlier", e.outlier}});
  }
  return {{"name", fit.name},
          {"width", k.width},
          {"height", k.height},
          {"fx", k.fx},
          {"fy", k.fy},
          {"cx", k.cx},
          {"cy", k.cy},
          {"k1", d.k1},
          {"k2", d.k2},
          {"p1", d.p1},
          {"p2", d.p2},
          {"k3", d.k3},
          {"rms_px", fit.rms_px},
          {"corners", fit.corners},
          {"views_used", fit.views.size()},
          {"sigma", Sigma(fit)},
          {"views", views}};
}

json ExtrinsicFitJson(const calib::ExtrinsicFit& e, calib::Method method) {
  const Eigen::AngleAxisd aa(e.pose.rotation);
  const Eigen::Vector3d rotvec = aa.axis() * aa.angle() * kRadToDeg;
  json j = {
      {"name", e.name},
      {"translation_m", {e.pose.translation.x(), e.pose.translation.y(), e.pose.translation.z()}},
      {"distance_m", e.pose.translation.norm()},
      {"rotation_axis_angle_deg", {rotvec.x(), rotvec.y(), rotvec.z()}},
      {"rotation_angle_deg", aa.angle() * kRadToDeg},
      {"common_views", e.common_views}};
  if (e.has_sigma) {
    j["sigma"] = {
        {"translation_m",
         {e.sigma.translation_m.x(), e.sigma.translation_m.y(), e.sigma.translation_m.z()}},
        {"rotation_deg",
         {e.sigma.rotation_deg.x(), e.sigma.rotation_deg.y(), e.sigma.rotation_deg.z()}}};
  } else {
    j["sigma"] = nullptr;
  }
  if (method == calib::Method::kPairwise) j["pair_rms_px"] = e.pair_rms_px;
  return j;
}

json CalibrationResultsJson(const calib::Calibration& c, const calib::CalibrationInput& input,
                            const std::vector<calib::SkippedImage>& skipped) {
  json results;
  results["method"] = calib::ToString(c.method);
  results["mode"] = c.mode;
  results["rms_px"] = c.rms_px;
  if (c.rig_rms_px) results["rig_rms_px"] = *c.rig_rms_px;
  results["corners"] = c.corners;
  if (c.method == calib::Method::kJoint) results["sigma0_px"] = c.sigma0_px;
  results["extrinsics"] = ExtrinsicsJson(c.extrinsics, c.method);
  if (c.baseline_m) results["baseline_m"] = *c.baseline_m;
  results["gauge"] = c.gauge;
  if (!c.solver.empty()) results["solver"] = c.solver;
  json sensors = json::array();
  for (size_t s = 0; s < c.sensors.size(); ++s) {
    sensors.push_back(SensorFitJson(c.sensors[s], input.sensors[s], input.frame_of_view));
  }
  results["sensors"] = sensors;
  results["outlier_views"] = OutlierJson(c.sensors, input.sensors, input.frame_of_view);
  json skipped_json = json::array();
  for (const calib::SkippedImage& s : skipped) {
    skipped_json.push_back({{"sensor", s.sensor},
                            {"view", input.frame_of_view[s.view]},
                            {"image", s.image},
                            {"reason", s.reason}});
  }
  results["skipped_images"] = skipped_json;
  return results;
}

json PairwiseComparisonJson(const calib::Calibration& pair, const calib::CalibrationInput& input) {
  json p = {{"rms_px", pair.rms_px},
            {"rig_rms_px", pair.rig_rms_px.value_or(0)},
            {"extrinsics", ExtrinsicsJson(pair.extrinsics, calib::Method::kPairwise)}};
  if (pair.baseline_m) p["baseline_m"] = *pair.baseline_m;
  if (pair.mode == "capture") {
    json sensors = json::array();
    for (size_t s = 0; s < pair.sensors.size(); ++s) {
      json sj = SensorFitJson(pair.sensors[s], input.sensors[s], input.frame_of_view);
      sj.erase("views");
      sensors.push_back(sj);
    }
    p["sensors"] = sensors;
  }
  return p;
}

}  // namespace hdr3d::tool

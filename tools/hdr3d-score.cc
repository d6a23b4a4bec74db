// hdr3d-score: scores an estimate (depth EXR, radiance EXR, rig YAML, response YAML, PLY cloud)
// against its ground truth and prints one line per metric; every number goes to --report.

#include <cmath>
#include <cstdlib>
#include <iostream>
#include <sstream>

#include "common/tool.h"
#include "hdr3d/core/error.h"
#include "hdr3d/depth/depth_map.h"
#include "hdr3d/eval/score.h"
#include "hdr3d/eval/trajectory.h"
#include "hdr3d/io/atomic_file.h"
#include "hdr3d/io/camera_formats.h"
#include "hdr3d/io/exr_io.h"
#include "hdr3d/io/image_io.h"
#include "hdr3d/io/ply_io.h"
#include "hdr3d/io/yaml_io.h"

namespace {

using nlohmann::json;

// One "name value unit" summary line per metric, collected in order.
class Summary {
 public:
  void Add(const std::string& name, double value, const std::string& unit = "") {
    std::ostringstream s;
    s.precision(6);
    s << name << " ";
    if (std::isnan(value)) {
      s << "n/a";
    } else {
      s << value;
      if (!unit.empty()) s << " " << unit;
    }
    lines_ += s.str() + "\n";
  }
  const std::string& text() const { return lines_; }

 private:
  std::string lines_;
};

// The score functions name "estimate", "truth", "outlier_m" or "threshold_m" as the source of an
// input error; put the file name or the flag in their place.
template <typename F>
auto Relabel(const std::string& estimate, const std::string& truth, const std::string& mask_path,
             F&& score) {
  try {
    return score();
  } catch (const hdr3d::Error& e) {
    if (e.source() == "estimate") throw e.WithSource(estimate);
    if (e.source() == "truth") throw e.WithSource(truth);
    if (e.source() == "outlier_m") throw e.WithSource("--outlier-m");
    if (e.source() == "threshold_m") throw e.WithSource("--threshold-m");
    if (e.source() == "mask") throw e.WithSource(mask_path);
    throw;
  }
}

json SensorJson(const hdr3d::SensorScore& s, const std::string& prefix, Summary* summary) {
  summary->Add(prefix + ".dfx", s.dfx_px, "px");
  summary->Add(prefix + ".dfy", s.dfy_px, "px");
  summary->Add(prefix + ".dcx", s.dcx_px, "px");
  summary->Add(prefix + ".dcy", s.dcy_px, "px");
  double max_dist = 0;
  for (double d : s.ddistortion) max_dist = std::max(max_dist, d);
  summary->Add(prefix + ".max_ddistortion", max_dist);
  return {{"dfx_px", s.dfx_px},
          {"dfy_px", s.dfy_px},
          {"dcx_px", s.dcx_px},
          {"dcy_px", s.dcy_px},
          {"dskew_px", s.dskew_px},
          {"ddistortion",
           {{"k1", s.ddistortion[0]},
            {"k2", s.ddistortion[1]},
            {"p1", s.ddistortion[2]},
            {"p2", s.ddistortion[3]},
            {"k3", s.ddistortion[4]}}}};
}

json PoseJson(const hdr3d::PoseScore& s, const std::string& prefix, Summary* summary) {
  summary->Add(prefix + ".rotation_error", s.rotation_error_deg, "deg");
  summary->Add(prefix + ".translation_error", s.translation_error_m, "m");
  return {{"rotation_error_deg", s.rotation_error_deg},
          {"translation_error_m", s.translation_error_m}};
}

}  // namespace

static int ToolMain(int argc, char** argv) {
  using namespace hdr3d;
  tool::Tool t("hdr3d-score",
               "Score an estimate against its ground truth: depth EXR (coverage, errors in "
               "metres), radiance EXR (log error after one global scale), rig YAML (intrinsic "
               "errors in pixels, pose errors in degrees and metres), response YAML (relative "
               "error of the inverse response up to scale), PLY cloud (accuracy in metres, "
               "completeness, precision) or camera trajectory (TUM trajectory or Redwood .log: "
               "ATE and RPE as the TUM RGB-D benchmark defines them). Prints one line per "
               "metric; --report has them all.");
  std::string kind, estimate, truth;
  double threshold_m = 0.01, outlier_m = 0.05;
  cli::App& app = t.app();
  app.add_option("--kind", kind,
                 "What is scored: depth, radiance, rig, response, cloud or trajectory")
      ->required()
      ->check(cli::IsMember({"depth", "radiance", "rig", "response", "cloud", "trajectory"}));
  app.add_option("--estimate", estimate, "The estimate (EXR, YAML or PLY, as --kind says)")
      ->required();
  app.add_option("--truth", truth, "The ground truth, of the same kind")->required();
  app.add_option("--threshold-m", threshold_m,
                 "cloud: distance in metres within which a point counts as matched "
                 "(completeness, precision)")
      ->capture_default_str();
  app.add_option("--outlier-m", outlier_m,
                 "depth: |error| in metres above which a pixel is an outlier")
      ->capture_default_str();
  TrajectoryScoreOptions trajectory;
  std::string rpe_unit = "s";
  app.add_option("--max-difference-s", trajectory.max_difference_s,
                 "trajectory: estimated and true poses further apart in time are not matched, "
                 "seconds (TUM's associate.py)")
      ->capture_default_str()
      ->check(cli::PositiveNumber);
  app.add_option("--time-offset-s", trajectory.time_offset_s,
                 "trajectory: added to the estimate's timestamps, seconds")
      ->capture_default_str();
  app.add_flag("--scale", trajectory.scale,
               "trajectory: align with a similarity (a monocular estimate's unknown scale), not "
               "a rigid motion");
  app.add_option("--rpe-delta", trajectory.rpe_delta, "trajectory: the RPE's delta, in --rpe-unit")
      ->capture_default_str()
      ->check(cli::PositiveNumber);
  app.add_option("--rpe-unit", rpe_unit,
                 "trajectory: s (seconds, TUM's default), f (frames) or m (metres travelled)")
      ->capture_default_str()
      ->check(cli::IsMember({"s", "f", "m"}));
  std::string mask_path;
  app.add_option("--mask", mask_path,
                 "depth, radiance: score only the pixels where this 8-bit single-channel image "
                 "(PNG, the maps' size) is non-zero, e.g. hdr3d-synth's gt/<camera>.measurable.png "
                 "(default: every pixel)");

  return t.Run(argc, argv, [&] {
    std::vector<std::string> inputs = {estimate, truth};
    if (!mask_path.empty()) inputs.push_back(mask_path);
    t.DeclareIO(inputs, {});
    cv::Mat1b mask;
    if (!mask_path.empty()) {
      if (kind != "depth" && kind != "radiance") {
        throw InputError("--mask", "applies to --kind depth and radiance only");
      }
      const cv::Mat image = ReadColourImage(mask_path);
      if (image.type() != CV_8UC1) {
        throw InputError(mask_path, "a mask must be an 8-bit single-channel image");
      }
      mask = image;
    }
    const bool trajectory_options = app.count("--max-difference-s") + app.count("--time-offset-s") +
                                        app.count("--scale") + app.count("--rpe-delta") +
                                        app.count("--rpe-unit") >
                                    0;
    if (trajectory_options && kind != "trajectory") {
      throw InputError("--rpe-delta",
                       "--max-difference-s, --time-offset-s, --scale, --rpe-delta and --rpe-unit "
                       "apply to --kind trajectory");
    }
    json& params = t.report()["parameters"];
    params["kind"] = kind;
    if (!mask_path.empty()) params["mask"] = mask_path;
    json& results = t.report()["results"];
    Summary summary;
    if (kind == "depth") {
      params["outlier_m"] = outlier_m;
      const DepthMap e = ReadDepthExr(estimate), g = ReadDepthExr(truth);
      const DepthScore s =
          Relabel(estimate, truth, mask_path, [&] { return ScoreDepth(e, g, outlier_m, mask); });
      results = {{"truth_pixels", s.truth_pixels},
                 {"joint_pixels", s.joint_pixels},
                 {"spurious_pixels", s.spurious_pixels},
                 {"coverage", s.coverage},
                 {"mean_error_m", s.mean_error_m},
                 {"mean_abs_error_m", s.mean_abs_error_m},
                 {"median_abs_error_m", s.median_abs_error_m},
                 {"rmse_m", s.rmse_m},
                 {"p90_abs_error_m", s.p90_abs_error_m},
                 {"outlier_fraction", s.outlier_fraction},
                 {"outlier_m", s.outlier_m}};
      summary.Add("coverage", s.coverage);
      summary.Add("mean_error", s.mean_error_m, "m");
      summary.Add("mean_abs_error", s.mean_abs_error_m, "m");
      summary.Add("median_abs_error", s.median_abs_error_m, "m");
      summary.Add("rmse", s.rmse_m, "m");
      summary.Add("p90_abs_error", s.p90_abs_error_m, "m");
      summary.Add("outlier_fraction", s.outlier_fraction);
      summary.Add("spurious_pixels", static_cast<double>(s.spurious_pixels));
    } else if (kind == "radiance") {
      const RadianceImage e = ReadRadianceExr(estimate), g = ReadRadianceExr(truth);
      const RadianceScore s =
          Relabel(estimate, truth, mask_path, [&] { return ScoreRadiance(e, g, mask); });
      results = {{"scale", s.scale},
                 {"log_rmse", s.log_rmse},
                 {"median_abs_log_error", s.median_abs_log_error},
                 {"pixels_used", s.pixels_used},
                 {"samples_used", s.samples_used}};
      summary.Add("scale", s.scale);
      summary.Add("log_rmse", s.log_rmse);
      summary.Add("median_abs_log_error", s.median_abs_log_error);
      summary.Add("pixels_used", static_cast<double>(s.pixels_used));
    } else if (kind == "rig") {
      const Rig e = ReadRigYaml(estimate), g = ReadRigYaml(truth);
      const RigScore s = Relabel(estimate, truth, mask_path, [&] { return ScoreRig(e, g); });
      json cameras = json::array();
      for (const RigCameraScore& c : s.cameras) {
        cameras.push_back(
            {{"name", c.name},
             {"colour", SensorJson(c.colour, c.name + ".colour", &summary)},
             {"depth", SensorJson(c.depth, c.name + ".depth", &summary)},
             {"colour_from_depth",
              PoseJson(c.colour_from_depth, c.name + ".colour_from_depth", &summary)},
             {"ref_from_depth", PoseJson(c.ref_from_depth, c.name + ".ref_from_depth", &summary)}});
      }
      results = {{"cameras", cameras},
                 {"max_rotation_error_deg", s.max_rotation_error_deg},
                 {"max_translation_error_m", s.max_translation_error_m}};
      summary.Add("max_rotation_error", s.max_rotation_error_deg, "deg");
      summary.Add("max_translation_error", s.max_translation_error_m, "m");
    } else if (kind == "response") {
      const Response e = ReadResponseYaml(estimate), g = ReadResponseYaml(truth);
      const ResponseScore s =
          Relabel(estimate, truth, mask_path, [&] { return ScoreResponse(e, g); });
      const char* names[] = {"R", "G", "B"};
      json channels = json::array();
      for (size_t c = 0; c < s.channels.size(); ++c) {
        const ResponseChannelScore& cs = s.channels[c];
        const std::string name = s.channels.size() == 3 ? names[c] : "Y";
        channels.push_back({{"channel", name},
                            {"rms_relative_error", cs.rms_relative_error},
                            {"max_relative_error", cs.max_relative_error},
                            {"rms_normalised_error", cs.rms_normalised_error},
                            {"max_normalised_error", cs.max_normalised_error},
                            {"codes_used", cs.codes_used}});
        summary.Add(name + ".rms_relative_error", cs.rms_relative_error);
        summary.Add(name + ".max_relative_error", cs.max_relative_error);
        summary.Add(name + ".rms_normalised_error", cs.rms_normalised_error);
      }
      results = {{"middle_code", s.middle_code},
                 {"channels", channels},
                 {"rms_relative_error", s.rms_relative_error},
                 {"max_relative_error", s.max_relative_error},
                 {"rms_normalised_error", s.rms_normalised_error},
                 {"max_normalised_error", s.max_normalised_error},
                 {"codes_used", s.codes_used}};
      summary.Add("rms_relative_error", s.rms_relative_error);
      summary.Add("max_relative_error", s.max_relative_error);
      summary.Add("rms_normalised_error", s.rms_normalised_error);
    } else if (kind == "trajectory") {
      trajectory.rpe_unit = rpe_unit == "s"   ? RpeUnit::kSeconds
                            : rpe_unit == "f" ? RpeUnit::kFrames
                                              : RpeUnit::kMetres;
      auto read = [](const std::string& path) {
        std::vector<StampedPose> poses;
        for (const LabelledPose& p : ReadPoseListFile(path)) {
          char* end = nullptr;
          const double time = std::strtod(p.label.c_str(), &end);
          if (p.label.empty() || *end != '\0' || !std::isfinite(time)) {
            throw InputError(path, "pose '" + p.label + "' has no time (a number)");
          }
          poses.push_back({time, p.world_from_camera});
        }
        return poses;
      };
      const std::vector<StampedPose> e = read(estimate), g = read(truth);
      const TrajectoryScore s = Relabel(estimate, truth, mask_path, [&] {
        try {
          return ScoreTrajectory(e, g, trajectory);
        } catch (const Error& err) {
          if (err.source() == "options") throw err.WithSource("--rpe-delta");
          throw;
        }
      });
      params["max_difference_s"] = trajectory.max_difference_s;
      params["time_offset_s"] = trajectory.time_offset_s;
      params["scale"] = trajectory.scale;
      params["rpe_delta"] = trajectory.rpe_delta;
      params["rpe_unit"] = rpe_unit;
      results = {{"estimate_poses", s.estimate_poses},
                 {"truth_poses", s.truth_poses},
                 {"matched", s.matched},
                 {"alignment_scale", s.alignment_scale},
                 {"ate_rmse_m", s.ate_rmse_m},
                 {"ate_mean_m", s.ate_mean_m},
                 {"ate_median_m", s.ate_median_m},
                 {"ate_std_m", s.ate_std_m},
                 {"ate_max_m", s.ate_max_m},
                 {"rpe_pairs", s.rpe_pairs},
                 {"rpe_translation_rmse_m", s.rpe_translation_rmse_m},
                 {"rpe_translation_mean_m", s.rpe_translation_mean_m},
                 {"rpe_rotation_rmse_deg", s.rpe_rotation_rmse_deg},
                 {"rpe_rotation_mean_deg", s.rpe_rotation_mean_deg},
                 {"rpe_mean_true_motion_m", s.rpe_mean_true_motion_m},
                 {"rpe_rotation_deg_per_m", s.rpe_rotation_deg_per_m},
                 {"truth_length_m", s.truth_length_m}};
      summary.Add("matched", static_cast<double>(s.matched));
      summary.Add("ate_rmse", s.ate_rmse_m, "m");
      summary.Add("ate_max", s.ate_max_m, "m");
      summary.Add("rpe_translation_rmse", s.rpe_translation_rmse_m, "m");
      summary.Add("rpe_rotation_rmse", s.rpe_rotation_rmse_deg, "deg");
      summary.Add("rpe_rotation_per_metre", s.rpe_rotation_deg_per_m, "deg/m");
    } else {
      params["threshold_m"] = threshold_m;
      const PointCloud7 e = ReadPly(estimate), g = ReadPly(truth);
      const auto start = std::chrono::steady_clock::now();
      const CloudScore s =
          Relabel(estimate, truth, mask_path, [&] { return ScoreCloud(e, g, threshold_m); });
      t.Time("score",
             std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
      results = {{"estimate_points", s.estimate_points},
                 {"truth_points", s.truth_points},
                 {"threshold_m", s.threshold_m},
                 {"accuracy_median_m", s.accuracy_median_m},
                 {"accuracy_mean_m", s.accuracy_mean_m},
                 {"completeness", s.completeness},
                 {"precision", s.precision},
                 {"f_score", s.f_score}};
      summary.Add("accuracy_median", s.accuracy_median_m, "m");
      summary.Add("accuracy_mean", s.accuracy_mean_m, "m");
      summary.Add("completeness", s.completeness);
      summary.Add("precision", s.precision);
      summary.Add("f_score", s.f_score);
    }
    if (!t.quiet()) std::cout << summary.text() << std::flush;
  });
}

int main(int argc, char** argv) { return hdr3d::tool::Main(argc, argv, ToolMain); }

// hdr3d-odometry: the trajectory of one RGB-D camera from its frames (issue 24): dense RGB-D
// odometry that compares light q = f^-1(p)/k through the response, not codes, so frames taken
// at different exposures align; geometry by projective point-to-plane ICP. TUM trajectory out.

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <opencv2/core.hpp>
#include <sstream>

#include "common/tool.h"
#include "hdr3d/camera/rgbd_presets.h"
#include "hdr3d/core/error.h"
#include "hdr3d/io/atomic_file.h"
#include "hdr3d/io/camera_formats.h"
#include "hdr3d/io/frame_io.h"
#include "hdr3d/io/image_io.h"
#include "hdr3d/io/yaml_io.h"
#include "hdr3d/motion/rgbd_odometry.h"
#include "hdr3d/photometric/merge_radiance.h"

namespace {

std::vector<int> ParseIterations(const std::string& text) {
  std::vector<int> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    size_t used = 0;
    int n = -1;
    try {
      n = std::stoi(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != item.size() || item.empty() || n < 0 || n > 1000) {
      throw hdr3d::InputError("--iterations", "'" + text +
                                                  "' is not a comma-separated list of step counts "
                                                  "0..1000, coarsest level first");
    }
    out.push_back(n);
  }
  if (out.empty() || out.size() > 8) {
    throw hdr3d::InputError("--iterations", "needs 1 to 8 levels, coarsest first");
  }
  return out;
}

// sqrt of the diagonal of the information's inverse: the pose's standard deviations, or -1 each
// when the information is singular.
Eigen::Matrix<double, 6, 1> Sigmas(const Eigen::Matrix<double, 6, 6>& info) {
  Eigen::Matrix<double, 6, 1> s;
  s.setConstant(-1);
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> es(info);
  if (es.info() != Eigen::Success || !(es.eigenvalues().minCoeff() > 1e-12)) return s;
  const Eigen::Matrix<double, 6, 6> cov = info.inverse();
  for (int i = 0; i < 6; ++i) s(i) = std::sqrt(std::max(0.0, cov(i, i)));
  return s;
}

}  // namespace

static int ToolMain(int argc, char** argv) {
  using namespace hdr3d;
  namespace fs = std::filesystem;
  tool::Tool t("hdr3d-odometry",
               "Estimate the trajectory of one RGB-D camera from its frames (capture layout), "
               "exposure-invariant: the photometric term compares ln q, q = f^-1(p)/k through the "
               "response (so frames of alternating exposures align; clipped samples take no "
               "part), the geometric term is projective point-to-plane ICP on the depth, coarse "
               "to fine, each residual weighted by its inverse variance. Each frame is aligned to "
               "a keyframe. Writes a TUM trajectory (timestamp tx ty tz qx qy qz qw, world from "
               "the camera's depth sensor, metres; world = the first frame's depth frame).");
  std::vector<std::string> frames;
  std::string rig_path, camera_preset, camera, model_path, depth_preset, response_path, out;
  std::string terms = "hybrid", iterations_text = "10,10,8,6";
  bool frame_to_frame = false, no_gain = false;
  double disparity_sigma_codes = 0.5;
  TrackerOptions tracker;
  OdometryOptions& odo = tracker.odometry;
  cli::App& app = t.app();
  app.add_option("frames", frames,
                 "Frame YAML files of one camera in time order (capture layout; globs, folders, "
                 "@list), each with a depth image and, for the photometric term, a colour image")
      ->required();
  auto* rig_opt = app.add_option("--rig", rig_path, "Rig YAML (hdr3d-rig) holding the camera");
  app.add_option("--camera-preset", camera_preset,
                 "Instead of --rig: a built-in RGB-D camera (hdr3d-rig --list-presets); it also "
                 "gives the depth model unless --depth-model or --preset")
      ->excludes(rig_opt);
  app.add_option("--camera", camera, "Rig camera of the frames (default: the first frame's)");
  auto* model_opt = app.add_option("--depth-model", model_path,
                                   "Depth model YAML that decodes the frames' raw depth images");
  tool::AddDepthPresetOption(app, depth_preset, model_opt, "the --camera-preset's");
  app.add_option("--response", response_path,
                 "Response YAML of the colour sensor (hdr3d-estimate-response), or a built-in "
                 "8-bit curve: srgb, rec709, linear; needed by the photometric term");
  app.add_option("-o,--out", out, "Output TUM trajectory (one line per frame)")->required();
  app.add_option("--terms", terms,
                 "hybrid (photometric + geometric), photometric or geometric (depth only)")
      ->check(cli::IsMember({"hybrid", "photometric", "geometric"}))
      ->capture_default_str();
  app.add_flag("--frame-to-frame", frame_to_frame,
               "Align each frame to the one before (no keyframes)");
  app.add_option("--keyframe-distance-m", tracker.keyframe_distance_m,
                 "A frame further than this from its keyframe becomes the keyframe, metres")
      ->capture_default_str()
      ->check(cli::Range(0.0, 10.0));
  app.add_option("--keyframe-angle-deg", tracker.keyframe_angle_deg,
                 "... or turned by more than this, degrees")
      ->capture_default_str()
      ->check(cli::Range(0.0, 180.0));
  app.add_option("--keyframe-fitness", tracker.keyframe_fitness,
                 "... or with fewer geometric pairs than this fraction of its depth pixels")
      ->capture_default_str()
      ->check(cli::Range(0.0, 1.0));
  app.add_option("--iterations", iterations_text,
                 "Gauss-Newton steps per pyramid level, comma-separated, coarsest first (the "
                 "count of levels; each halves the resolution)")
      ->capture_default_str();
  app.add_option("--stride", odo.finest_stride,
                 "Every n-th source pixel in x and y takes part at the two finest levels")
      ->capture_default_str()
      ->check(cli::Range(1, 16));
  app.add_option("--max-distance-m", odo.max_distance_m,
                 "Geometric pairs: a point and its projective partner at most this far apart, "
                 "metres")
      ->capture_default_str()
      ->check(cli::Range(1e-4, 10.0));
  app.add_option("--z-min-m", odo.min_depth_m, "Depths at or below this take no part, metres")
      ->capture_default_str()
      ->check(cli::Range(0.0, 100.0));
  app.add_option("--z-max-m", odo.max_depth_m, "Depths at or above this take no part, metres")
      ->capture_default_str()
      ->check(cli::Range(0.0, 1000.0));
  app.add_option("--light-sigma-floor", odo.light_sigma_floor,
                 "Noise floor of ln q added to the radiance's own (response error, "
                 "interpolation), in ln units")
      ->capture_default_str()
      ->check(cli::Range(1e-4, 10.0));
  app.add_option("--disparity-sigma-codes", disparity_sigma_codes,
                 "Depth noise per estimate in disparity codes: sigma(Z) = this x |alpha| x Z^2 "
                 "(metric models use their sigma_at_1m_m x Z^2)")
      ->capture_default_str()
      ->check(cli::Range(0.0, 100.0));
  app.add_flag("--no-gain", no_gain,
               "Do not estimate a global gain between frames (trust the exposures exactly)");
  return t.Run(argc, argv, [&] {
    t.Stage("read");
    odo.iterations = ParseIterations(iterations_text);
    odo.estimate_gain = !no_gain;
    odo.photometric = terms != "geometric";
    odo.geometric = terms != "photometric";
    if (frame_to_frame) tracker.keyframe_distance_m = 0;
    if (rig_path.empty() && camera_preset.empty()) {
      throw InputError("--rig", "give --rig or --camera-preset");
    }
    if (odo.photometric && response_path.empty()) {
      throw InputError("--response", "is needed by the photometric term (or --terms geometric)");
    }
    Rig rig;
    std::string rig_name = rig_path;
    if (!camera_preset.empty()) {
      const RgbdPreset& p = FindRgbdPreset(camera_preset, "--camera-preset");
      if (model_path.empty() && depth_preset.empty()) depth_preset = p.depth_preset;
      rig_name = "--camera-preset " + camera_preset;
    } else {
      rig = ReadRigYaml(rig_path);
    }
    if (model_path.empty() && depth_preset.empty()) {
      throw InputError("--depth-model", "give --depth-model or --preset");
    }
    const std::vector<std::string> files = tool::ExpandInputs(frames, {".yaml"});
    if (files.size() < 2) throw InputError("frames", "needs at least two frames");
    std::vector<FrameInfo> infos;
    std::vector<std::string> inputs = files;
    if (!rig_path.empty()) inputs.push_back(rig_path);
    if (!model_path.empty()) inputs.push_back(model_path);
    if (odo.photometric && !IsResponsePreset(response_path)) inputs.push_back(response_path);
    for (const std::string& f : files) {
      infos.push_back(ReadFrameYaml(f));
      const FrameInfo& info = infos.back();
      if (camera.empty()) camera = info.camera;
      CheckFrameCamera(info, f, camera,
                       app.count("--camera") ? "camera '" + camera + "' (--camera)"
                                             : "camera '" + camera + "' of the first frame");
      if (info.depth_file.empty()) throw InputError(f, "frame has no depth image");
      if (odo.photometric && info.colour_file.empty()) {
        throw InputError(f, "frame has no colour image (or --terms geometric)");
      }
      inputs.push_back((fs::path(f).parent_path() / info.depth_file).string());
      if (odo.photometric) {
        inputs.push_back((fs::path(f).parent_path() / info.colour_file).string());
      }
      if (infos.size() > 1 && info.timestamp_s < infos[infos.size() - 2].timestamp_s) {
        throw InputError(f, "timestamp_s",
                         "frames must be in time order (this one is earlier than the one "
                         "before)");
      }
    }
    if (!camera_preset.empty()) {
      rig = PresetRig(camera, FindRgbdPreset(camera_preset, "--camera-preset"));
    }
    // Frames without times are labelled by their index (hdr3d-score matches either label).
    const bool by_index = FramesWithoutTimes(infos);
    const int cam_index = rig.Find(camera);
    if (cam_index < 0) {
      throw InputError(rig_name, "has no camera '" + camera + "' (the frames' camera)");
    }
    const RigCamera& cam = rig.cameras[cam_index];
    // Each level halves the images; the coarsest keeps 8 pixels a side. The default's coarsest
    // levels are dropped for small images; levels given that do not fit are refused.
    const int smallest =
        std::min({cam.depth.width(), cam.depth.height(), cam.colour.width(), cam.colour.height()});
    auto fits = [&](size_t levels) { return (smallest >> (levels - 1)) >= 8; };
    if (app.count("--iterations") == 0) {
      while (odo.iterations.size() > 1 && !fits(odo.iterations.size())) {
        odo.iterations.erase(odo.iterations.begin());
      }
    }
    if (!fits(odo.iterations.size())) {
      throw InputError("--iterations", std::to_string(odo.iterations.size()) +
                                           " pyramid levels need images of at least " +
                                           std::to_string(8 << (odo.iterations.size() - 1)) +
                                           " pixels a side; " + camera + "'s smallest is " +
                                           std::to_string(smallest) + ": give fewer levels");
    }
    t.DeclareIO(inputs, {out});
    const DepthModel model = model_path.empty() ? DepthModel::Preset(depth_preset, "--preset")
                                                : ReadDepthModelYaml(model_path);
    odo.depth_sigma_at_1m_m = model.SigmaAt1mM(disparity_sigma_codes);
    if (!(odo.max_depth_m > odo.min_depth_m)) {
      throw InputError("--z-max-m", "must be above --z-min-m");
    }
    Response response;
    bool response_read = false;

    t.Stage("odometry");
    OdometryTracker tracker_run(tracker);
    std::vector<LabelledPose> poses;
    nlohmann::json per_frame = nlohmann::json::array();
    double prepare_s = 0, align_s = 0;
    size_t failed = 0;
    tool::Progress progress(t, "odometry", files.size());
    for (size_t i = 0; i < files.size(); ++i) {
      const FrameInfo& info = infos[i];
      const fs::path dir = fs::path(files[i]).parent_path();
      const std::string depth_file = (dir / info.depth_file).string();
      const DepthMap depth = DecodeDepth(
          ReadRawDepthImage(depth_file, ParseDepthImageFormat(info.depth_format, "depth.format")),
          model);
      tool::CheckSensorSize(depth_file, depth.width(), depth.height(), cam.depth.width(),
                            cam.depth.height(), camera + "'s depth sensor in " + rig_name);
      RadianceImage radiance;
      if (odo.photometric) {
        const std::string colour_file = (dir / info.colour_file).string();
        const cv::Mat image = ReadColourImage(colour_file);
        if (!response_read) {
          response =
              ReadResponse(response_path, image.depth() == CV_16U ? 16 : 8, image.channels());
          response_read = true;
        }
        try {
          radiance = MergeRadiance({image}, {info.colour_exposure_k}, response);
        } catch (const InputError& e) {
          if (e.source() != "exposures") throw InputError(colour_file, e.reason());
          throw InputError(files[i], "colour.exposure_k", e.reason());
        }
        tool::CheckSensorSize(colour_file, radiance.light.cols, radiance.light.rows,
                              cam.colour.width(), cam.colour.height(),
                              camera + "'s colour sensor in " + rig_name);
      }
      auto start = std::chrono::steady_clock::now();
      OdometryFrame frame(cam, depth, odo.photometric ? &radiance : nullptr, odo);
      auto mid = std::chrono::steady_clock::now();
      const OdometryTracker::Step step = tracker_run.Track(std::move(frame));
      auto end = std::chrono::steady_clock::now();
      prepare_s += std::chrono::duration<double>(mid - start).count();
      align_s += std::chrono::duration<double>(end - mid).count();
      failed += !step.result.success;
      char stamp[64];
      if (by_index) {
        std::snprintf(stamp, sizeof stamp, "%d", info.index);
      } else {
        std::snprintf(stamp, sizeof stamp, "%.6f", info.timestamp_s);
      }
      poses.push_back({stamp, step.world_from_frame});
      const Eigen::Matrix<double, 6, 1> sig = Sigmas(step.result.information);
      const double rad = 180.0 / M_PI;
      per_frame.push_back(
          {{"frame", files[i]},
           {"timestamp_s", info.timestamp_s},
           {"exposure_k", info.colour_exposure_k},
           {"keyframe", step.keyframe},
           {"success", step.result.success},
           {"iterations", step.result.iterations},
           {"fitness", step.result.fitness},
           {"geometric_pairs", step.result.geometric_pairs},
           {"photometric_pairs", step.result.photometric_pairs},
           {"geometric_rmse_m", step.result.geometric_rmse_m},
           {"photometric_rmse", step.result.photometric_rmse},
           {"log_gain", step.result.log_gain},
           {"sigma_rotation_deg", i == 0 || sig(0) < 0 ? -1.0 : rad * sig.head<3>().norm()},
           {"sigma_translation_m", i == 0 || sig(3) < 0 ? -1.0 : sig.tail<3>().norm()}});
      progress.Step(i + 1);
    }
    t.Time("prepare", prepare_s);
    t.Time("align", align_s);
    t.Stage("write", out);
    WriteFileAtomically(out, "# hdr3d-odometry: world from " + camera +
                                 "'s depth sensor; timestamp tx ty tz qx qy qz qw\n" +
                                 FormatPoseList(poses, PoseListFormat::kTum));
    t.report()["parameters"] = {{"camera", camera},
                                {"terms", terms},
                                {"iterations", odo.iterations},
                                {"stride", odo.finest_stride},
                                {"estimate_gain", odo.estimate_gain},
                                {"frame_to_frame", frame_to_frame},
                                {"keyframe_distance_m", tracker.keyframe_distance_m},
                                {"keyframe_angle_deg", tracker.keyframe_angle_deg},
                                {"keyframe_fitness", tracker.keyframe_fitness},
                                {"max_distance_m", odo.max_distance_m},
                                {"light_sigma_floor", odo.light_sigma_floor},
                                {"depth_sigma_at_1m_m", odo.depth_sigma_at_1m_m}};
    t.report()["results"] = {{"frames", files.size()},
                             {"failed", failed},
                             {"times", by_index ? "frame-index" : "timestamp_s"},
                             {"poses", per_frame}};
  });
}

int main(int argc, char** argv) { return hdr3d::tool::Main(argc, argv, ToolMain); }

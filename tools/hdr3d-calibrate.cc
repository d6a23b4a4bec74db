// hdr3d-calibrate: geometric calibration from checkerboard views (paper Table I): a whole RGB-D
// rig from a capture folder (colour + IR images of every camera), or one sensor / a stereo pair
// from image lists. Writes the rig YAML (or hdr3d-virtual-camera YAML per sensor), a JSON
// report with uncertainties and per-view errors, and a residual picture.

#include <Eigen/Geometry>
#include <algorithm>
#include <filesystem>
#include <memory>

#include "common/tool.h"
#include "hdr3d/calib/calibration_input.h"
#include "hdr3d/calib/checkerboard.h"
#include "hdr3d/calib/residual_plot.h"
#include "hdr3d/calib/rig_calibration.h"
#include "hdr3d/core/error.h"
#include "hdr3d/io/image_io.h"
#include "hdr3d/io/yaml_io.h"

namespace {

using namespace hdr3d;
namespace fs = std::filesystem;
using json = nlohmann::json;

constexpr double kRadToDeg = 180.0 / 3.14159265358979323846;
const std::vector<std::string> kImageExtensions = {".png", ".jpg", ".jpeg", ".tif", ".tiff",
                                                   ".bmp", ".pgm", ".ppm",  ".pnm"};

using SensorInput = calib::SensorImages;

json Sigma(const calib::SensorFit& fit) {
  if (!fit.has_sigma) return nullptr;
  const calib::IntrinsicsSigma& s = fit.sigma;
  return {{"fx", s.fx}, {"fy", s.fy}, {"cx", s.cx}, {"cy", s.cy}, {"k1", s.k1},
          {"k2", s.k2}, {"p1", s.p1}, {"p2", s.p2}, {"k3", s.k3}};
}

json SensorJson(const calib::SensorFit& fit, const SensorInput& input,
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

json ExtrinsicJson(const calib::ExtrinsicFit& e, calib::Method method) {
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

json OutlierJson(const std::vector<calib::SensorFit>& fits, const std::vector<SensorInput>& inputs,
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

VirtualCamera AsVirtualCamera(const std::string& name, const CameraModel& model,
                              const Pose& ref_from_camera) {
  VirtualCamera v;
  v.name = name;
  v.model = model;
  v.ref_from_camera = ref_from_camera;
  return v;
}

}  // namespace

int main(int argc, char** argv) {
  tool::Tool t("hdr3d-calibrate",
               "Geometric calibration from checkerboard views (Zhang; OpenCV's distortion model "
               "k1 k2 p1 p2 k3). --capture: a whole RGB-D rig from a capture folder (colour and "
               "IR images of every camera; frames with the same index are one synchronous view) "
               "-> rig YAML. --images [--right-images]: one sensor or a stereo pair from image "
               "lists -> hdr3d-virtual-camera YAML per sensor.");
  std::string capture, out, out_right, board_text = "9x6", method_name = "joint";
  std::string loss_name = "huber", residuals_png;
  std::vector<std::string> image_args, right_args;
  double square_m = 0;
  calib::SolveOptions solve;
  calib::DetectOptions detect;
  bool compare_pairwise = false;
  cli::App& app = t.app();
  auto* capture_opt =
      app.add_option("--capture", capture,
                     "Capture folder (docs/capture-layout.md): rig.yaml (camera names and image "
                     "sizes only; its calibration values are not used) and per camera "
                     "NNNNNN.yaml frames naming a colour and an IR image");
  auto* images_opt = app.add_option("--images", image_args,
                                    "Images of one sensor: files, folders, glob patterns (quote "
                                    "them) or @list.txt; sorted")
                         ->excludes(capture_opt);
  app.add_option("--right-images", right_args,
                 "Images of the second sensor of a stereo pair, matched to --images by position")
      ->needs(images_opt);
  app.add_option("-o,--out", out,
                 "Output: the rig YAML (--capture), or the first sensor's hdr3d-virtual-camera "
                 "YAML (--images; its ref_from_camera is the identity)")
      ->required();
  app.add_option("--out-right", out_right,
                 "With --right-images: the second sensor's hdr3d-virtual-camera YAML, "
                 "ref_from_camera = first_from_second (the first sensor's frame is the reference)");
  app.add_option("--board", board_text,
                 "Board inner corners COLSxROWS (a 9x6 board has 10x7 "
                 "squares); COLS + ROWS odd lets rotated sensors agree")
      ->capture_default_str();
  app.add_option("--square-m", square_m, "Board square size in metres (e.g. 0.025 for 25 mm)")
      ->required()
      ->check(cli::PositiveNumber);
  app.add_flag("--fix-aspect", solve.intrinsics.fix_aspect,
               "Hold fy / fx fixed (at 1 for the Zhang start: square pixels)");
  app.add_flag("--fix-k3", solve.intrinsics.fix_k3, "Hold k3 at 0 (radial k1, k2 only)");
  app.add_flag("--zero-tangential", solve.intrinsics.zero_tangential, "Hold p1 = p2 = 0");
  app.add_flag("--fix-principal-point", solve.intrinsics.fix_principal_point,
               "Hold (cx, cy) at the image centre ((w - 1) / 2, (h - 1) / 2)");
  app.add_option("--method", method_name,
                 "joint: Zhang per sensor, then one Ceres refinement of every sensor, extrinsic "
                 "and board pose with a robust loss, and one-sigma uncertainties; pairwise: Zhang "
                 "per sensor, cv::stereoCalibrate per pair (fixed intrinsics), chained to the "
                 "reference")
      ->check(cli::IsMember({"joint", "pairwise"}))
      ->capture_default_str();
  app.add_option("--robust-loss", loss_name,
                 "Robust loss on each corner's error in the joint refinement: huber, cauchy, none")
      ->check(cli::IsMember({"huber", "cauchy", "none"}))
      ->capture_default_str();
  app.add_option("--robust-loss-px", solve.loss_scale_px,
                 "Scale of the robust loss, pixels: errors below it count quadratically")
      ->capture_default_str()
      ->check(cli::PositiveNumber);
  app.add_option("--outlier-factor", solve.outlier_factor,
                 "Report a view as an outlier when its RMS exceeds this times the median view RMS "
                 "(and --outlier-min-px)")
      ->capture_default_str()
      ->check(cli::PositiveNumber);
  app.add_option("--outlier-min-px", solve.outlier_min_px, "... and this many pixels")
      ->capture_default_str()
      ->check(cli::NonNegativeNumber);
  app.add_option("--subpix-window-px", detect.subpix_half_window_px,
                 "Half size n of the cornerSubPix window (2n+1 px); 0 = 0.4 x the corner spacing, "
                 "2..11")
      ->capture_default_str()
      ->check(cli::Range(0, 50));
  app.add_option("--ir-max-code", detect.max_code,
                 "Code that maps to white when detecting in 16-bit images (1023 for 10-bit IR); 0 "
                 "= each image's largest code")
      ->capture_default_str()
      ->check(cli::Range(0, 65535));
  app.add_flag("--compare-pairwise", compare_pairwise,
               "Also run the pairwise method and put its results in the report (results.pairwise)");
  app.add_option("--residuals-png", residuals_png,
                 "Write a picture of the residuals: per sensor the magnified residual of every "
                 "corner and the RMS of every view");

  return t.Run(argc, argv, [&] {
    const auto start = std::chrono::steady_clock::now();
    auto seconds = [](std::chrono::steady_clock::time_point since) {
      return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
    };
    if (capture.empty() && image_args.empty()) {
      throw InputError("--capture", "give --capture DIR or --images");
    }
    const calib::Checkerboard board = calib::ParseBoardSize(board_text, square_m, "--board");
    const calib::Method method = calib::ParseMethod(method_name, "--method");
    solve.loss = calib::ParseRobustLoss(loss_name, "--robust-loss");
    solve.Validate();
    if (!right_args.empty() && out_right.empty()) {
      throw InputError("--out-right", "is required with --right-images");
    }
    if (right_args.empty() && !out_right.empty()) {
      throw InputError("--out-right", "needs --right-images");
    }

    std::vector<SensorInput> sensors;
    std::vector<int> frame_of_view;
    std::vector<std::string> inputs;
    Rig capture_rig;
    if (!capture.empty()) {
      const std::string rig_path = (fs::path(capture) / "rig.yaml").string();
      capture_rig = ReadRigYaml(rig_path);
      inputs.push_back(rig_path);
      sensors = calib::ReadRigCapture(capture, capture_rig, &frame_of_view, &inputs);
    } else {
      const std::vector<std::string> left = tool::ExpandInputs(image_args, kImageExtensions);
      SensorInput first;
      first.name = right_args.empty() ? "camera" : "left";
      first.images = left;
      sensors.push_back(first);
      if (!right_args.empty()) {
        const std::vector<std::string> right = tool::ExpandInputs(right_args, kImageExtensions);
        if (right.size() != left.size()) {
          throw InputError("--right-images",
                           std::to_string(right.size()) + " images, but --images has " +
                               std::to_string(left.size()) + " (pairs are matched by position)");
        }
        SensorInput second;
        second.name = "right";
        second.images = right;
        sensors.push_back(second);
        inputs.insert(inputs.end(), right.begin(), right.end());
      }
      inputs.insert(inputs.end(), left.begin(), left.end());
      for (size_t v = 0; v < left.size(); ++v) frame_of_view.push_back(static_cast<int>(v));
    }
    std::vector<std::string> outputs = {out};
    if (!out_right.empty()) outputs.push_back(out_right);
    if (!residuals_png.empty()) outputs.push_back(residuals_png);
    t.DeclareIO(inputs, outputs);
    t.report()["parameters"] = {{"board", board_text},
                                {"square_m", square_m},
                                {"method", method_name},
                                {"fix_aspect", solve.intrinsics.fix_aspect},
                                {"fix_k3", solve.intrinsics.fix_k3},
                                {"zero_tangential", solve.intrinsics.zero_tangential},
                                {"fix_principal_point", solve.intrinsics.fix_principal_point},
                                {"robust_loss", loss_name},
                                {"robust_loss_px", solve.loss_scale_px},
                                {"outlier_factor", solve.outlier_factor},
                                {"outlier_min_px", solve.outlier_min_px},
                                {"subpix_window_px", detect.subpix_half_window_px},
                                {"ir_max_code", detect.max_code}};

    // Detection.
    const auto detect_start = std::chrono::steady_clock::now();
    std::vector<calib::SkippedImage> skipped;
    {
      std::unique_ptr<tool::Progress> progress;
      calib::DetectCallbacks callbacks;
      callbacks.warn = [&](const std::string& m) { t.Warn(m); };
      callbacks.info = [&](const std::string& m) { t.Info(m); };
      callbacks.progress = [&](size_t done, size_t total) {
        if (!progress) progress = std::make_unique<tool::Progress>(t, "detecting", total);
        progress->Step(done);
      };
      skipped = calib::DetectBoards(board, detect, &sensors, callbacks);
    }
    t.Time("detection", seconds(detect_start));
    for (const SensorInput& s : sensors) {
      int n = 0;
      for (const calib::Corners& c : s.observations.views) n += !c.empty();
      t.Info(s.name + ": board found in " + std::to_string(n) + " of " +
             std::to_string(s.images.size()) + " views");
    }

    // Calibration.
    const auto solve_start = std::chrono::steady_clock::now();
    json& results = t.report()["results"];
    results["method"] = method_name;
    std::vector<calib::SensorFit> fits;
    if (!capture.empty()) {
      calib::RigObservations obs;
      obs.board = board;
      for (size_t c = 0; c < capture_rig.cameras.size(); ++c) {
        calib::RigCameraObservations cam;
        cam.name = capture_rig.cameras[c].name;
        cam.depth = sensors[2 * c].observations;
        cam.colour = sensors[2 * c + 1].observations;
        obs.cameras.push_back(cam);
      }
      const calib::RigCalibration rig = calib::CalibrateRig(obs, method, solve);
      t.Time("calibration", seconds(solve_start));
      WriteRigYaml(out, rig.rig);
      fits = rig.sensors;
      results["mode"] = "capture";
      results["rms_px"] = rig.rms_px;
      results["rig_rms_px"] = rig.rig_rms_px;
      results["corners"] = rig.corners;
      if (method == calib::Method::kJoint) results["sigma0_px"] = rig.sigma0_px;
      json extrinsics = json::array();
      for (const calib::ExtrinsicFit& e : rig.extrinsics)
        extrinsics.push_back(ExtrinsicJson(e, method));
      results["extrinsics"] = extrinsics;
      results["gauge"] = rig.gauge;
      if (!rig.solver.empty()) results["solver"] = rig.solver;
      if (compare_pairwise && method == calib::Method::kJoint) {
        const auto pair_start = std::chrono::steady_clock::now();
        const calib::RigCalibration pair =
            calib::CalibrateRig(obs, calib::Method::kPairwise, solve);
        t.Time("pairwise", seconds(pair_start));
        json p = {{"rms_px", pair.rms_px}, {"rig_rms_px", pair.rig_rms_px}};
        json pe = json::array(), ps = json::array();
        for (const calib::ExtrinsicFit& e : pair.extrinsics) {
          pe.push_back(ExtrinsicJson(e, calib::Method::kPairwise));
        }
        for (size_t s = 0; s < pair.sensors.size(); ++s) {
          json sj = SensorJson(pair.sensors[s], sensors[s], frame_of_view);
          sj.erase("views");
          ps.push_back(sj);
        }
        p["extrinsics"] = pe;
        p["sensors"] = ps;
        results["pairwise"] = p;
      }
    } else if (sensors.size() == 2) {
      const calib::StereoCalibration st = calib::CalibrateStereo(
          board, sensors[0].observations, sensors[1].observations, method, solve, "left", "right");
      t.Time("calibration", seconds(solve_start));
      WriteVirtualCameraYaml(out, AsVirtualCamera("left", st.first.model, Pose::Identity()));
      WriteVirtualCameraYaml(out_right, AsVirtualCamera("right", st.second.model,
                                                        st.second_from_first.pose.Inverse()));
      fits = {st.first, st.second};
      results["mode"] = "stereo";
      results["rms_px"] = st.rms_px;
      results["rig_rms_px"] = st.rig_rms_px;
      results["corners"] = st.corners;
      if (method == calib::Method::kJoint) results["sigma0_px"] = st.sigma0_px;
      results["extrinsics"] = json::array({ExtrinsicJson(st.second_from_first, method)});
      results["baseline_m"] = st.second_from_first.pose.translation.norm();
      results["gauge"] = st.gauge;
      if (!st.solver.empty()) results["solver"] = st.solver;
      if (compare_pairwise && method == calib::Method::kJoint) {
        const calib::StereoCalibration pair =
            calib::CalibrateStereo(board, sensors[0].observations, sensors[1].observations,
                                   calib::Method::kPairwise, solve, "left", "right");
        results["pairwise"] = {
            {"rms_px", pair.rms_px},
            {"rig_rms_px", pair.rig_rms_px},
            {"extrinsics",
             json::array({ExtrinsicJson(pair.second_from_first, calib::Method::kPairwise)})},
            {"baseline_m", pair.second_from_first.pose.translation.norm()}};
      }
    } else {
      std::string solver;
      double sigma0 = 0;
      const calib::SensorFit fit = calib::CalibrateSingle(board, sensors[0].observations, method,
                                                          solve, "camera", &solver, &sigma0);
      t.Time("calibration", seconds(solve_start));
      WriteVirtualCameraYaml(out, AsVirtualCamera("camera", fit.model, Pose::Identity()));
      fits = {fit};
      results["mode"] = "images";
      results["rms_px"] = fit.rms_px;
      results["corners"] = fit.corners;
      if (method == calib::Method::kJoint) results["sigma0_px"] = sigma0;
      results["extrinsics"] = json::array();
      results["gauge"] = "Each view's board pose is a free nuisance parameter. Skew is 0.";
      if (!solver.empty()) results["solver"] = solver;
    }
    json sensor_json = json::array();
    for (size_t s = 0; s < fits.size(); ++s) {
      sensor_json.push_back(SensorJson(fits[s], sensors[s], frame_of_view));
    }
    results["sensors"] = sensor_json;
    results["outlier_views"] = OutlierJson(fits, sensors, frame_of_view);
    json skipped_json = json::array();
    for (const calib::SkippedImage& s : skipped) {
      skipped_json.push_back({{"sensor", s.sensor},
                              {"view", frame_of_view[s.view]},
                              {"image", s.image},
                              {"reason", s.reason}});
    }
    results["skipped_images"] = skipped_json;
    for (const json& o : results["outlier_views"]) {
      t.Info("outlier view: " + o["sensor"].get<std::string>() + " " +
             o["image"].get<std::string>());
    }
    if (!residuals_png.empty()) WriteImage(residuals_png, calib::DrawResiduals(fits));
    t.Info("rms " + std::to_string(results["rms_px"].get<double>()) + " px over " +
           std::to_string(results["corners"].get<int>()) + " corners in " +
           std::to_string(seconds(start)) + " s");
  });
}

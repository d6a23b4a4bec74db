// hdr3d-calibrate: geometric calibration from checkerboard views (paper Table I): a whole RGB-D
// rig from a capture folder (colour + IR images of every camera), or one sensor / a stereo pair
// from image lists. Writes the rig YAML (or hdr3d-virtual-camera YAML per sensor), a JSON
// report with uncertainties and per-view errors, and a residual picture.

#include <memory>

#include "common/calib_report.h"
#include "common/tool.h"
#include "hdr3d/calib/calibration_input.h"
#include "hdr3d/calib/calibration_run.h"
#include "hdr3d/calib/checkerboard.h"
#include "hdr3d/calib/residual_plot.h"
#include "hdr3d/core/error.h"
#include "hdr3d/io/image_io.h"
#include "hdr3d/io/yaml_io.h"

namespace {

const std::vector<std::string> kImageExtensions = {".png", ".jpg", ".jpeg", ".tif", ".tiff",
                                                   ".bmp", ".pgm", ".ppm",  ".pnm"};

}  // namespace

int main(int argc, char** argv) {
  using namespace hdr3d;
  using json = nlohmann::json;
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
                     "Capture folder (docs/capture-layout.md): per camera NNNNNN.yaml frames "
                     "naming a colour and an IR image, and optionally rig.yaml (camera names and "
                     "image sizes only; its calibration values are not used; without it the "
                     "camera folders with frames, sorted by name, and their images' sizes)");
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
    t.Stage("read");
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

    calib::CalibrationInput input;
    if (!capture.empty()) {
      input = calib::ReadCalibrationCapture(capture);
    } else {
      const std::vector<std::string> left = tool::ExpandInputs(image_args, kImageExtensions);
      const std::vector<std::string> right =
          right_args.empty() ? right_args : tool::ExpandInputs(right_args, kImageExtensions);
      input = calib::CalibrationImageLists(left, right, "--images", "--right-images");
    }
    std::vector<std::string> outputs = {out};
    if (!out_right.empty()) outputs.push_back(out_right);
    if (!residuals_png.empty()) outputs.push_back(residuals_png);
    t.DeclareIO(input.files, outputs);
    if (!residuals_png.empty()) CheckImageOutputName(residuals_png);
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
    t.Stage("detection");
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
      skipped = calib::DetectBoards(board, detect, &input.sensors, callbacks);
    }
    t.Time("detection", seconds(detect_start));
    for (const calib::SensorImages& s : input.sensors) {
      int n = 0;
      for (const calib::Corners& c : s.observations.views) n += !c.empty();
      t.Info(s.name + ": board found in " + std::to_string(n) + " of " +
             std::to_string(s.images.size()) + " views");
    }

    // Calibration.
    t.Stage("calibration");
    const auto solve_start = std::chrono::steady_clock::now();
    const calib::Calibration calibration = calib::Calibrate(board, input, method, solve);
    t.Time("calibration", seconds(solve_start));
    if (calibration.mode == "capture") {
      WriteRigYaml(out, calibration.rig);
    } else {
      WriteVirtualCameraYaml(out, calibration.cameras[0]);
      if (calibration.cameras.size() == 2)
        WriteVirtualCameraYaml(out_right, calibration.cameras[1]);
    }
    json& results = t.report()["results"];
    results = tool::CalibrationResultsJson(calibration, input, skipped);
    if (compare_pairwise && method == calib::Method::kJoint && calibration.mode != "images") {
      const auto pair_start = std::chrono::steady_clock::now();
      const calib::Calibration pair =
          calib::Calibrate(board, input, calib::Method::kPairwise, solve);
      if (calibration.mode == "capture") t.Time("pairwise", seconds(pair_start));
      results["pairwise"] = tool::PairwiseComparisonJson(pair, input);
    }
    for (const json& o : results["outlier_views"]) {
      t.Info("outlier view: " + o["sensor"].get<std::string>() + " " +
             o["image"].get<std::string>());
    }
    if (!residuals_png.empty())
      WriteImage(residuals_png, calib::DrawResiduals(calibration.sensors));
    t.Info("rms " + std::to_string(results["rms_px"].get<double>()) + " px over " +
           std::to_string(results["corners"].get<int>()) + " corners in " +
           std::to_string(seconds(start)) + " s");
  });
}

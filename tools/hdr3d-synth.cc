// hdr3d-synth: ground-truth 3D HDR captures of analytic scenes, in the layout hdr3d-capture
// writes (docs/capture-layout.md), plus gt/ with the truth.

#include <cstdio>
#include <filesystem>
#include <memory>

#include "common/tool.h"
#include "hdr3d/capture/exposure_sequence.h"
#include "hdr3d/core/error.h"
#include "hdr3d/io/atomic_file.h"
#include "hdr3d/io/camera_formats.h"
#include "hdr3d/io/capture_layout.h"
#include "hdr3d/io/scene_io.h"
#include "hdr3d/io/synth_capture_writer.h"
#include "hdr3d/io/yaml_io.h"
#include "hdr3d/synth/rig_capture.h"

namespace fs = std::filesystem;

int main(int argc, char** argv) {
  using namespace hdr3d;
  tool::Tool t("hdr3d-synth",
               "Render ground-truth captures of an analytic scene (scene YAML) seen by an RGB-D "
               "rig (rig YAML): colour through a non-linear response with shot/read noise and "
               "clipping, structured-light depth lost where the IR pattern saturates or is too "
               "dark, in the layout hdr3d-capture writes, plus the truth in OUT/gt/.");
  std::string scene_path, rig_path, out, mode = "sequence", exposures_text = "1,0.125";
  std::string nd_text = "1,0.0625", board_text = "9x6";
  synth::RigCaptureOptions options;  // the flags' defaults are the library's
  int &frames = options.frames, &camera = options.camera, &views = options.views;
  int& supersampling = options.supersampling;
  double square_m = 0.04, fps = 30;
  double& ir_lamp = options.ir_lamp;
  uint64_t& seed = options.seed;
  bool no_gt = false;
  bool& write_ir = options.ir;
  cli::App& app = t.app();
  app.add_option("--scene", scene_path,
                 "Scene YAML (hdr3d-scene). Optional for --mode checkerboard (default: a grey "
                 "wall 3 m away)");
  app.add_option("--rig", rig_path, "Rig YAML (hdr3d-rig): the true geometry")->required();
  app.add_option(
         "-o,--out", out,
         "Output folder (created if missing). Files this run writes replace files of the same "
         "name once the whole run has succeeded; other files already there are left as they are")
      ->required();
  app.add_option("--mode", mode,
                 "sequence: one camera alternating --exposures; nd-pair: every camera at once, "
                 "camera j with ND transmission --nd-transmission[j]; wyckoff: one camera, one "
                 "frame per exposure; checkerboard: --views board poses seen by every sensor "
                 "(colour + IR under an IR lamp, projector off)")
      ->check(cli::IsMember({"sequence", "nd-pair", "wyckoff", "checkerboard"}))
      ->capture_default_str();
  app.add_option("--exposures", exposures_text,
                 "Comma-separated exposures k (relative; time x gain), cycled over frames; they "
                 "scale colour and IR alike")
      ->capture_default_str();
  app.add_option("--nd-transmission", nd_text,
                 "Comma-separated ND filter transmission per rig camera (nd-pair mode; 1 = none)")
      ->capture_default_str();
  app.add_option("--frames", frames,
                 "Frames to capture (sequence: default 2 x the number of exposures; nd-pair: "
                 "default 1; wyckoff: always one per exposure). Frames of a static scene differ "
                 "in their noise only (a time series)")
      ->check(cli::Range(0, 100000));
  std::string camera_name;
  app.add_option("--camera", camera_name,
                 "Rig camera (its name) for sequence and wyckoff modes (default: the first)");
  app.add_option("--views", views, "Board poses (checkerboard mode)")
      ->capture_default_str()
      ->check(cli::Range(1, 1000));
  app.add_option("--board", board_text, "Board inner corners COLSxROWS (checkerboard mode)")
      ->capture_default_str();
  app.add_option("--square-m", square_m, "Board square size in metres (checkerboard mode)")
      ->capture_default_str()
      ->check(cli::PositiveNumber);
  app.add_option("--ir-lamp", ir_lamp,
                 "IR lamp irradiance for checkerboard views, fraction of IR full scale")
      ->capture_default_str()
      ->check(cli::PositiveNumber);
  app.add_option("--supersampling", supersampling,
                 "n x n samples per pixel for radiance and IR (anti-aliasing; checkerboard mode "
                 "uses at least 4)")
      ->capture_default_str()
      ->check(cli::Range(1, 16));
  app.add_option("--fps", fps, "Frame rate for timestamps, frames per second")
      ->capture_default_str()
      ->check(cli::PositiveNumber);
  app.add_option("--seed", seed, "Noise and board-pose seed: the same seed gives identical files")
      ->capture_default_str();
  app.add_flag("--ir", write_ir, "Also write the IR image of every frame");
  app.add_flag("--no-gt", no_gt, "Do not write OUT/gt/");
  std::string motion = "none", trajectory_path;
  double speed_mps = 0.5, turn_dps = 30;
  auto* motion_opt =
      app.add_option("--motion", motion,
                     "sequence, nd-pair: none (the rig stands still), or handheld (it sways "
                     "sideways at up to --speed-mps and turns at up to --turn-dps; "
                     "docs/tools.md)")
          ->check(cli::IsMember({"none", "handheld"}))
          ->capture_default_str();
  app.add_option("--speed-mps", speed_mps, "--motion handheld: peak speed, metres per second")
      ->capture_default_str()
      ->check(cli::NonNegativeNumber);
  app.add_option("--turn-dps", turn_dps, "--motion handheld: peak angular rate, degrees per second")
      ->capture_default_str()
      ->check(cli::NonNegativeNumber);
  app.add_option("--trajectory", trajectory_path,
                 "sequence, nd-pair: move the rig along this pose list instead (TUM trajectory or "
                 "Redwood .log, world from rig; pose i for frame i, relative to the first)")
      ->excludes(motion_opt);

  return t.Run(argc, argv, [&] {
    const Rig rig = ReadRigYaml(rig_path);
    synth::Scene scene;
    if (!scene_path.empty()) {
      scene = ReadSceneYaml(scene_path);
    } else if (mode == "checkerboard") {
      scene = synth::GreyWallScene();
    } else {
      throw InputError("--scene", "required for --mode " + mode);
    }
    options.exposures = capture::ParsePositiveList(exposures_text, "--exposures");
    options.nd_transmission = capture::ParsePositiveList(nd_text, "--nd-transmission");
    const std::vector<double>& exposures = options.exposures;
    const std::vector<double>& nd = options.nd_transmission;
    for (double v : nd) {
      if (v > 1) throw InputError("--nd-transmission", "a transmission must be in (0, 1]");
    }
    if (!camera_name.empty()) {
      camera = rig.Find(camera_name);
      // Before 0.2, --camera was the camera's index: a number that is no camera's name still
      // works this release.
      const bool digits = camera_name.find_first_not_of("0123456789") == std::string::npos;
      if (camera < 0 && digits && camera_name.size() <= 2 &&
          std::stoi(camera_name) < static_cast<int>(rig.cameras.size())) {
        camera = std::stoi(camera_name);
        t.Warn("--camera takes the camera's name now ('" + rig.cameras[camera].name +
               "'); an index goes in the next release");
      }
      if (camera < 0) {
        throw InputError(rig_path, "cameras", "no camera named " + QuoteName(camera_name));
      }
    }
    if (mode == "nd-pair" && nd.size() != rig.cameras.size()) {
      throw InputError("--nd-transmission", "needs one value per rig camera (" +
                                                std::to_string(rig.cameras.size()) + ")");
    }
    synth::Board& board = options.board;
    if (std::sscanf(board_text.c_str(), "%dx%d", &board.cols, &board.rows) != 2 || board.cols < 2 ||
        board.rows < 2 || board.cols > 100 || board.rows > 100) {
      throw InputError("--board", "expected COLSxROWS inner corners, e.g. 9x6");
    }
    board.square_m = square_m;

    std::vector<std::string> inputs = {rig_path};
    if (!scene_path.empty()) inputs.push_back(scene_path);
    if (!trajectory_path.empty()) inputs.push_back(trajectory_path);
    const bool moves = motion != "none" || !trajectory_path.empty();
    if (moves && mode != "sequence" && mode != "nd-pair") {
      throw InputError(trajectory_path.empty() ? "--motion" : "--trajectory",
                       "only --mode sequence or nd-pair moves");
    }
    if (motion != "handheld" && (app.count("--speed-mps") > 0 || app.count("--turn-dps") > 0)) {
      throw InputError("--speed-mps", "--speed-mps and --turn-dps need --motion handheld");
    }
    const int n_frames = frames > 0          ? frames
                         : mode == "nd-pair" ? 1
                                             : 2 * static_cast<int>(exposures.size());
    if (motion == "handheld") {
      options.trajectory = synth::HandHeldTrajectory(n_frames, fps, speed_mps, turn_dps, seed);
    } else if (!trajectory_path.empty()) {
      const std::vector<LabelledPose> poses = ReadPoseListFile(trajectory_path);
      if (poses.size() < static_cast<size_t>(n_frames)) {
        throw InputError(trajectory_path, "lists " + std::to_string(poses.size()) + " poses for " +
                                              std::to_string(n_frames) + " frames (--frames)");
      }
      const Pose first_inverse = poses.front().world_from_camera.Inverse();
      for (int i = 0; i < n_frames; ++i) {
        options.trajectory.push_back(first_inverse * poses[i].world_from_camera);
      }
    }

    t.DeclareIO(inputs, {}, {out});
    // The output folder must not hold an input (it would be overwritten), and camera names
    // become folder names: keep them inside OUT and away from gt/.
    const fs::path out_abs = fs::weakly_canonical(fs::absolute(out));
    for (const std::string& in : inputs) {
      const fs::path in_abs = fs::weakly_canonical(fs::absolute(in));
      const auto rel = in_abs.lexically_relative(out_abs);
      if (!rel.empty() && *rel.begin() != "..") {
        throw InputError(in, "lies inside the output folder " + out + ", which would overwrite it");
      }
    }
    for (const RigCamera& c : rig.cameras) CheckCameraFolderName(c.name, rig_path, "cameras.name");
    std::error_code ec;
    fs::create_directories(out, ec);
    if (!fs::is_directory(out)) throw RuntimeError(out, "cannot create the output folder");
    SynthCaptureWriter writer(out, rig, scene, fps, !no_gt);

    t.report()["parameters"] = {
        {"mode", mode},        {"exposures", exposures}, {"nd_transmission", nd},
        {"frames", frames},    {"camera", camera},       {"views", views},
        {"board", board_text}, {"square_m", square_m},   {"ir_lamp", ir_lamp},
        {"fps", fps},          {"seed", seed},           {"supersampling", supersampling},
        {"scene", scene.name}};
    writer.WriteSetup();

    const auto render_start = std::chrono::steady_clock::now();
    options.mode = synth::ParseRigCaptureMode(mode, "--mode");
    options.truth = !no_gt;
    t.report()["parameters"]["motion"] = trajectory_path.empty() ? motion : "trajectory";
    if (motion == "handheld") {
      t.report()["parameters"]["speed_mps"] = speed_mps;
      t.report()["parameters"]["turn_dps"] = turn_dps;
    }
    std::unique_ptr<tool::Progress> progress;
    synth::SimulateRigCapture(scene, rig, options, &writer, [&](size_t done, size_t total) {
      if (!progress)
        progress.reset(new tool::Progress(t, mode == "checkerboard" ? "views" : "frames", total));
      if (done > 0) progress->Step(done);
    });
    t.Time("render_and_write",
           std::chrono::duration<double>(std::chrono::steady_clock::now() - render_start).count());
    nlohmann::json frames_report = nlohmann::json::array();
    for (const SynthCaptureWriter::Written& w : writer.written()) {
      nlohmann::json f = {{"camera", rig.cameras[w.camera].name},
                          {"camera_index", w.camera},
                          {"index", w.index},
                          {"colour_k", w.colour_k},
                          {"ir_k", w.ir_k}};
      if (w.depth_valid_fraction >= 0) f["depth_valid_fraction"] = w.depth_valid_fraction;
      frames_report.push_back(f);
    }
    t.report()["results"]["frames"] = frames_report;
  });
}

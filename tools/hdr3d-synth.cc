// hdr3d-synth: ground-truth 3D HDR captures of analytic scenes, in the layout hdr3d-capture
// writes (docs/capture-layout.md), plus gt/ with the truth.

#include <cstdio>
#include <filesystem>
#include <opencv2/core.hpp>
#include <sstream>

#include "common/tool.h"
#include "hdr3d/capture/exposure_sequence.h"
#include "hdr3d/core/error.h"
#include "hdr3d/depth/depth_map.h"
#include "hdr3d/io/capture_layout.h"
#include "hdr3d/io/exr_io.h"
#include "hdr3d/io/image_io.h"
#include "hdr3d/io/ply_io.h"
#include "hdr3d/io/scene_io.h"
#include "hdr3d/io/yaml_io.h"
#include "hdr3d/synth/boards.h"
#include "hdr3d/synth/simulate.h"

namespace {

using namespace hdr3d;
namespace fs = std::filesystem;

struct Writer {
  std::string out;
  const synth::SensorModel* sensor;
  double fps;
  nlohmann::json* frames_report;

  // Writes one camera's frame: images plus the frame YAML.
  void Write(const RigCamera& cam, int camera_index, int index, const synth::Exposure& e, double nd,
             const synth::Frame& frame, bool with_depth, bool with_ir) const {
    const fs::path dir = fs::path(out) / cam.name;
    fs::create_directories(dir);
    FrameInfo info;
    info.camera = cam.name;
    info.index = index;
    info.timestamp_s = index / fps;
    info.colour_exposure_k = e.colour_k;
    info.nd_transmission = nd;
    info.colour_bits = sensor->colour_bits;
    info.ir_exposure_k = e.ir_k;
    FrameImages images;
    images.colour = &frame.colour;
    if (with_depth) images.depth = &frame.depth_raw;
    if (with_ir) images.ir = &frame.ir;
    WriteFrame(dir.string(), info, images);
    const int valid = with_depth
                          ? cv::countNonZero(frame.depth_raw !=
                                             static_cast<int>(sensor->depth_model.invalid_code))
                          : 0;
    nlohmann::json f = {{"camera", cam.name},
                        {"camera_index", camera_index},
                        {"index", index},
                        {"colour_k", e.colour_k},
                        {"ir_k", e.ir_k}};
    if (with_depth) f["depth_valid_fraction"] = double(valid) / frame.depth_raw.total();
    frames_report->push_back(f);
  }
};

// Writes the truth of a static scene for one camera.
void WriteTruth(const std::string& gt, const RigCamera& cam, const synth::CameraTruth& truth) {
  DepthMap depth;
  depth.depth_m = truth.depth_m.clone();
  cv::Mat valid = truth.depth_m > 0;
  valid.convertTo(depth.certainty, CV_32F, 1.0 / 255);
  depth.model = "ground truth (Z of the first surface at each depth pixel centre)";
  WriteDepthExr(gt + "/" + cam.name + ".depth.exr", depth);
  RadianceImage radiance;
  radiance.light = truth.radiance.clone();
  radiance.certainty = cv::Mat1f(truth.radiance.size(), 1.0f);
  WriteRadianceExr(gt + "/" + cam.name + ".radiance.exr", radiance);
  WriteImage(gt + "/" + cam.name + ".measurable.png", truth.measurable);
}

}  // namespace

int main(int argc, char** argv) {
  tool::Tool t("hdr3d-synth",
               "Render ground-truth captures of an analytic scene (scene YAML) seen by an RGB-D "
               "rig (rig YAML): colour through a non-linear response with shot/read noise and "
               "clipping, structured-light depth lost where the IR pattern saturates or is too "
               "dark, in the layout hdr3d-capture writes, plus the truth in OUT/gt/.");
  std::string scene_path, rig_path, out, mode = "sequence", exposures_text = "1,0.125";
  std::string nd_text = "1,0.0625", board_text = "9x6";
  int frames = 0, camera = 0, views = 20, supersampling = 2;
  double square_m = 0.04, fps = 30, ir_lamp = 0.35;
  uint64_t seed = 1;
  bool no_gt = false, write_ir = false;
  cli::App& app = t.app();
  app.add_option("--scene", scene_path,
                 "Scene YAML (hdr3d-scene). Optional for --mode checkerboard (default: a grey "
                 "wall 3 m away)");
  app.add_option("--rig", rig_path, "Rig YAML (hdr3d-rig): the true geometry")->required();
  app.add_option(
         "-o,--out", out,
         "Output folder (created if missing). Files this run writes replace files of the same "
         "name; other files already there are left as they are")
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
  app.add_option("--camera", camera, "Rig camera index for sequence and wyckoff modes")
      ->capture_default_str()
      ->check(cli::Range(0, 63));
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

  return t.Run(argc, argv, [&] {
    const Rig rig = ReadRigYaml(rig_path);
    synth::Scene scene;
    if (!scene_path.empty()) {
      scene = ReadSceneYaml(scene_path);
    } else if (mode == "checkerboard") {
      scene.name = "grey wall";
      synth::Material grey;
      grey.name = "grey-wall";
      scene.materials.push_back(grey);
      synth::Object wall;
      wall.centre = {0, 0, 3};
      scene.objects.push_back(wall);
    } else {
      throw InputError("--scene", "required for --mode " + mode);
    }
    const std::vector<double> exposures = capture::ParsePositiveList(exposures_text, "--exposures");
    const std::vector<double> nd = capture::ParsePositiveList(nd_text, "--nd-transmission");
    for (double v : nd) {
      if (v > 1) throw InputError("--nd-transmission", "a transmission must be in (0, 1]");
    }
    if (camera >= static_cast<int>(rig.cameras.size())) {
      throw InputError("--camera",
                       "the rig has " + std::to_string(rig.cameras.size()) + " camera(s)");
    }
    if (mode == "nd-pair" && nd.size() != rig.cameras.size()) {
      throw InputError("--nd-transmission", "needs one value per rig camera (" +
                                                std::to_string(rig.cameras.size()) + ")");
    }
    synth::Board board;
    if (std::sscanf(board_text.c_str(), "%dx%d", &board.cols, &board.rows) != 2 || board.cols < 2 ||
        board.rows < 2 || board.cols > 100 || board.rows > 100) {
      throw InputError("--board", "expected COLSxROWS inner corners, e.g. 9x6");
    }
    board.square_m = square_m;

    std::vector<std::string> inputs = {rig_path};
    if (!scene_path.empty()) inputs.push_back(scene_path);
    t.DeclareIO(inputs, {out});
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
    const std::string gt = out + "/gt";
    if (!no_gt) fs::create_directories(gt);

    t.report()["parameters"] = {
        {"mode", mode},        {"exposures", exposures}, {"nd_transmission", nd},
        {"frames", frames},    {"camera", camera},       {"views", views},
        {"board", board_text}, {"square_m", square_m},   {"ir_lamp", ir_lamp},
        {"fps", fps},          {"seed", seed},           {"supersampling", supersampling},
        {"scene", scene.name}};
    nlohmann::json frames_report = nlohmann::json::array();
    Writer writer{out, &scene.sensor, fps, &frames_report};
    WriteRigYaml(out + "/rig.yaml", rig);
    WriteDepthModelYaml(out + "/depth-model.yaml", scene.sensor.depth_model);
    if (!no_gt) {
      WriteRigYaml(gt + "/rig.yaml", rig);
      WriteResponseYaml(gt + "/response.yaml", synth::TrueResponse(scene.sensor));
      WriteDepthModelYaml(gt + "/depth-model.yaml", scene.sensor.depth_model);
      WriteSceneYaml(gt + "/scene.yaml", scene);
    }

    const auto render_start = std::chrono::steady_clock::now();
    const synth::RigRays rays(rig);
    if (mode == "checkerboard") {
      const std::vector<Pose> poses = synth::SampleBoardPoses(rig, board, views, seed);
      tool::Progress progress(t, "views", poses.size());
      for (size_t v = 0; v < poses.size(); ++v) {
        const synth::Scene view = synth::BoardScene(scene, board, poses[v], ir_lamp);
        for (size_t c = 0; c < rig.cameras.size(); ++c) {
          const synth::CameraTruth truth =
              synth::RenderTruth(view, rig, rays, static_cast<int>(c), std::max(4, supersampling));
          synth::Exposure e;
          e.colour_k = exposures[0];
          e.ir_k = exposures[0];
          e.projector_on = false;
          const synth::Frame frame =
              synth::SimulateCapture(view.sensor, truth, e, synth::MixSeed(seed, c, v));
          writer.Write(rig.cameras[c], static_cast<int>(c), static_cast<int>(v), e, 1, frame, false,
                       true);
        }
        progress.Step(v + 1);
      }
      if (!no_gt) WriteBoardsYaml(gt + "/boards.yaml", BoardViews{board, poses});
    } else {
      std::vector<int> cams;
      if (mode == "nd-pair") {
        for (size_t c = 0; c < rig.cameras.size(); ++c) cams.push_back(static_cast<int>(c));
      } else {
        cams.push_back(camera);
      }
      int n = frames;
      if (mode == "wyckoff") n = static_cast<int>(exposures.size());
      if (n == 0) n = mode == "nd-pair" ? 1 : 2 * static_cast<int>(exposures.size());
      PointCloud7 points;
      tool::Progress progress(t, "frames", n * cams.size());
      size_t done = 0;
      for (int c : cams) {
        const synth::CameraTruth truth = synth::RenderTruth(scene, rig, rays, c, supersampling);
        if (!no_gt) {
          WriteTruth(gt, rig.cameras[c], truth);
          const PointCloud7 p = synth::TruePoints(scene, rig, rays, c);
          points.points.insert(points.points.end(), p.points.begin(), p.points.end());
        }
        for (int i = 0; i < n; ++i) {
          const double k = exposures[i % exposures.size()];
          const double transmission = mode == "nd-pair" ? nd[c] : 1.0;
          synth::Exposure e;
          e.colour_k = k * transmission;
          e.ir_k = k * transmission;
          const synth::Frame frame =
              synth::SimulateCapture(scene.sensor, truth, e, synth::MixSeed(seed, c, i));
          writer.Write(rig.cameras[c], c, i, e, transmission, frame, true, write_ir);
          progress.Step(++done);
        }
      }
      if (!no_gt) {
        AssignDisplayColours(&points);
        WritePly(gt + "/points.ply", points);
      }
    }
    t.Time("render_and_write",
           std::chrono::duration<double>(std::chrono::steady_clock::now() - render_start).count());
    t.report()["results"]["frames"] = frames_report;
  });
}

// hdr3d-rig: build a rig (docs/formats.md, hdr3d-rig) without a calibration: from intrinsics
// on the command line, a published camera preset, another tool's camera file (Open3D, ROS,
// OpenCV) and a pose list (TUM trajectory, Redwood .log) that places one camera per pose; or
// export a rig's sensor to those formats and its poses to those lists.

#include <filesystem>

#include "common/tool.h"
#include "hdr3d/camera/rgbd_presets.h"
#include "hdr3d/core/error.h"
#include "hdr3d/io/atomic_file.h"
#include "hdr3d/io/camera_formats.h"
#include "hdr3d/io/yaml_io.h"

namespace {

constexpr size_t kMaxCameraFileBytes = size_t{16} << 20;

std::string IndexedName(const std::string& name, size_t i) {
  std::string digits = std::to_string(i);
  if (digits.size() < 5) digits.insert(0, 5 - digits.size(), '0');
  return name + digits;
}

}  // namespace

static int ToolMain(int argc, char** argv) {
  using namespace hdr3d;
  tool::Tool t("hdr3d-rig",
               "Build a rig YAML (format hdr3d-rig) without a calibration: one registered RGB-D "
               "camera (its depth images aligned to the colour image, one model for both "
               "sensors) from --fx --fy --cx --cy, a --camera-preset, or another tool's camera "
               "file (--import: Open3D camera JSON, ROS camera_info YAML, OpenCV calibration "
               "YAML/XML, COLMAP cameras.txt); with --poses, one such camera per pose of a TUM "
               "trajectory or a "
               "Redwood/Open3D .log (camera 0 the reference). Or export: a rig's sensor to "
               "open3d, ros, opencv or colmap, its cameras' poses to tum or redwood (--export).");
  std::string out, rig_path, import_path, import_format = "auto", camera_preset, name = "camera";
  std::string distortion_text, poses_path, pose_format = "auto", export_format, camera,
                                           sensor_name = "colour";
  double fx = 0, fy = 0, cx = -1, cy = -1;
  int width = 0, height = 0;
  cli::App& app = t.app();
  app.add_option("-o,--out", out,
                 "Output: a hdr3d rig YAML, or with --export the other tool's file")
      ->required();
  auto* rig_opt = app.add_option("--rig", rig_path, "Start from this rig YAML (to --export it)");
  auto* import_opt =
      app.add_option("--import", import_path,
                     "A camera file of another tool: Open3D PinholeCameraIntrinsic JSON, ROS "
                     "camera_info YAML, OpenCV calibration YAML/XML (camera_matrix, "
                     "distortion_coefficients, image_width, image_height), COLMAP cameras.txt "
                     "(its first camera)")
          ->excludes(rig_opt);
  app.add_option("--import-format", import_format,
                 "The --import file's format: auto (from its content), open3d, ros, opencv, colmap")
      ->check(cli::IsMember({"auto", "open3d", "ros", "opencv", "colmap"}))
      ->capture_default_str();
  auto* preset_opt =
      app.add_option("--camera-preset", camera_preset,
                     "A registered RGB-D camera's published model: " + RgbdPresetNames() +
                         " (docs/tools.md)")
          ->excludes(rig_opt)
          ->excludes(import_opt);
  app.add_option("--fx", fx, "Focal length in x, pixels")
      ->check(cli::PositiveNumber)
      ->excludes(rig_opt)
      ->excludes(import_opt)
      ->excludes(preset_opt);
  app.add_option("--fy", fy, "Focal length in y, pixels (default --fx)")
      ->check(cli::PositiveNumber);
  app.add_option("--cx", cx,
                 "Principal point x, pixels, (0, 0) the centre of the top-left pixel (default "
                 "(width - 1) / 2)");
  app.add_option("--cy", cy, "Principal point y, pixels (default (height - 1) / 2)");
  app.add_option("--width", width, "With --fx: image width, pixels")->check(cli::Range(1, 1000000));
  app.add_option("--height", height, "With --fx: image height, pixels")
      ->check(cli::Range(1, 1000000));
  app.add_option("--distortion", distortion_text,
                 "With --fx: Brown distortion k1,k2,p1,p2,k3 (OpenCV's order; default none)");
  app.add_option("--name", name,
                 "The camera's name (with --poses: the name plus the pose's index, 00000, "
                 "00001, ...)")
      ->capture_default_str();
  app.add_option("--poses", poses_path,
                 "A pose list, world from camera: TUM trajectory (timestamp tx ty tz qx qy qz qw, "
                 "metres) or Redwood/Open3D .log (id id id+1, then the 4 x 4 matrix); one camera "
                 "per pose, poses relative to the first")
      ->excludes(rig_opt);
  app.add_option("--pose-format", pose_format, "The --poses list's format: auto, tum, redwood")
      ->check(cli::IsMember({"auto", "tum", "redwood"}))
      ->capture_default_str();
  app.add_option(
         "--export", export_format,
         "Write this format instead of a hdr3d rig: open3d, ros, opencv, colmap (one sensor: "
         "--camera, --sensor), tum, redwood (every camera's pose, ref from depth)")
      ->check(cli::IsMember({"open3d", "ros", "opencv", "colmap", "tum", "redwood"}));
  app.add_option("--camera", camera,
                 "With --export open3d/ros/opencv/colmap: the camera (default: the first)");
  app.add_option("--sensor", sensor_name, "With --export open3d/ros/opencv/colmap: colour or depth")
      ->check(cli::IsMember({"colour", "depth"}))
      ->capture_default_str();
  return t.Run(argc, argv, [&] {
    const bool camera_export = export_format == "open3d" || export_format == "ros" ||
                               export_format == "opencv" || export_format == "colmap";
    if (!camera_export && (!camera.empty() || app.count("--sensor") > 0)) {
      throw InputError("--camera",
                       "--camera and --sensor choose what --export open3d, ros, "
                       "opencv or colmap writes");
    }
    if (import_path.empty() && app.count("--import-format") > 0) {
      throw InputError("--import-format", "needs --import");
    }
    if (poses_path.empty() && app.count("--pose-format") > 0) {
      throw InputError("--pose-format", "needs --poses");
    }
    if (fx == 0 &&
        (fy > 0 || cx >= 0 || cy >= 0 || width > 0 || height > 0 || !distortion_text.empty())) {
      throw InputError("--fx", "--fy, --cx, --cy, --width, --height and --distortion need --fx");
    }
    std::vector<std::string> inputs;
    for (const std::string* p : {&rig_path, &import_path, &poses_path}) {
      if (!p->empty()) inputs.push_back(*p);
    }
    t.DeclareIO(inputs, {out});
    Rig rig;
    if (!rig_path.empty()) {
      rig = ReadRigYaml(rig_path);
    } else {
      CameraModel model;
      if (!import_path.empty()) {
        const std::string text = ReadFileBytes(import_path, kMaxCameraFileBytes);
        const CameraFormat format = import_format == "auto"
                                        ? SniffCameraFormat(text, import_path)
                                        : ParseCameraFormat(import_format, "--import-format");
        model = ParseCameraModel(text, import_path, format);
        t.report()["parameters"]["import_format"] = ToString(format);
      } else if (!camera_preset.empty()) {
        const RgbdPreset& p = FindRgbdPreset(camera_preset, "--camera-preset");
        model = CameraModel(p.intrinsics, p.distortion);
      } else if (fx > 0) {
        if (width == 0 || height == 0) {
          throw InputError("--width", "give --width and --height with --fx (pixels)");
        }
        Intrinsics k;
        k.fx = fx;
        k.fy = fy > 0 ? fy : fx;
        k.width = width;
        k.height = height;
        k.cx = cx >= 0 ? cx : (width - 1) / 2.0;
        k.cy = cy >= 0 ? cy : (height - 1) / 2.0;
        Distortion d;
        if (!distortion_text.empty()) d = ParseDistortion(distortion_text, "--distortion");
        model = CameraModel(k, d);
        model.Validate("--fx/--fy/--cx/--cy");
      } else {
        throw InputError("--fx",
                         "give --fx (with --fy --cx --cy --width --height), "
                         "--camera-preset, --import or --rig");
      }
      if (poses_path.empty()) {
        rig = RegisteredRig(name, model);
      } else {
        const std::string text = ReadFileBytes(poses_path, size_t{256} << 20);
        const PoseListFormat format = pose_format == "auto"
                                          ? SniffPoseListFormat(text, poses_path)
                                          : ParsePoseListFormat(pose_format, "--pose-format");
        const std::vector<LabelledPose> poses = ParsePoseList(text, poses_path, format);
        const Pose ref_from_world = poses.front().world_from_camera.Inverse();
        for (size_t i = 0; i < poses.size(); ++i) {
          RigCamera c;
          c.name = IndexedName(name, i);
          c.colour = c.depth = model;
          c.ref_from_depth =
              i == 0 ? Pose::Identity() : ref_from_world * poses[i].world_from_camera;
          rig.cameras.push_back(c);
        }
        rig.Validate(poses_path);
        t.report()["results"]["poses"] = poses.size();
      }
    }
    t.report()["results"]["cameras"] = rig.cameras.size();
    if (export_format.empty()) {
      WriteRigYaml(out, rig);
      return;
    }
    if (export_format == "tum" || export_format == "redwood") {
      std::vector<LabelledPose> poses;
      for (size_t i = 0; i < rig.cameras.size(); ++i) {
        poses.push_back({std::to_string(i), rig.cameras[i].ref_from_depth});
      }
      WriteFileAtomically(out,
                          FormatPoseList(poses, ParsePoseListFormat(export_format, "--export")));
      return;
    }
    if (camera.empty()) camera = rig.cameras.front().name;
    const int index = rig.Find(camera);
    if (index < 0) throw InputError("--camera", "the rig has no camera '" + camera + "'");
    const RigCamera& c = rig.cameras[index];
    const CameraModel& model = sensor_name == "depth" ? c.depth : c.colour;
    WriteFileAtomically(out, FormatCameraModel(model, ParseCameraFormat(export_format, "--export"),
                                               camera + "_" + sensor_name));
  });
}

int main(int argc, char** argv) { return hdr3d::tool::Main(argc, argv, ToolMain); }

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
#include "hdr3d/io/rig_formats.h"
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
               "YAML/XML, COLMAP cameras.txt), or a colour-depth pair with its extrinsic "
               "(Kalibr camchain, OpenCV stereo calibration); with --poses, one such camera per "
               "pose of a TUM "
               "trajectory or a "
               "Redwood/Open3D .log (camera 0 the reference). Or export: a rig's sensor to "
               "open3d, ros, opencv or colmap, a camera's sensor pair to kalibr or "
               "opencv-stereo, its cameras' poses to tum or redwood (--export).");
  std::string out, rig_path, import_format = "auto", camera_preset, name = "camera",
                             first_sensor = "depth";
  std::vector<std::string> import_paths;
  double translation_unit_m = 1;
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
      app.add_option("--import", import_paths,
                     "A camera file of another tool: Open3D PinholeCameraIntrinsic JSON, ROS "
                     "camera_info YAML, OpenCV calibration YAML/XML (camera_matrix, "
                     "distortion_coefficients, image_width, image_height), COLMAP cameras.txt "
                     "(its first camera); or a sensor pair: Kalibr camchain YAML, OpenCV stereo "
                     "calibration (M1 D1 M2 D2 R T; intrinsics.yml and extrinsics.yml may be two "
                     "files), or hdr3d-calibrate --images' sensor files (hdr3d-virtual-camera: "
                     "one, or two making a pair)")
          ->excludes(rig_opt);
  app.add_option("--import-format", import_format,
                 "The --import file's format: auto (from its content), open3d, ros, opencv, "
                 "colmap, kalibr, opencv-stereo")
      ->check(
          cli::IsMember({"auto", "open3d", "ros", "opencv", "colmap", "kalibr", "opencv-stereo"}))
      ->capture_default_str();
  app.add_option("--first-sensor", first_sensor,
                 "kalibr and opencv-stereo: the sensor of cam0 / camera 1 (depth: the file's "
                 "extrinsic is colour from depth, as the rig holds it), depth or colour")
      ->check(cli::IsMember({"depth", "colour"}))
      ->capture_default_str();
  app.add_option("--translation-unit-m", translation_unit_m,
                 "opencv-stereo import: T's unit, metres (stereo_calib's T is in its square "
                 "size's unit: 0.001 for millimetres)")
      ->check(cli::PositiveNumber)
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
  app.add_option("--width", width,
                 "With --fx, or an opencv-stereo --import without a size: image width, pixels")
      ->check(cli::Range(1, 1000000));
  app.add_option("--height", height, "With --fx or opencv-stereo: image height, pixels")
      ->check(cli::Range(1, 1000000));
  app.add_option("--distortion", distortion_text,
                 "With --fx: Brown distortion k1,k2,p1,p2,k3 (OpenCV's order; default none)");
  app.add_option("--name", name,
                 "The camera's name (with --poses: the name plus the pose's index, 00000, "
                 "00001, ...)")
      ->capture_default_str();
  app.add_option("--poses", poses_path,
                 "A pose list, world from camera: TUM trajectory (timestamp tx ty tz qx qy qz qw, "
                 "metres), Redwood/Open3D .log (id id id+1, then the 4 x 4 matrix) or COLMAP "
                 "images.txt (camera from world); one camera per pose, poses relative to the "
                 "first")
      ->excludes(rig_opt);
  tool::AddPoseListOptions(app, pose_format, nullptr);
  app.add_option(
         "--export", export_format,
         "Write this format instead of a hdr3d rig: open3d, ros, opencv, colmap (one sensor: "
         "--camera, --sensor), kalibr, opencv-stereo (a camera's two sensors and extrinsic, "
         "--first-sensor first), tum, redwood, colmap-images (every camera's pose, ref from "
         "depth; COLMAP's images.txt names each pose by its camera)")
      ->check(cli::IsMember({"open3d", "ros", "opencv", "colmap", "kalibr", "opencv-stereo", "tum",
                             "redwood", "colmap-images"}));
  app.add_option("--camera", camera,
                 "With --export open3d/ros/opencv/colmap/kalibr/opencv-stereo: the camera "
                 "(default: the first)");
  app.add_option("--sensor", sensor_name, "With --export open3d/ros/opencv/colmap: colour or depth")
      ->check(cli::IsMember({"colour", "depth"}))
      ->capture_default_str();
  return t.Run(argc, argv, [&] {
    const bool sensor_export = export_format == "open3d" || export_format == "ros" ||
                               export_format == "opencv" || export_format == "colmap";
    const bool pair_export = export_format == "kalibr" || export_format == "opencv-stereo";
    if (!sensor_export && app.count("--sensor") > 0) {
      throw InputError("--sensor",
                       "--sensor chooses what --export open3d, ros, opencv or "
                       "colmap writes");
    }
    if (!sensor_export && !pair_export && !camera.empty()) {
      throw InputError("--camera",
                       "--camera chooses what --export open3d, ros, opencv, "
                       "colmap, kalibr or opencv-stereo writes");
    }
    const bool depth_first = first_sensor == "depth";
    if (import_paths.empty() && app.count("--import-format") > 0) {
      throw InputError("--import-format", "needs --import");
    }
    // What the --import files are: one camera model, or a sensor pair.
    if (import_paths.size() > 2) {
      throw InputError("--import", "one camera file, or an OpenCV stereo calibration's two");
    }
    std::vector<TextFile> import_files;
    for (const std::string& p : import_paths) {
      CheckRegularInputFile(p);
      import_files.push_back({ReadFileBytes(p, kMaxCameraFileBytes), p});
    }
    std::optional<PairFormat> pair_format;
    // hdr3d-calibrate --images sensors (hdr3d-virtual-camera YAML): one, or a pair.
    size_t sensor_files = 0;
    for (const TextFile& f : import_files) {
      sensor_files += SniffYamlFormat(f.text) == "hdr3d-virtual-camera" ? 1 : 0;
    }
    if (sensor_files > 0 && sensor_files != import_files.size()) {
      throw InputError(import_paths.front(),
                       "hdr3d-virtual-camera files combine only with each other");
    }
    if (sensor_files > 0 && import_format != "auto") {
      throw InputError("--import-format", "hdr3d-virtual-camera files need none");
    }
    if (!import_files.empty() && sensor_files == 0) {
      if (import_format == "kalibr" || import_format == "opencv-stereo") {
        pair_format = ParsePairFormat(import_format, "--import-format");
      } else if (import_format == "auto") {
        pair_format = SniffPairFormat(import_files.front().text);
      }
      if (!pair_format && import_files.size() > 1) {
        throw InputError(import_paths[1],
                         "only an OpenCV stereo calibration or two hdr3d-calibrate sensors are "
                         "two files");
      }
    }
    if (!pair_format && sensor_files < 2 && !pair_export && app.count("--first-sensor") > 0) {
      throw InputError("--first-sensor", "applies to kalibr and opencv-stereo files");
    }
    if (pair_format != PairFormat::kOpenCvStereo && app.count("--translation-unit-m") > 0) {
      throw InputError("--translation-unit-m", "applies to an opencv-stereo --import");
    }
    const bool stereo_size = pair_format == PairFormat::kOpenCvStereo;
    if (poses_path.empty() && app.count("--pose-format") > 0) {
      throw InputError("--pose-format", "needs --poses");
    }
    if (fx == 0 && (fy > 0 || cx >= 0 || cy >= 0 || (!stereo_size && (width > 0 || height > 0)) ||
                    !distortion_text.empty())) {
      throw InputError("--fx", "--fy, --cx, --cy, --width, --height and --distortion need --fx");
    }
    std::vector<std::string> inputs;
    for (const std::string* p : {&rig_path, &poses_path}) {
      if (!p->empty()) inputs.push_back(*p);
    }
    inputs.insert(inputs.end(), import_paths.begin(), import_paths.end());
    t.DeclareIO(inputs, {out});
    Rig rig;
    if (!rig_path.empty()) {
      rig = ReadRigYaml(rig_path);
    } else {
      CameraModel model;
      std::optional<SensorPair> pair;
      if (sensor_files > 0) {
        std::vector<VirtualCamera> sensors;
        for (const TextFile& f : import_files) {
          sensors.push_back(ParseVirtualCameraYaml(f.text, f.source));
        }
        pair = sensors.size() == 1
                   ? SensorPair{sensors[0].model, sensors[0].model, Pose::Identity()}
                   : SensorPairFromCameras(sensors[0], sensors[1], depth_first);
        t.report()["parameters"]["import_format"] = "hdr3d-virtual-camera";
      } else if (pair_format) {
        pair = ParseSensorPair(import_files, *pair_format, depth_first, width, height);
        if (*pair_format == PairFormat::kOpenCvStereo) {
          pair->colour_from_depth.translation *= translation_unit_m;
        }
        t.report()["parameters"]["import_format"] = ToString(*pair_format);
      } else if (!import_files.empty()) {
        const std::string& text = import_files.front().text;
        const std::string& path = import_files.front().source;
        const CameraFormat format = import_format == "auto"
                                        ? SniffCameraFormat(text, path)
                                        : ParseCameraFormat(import_format, "--import-format");
        model = ParseCameraModel(text, path, format);
        t.report()["parameters"]["import_format"] = ToString(format);
      } else if (!camera_preset.empty()) {
        const RgbdPreset& p = FindRgbdPreset(camera_preset, "--camera-preset");
        model = CameraModel(p.intrinsics, p.distortion);
        const RigCamera c = PresetRig(name, p).cameras[0];
        pair = SensorPair{c.colour, c.depth, c.colour_from_depth};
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
      if (!pair) pair = SensorPair{model, model, Pose::Identity()};
      if (poses_path.empty()) {
        rig = RegisteredRig(name, pair->colour);
        rig.cameras[0].depth = pair->depth;
        rig.cameras[0].colour_from_depth = pair->colour_from_depth;
        rig.Validate(import_paths.empty() ? "--fx" : import_paths.front());
      } else {
        const std::vector<LabelledPose> poses = ReadPoseListFile(poses_path, pose_format);
        const Pose ref_from_world = poses.front().world_from_camera.Inverse();
        for (size_t i = 0; i < poses.size(); ++i) {
          RigCamera c;
          c.name = IndexedName(name, i);
          c.colour = pair->colour;
          c.depth = pair->depth;
          c.colour_from_depth = pair->colour_from_depth;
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
    if (export_format == "tum" || export_format == "redwood" || export_format == "colmap-images") {
      const bool colmap = export_format == "colmap-images";
      std::vector<LabelledPose> poses;
      for (size_t i = 0; i < rig.cameras.size(); ++i) {
        poses.push_back(
            {colmap ? rig.cameras[i].name : std::to_string(i), rig.cameras[i].ref_from_depth});
      }
      WriteFileAtomically(
          out, FormatPoseList(poses, colmap ? PoseListFormat::kColmap
                                            : ParsePoseListFormat(export_format, "--export")));
      return;
    }
    if (camera.empty()) camera = rig.cameras.front().name;
    const int index = rig.Find(camera);
    if (index < 0) throw InputError("--camera", "the rig has no camera '" + camera + "'");
    const RigCamera& c = rig.cameras[index];
    if (pair_export) {
      WriteFileAtomically(
          out, FormatSensorPair({c.colour, c.depth, c.colour_from_depth},
                                ParsePairFormat(export_format, "--export"), depth_first, camera));
      return;
    }
    const CameraModel& model = sensor_name == "depth" ? c.depth : c.colour;
    WriteFileAtomically(out, FormatCameraModel(model, ParseCameraFormat(export_format, "--export"),
                                               camera + "_" + sensor_name));
  });
}

int main(int argc, char** argv) { return hdr3d::tool::Main(argc, argv, ToolMain); }

// hdr3d-convert-cloud: PLY or PCD point clouds -> one hdr3d PLY (binary or ASCII), optionally
// moved by poses, concatenated, cropped and voxel-downsampled, every hdr3d field kept.

#include <Eigen/Core>
#include <algorithm>
#include <filesystem>
#include <optional>

#include "common/tool.h"
#include "hdr3d/cloud/cloud_ops.h"
#include "hdr3d/core/error.h"
#include "hdr3d/io/atomic_file.h"
#include "hdr3d/io/camera_formats.h"
#include "hdr3d/io/pcd_io.h"
#include "hdr3d/io/ply_io.h"
#include "hdr3d/io/yaml_io.h"

static int ToolMain(int argc, char** argv) {
  using namespace hdr3d;
  tool::Tool t("hdr3d-convert-cloud",
               "Convert a point cloud (hdr3d or foreign PLY, PCL PCD) into a hdr3d PLY: x y z in "
               "metres, light, exposure, certainty, camera id and an 8-bit display colour. "
               "Several inputs are concatenated, each first moved by its --pose or --poses "
               "entry; then --crop-m and --voxel-m apply to the whole.");
  std::vector<std::string> ins;
  std::string out, rig_path, pose_text, poses_path, pose_format = "auto", crop_text;
  double voxel_m = 0;
  bool ascii = false, recolour = false;
  std::string display_colour, depth_model_path, depth_preset;
  int normals = 0, pose_stride = 1;
  double normal_radius_m = 0;
  cli::App& app = t.app();
  app.add_option("inputs", ins, "Input clouds (.ply or .pcd), concatenated in order")->required();
  auto* pose_opt = app.add_option(
      "--pose", pose_text,
      "Move every input by this pose, target from cloud: tx,ty,tz,qx,qy,qz,qw (metres; a unit "
      "quaternion, scalar last, as in a TUM trajectory)");
  auto* poses_opt =
      app.add_option("--poses", poses_path,
                     "Move input i by pose i of this list (TUM trajectory or Redwood/Open3D .log, "
                     "world from camera): one pose per input (see --pose-stride)")
          ->excludes(pose_opt);
  tool::AddPoseListOptions(app, pose_format, poses_opt, &pose_stride);
  app.add_option("--crop-m", crop_text,
                 "Keep the points inside this box, metres, after the poses: "
                 "xmin,ymin,zmin,xmax,ymax,zmax");
  app.add_option("--voxel-m", voxel_m,
                 "Voxel downsample, side in metres (0 = none): one point per voxel, the "
                 "certainty-weighted mean of its points (docs/tools.md)")
      ->capture_default_str()
      ->check(cli::NonNegativeNumber);
  app.add_option("-o,--out", out, "Output PLY")->required();
  app.add_flag("--ascii", ascii, "Write ASCII PLY instead of binary little-endian");
  app.add_flag("--recolour", recolour,
               "Recompute the display colour from the light as --display-colour normalised "
               "(99th-percentile luminance -> white, sRGB curve)");
  tool::AddDisplayColourOption(app, display_colour, "Recompute the display colour from the light",
                               "keep the input's");
  app.add_option("--normals", normals,
                 "Also write normals nx ny nz (for shading in MeshLab, CloudCompare, Open3D): the "
                 "plane through each point's N nearest neighbours, turned to face the point's "
                 "camera; 0 = none")
      ->capture_default_str()
      ->check(cli::Range(0, 1000));
  app.add_option("--normal-radius-m", normal_radius_m,
                 "With --normals: leave out neighbours farther than this, metres; 0 = no limit")
      ->capture_default_str()
      ->check(cli::NonNegativeNumber);
  app.add_option("--rig", rig_path,
                 "With --normals: normals face each point's camera (its depth sensor in this rig, "
                 "by the points' camera id); without it they face the origin (camera 0)");
  auto* model_opt = app.add_option(
      "--depth-model", depth_model_path,
      "PCD inputs without a certainty field: each point's certainty is this depth model's at its "
      "z (the cloud in the depth sensor's frame, as a grabber's organised cloud)");
  tool::AddDepthPresetOption(app, depth_preset, model_opt, "certainty 1");
  return t.Run(argc, argv, [&] {
    std::vector<std::string> inputs = ins;
    if (!rig_path.empty()) inputs.push_back(rig_path);
    if (!depth_model_path.empty()) inputs.push_back(depth_model_path);
    if (!poses_path.empty()) inputs.push_back(poses_path);
    t.DeclareIO(inputs, {out});
    if (normals == 1 || normals == 2) throw InputError("--normals", "need 0 or at least 3");
    if (normals == 0 && (normal_radius_m > 0 || !rig_path.empty())) {
      throw InputError("--normal-radius-m/--rig", "need --normals");
    }
    std::vector<Pose> poses;
    if (!pose_text.empty()) {
      // One TUM trajectory line without its timestamp: ParsePoseList's checks and conversion.
      if (std::count(pose_text.begin(), pose_text.end(), ',') != 6) {
        throw InputError("--pose", "expected tx,ty,tz,qx,qy,qz,qw");
      }
      std::string line = "0 " + pose_text;
      std::replace(line.begin(), line.end(), ',', ' ');
      poses.assign(ins.size(),
                   ParsePoseList(line, "--pose", PoseListFormat::kTum).front().world_from_camera);
    }
    if (!poses_path.empty()) {
      poses = tool::PosesOfInputs(poses_path, pose_format, ins.size(), pose_stride);
    }
    if (normals > 0 && (!pose_text.empty() || !poses_path.empty())) {
      throw InputError("--normals",
                       "faces the points' cameras in the input frame: write the "
                       "moved cloud first, then add normals to it");
    }
    Eigen::Vector3d crop_min, crop_max;
    if (!crop_text.empty()) {
      double v[6];
      char tail = 0;
      if (std::sscanf(crop_text.c_str(), "%lf,%lf,%lf,%lf,%lf,%lf%c", &v[0], &v[1], &v[2], &v[3],
                      &v[4], &v[5], &tail) != 6 ||
          !(v[0] <= v[3] && v[1] <= v[4] && v[2] <= v[5])) {
        throw InputError("--crop-m", "expected xmin,ymin,zmin,xmax,ymax,zmax with min <= max");
      }
      crop_min = {v[0], v[1], v[2]};
      crop_max = {v[3], v[4], v[5]};
    }
    std::optional<DepthModel> depth_model;
    if (!depth_model_path.empty()) depth_model = ReadDepthModelYaml(depth_model_path);
    if (!depth_preset.empty()) depth_model = DepthModel::Preset(depth_preset, "--preset");
    PointCloud7 cloud;
    std::vector<size_t> sizes;
    // A PCD's normals and other fields, kept when every input has the same ones and no
    // --crop-m, --voxel-m or --normals changes the points.
    std::vector<Normal> kept_normals;
    std::vector<PlyExtraProperty> kept_extras;
    bool keep_fields = crop_text.empty() && voxel_m == 0 && normals == 0;
    std::vector<std::string> dropped;
    for (size_t i = 0; i < ins.size(); ++i) {
      const std::string& in = ins[i];
      const std::string ext = tool::Extension(in);
      PcdCloud c;
      if (ext == ".pcd") {
        c = ReadPcdFields(in, depth_model ? &*depth_model : nullptr);
      } else if (ext == ".ply") {
        if (depth_model) {
          throw InputError(in,
                           "--depth-model and --preset give PCD inputs their certainty; a "
                           "PLY has its own");
        }
        c.cloud = ReadPly(in);
      } else {
        throw InputError(in, "unknown point cloud type (expected .ply or .pcd)");
      }
      if (!poses.empty()) {
        TransformCloud(poses[i], &c.cloud);
        const Eigen::Matrix3f r = poses[i].rotation.cast<float>();
        for (Normal& n : c.normals) {
          const Eigen::Vector3f v = r * Eigen::Vector3f(n.x, n.y, n.z);
          n = {v.x(), v.y(), v.z()};
        }
      }
      sizes.push_back(c.cloud.size());
      // The same fields as the inputs before (names, and normals or none)?
      bool same = i == 0 || (c.normals.empty() == kept_normals.empty() &&
                             c.extras.size() == kept_extras.size());
      for (size_t e = 0; i > 0 && same && e < c.extras.size(); ++e) {
        same = c.extras[e].name == kept_extras[e].name;
      }
      if (!same && keep_fields) {
        keep_fields = false;
        dropped.push_back("the inputs' fields differ");
      }
      if (keep_fields) {
        kept_normals.insert(kept_normals.end(), c.normals.begin(), c.normals.end());
        if (i == 0) {
          kept_extras = std::move(c.extras);
        } else {
          for (size_t e = 0; e < kept_extras.size(); ++e) {
            kept_extras[e].values.insert(kept_extras[e].values.end(), c.extras[e].values.begin(),
                                         c.extras[e].values.end());
          }
        }
      } else if (!c.normals.empty() || !c.extras.empty()) {
        dropped.push_back(in);
      }
      if (ins.size() == 1) {
        cloud = std::move(c.cloud);
      } else {
        cloud.points.insert(cloud.points.end(), c.cloud.points.begin(), c.cloud.points.end());
      }
    }
    if (!keep_fields && (!kept_normals.empty() || !kept_extras.empty() || !dropped.empty())) {
      kept_normals.clear();
      kept_extras.clear();
      t.Warn(
          "the PCD normals and extra fields are not written: they are kept only when every "
          "input has the same ones and no --crop-m, --voxel-m or --normals is given");
    }
    if (!crop_text.empty()) CropCloud(crop_min, crop_max, &cloud);
    const size_t before_voxels = cloud.size();
    if (voxel_m > 0) cloud = VoxelDownsample(cloud, voxel_m);
    t.report()["results"]["input_points"] = sizes;
    t.report()["results"]["after_crop"] = before_voxels;
    if (recolour && display_colour == "camera") {
      throw InputError("--recolour", "means --display-colour normalised; give one of them");
    }
    if (recolour) display_colour = "normalised";
    if (!display_colour.empty()) {
      AssignDisplayColours(&cloud, ParseDisplayColours(display_colour, "--display-colour"));
    }
    std::vector<Normal> normal_list;
    if (normals > 0) {
      NormalOptions options;
      options.neighbours = normals;
      options.max_radius_m = normal_radius_m;
      if (!rig_path.empty()) {
        const Rig rig = ReadRigYaml(rig_path);
        for (const RigCamera& c : rig.cameras)
          options.viewpoints.push_back(c.ref_from_depth.translation);
        for (const Point7& p : cloud.points) {
          if (p.camera_id >= rig.cameras.size()) {
            throw InputError(ins.front(), "camera",
                             "a point of camera " + std::to_string(p.camera_id) + ", but the rig " +
                                 rig_path + " has " + std::to_string(rig.cameras.size()) +
                                 " cameras");
          }
        }
      }
      normal_list = EstimateNormals(cloud, options);
      size_t unknown = 0;
      for (const Normal& n : normal_list) unknown += n.x == 0 && n.y == 0 && n.z == 0;
      t.report()["results"]["normals_unknown"] = unknown;
    }
    if (normals == 0 && !kept_normals.empty()) normal_list = std::move(kept_normals);
    WritePly(out, cloud, ascii ? PlyEncoding::kAscii : PlyEncoding::kBinaryLittleEndian,
             normals > 0 || !normal_list.empty() ? &normal_list : nullptr,
             kept_extras.empty() ? nullptr : &kept_extras);
    t.report()["results"]["extra_fields"] = kept_extras.size();
    t.report()["results"]["normals_kept"] = normals == 0 && !normal_list.empty();
    t.report()["results"]["points"] = cloud.size();
  });
}

int main(int argc, char** argv) { return hdr3d::tool::Main(argc, argv, ToolMain); }

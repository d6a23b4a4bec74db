// hdr3d-convert-cloud: PLY or PCD point cloud -> hdr3d PLY (binary or ASCII).

#include <filesystem>

#include "common/tool.h"
#include "hdr3d/core/error.h"
#include "hdr3d/io/pcd_io.h"
#include "hdr3d/io/ply_io.h"
#include "hdr3d/io/yaml_io.h"

static int ToolMain(int argc, char** argv) {
  using namespace hdr3d;
  tool::Tool t("hdr3d-convert-cloud",
               "Convert a point cloud (hdr3d or foreign PLY, PCL PCD) into a hdr3d PLY: x y z in "
               "metres, light, exposure, certainty, camera id and an 8-bit display colour.");
  std::string in, out, rig_path;
  bool ascii = false, recolour = false;
  std::string display_colour;
  int normals = 0;
  double normal_radius_m = 0;
  cli::App& app = t.app();
  app.add_option("input", in, "Input cloud (.ply or .pcd)")->required();
  app.add_option("-o,--out", out, "Output PLY")->required();
  app.add_flag("--ascii", ascii, "Write ASCII PLY instead of binary little-endian");
  app.add_flag("--recolour", recolour,
               "Recompute the display colour from the light as --display-colour normalised "
               "(99th-percentile luminance -> white, sRGB curve)");
  app.add_option("--display-colour", display_colour,
                 "Recompute the display colour from the light: camera (sRGB of the light, "
                 "clipped) or normalised; default: keep the input's")
      ->check(cli::IsMember({"camera", "normalised"}));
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
  return t.Run(argc, argv, [&] {
    std::vector<std::string> inputs = {in};
    if (!rig_path.empty()) inputs.push_back(rig_path);
    t.DeclareIO(inputs, {out});
    if (normals == 1 || normals == 2) throw InputError("--normals", "need 0 or at least 3");
    if (normals == 0 && (normal_radius_m > 0 || !rig_path.empty())) {
      throw InputError("--normal-radius-m/--rig", "need --normals");
    }
    const std::string ext = tool::Extension(in);
    PointCloud7 cloud;
    if (ext == ".pcd") {
      cloud = ReadPcd(in);
    } else if (ext == ".ply") {
      cloud = ReadPly(in);
    } else {
      throw InputError(in, "unknown point cloud type (expected .ply or .pcd)");
    }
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
            throw InputError(in, "camera",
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
    WritePly(out, cloud, ascii ? PlyEncoding::kAscii : PlyEncoding::kBinaryLittleEndian,
             normals > 0 ? &normal_list : nullptr);
    t.report()["results"]["points"] = cloud.size();
  });
}

int main(int argc, char** argv) { return hdr3d::tool::Main(argc, argv, ToolMain); }

// hdr3d-render: a 7-D point cloud seen from a virtual camera (paper §IV-D) -> a tonemapped PNG,
// a radiance EXR, a depth EXR and a coverage map, all from one deterministic CPU render.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <opencv2/core.hpp>

#include "common/tool.h"
#include "hdr3d/core/error.h"
#include "hdr3d/io/camera_formats.h"
#include "hdr3d/io/exr_io.h"
#include "hdr3d/io/image_io.h"
#include "hdr3d/io/ply_io.h"
#include "hdr3d/io/yaml_io.h"
#include "hdr3d/photometric/clipping.h"
#include "hdr3d/photometric/tonemap.h"
#include "hdr3d/render/orbit.h"
#include "hdr3d/render/render.h"

namespace {

double Seconds(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

Eigen::Vector3d Triple(const std::vector<double>& values, const std::string& option) {
  if (values.size() != 3) {
    throw hdr3d::InputError(option, "give three comma-separated numbers, e.g. 0.1,0,-0.05");
  }
  for (double v : values) {
    if (!std::isfinite(v)) throw hdr3d::InputError(option, "values must be finite");
  }
  return {values[0], values[1], values[2]};
}

bool EndsWith(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() &&
         s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

}  // namespace

static int ToolMain(int argc, char** argv) {
  using namespace hdr3d;
  tool::Tool t(
      "hdr3d-render",
      "Render a 7-D point cloud (PLY, positions in the rig frame, or the world frame of --poses) "
      "from a virtual camera: "
      "a deterministic CPU soft z-buffer of square splats sized from each point's "
      "sampling footprint (its source depth sensor's pixel at its depth, with --rig) and "
      "the virtual pixel, so near surfaces have no cracks and far ones do not bloat. "
      "Writes a tonemapped 8-bit PNG, an HDR radiance EXR, a depth EXR (Z along the "
      "virtual optical axis) and a coverage map, all from the same render. No GPU, no "
      "display.");
  std::string cloud_path, camera_path, rig_path, from_camera, sensor_name = "colour";
  std::string png_path, radiance_path, depth_path, coverage_path;
  std::vector<double> offset_m, rotate_deg;
  RenderOptions options;
  double key = 0.18;
  int orbit = 0, pose_index = -1;
  std::string poses_path, pose_format = "auto";
  std::string exr_compression;  // its default: tool::AddExrCompressionOption
  cli::App& app = t.app();
  app.add_option("--cloud", cloud_path, "7-D point cloud PLY (hdr3d-merge-cloud, hdr3d-synth)")
      ->required();
  app.add_option("--view", camera_path,
                 "Virtual camera YAML (format hdr3d-virtual-camera: intrinsics with distortion, "
                 "image size, ref_from_camera)");
  app.add_option("--rig", rig_path,
                 "Rig YAML: gives each point's footprint through its camera id (else "
                 "--spacing-rad), and the cameras --camera names");
  app.add_option("--camera", from_camera,
                 "Instead of --view: the view of this rig camera's sensor (needs --rig), moved "
                 "by --offset-m and --rotate-deg");
  app.alias("--from-camera", "--camera");
  app.add_option("--sensor", sensor_name, "With --camera: colour or depth")
      ->check(cli::IsMember({"colour", "depth"}, {{"color", "colour"}}))
      ->capture_default_str();
  app.add_option("--offset-m", offset_m,
                 "With --camera: x,y,z translation of the virtual camera in the sensor's "
                 "frame, metres (x right, y down, z forward)")
      ->delimiter(',');
  app.add_option("--rotate-deg", rotate_deg,
                 "With --camera: rx,ry,rz rotation of the virtual camera relative to the "
                 "sensor, degrees, R = Rz Ry Rx")
      ->delimiter(',');
  app.add_option("--png", png_path, "Tonemapped 8-bit sRGB PNG (Reinhard global, --key)");
  app.add_option("--out-radiance", radiance_path,
                 "Radiance EXR: R G B light q (certainty-weighted mean of the points), certainty "
                 "= sum of their weighted light certainties");
  app.alias("--radiance", "--out-radiance");
  app.add_option("--out-depth", depth_path,
                 "Depth EXR: Z in metres along the virtual camera's optical axis, certainty = sum "
                 "of the weighted point certainties, count = points per pixel (max 255)");
  app.alias("--depth", "--out-depth");
  app.add_option("--coverage", coverage_path,
                 "Coverage map: 16-bit PNG (or TIFF) of the number of points that joined each "
                 "pixel, 0 = hole");
  app.add_option("--key", key, "Tonemap: the log-average luminance maps to this")
      ->capture_default_str()
      ->check(cli::Range(0.001, 1.0));
  app.add_option("--splat-scale", options.splat_scale,
                 "Splat side in units of the point's projected footprint")
      ->capture_default_str();
  app.add_option("--min-splat-px", options.min_splat_radius_px,
                 "Smallest splat half-width, pixels (>= 0.5: a far point covers the pixel it "
                 "falls in)")
      ->capture_default_str();
  app.add_option("--max-splat-px", options.max_splat_radius_px,
                 "Largest splat half-width, pixels (<= 64)")
      ->capture_default_str();
  app.add_option("--depth-tolerance", options.depth_tolerance,
                 "Soft z-buffer: points within this fraction of the front depth join a pixel")
      ->capture_default_str();
  app.add_option("--spacing-rad", options.default_spacing_rad,
                 "Without --rig: a point's footprint is its distance from the rig origin times "
                 "this angle, radians (Kinect v1 depth: 1/580)")
      ->capture_default_str();
  auto* orbit_opt =
      app.add_option("--orbit", orbit,
                     "A turntable: N views, the first the one given, each next turned by 360/N "
                     "degrees round the vertical axis (the view's y) through the middle of what it "
                     "sees (its optical axis at the median depth of the points); every output is "
                     "written per view, numbered: view.png -> view-000.png, view-001.png, ... "
                     "(0 = one view)")
          ->capture_default_str()
          ->check(cli::Range(0, 3600));
  auto* poses_opt = app.add_option(
      "--poses", poses_path,
      "Views along a trajectory (the wearer's point of eye, frame by frame): the view given "
      "(--camera or --view, in the rig frame) carried by each pose of this list (world from rig: "
      "TUM, e.g. hdr3d-odometry's, or Redwood/Open3D .log), for a cloud in the list's world frame "
      "(hdr3d-merge-cloud --poses); with --rig every point's footprint is taken at the view's "
      "pose. One view per pose, every output numbered as with --orbit, or only --pose-index's");
  poses_opt->excludes(orbit_opt);
  tool::AddPoseListOptions(app, pose_format, poses_opt);
  app.add_option("--pose-index", pose_index,
                 "With --poses: only the view at this pose (0 = the list's first line), its "
                 "outputs named as given (default: every pose)")
      ->needs(poses_opt)
      ->check(cli::NonNegativeNumber);
  app.add_option("--fill-holes", options.fill_holes_px,
                 "Fill empty pixels from rendered ones within N pixels (certainty-weighted "
                 "normalised convolution that neither crosses depth edges nor grows "
                 "silhouettes); 0 = leave holes empty")
      ->capture_default_str();
  tool::AddExrCompressionOption(app, exr_compression);
  return t.Run(argc, argv, [&] {
    const ExrCompression compression = ParseExrCompression(exr_compression, "--exr-compression");
    // Before 0.2, --camera named the virtual camera YAML that --view names now: such a value
    // (a .yaml file; a rig camera's name holds no '/' and is no file) still works this release.
    if (camera_path.empty() && (EndsWith(from_camera, ".yaml") || EndsWith(from_camera, ".yml")) &&
        std::filesystem::is_regular_file(from_camera)) {
      t.Warn("--camera FILE is now --view FILE (the old meaning goes in the next release)");
      camera_path = from_camera;
      from_camera.clear();
    }
    if (camera_path.empty() == from_camera.empty()) {
      throw InputError("--view", "give either --view or --camera (with --rig)");
    }
    if (!from_camera.empty() && rig_path.empty()) {
      throw InputError("--camera", "needs --rig");
    }
    if (from_camera.empty() &&
        (!offset_m.empty() || !rotate_deg.empty() || app.count("--sensor") > 0)) {
      throw InputError("--offset-m", "--sensor, --offset-m and --rotate-deg go with --camera");
    }
    if (png_path.empty() && radiance_path.empty() && depth_path.empty() && coverage_path.empty()) {
      throw InputError("--png",
                       "give at least one output: --png, --out-radiance, --out-depth, --coverage");
    }
    if (!coverage_path.empty() && EndsWith(coverage_path, ".exr")) {
      throw InputError("--coverage",
                       "write the coverage as a 16-bit PNG or TIFF (the depth EXR already holds "
                       "certainty and count)");
    }
    options.Validate();
    std::vector<std::string> inputs = {cloud_path};
    if (!camera_path.empty()) inputs.push_back(camera_path);
    if (!rig_path.empty()) inputs.push_back(rig_path);
    // With --poses, the rig's poses in the world, one view each (or --pose-index's alone).
    std::vector<Pose> world_from_rig;
    if (!poses_path.empty()) {
      inputs.push_back(poses_path);
      for (const LabelledPose& p : ReadPoseListFile(poses_path, pose_format)) {
        world_from_rig.push_back(p.world_from_camera);
      }
      if (pose_index >= 0) {
        if (static_cast<size_t>(pose_index) >= world_from_rig.size()) {
          throw InputError(poses_path, "has " + std::to_string(world_from_rig.size()) +
                                           " poses: no --pose-index " + std::to_string(pose_index));
        }
        world_from_rig = {world_from_rig[pose_index]};
      }
    }
    // With --orbit or every pose of --poses, each output once per view: NAME-000.EXT, ...
    const bool per_view_files = orbit > 0 || (!poses_path.empty() && pose_index < 0);
    const int views =
        std::max<int>(1, poses_path.empty() ? orbit : static_cast<int>(world_from_rig.size()));
    const auto numbered = [&](const std::string& path, int view) {
      if (!per_view_files || path.empty()) return path;
      const std::filesystem::path p(path);
      char suffix[16];
      std::snprintf(suffix, sizeof(suffix), "-%03d", view);
      return (p.parent_path() / (p.stem().string() + suffix + p.extension().string())).string();
    };
    std::vector<std::string> outputs;
    for (int v = 0; v < views; ++v) {
      for (const std::string* o : {&png_path, &radiance_path, &depth_path, &coverage_path}) {
        if (!o->empty()) outputs.push_back(numbered(*o, v));
      }
    }
    if (per_view_files && (png_path == "-" || radiance_path == "-" || depth_path == "-")) {
      throw InputError(orbit > 0 ? "--orbit" : "--poses",
                       "writes one file per view: name files, not '-'");
    }
    t.DeclareIO(inputs, outputs);
    if (!png_path.empty()) CheckImageOutputName(png_path);
    if (!coverage_path.empty()) CheckImageOutputName(coverage_path);

    t.Stage("read");
    auto start = std::chrono::steady_clock::now();
    Rig rig;
    if (!rig_path.empty()) rig = ReadRigYaml(rig_path);
    VirtualCamera camera;
    if (!camera_path.empty()) {
      camera = ReadVirtualCameraYaml(camera_path);
    } else {
      const int index = rig.Find(from_camera);
      if (index < 0) throw InputError(rig_path, "cameras", "no camera named '" + from_camera + "'");
      Pose sensor_from_virtual;
      if (!offset_m.empty()) sensor_from_virtual.translation = Triple(offset_m, "--offset-m");
      if (!rotate_deg.empty()) {
        sensor_from_virtual.rotation = RotationFromDegrees(Triple(rotate_deg, "--rotate-deg"));
      }
      camera = VirtualCameraFromRig(rig, index, ParseRigSensor(sensor_name, "--sensor"),
                                    sensor_from_virtual);
    }
    const PointCloud7 cloud = ReadPly(cloud_path);
    t.Time("read", Seconds(start));
    double render_s = 0, tonemap_s = 0, write_s = 0;

    std::vector<VirtualCamera> cameras = {camera};
    std::vector<Rig> rigs;  // per view with --poses and --rig: the rig at the view's pose
    Eigen::Vector3d pivot = Eigen::Vector3d::Zero();
    if (orbit > 0) {
      pivot = OrbitPivot(cloud, camera);
      cameras = OrbitViews(camera, pivot, orbit);
    }
    if (!world_from_rig.empty()) {
      cameras.clear();
      for (const Pose& p : world_from_rig) {
        cameras.push_back(camera);
        cameras.back().ref_from_camera = p * camera.ref_from_camera;
        if (!rig_path.empty()) rigs.push_back(RigAtPose(rig, p));
      }
    }
    t.report()["parameters"] = {{"camera", camera.name},
                                {"width", camera.model.width()},
                                {"height", camera.model.height()},
                                {"footprint", rig_path.empty() ? "spacing-rad" : "rig"},
                                {"splat_scale", options.splat_scale},
                                {"min_splat_px", options.min_splat_radius_px},
                                {"max_splat_px", options.max_splat_radius_px},
                                {"depth_tolerance", options.depth_tolerance},
                                {"spacing_rad", options.default_spacing_rad},
                                {"fill_holes", options.fill_holes_px},
                                {"key", key}};
    nlohmann::json per_view = nlohmann::json::array();
    tool::Progress progress(t, "rendering", cameras.size());
    for (size_t v = 0; v < cameras.size(); ++v) {
      t.Stage("render", cloud_path);
      start = std::chrono::steady_clock::now();
      RenderResult r;
      try {
        r = RenderCloud(cloud, cameras[v],
                        rig_path.empty() ? nullptr : (rigs.empty() ? &rig : &rigs[v]), options);
      } catch (const InputError& e) {
        const std::string source = e.source() == "cloud" ? cloud_path
                                   : e.source() == "virtual camera"
                                       ? (camera_path.empty() ? rig_path : camera_path)
                                       : e.source();
        throw InputError(source, e.field(), e.reason());
      }
      render_s += Seconds(start);

      t.Stage("tonemap");
      start = std::chrono::steady_clock::now();
      const cv::Mat tonemapped = Tonemap(r.radiance, key);
      const cv::Mat has_light = r.radiance.certainty > 0;
      const double clipped = ClippedFraction(tonemapped, has_light);
      const double washed_out = ClippedFraction(tonemapped, has_light, true);
      tonemap_s += Seconds(start);

      t.Stage("write");
      start = std::chrono::steady_clock::now();
      if (!png_path.empty()) WriteImage(numbered(png_path, v), tonemapped);
      if (!radiance_path.empty()) {
        WriteRadianceExr(numbered(radiance_path, v), r.radiance, compression);
      }
      if (!depth_path.empty()) WriteDepthExr(numbered(depth_path, v), r.depth, compression);
      if (!coverage_path.empty()) WriteImage(numbered(coverage_path, v), r.coverage);
      write_s += Seconds(start);
      progress.Step(v + 1);

      const double pixels = static_cast<double>(r.coverage.total());
      const RenderStats& s = r.stats;
      nlohmann::json view_results = {
          {"points", s.input_points},
          {"points_drawn", s.drawn},
          {"points_behind", s.behind},
          {"points_outside", s.outside},
          {"points_without_certainty", s.no_certainty},
          {"contributions", s.contributions},
          {"coverage_fraction", static_cast<double>(s.covered_pixels) / pixels},
          {"filled_fraction", static_cast<double>(s.filled_pixels) / pixels},
          {"light_fraction", static_cast<double>(cv::countNonZero(has_light)) / pixels},
          {"clipped_fraction", clipped},
          {"washed_out_fraction", washed_out}};
      if (v == 0) t.report()["results"] = view_results;
      if (per_view_files) {
        view_results["view"] = v;
        view_results["ref_from_camera_translation_m"] = {
            cameras[v].ref_from_camera.translation.x(), cameras[v].ref_from_camera.translation.y(),
            cameras[v].ref_from_camera.translation.z()};
        per_view.push_back(view_results);
      }
    }
    t.Time("render", render_s);
    t.Time("tonemap", tonemap_s);
    t.Time("write", write_s);
    if (!poses_path.empty()) {
      t.report()["parameters"]["poses"] = poses_path;
      t.report()["parameters"]["pose_index"] = pose_index;
      if (pose_index < 0) t.report()["results"]["views"] = per_view;
    }
    if (orbit > 0) {
      t.report()["parameters"]["orbit"] = orbit;
      t.report()["results"]["orbit"] = {{"pivot_m", {pivot.x(), pivot.y(), pivot.z()}},
                                        {"views", per_view}};
    }
  });
}

int main(int argc, char** argv) { return hdr3d::tool::Main(argc, argv, ToolMain); }

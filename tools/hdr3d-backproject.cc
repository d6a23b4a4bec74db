// hdr3d-backproject: one depth map of a rig camera -> a 7-D point cloud (paper §II-D): eq. 4
// through the full calibrated depth model, then light from one or several colour cameras of the
// rig (eq. 5, 9), z-buffered so that hidden points get no colour.

#include <filesystem>
#include <limits>
#include <opencv2/core.hpp>

#include "common/tool.h"
#include "hdr3d/camera/rgbd_presets.h"
#include "hdr3d/cloud/backproject.h"
#include "hdr3d/core/error.h"
#include "hdr3d/depth/depth_map.h"
#include "hdr3d/io/exr_io.h"
#include "hdr3d/io/frame_io.h"
#include "hdr3d/io/image_io.h"
#include "hdr3d/io/ply_io.h"
#include "hdr3d/io/yaml_io.h"
#include "hdr3d/photometric/merge_radiance.h"

namespace fs = std::filesystem;

namespace {

using hdr3d::InputError;

// "[CAMERA=]FILE": the camera part when it names a rig camera. '=' in the name of a file that
// exists still works without a camera; otherwise a part before '=' that names no rig camera is
// refused as such (naming the rig), not reported as a missing file "NAME=FILE".
std::pair<std::string, std::string> SplitCamera(const std::string& arg, const hdr3d::Rig& rig,
                                                const std::string& rig_path,
                                                const std::string& default_camera,
                                                const std::string& option) {
  const size_t eq = arg.find('=');
  if (eq == std::string::npos) return {default_camera, arg};
  const std::string name = arg.substr(0, eq);
  if (rig.Find(name) >= 0) return {name, arg.substr(eq + 1)};
  std::error_code ec;
  if (fs::exists(arg, ec) || name.find('/') != std::string::npos) return {default_camera, arg};
  throw InputError(
      rig_path, "rig has no camera '" + name + "' (" + option + " " + hdr3d::QuoteName(arg) + ")");
}

bool EndsWith(const std::string& s, const std::string& tail) {
  return s.size() >= tail.size() && s.compare(s.size() - tail.size(), tail.size(), tail) == 0;
}

}  // namespace

static int ToolMain(int argc, char** argv) {
  using namespace hdr3d;
  tool::Tool t("hdr3d-backproject",
               "Back-project one depth map of a rig camera into a 7-D point cloud PLY in the rig's "
               "reference frame (paper eq. 4, full model: fx, fy, skew, distortion) and give each "
               "point the light q = f^-1(p)/k of one or several colour cameras (eq. 5 and 9): "
               "bilinear, certainty-weighted, fused across cameras by certainty; a point hidden "
               "from a colour camera (depth buffer) or outside its image gets no light from it.");
  std::string rig_path, camera, depth_path, model_path, response_path, format_name = "png16", out;
  std::vector<std::string> frames, radiances, occluder_paths, colour_images;
  std::string camera_preset, depth_preset, distortion_text, display_colour = "camera";
  double fx = 0, fy = 0, cx = -1, cy = -1, exposure_k = 1;
  bool registered = false;
  double z_min = 0, z_max = 1e30;
  ColourOptions colour_options;
  bool ascii = false;
  cli::App& app = t.app();
  auto* rig_opt =
      app.add_option("--rig", rig_path,
                     "Rig YAML (hdr3d-rig): sensor models and poses. Without it: one camera from "
                     "--camera-preset or --fx --fy --cx --cy (its image size the depth map's)");
  auto* preset_opt = app.add_option("--camera-preset", camera_preset,
                                    "Without --rig: a registered RGB-D camera's published model: " +
                                        RgbdPresetNames() + " (docs/tools.md)")
                         ->excludes(rig_opt);
  auto* fx_opt = app.add_option("--fx", fx, "Without --rig: focal length in x, pixels")
                     ->check(cli::PositiveNumber)
                     ->excludes(rig_opt)
                     ->excludes(preset_opt);
  auto* fy_opt =
      app.add_option("--fy", fy, "Without --rig: focal length in y, pixels (default --fx)")
          ->check(cli::PositiveNumber)
          ->excludes(rig_opt)
          ->excludes(preset_opt);
  auto* cx_opt = app.add_option("--cx", cx,
                                "Without --rig: principal point x, pixels, (0, 0) the centre of "
                                "the top-left pixel (default (width - 1) / 2)")
                     ->excludes(rig_opt)
                     ->excludes(preset_opt);
  auto* cy_opt =
      app.add_option("--cy", cy,
                     "Without --rig: principal point y, pixels (default (height - 1) / 2)")
          ->excludes(rig_opt)
          ->excludes(preset_opt);
  app.add_option("--distortion", distortion_text,
                 "Without --rig: Brown distortion k1,k2,p1,p2,k3 (OpenCV's order; default none)")
      ->excludes(rig_opt)
      ->excludes(preset_opt);
  app.add_flag("--registered", registered,
               "Without --rig: the colour images are aligned to the depth map pixel for pixel "
               "(OpenNI registration, TUM, Open3D), so one model serves both; needed for colour "
               "without a rig (a --camera-preset is registered)")
      ->excludes(rig_opt);
  (void)fy_opt;
  (void)cx_opt;
  (void)cy_opt;
  (void)fx_opt;
  app.add_option("--camera", camera, "Rig camera whose depth map this is (default: the first)");
  app.add_option("--depth", depth_path,
                 "Depth map: depth EXR (hdr3d-convert-depth, hdr3d-merge-depth) or a raw depth "
                 "image decoded with --depth-model. Default: the depth file of the first --frame "
                 "of --camera");
  auto* model_opt = app.add_option("--depth-model", model_path,
                                   "Depth model YAML (hdr3d-depth-model) for raw depth images");
  tool::AddDepthPresetOption(app, depth_preset, model_opt, "the --camera-preset's (mm or tum)");
  app.add_option("--format", format_name, "Raw depth: png16, kinect-pgm-le, kinect-pgm, sun-rgbd")
      ->capture_default_str();
  app.add_option(
      "--frame", frames,
      "[CAMERA=]FRAME.yaml (repeatable): an hdr3d-frame whose colour image, decoded with "
      "--response and divided by its exposure_k, colours the points; CAMERA (default "
      "--camera) is the rig camera that took it");
  app.add_option("--radiance", radiances,
                 "[CAMERA=]RADIANCE.exr (repeatable): an HDR radiance EXR (hdr3d-merge-image) of "
                 "CAMERA's colour sensor (default --camera); recorded with exposure_k 1");
  app.add_option("--colour", colour_images,
                 "[CAMERA=]IMAGE (repeatable): a plain colour image (8- or 16-bit PNG, JPEG, "
                 "TIFF) of CAMERA's colour sensor (default --camera) taken at --exposure-k, "
                 "decoded with --response (default srgb)");
  app.add_option("--exposure-k", exposure_k,
                 "The exposure k of every --colour image (relative: time x gain x ND)")
      ->capture_default_str()
      ->check(cli::PositiveNumber);
  app.add_option("--response", response_path,
                 "Colour response for --frame and --colour: a response YAML "
                 "(hdr3d-estimate-response) or a built-in 8-bit RGB curve: srgb, rec709, linear");
  app.add_option("--occluders", occluder_paths,
                 "PLY clouds (rig frame) of surfaces this depth map may lack, added to the colour "
                 "cameras' depth buffers (e.g. the other camera's cloud)");
  app.add_option("--z-min-m", z_min, "Keep points with Z above this, metres (eq. 4)")
      ->capture_default_str()
      ->check(cli::NonNegativeNumber);
  app.add_option("--z-max-m", z_max, "Keep points with Z below this, metres (eq. 4)")
      ->check(cli::PositiveNumber);
  app.add_option("--occlusion-rel", colour_options.occlusion_rel,
                 "Occluded when the point lies more than occlusion-rel * Z + occlusion-m behind "
                 "the colour camera's depth buffer")
      ->capture_default_str()
      ->check(cli::NonNegativeNumber);
  app.add_option("--occlusion-m", colour_options.occlusion_m, "See --occlusion-rel, metres")
      ->capture_default_str()
      ->check(cli::NonNegativeNumber);
  app.add_option("--splat-px", colour_options.splat_px,
                 "Depth-buffer splat: each point covers (splat+1)^2 colour pixels; raise when the "
                 "colour sensor has more pixels per angle than the depth sensor")
      ->capture_default_str()
      ->check(cli::Range(1, 8));
  tool::AddDisplayColourOption(app, display_colour, "The PLY's red green blue", "camera");
  app.add_flag("--ascii", ascii, "Write ASCII PLY instead of binary little-endian");
  app.add_option("-o,--out", out, "Output PLY (hdr3d 7-D points, docs/formats.md)")->required();

  return t.Run(argc, argv, [&] {
    t.Stage("read");
    const DisplayColours colours = ParseDisplayColours(display_colour, "--display-colour");
    const bool rig_from_flags = rig_path.empty();
    if (rig_from_flags && camera_preset.empty() && fx == 0) {
      throw InputError("--rig", "give --rig, --camera-preset, or --fx (with --fy --cx --cy)");
    }
    if (!camera_preset.empty()) {
      const RgbdPreset& p = FindRgbdPreset(camera_preset, "--camera-preset");
      registered = true;  // colour and depth related by the preset, aligned or not
      if (depth_preset.empty() && model_path.empty()) depth_preset = p.depth_preset;
      if (app.count("--format") == 0) format_name = p.depth_format;
    }
    // The rig of the flags needs the image size: the depth map's, read below.
    Rig rig;
    if (!rig_from_flags) rig = ReadRigYaml(rig_path);
    const std::string rig_name = rig_from_flags ? std::string("--fx/--camera-preset") : rig_path;
    if (rig_from_flags) {
      if (camera.empty()) camera = "camera";
      // A placeholder with the camera's name, so that CAMERA= prefixes resolve; its model is
      // made once the depth map's size is known.
      rig = RegisteredRig(camera, CameraModel(Intrinsics{1, 1, 0, 0, 0, 1, 1}, {}));
    }
    if (camera.empty()) camera = rig.cameras.front().name;
    const int cam_index = rig.Find(camera);
    if (cam_index < 0) throw InputError(rig_path, "has no camera '" + camera + "' (--camera)");

    struct Source {
      std::string camera, file, kind;  // kind: "frame" or "radiance"
      double k = 1;
      std::string image;  // frame: the colour image
    };
    std::vector<Source> sources;
    std::vector<std::string> inputs;
    if (!rig_from_flags) inputs.push_back(rig_path);
    for (const std::string& arg : frames) {
      auto [c, f] = SplitCamera(arg, rig, rig_name, camera, "--frame");
      const FrameInfo info = ReadFrameYaml(f);
      if (rig.Find(info.camera) < 0) {
        throw InputError(f, "camera",
                         "the frame is of camera '" + info.camera + "', which " +
                             QuoteName(rig_path) + " does not have");
      }
      CheckFrameCamera(info, f, c, "camera '" + c + "' it is given for");
      const bool gives_depth = depth_path.empty() && c == camera && !info.depth_file.empty();
      if (info.colour_file.empty() && !gives_depth)
        throw InputError(f, "frame has no colour image");
      if (gives_depth) {
        depth_path = (fs::path(f).parent_path() / info.depth_file).string();
        if (format_name == "png16") format_name = info.depth_format;
      }
      inputs.push_back(f);
      if (!info.colour_file.empty()) {
        Source s{c, f, "frame", info.colour_exposure_k,
                 (fs::path(f).parent_path() / info.colour_file).string()};
        inputs.push_back(s.image);
        sources.push_back(s);
      }
    }
    for (const std::string& arg : radiances) {
      auto [c, f] = SplitCamera(arg, rig, rig_name, camera, "--radiance");
      sources.push_back({c, f, "radiance", 1, ""});
      inputs.push_back(f);
    }
    for (const std::string& arg : colour_images) {
      auto [c, f] = SplitCamera(arg, rig, rig_name, camera, "--colour");
      sources.push_back({c, f, "image", exposure_k, f});
      inputs.push_back(f);
    }
    if (rig_from_flags && !sources.empty() && !registered) {
      throw InputError("--registered",
                       "colour without --rig needs --registered (colour aligned to depth), or a "
                       "rig with the colour sensor's model");
    }
    if (depth_path.empty()) {
      throw InputError("--depth", "no depth map: give --depth or a --frame of " + camera +
                                      " that names a depth image");
    }
    inputs.push_back(depth_path);
    const bool depth_is_exr = EndsWith(depth_path, ".exr");
    if (!depth_is_exr) {
      if (model_path.empty() && depth_preset.empty()) {
        throw InputError(depth_path,
                         "is a raw depth image: give --depth-model or --preset to decode it");
      }
      if (!model_path.empty()) inputs.push_back(model_path);
    }
    bool need_response = false;
    for (const Source& s : sources) need_response |= s.kind == "frame";
    bool plain_images = false;
    for (const Source& s : sources) plain_images |= s.kind == "image";
    if (plain_images && response_path.empty()) response_path = "srgb";
    need_response |= plain_images;
    if (need_response && response_path.empty()) {
      throw InputError("--response", "is needed to decode the colour of --frame");
    }
    if (need_response && !IsResponsePreset(response_path)) inputs.push_back(response_path);
    for (const std::string& o : occluder_paths) inputs.push_back(o);
    t.DeclareIO(inputs, {out});

    const DepthMap depth =
        depth_is_exr ? ReadDepthExr(depth_path)
                     : DecodeDepth(ReadRawDepthImage(
                                       depth_path, ParseDepthImageFormat(format_name, "--format")),
                                   model_path.empty() ? DepthModel::Preset(depth_preset, "--preset")
                                                      : ReadDepthModelYaml(model_path));
    if (rig_from_flags) {
      // One registered camera of the depth map's size, or the preset's camera.
      Intrinsics in;
      Distortion d;
      if (!camera_preset.empty()) {
        const RgbdPreset& p = FindRgbdPreset(camera_preset, "--camera-preset");
        const Intrinsics& di = p.registered ? p.intrinsics : p.depth_intrinsics;
        tool::CheckSensorSize(depth_path, depth.width(), depth.height(), di.width, di.height,
                              "the preset " + camera_preset);
        in = p.intrinsics;
        d = p.distortion;
      } else {
        in.width = depth.width();
        in.height = depth.height();
        in.fx = fx;
        in.fy = fy > 0 ? fy : fx;
        in.cx = cx >= 0 ? cx : (in.width - 1) / 2.0;
        in.cy = cy >= 0 ? cy : (in.height - 1) / 2.0;
        if (!distortion_text.empty()) d = ParseDistortion(distortion_text, "--distortion");
      }
      CameraModel model(in, d);
      model.Validate("--fx/--fy/--cx/--cy");
      rig = camera_preset.empty()
                ? RegisteredRig(camera, model)
                : PresetRig(camera, FindRgbdPreset(camera_preset, "--camera-preset"));
    }
    const RigCamera& cam = rig.cameras[cam_index];
    tool::CheckSensorSize(depth_path, depth.width(), depth.height(), cam.depth.width(),
                          cam.depth.height(), camera + "'s depth sensor in " + rig_name);
    Response response;
    if (need_response && !IsResponsePreset(response_path)) response = ReadResponse(response_path);
    PointCloud7 occluders;
    for (const std::string& o : occluder_paths) {
      const PointCloud7 c = ReadPly(o);
      occluders.points.insert(occluders.points.end(), c.points.begin(), c.points.end());
    }
    if (!occluder_paths.empty()) colour_options.extra_occluders = &occluders;

    auto start = std::chrono::steady_clock::now();
    auto lap = [&](const char* stage) {
      const auto now = std::chrono::steady_clock::now();
      t.Time(stage, std::chrono::duration<double>(now - start).count());
      start = now;
    };
    const PixelRays rays(cam.depth);
    lap("rays");
    BackProjectOptions bp;
    bp.z_min_m = z_min;
    bp.z_max_m = z_max;
    // All sources first, then one call that back-projects and colours from all of them.
    std::vector<RadianceImage> radiance(sources.size());
    std::vector<ColourSource> colour_sources;
    for (size_t i = 0; i < sources.size(); ++i) {
      const Source& s = sources[i];
      const RigCamera& c = rig.cameras[rig.Find(s.camera)];
      if (s.kind == "frame" || s.kind == "image") {
        const cv::Mat image = ReadColourImage(s.image);
        // A built-in response takes each image's bit depth and channels.
        const Response preset =
            IsResponsePreset(response_path)
                ? ReadResponse(response_path, image.depth() == CV_16U ? 16 : 8, image.channels())
                : Response{};
        try {
          radiance[i] =
              MergeRadiance({image}, {s.k}, IsResponsePreset(response_path) ? preset : response);
        } catch (const InputError& e) {
          // An exposure out of the merge's range: the frame's.
          if (e.source() != "exposures") throw;
          throw InputError(s.file, "colour.exposure_k", e.reason());
        }
      } else {
        radiance[i] = ReadRadianceExr(s.file);
      }
      tool::CheckSensorSize(s.kind == "radiance" ? s.file : s.image, radiance[i].light.cols,
                            radiance[i].light.rows, c.colour.width(), c.colour.height(),
                            s.camera + "'s colour sensor in " + rig_name);
      colour_sources.push_back({&radiance[i], s.k, &c.colour, c.ref_from_colour().Inverse()});
    }
    lap("read_colour");
    // A registered camera colouring its own depth map sees through the depth pixel's own ray:
    // nothing can hide a point from it (a depth buffer would only hide points at depth edges
    // behind their neighbours' splats).
    bool all_registered = !sources.empty() && occluder_paths.empty();
    for (const Source& s : sources) {
      const RigCamera& c = rig.cameras[rig.Find(s.camera)];
      const Intrinsics &a = c.colour.intrinsics(), &b = c.depth.intrinsics();
      const Distortion &da = c.colour.distortion(), &db = c.depth.distortion();
      all_registered &= s.camera == camera && a.fx == b.fx && a.fy == b.fy && a.cx == b.cx &&
                        a.cy == b.cy && a.skew == b.skew && a.width == b.width &&
                        a.height == b.height && da.AsArray() == db.AsArray() &&
                        c.colour_from_depth.Matrix() == Eigen::Matrix4d::Identity();
    }
    const double occlusion_rel_given = colour_options.occlusion_rel;
    if (all_registered) colour_options.occlusion_rel = std::numeric_limits<double>::infinity();
    t.Stage("backproject_colour", depth_path);
    PointCloud7 cloud;
    const std::vector<ColourStats> colour_stats =
        BackProjectColoured(depth, rays, cam.ref_from_depth, static_cast<uint16_t>(cam_index), bp,
                            colour_sources, colour_options, &cloud);
    lap("backproject_colour");
    nlohmann::json per_source = nlohmann::json::array();
    for (size_t i = 0; i < sources.size(); ++i) {
      const ColourStats& st = colour_stats[i];
      per_source.push_back({{"camera", sources[i].camera},
                            {"input", sources[i].file},
                            {"exposure_k", sources[i].k},
                            {"coloured", st.coloured},
                            {"off_image", st.off_image},
                            {"occluded", st.occluded}});
    }
    size_t certain = 0;
    for (const Point7& p : cloud.points) certain += p.light_certainty > 0;
    t.Stage("write", out);
    AssignDisplayColours(&cloud, colours);
    WritePly(out, cloud, ascii ? PlyEncoding::kAscii : PlyEncoding::kBinaryLittleEndian);
    lap("write");
    t.report()["parameters"] = {{"camera", camera},
                                {"display_colour", display_colour},
                                {"z_min_m", z_min},
                                {"z_max_m", z_max},
                                {"occlusion_rel", occlusion_rel_given},
                                {"registered_own_colour", all_registered},
                                {"occlusion_m", colour_options.occlusion_m},
                                {"splat_px", colour_options.splat_px}};
    t.report()["results"] = {{"points", cloud.size()},
                             {"depth_pixels", depth.depth_m.total()},
                             {"points_with_certain_light", certain},
                             {"colour_sources", per_source}};
  });
}

int main(int argc, char** argv) { return hdr3d::tool::Main(argc, argv, ToolMain); }

// hdr3d-merge-depth: differently exposed depth maps of one camera -> one HDR depth map with
// fewer holes (paper §III-B, eq. 8), guarded against averaging across two surfaces; optionally
// a sequence of such merges, a temporal filter over it and edge-preserving hole filling (the
// paper's future work, §VI), all off by default.

#include <filesystem>
#include <opencv2/core.hpp>

#include "common/tool.h"
#include "hdr3d/core/error.h"
#include "hdr3d/depth/depth_filter.h"
#include "hdr3d/depth/depth_map.h"
#include "hdr3d/depth/merge_depth.h"
#include "hdr3d/io/atomic_file.h"
#include "hdr3d/io/camera_formats.h"
#include "hdr3d/io/exr_io.h"
#include "hdr3d/io/image_io.h"
#include "hdr3d/io/yaml_io.h"
#include "hdr3d/motion/warp.h"

namespace {

double Seconds(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

double Fraction(const cv::Mat& mask) { return double(cv::countNonZero(mask)) / mask.total(); }

}  // namespace

static int ToolMain(int argc, char** argv) {
  using namespace hdr3d;
  tool::Tool t("hdr3d-merge-depth",
               "Merge N >= 2 depth maps of one camera taken at different exposures into one depth "
               "EXR: per pixel the certainty-weighted mean of the valid estimates (paper eq. 8, "
               "certainty from the depth model, eq. 7 or inverse variance), using only estimates "
               "within --consistency-sigmas of the most certain one so that a depth edge or a "
               "reflection never yields a depth between two surfaces. Inputs are depth EXR "
               "(hdr3d-convert-depth) or raw depth images (decoded with --depth-model). With "
               "--group, a sequence: every M consecutive inputs are one time step, merged into "
               "one map each (--out-dir), optionally filtered over time (--temporal). "
               "--fill-holes fills holes inside planar surfaces. Both filters are off by default.");
  std::vector<std::string> args;
  std::string model_path, out, out_dir, rule = "certainty", format_name = "png16";
  double consistency = 3.0, disparity_sigma = 0.5;
  int group = 0, temporal = 0, fill_radius = 0;
  bool temporal_hold = false;
  std::string exr_compression;  // its default: tool::AddExrCompressionOption
  cli::App& app = t.app();
  app.add_option("inputs", args, "Depth maps (EXR or raw PNG/PGM), folders, globs or @list.txt")
      ->required();
  std::string depth_preset;
  auto* model_opt =
      app.add_option("--depth-model", model_path,
                     "Depth model YAML of the sensor (hdr3d-depth-model): decodes raw inputs and "
                     "gives each estimate's noise for the surface guard (or --preset)");
  tool::AddDepthPresetOption(app, depth_preset, model_opt, "none: give one of them");
  app.add_option("--format", format_name, "Raw inputs: png16, kinect-pgm-le, kinect-pgm, sun-rgbd")
      ->capture_default_str();
  app.add_option("--rule", rule,
                 "certainty: eq. 8 with the surface guard; first-valid: the first input with "
                 "depth wins (librealsense's rule, for comparison)")
      ->check(cli::IsMember({"certainty", "first-valid"}))
      ->capture_default_str();
  app.add_option("--consistency-sigmas", consistency,
                 "Surface guard: join estimates within this many combined standard deviations of "
                 "the most certain one (also the agreement test of --temporal and --fill-holes)")
      ->capture_default_str()
      ->check(cli::PositiveNumber);
  app.add_option("--disparity-sigma-codes", disparity_sigma,
                 "Disparity noise per estimate, codes (sigma_r = this * |alpha| * r^2); metric "
                 "models use their sigma_at_1m_m")
      ->capture_default_str()
      ->check(cli::PositiveNumber);
  app.add_option("--group", group,
                 "Sequence mode: every M consecutive inputs (the exposures of one time step, in "
                 "time order) are merged into one map, written to --out-dir; M = 1 takes each "
                 "input alone. 0: all inputs are one merge (-o)")
      ->capture_default_str()
      ->check(cli::Range(0, 255));
  app.add_option("--temporal", temporal,
                 "Temporal filter over the sequence of merged maps (static or slow scenes): per "
                 "pixel the certainty-weighted mean of the last N maps that agree with the newest "
                 "(within --consistency-sigmas), reset where the scene changed; 0 = off")
      ->capture_default_str()
      ->check(cli::Range(0, 255));
  app.add_flag("--temporal-hold", temporal_hold,
               "With --temporal: a pixel without depth in the newest map keeps the most recent "
               "surface seen there within the window (default: it stays a hole)");
  app.add_option("--fill-holes", fill_radius,
                 "Fill holes inside planar surfaces from valid neighbours within this radius, "
                 "pixels: a certainty-weighted plane fit in inverse depth, only when every "
                 "neighbour agrees with it within --consistency-sigmas and they surround the hole "
                 "(never across a depth edge); filled pixels get count 0 and half the smallest "
                 "neighbour certainty; 0 = off")
      ->capture_default_str()
      ->check(cli::Range(0, 32));
  app.add_option("-o,--out", out, "Output depth EXR (Z, certainty, count)");
  app.add_option("--out-dir", out_dir,
                 "With --group: output folder (created if missing), one <stem of the group's first "
                 "input>.exr "
                 "per group");
  std::string poses_path, rig_path, camera;
  app.add_option("--poses", poses_path,
                 "A moving camera: warp each input into its group's first one before merging "
                 "(forward, z-buffered): pose i of this TUM trajectory or Redwood .log (world "
                 "from the depth sensor, metres; e.g. hdr3d-odometry's) is input i's; needs "
                 "--rig");
  app.add_option("--rig", rig_path, "With --poses: rig YAML holding the depth sensor");
  app.add_option("--camera", camera, "With --poses: the rig camera (default: the first)");
  tool::AddExrCompressionOption(app, exr_compression);
  return t.Run(argc, argv, [&] {
    const ExrCompression compression = ParseExrCompression(exr_compression, "--exr-compression");
    const auto start_read = std::chrono::steady_clock::now();
    const std::vector<std::string> inputs =
        tool::ExpandInputs(args, {".exr", ".png", ".pgm", ".tif", ".tiff"});
    // One input (a setup with one exposure per camera, or a group missing its other frames) is
    // passed through: decoded, with its certainty (issue 23).
    const size_t m = group == 0 ? inputs.size() : size_t(group);
    if (inputs.size() % m != 0) {
      throw InputError("--group", std::to_string(inputs.size()) + " inputs are not a multiple of " +
                                      std::to_string(m));
    }
    const size_t groups = inputs.size() / m;
    if (out.empty() == out_dir.empty()) throw InputError("--out", "give either -o or --out-dir");
    if (!out.empty() && groups != 1) {
      throw InputError("--out",
                       "takes one merge; use --out-dir for " + std::to_string(groups) + " groups");
    }
    if (!out_dir.empty() && group == 0) throw InputError("--out-dir", "needs --group");
    if (temporal_hold && temporal == 0) throw InputError("--temporal-hold", "needs --temporal");
    if (temporal == 1) throw InputError("--temporal", "needs a window of at least 2 maps");
    std::vector<std::string> outputs;
    for (size_t g = 0; g < groups; ++g) {
      outputs.push_back(out.empty() ? tool::OutputInDir(out_dir, inputs[g * m], ".exr") : out);
    }
    std::vector<std::string> declared = inputs;
    if (model_path.empty() && depth_preset.empty()) {
      throw InputError("--depth-model", "give --depth-model or --preset");
    }
    if (!model_path.empty()) declared.push_back(model_path);
    if (poses_path.empty() != rig_path.empty()) {
      throw InputError(poses_path.empty() ? "--rig" : "--poses",
                       "--poses and --rig go together (warping needs the depth sensor)");
    }
    if (!camera.empty() && rig_path.empty())
      throw InputError("--camera", "needs --poses and --rig");
    std::vector<Pose> poses;
    CameraModel sensor;
    PixelRays rays;  // the sensor's undistorted rays, made once for every group's warps
    if (!poses_path.empty()) {
      declared.push_back(poses_path);
      declared.push_back(rig_path);
      poses = tool::PosesOfInputs(poses_path, "auto", inputs.size(), 1);
      const Rig rig = ReadRigYaml(rig_path);
      const int c = camera.empty() ? 0 : rig.Find(camera);
      if (c < 0) throw InputError(rig_path, "has no camera '" + camera + "' (--camera)");
      sensor = rig.cameras[c].depth;
      rays = PixelRays(sensor);
    }
    t.DeclareIO(declared, outputs,
                out_dir.empty() ? std::vector<std::string>{} : std::vector<std::string>{out_dir});
    const DepthModel model = model_path.empty() ? DepthModel::Preset(depth_preset, "--preset")
                                                : ReadDepthModelYaml(model_path);
    const DepthImageFormat format = ParseDepthImageFormat(format_name, "--format");

    MergeDepthOptions options;
    options.rule = rule == "certainty" ? MergeDepthOptions::Rule::kCertaintyWeighted
                                       : MergeDepthOptions::Rule::kFirstValid;
    options.consistency_sigmas = consistency;
    options.disparity_sigma_codes = disparity_sigma;
    TemporalFilterOptions temporal_options;
    temporal_options.window_frames = std::max(temporal, 2);
    temporal_options.consistency_sigmas = consistency;
    temporal_options.disparity_sigma_codes = disparity_sigma;
    temporal_options.hold_missing = temporal_hold;
    TemporalDepthFilter filter(model, temporal_options);
    FillHolesOptions fill_options;
    fill_options.radius_px = std::max(fill_radius, 1);
    fill_options.consistency_sigmas = consistency;
    fill_options.disparity_sigma_codes = disparity_sigma;

    double read_s = 0, merge_s = 0, temporal_s = 0, fill_s = 0, write_s = 0;
    nlohmann::json per_input = nlohmann::json::array(), per_output = nlohmann::json::array();
    cv::Size size;
    read_s += Seconds(start_read);
    tool::Progress progress(t, "merging", groups);
    for (size_t g = 0; g < groups; ++g) {
      t.Stage("read");
      auto start = std::chrono::steady_clock::now();
      std::vector<DepthMap> maps;
      for (size_t i = g * m; i < (g + 1) * m; ++i) {
        const std::string& in = inputs[i];
        const bool exr = in.size() > 4 && in.substr(in.size() - 4) == ".exr";
        maps.push_back(exr ? ReadDepthExr(in) : DecodeDepth(ReadRawDepthImage(in, format), model));
        if (size.empty()) size = maps.back().depth_m.size();
        if (maps.back().depth_m.size() != size) {
          throw InputError(in, "size differs from " + inputs.front());
        }
        per_input.push_back({{"input", in}, {"valid_fraction", Fraction(maps.back().depth_m)}});
      }
      WarpStats warp_total;
      if (!poses.empty()) {
        tool::CheckSensorSize(inputs[g * m], size.width, size.height, sensor.width(),
                              sensor.height(), "the depth sensor in " + rig_path);
        // Into the group's first input: first_from_i = world_from_first^-1 * world_from_i.
        const Pose first_from_world = poses[g * m].Inverse();
        for (size_t i = 1; i < m; ++i) {
          WarpStats st;
          maps[i] =
              WarpDepth(maps[i], sensor, rays, first_from_world * poses[g * m + i], model, &st);
          warp_total.hidden += st.hidden;
          warp_total.outside += st.outside;
        }
      }
      read_s += Seconds(start);
      t.Stage("merge", outputs[g]);
      start = std::chrono::steady_clock::now();
      DepthMap merged = MergeDepth(maps, model, options);
      merge_s += Seconds(start);
      // The surface guard's rejections: estimates at a pixel that did not join its mean.
      size_t rejected = 0;
      if (options.rule == MergeDepthOptions::Rule::kCertaintyWeighted && !merged.count.empty()) {
        for (int y = 0; y < size.height; ++y) {
          for (int x = 0; x < size.width; ++x) {
            int valid = 0;
            for (const DepthMap& d : maps) valid += d.depth_m(y, x) > 0;
            if (valid > merged.count(y, x)) rejected += valid - merged.count(y, x);
          }
        }
      }
      const double joined_several = Fraction(merged.count >= 2);
      if (temporal > 0) {
        t.Stage("temporal", outputs[g]);
        start = std::chrono::steady_clock::now();
        merged = filter.Add(merged);
        temporal_s += Seconds(start);
      }
      double filled = 0;
      if (fill_radius > 0) {
        t.Stage("fill_holes", outputs[g]);
        start = std::chrono::steady_clock::now();
        const DepthMap before = merged;
        merged = FillHoles(merged, model, fill_options);
        filled = Fraction((merged.depth_m > 0) & (before.depth_m == 0));
        fill_s += Seconds(start);
      }
      t.Stage("write", outputs[g]);
      start = std::chrono::steady_clock::now();
      WriteDepthExr(outputs[g], merged, compression);
      write_s += Seconds(start);
      nlohmann::json result = {{"output", outputs[g]},
                               {"valid_fraction", Fraction(merged.depth_m)},
                               {"joined_two_or_more_fraction", joined_several}};
      if (fill_radius > 0) result["filled_fraction"] = filled;
      if (options.rule == MergeDepthOptions::Rule::kCertaintyWeighted) {
        result["guard_rejected"] = rejected;
      }
      if (!poses.empty()) {
        result["warp_hidden"] = warp_total.hidden;
        result["warp_outside"] = warp_total.outside;
      }
      per_output.push_back(result);
      progress.Step(g + 1);
    }
    t.Time("read", read_s);
    t.Time("merge", merge_s);
    if (temporal > 0) t.Time("temporal", temporal_s);
    if (fill_radius > 0) t.Time("fill_holes", fill_s);
    t.Time("write", write_s);
    t.report()["parameters"] = {{"rule", rule},
                                {"consistency_sigmas", consistency},
                                {"disparity_sigma_codes", disparity_sigma},
                                {"group", group},
                                {"temporal", temporal},
                                {"temporal_hold", temporal_hold},
                                {"fill_holes", fill_radius},
                                {"motion_compensated", !poses.empty()},
                                {"depth_model", model.Describe()}};
    if (groups == 1) {
      nlohmann::json results = per_output[0];
      results.erase("output");
      results["inputs"] = per_input;
      t.report()["results"] = results;
    } else {
      t.report()["results"] = {{"inputs", per_input}, {"outputs", per_output}};
    }
  });
}

int main(int argc, char** argv) { return hdr3d::tool::Main(argc, argv, ToolMain); }

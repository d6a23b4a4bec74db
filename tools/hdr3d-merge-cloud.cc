// hdr3d-merge-cloud: N 7-D clouds of differently exposed cameras, in the rig's reference frame
// -> one cloud. By default the order-free fusion of fuse_clouds.h (anisotropic uncertainty, each
// point moved along its own ray); --method paper: eq. 10-11 as the paper states them (candidates
// within a gate, the best by the joint spatial and tonal score, fused into the first cloud).

#include <cmath>

#include "common/merge_cloud_report.h"
#include "common/tool.h"
#include "hdr3d/cloud/cloud_ops.h"
#include "hdr3d/cloud/merge_pipeline.h"
#include "hdr3d/core/error.h"
#include "hdr3d/io/ply_io.h"
#include "hdr3d/io/yaml_io.h"

static int ToolMain(int argc, char** argv) {
  using namespace hdr3d;
  tool::Tool t(
      "hdr3d-merge-cloud",
      "Merge N >= 2 7-D point clouds (PLY, rig reference frame; hdr3d-backproject) into one PLY. "
      "--method fuse (default): every point is a measurement along its sensor's ray (origin: its "
      "camera's depth sensor in --rig, else --origin per input), uncertain along the ray by the "
      "depth model (eq. 6-7) and across it by half a pixel footprint; per point and other cloud "
      "the nearest point within the Mahalanobis gate is its partner (symmetric); each point moves "
      "along its own ray only, to the inverse-variance mean of its partners' evidence (at most "
      "--max-move-sigmas of its own sigma), and its light becomes the light-certainty-weighted "
      "mean (differently exposed samples of one point compose as in HDR). The result does not "
      "depend on the order of the inputs. Mixed pixels at depth edges are down-weighted (needs "
      "--rig). Every point is kept unless --dedupe. --method paper: eq. 10-11 as in the paper, "
      "the first cloud the base, later ones fused into it in order by the best score "
      "I = (w d + c l) / (w + c), candidates from a k-d tree or, with --association projective "
      "and --rig, from the base cloud's own depth-sensor pixel grid.");
  std::vector<std::string> args;
  std::string out, rig_path, model_path, association = "kdtree", method = "fuse",
                                         flying = "downweight";
  std::vector<std::string> origin_text;
  MergePipelineOptions options;
  MergeCloudOptions& o = options.merge;
  FuseCloudsOptions& f = options.fuse;
  bool& dedupe = f.drop_redundant;
  bool& certainty_from_model = options.recompute_certainty;
  int max_candidates = -1;
  bool ascii = false;
  std::string depth_preset, display_colour = "camera";
  cli::App& app = t.app();
  app.add_option("inputs", args, "PLY clouds (files, folders, globs or @list.txt), base first")
      ->required();
  app.add_option("-o,--out", out, "Output PLY")->required();
  app.add_option("--method", method,
                 "fuse: the order-free fusion along each point's ray (above); paper: eq. 10-11 "
                 "into the first cloud")
      ->check(cli::IsMember({"fuse", "paper"}))
      ->capture_default_str();
  app.add_option("--origin", origin_text,
                 "fuse without --rig: X,Y,Z of each input's sensor in the common frame, metres, "
                 "once per input in order (default: 0,0,0 for every input); --register moves "
                 "each with its cloud");
  app.add_option("--max-move-sigmas", f.max_move_sigmas,
                 "fuse: a point moves along its ray by at most this many of its own sigma")
      ->capture_default_str()
      ->check(cli::PositiveNumber);
  app.add_flag("--dedupe", dedupe,
               "fuse: drop a point when a kept partner of higher priority (smaller sigma) lies "
               "within half its footprint of its ray and within the gate along it (it covers the "
               "point's pixel in its own camera): a smaller cloud, every camera's coverage kept");
  app.add_option("--flying", flying,
                 "fuse, with --rig: mixed pixels at depth edges are down-weighted (certainty x "
                 "1e-3, pulled to the surface by their partners), dropped, or kept as they are")
      ->check(cli::IsMember({"downweight", "drop", "keep"}))
      ->capture_default_str();
  app.add_option("--flying-jump-sigmas", f.flying_jump_sigmas,
                 "fuse: a mixed pixel lies this many sigma from both its neighbours")
      ->capture_default_str()
      ->check(cli::PositiveNumber);
  app.add_flag("--certainty-from-depth-model", certainty_from_model,
               "Recompute every point's position certainty from --depth-model at its range from "
               "its sensor (for clouds from other tools). Done anyway, with a note, for an input "
               "whose certainties are all exactly 1 (a PCD or a foreign PLY)");
  app.add_option("--association", association,
                 "kdtree: any geometry; projective: candidates in the 3x3 pixels around the "
                 "point's projection into each base camera's depth sensor (needs --rig)")
      ->check(cli::IsMember({"kdtree", "projective"}))
      ->capture_default_str();
  app.add_option("--rig", rig_path, "Rig YAML (hdr3d-rig), needed for --association projective");
  auto* model_opt = app.add_option("--depth-model", model_path,
                                   "Depth model YAML that produced the clouds' certainties "
                                   "(default: the paper's Kinect model, certainty eq. 7)");
  tool::AddDepthPresetOption(app, depth_preset, model_opt, "kinect");
  app.add_option("--disparity-sigma-codes", o.disparity_sigma_codes,
                 "Disparity noise incl. quantisation, codes RMS: e(Z) = this / certainty (paper "
                 "certainty); inverse-variance certainties give e = 1/sqrt(c)")
      ->capture_default_str()
      ->check(cli::PositiveNumber);
  app.add_option("--gate-sigmas", o.gate_sigmas,
                 "Gate: |Xa - Xb| <= gate * (e_a + e_b) + 2 * spacing * range")
      ->capture_default_str()
      ->check(cli::PositiveNumber);
  app.add_option("--spacing-rad", o.sample_spacing_rad,
                 "Angular pixel spacing of the depth sensors, radians (1/fx; Kinect v1 depth: "
                 "1/580)")
      ->capture_default_str()
      ->check(cli::NonNegativeNumber);
  app.alias("--sample-spacing-rad", "--spacing-rad");
  app.add_option("--max-radius-m", o.max_radius_m, "Never match beyond this distance, metres")
      ->capture_default_str()
      ->check(cli::PositiveNumber);
  app.add_option("--max-candidates", max_candidates,
                 "Nearest candidates examined per point (default 16 for fuse, 4 for the paper's "
                 "k-d tree)")
      ->check(cli::Range(1, 64));
  app.add_option("--projective-window-px", o.projective_window_px,
                 "Projective association: candidates in the (2r+1)^2 depth pixels around the "
                 "point's projection (0: only the pixel it falls in)")
      ->capture_default_str()
      ->check(cli::Range(0, 3));
  app.add_option("--s-d-m", o.s_d_m, "Eq. 11 s_d, metres: w = s_d / (e_a + e_b)")
      ->capture_default_str()
      ->check(cli::PositiveNumber);
  app.add_option("--s-c", o.s_c, "Eq. 11 s_c: weight of the light term (0: geometry only)")
      ->capture_default_str()
      ->check(cli::NonNegativeNumber);
  app.add_option("--light-scale-m", o.light_scale_m,
                 "Metres that a 100% light difference counts as in the score")
      ->capture_default_str()
      ->check(cli::NonNegativeNumber);
  bool& refine_icp = options.register_first;
  MultiviewOptions& multiview = options.multiview;
  IcpOptions& icp = multiview.icp;
  icp.max_distance_m = 0.08;
  app.add_flag("--register", refine_icp,
               "Before merging, register the clouds' poses together (multi-view: coloured ICP of "
               "every overlapping pair, Park et al. 2017 as Open3D's colored ICP, residuals "
               "weighted by the points' uncertainties from --depth-model; then one pose graph of "
               "all poses, Ceres; the first cloud holds its pose), for approximate poses or a "
               "drifted rig. Three rounds, correspondences within --icp-max-distance-m, then 0.4 "
               "and 0.2 of it. A pair whose ICP stops at its cap is said on stderr");
  app.alias("--refine-icp", "--register");
  app.add_option("--icp-max-distance-m", icp.max_distance_m,
                 "ICP: the first round's correspondence limit, metres")
      ->capture_default_str();
  app.add_option("--icp-iterations", icp.iterations, "ICP: Gauss-Newton steps at most")
      ->capture_default_str();
  app.add_option("--icp-lambda-geometric", icp.lambda_geometric,
                 "ICP: weight of the geometric term (1 - it: the light term; 1 = point-to-plane "
                 "ICP), in (0, 1]")
      ->capture_default_str();
  std::string poses_path, pose_format = "auto";
  int pose_stride = 1;
  auto* poses_opt = app.add_option(
      "--poses", poses_path,
      "Clouds of a moving rig (a sequence): input i was taken at pose i of this list (TUM "
      "trajectory, e.g. hdr3d-odometry's, or Redwood/Open3D .log; world from camera, see "
      "--pose-stride); each cloud and its sensors move there, and the merged cloud is in the "
      "list's world frame (fuse only)");
  tool::AddPoseListOptions(app, pose_format, poses_opt, &pose_stride);
  tool::AddDisplayColourOption(app, display_colour, "The merged PLY's red green blue", "camera");
  app.add_flag("--ascii", ascii, "Write ASCII PLY instead of binary little-endian");

  return t.Run(argc, argv, [&] {
    const std::vector<std::string> inputs = tool::ExpandInputs(args, {".ply"});
    if (association == "projective" && rig_path.empty()) {
      throw InputError("--association", "projective association needs --rig");
    }
    if (method == "fuse" && association == "projective") {
      throw InputError("--association", "projective association is for --method paper");
    }
    if (!origin_text.empty() && !rig_path.empty()) {
      throw InputError("--origin", "give --rig or --origin, not both");
    }
    if (!origin_text.empty() && origin_text.size() != inputs.size()) {
      throw InputError("--origin", "give one per input (" + std::to_string(inputs.size()) + ")");
    }
    std::vector<Eigen::Vector3d> origins;
    for (const std::string& text : origin_text) {
      double x, y, z;
      char tail;
      if (std::sscanf(text.c_str(), "%lf,%lf,%lf%c", &x, &y, &z, &tail) != 3 || !std::isfinite(x) ||
          !std::isfinite(y) || !std::isfinite(z)) {
        throw InputError("--origin", "expected X,Y,Z in metres, got '" + text + "'");
      }
      origins.emplace_back(x, y, z);
    }
    if (!poses_path.empty() && method != "fuse") {
      throw InputError("--poses", "a moving rig's clouds go with --method fuse");
    }
    std::vector<std::string> declared = inputs;
    if (!poses_path.empty()) declared.push_back(poses_path);
    if (!rig_path.empty()) declared.push_back(rig_path);
    if (!model_path.empty()) declared.push_back(model_path);
    t.DeclareIO(declared, {out});
    Rig rig;
    if (!rig_path.empty()) rig = ReadRigYaml(rig_path);
    if (!model_path.empty()) o.depth_model = ReadDepthModelYaml(model_path);
    if (!depth_preset.empty()) o.depth_model = DepthModel::Preset(depth_preset, "--preset");
    std::vector<Pose> poses;
    if (!poses_path.empty()) {
      poses = tool::PosesOfInputs(poses_path, pose_format, inputs.size(), pose_stride);
    }
    const DisplayColours colours = ParseDisplayColours(display_colour, "--display-colour");
    o.association = association == "projective" ? MergeCloudOptions::Association::kProjective
                                                : MergeCloudOptions::Association::kKdTree;
    std::vector<PointCloud7> clouds;
    std::vector<size_t> sizes;
    const auto start = std::chrono::steady_clock::now();
    for (const std::string& in : inputs) {
      clouds.push_back(ReadPly(in));
      sizes.push_back(clouds.back().size());
      if (association == "projective" || (method == "fuse" && !rig_path.empty())) {
        for (const Point7& p : clouds.back().points) {
          if (p.camera_id >= rig.cameras.size()) {
            throw InputError(in, "camera",
                             "a point has camera id " + std::to_string(p.camera_id) + " but " +
                                 rig_path + " has " + std::to_string(rig.cameras.size()) +
                                 " cameras");
          }
        }
      }
    }
    const double read_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    options.method = method == "fuse" ? MergePipelineOptions::Method::kFuse
                                      : MergePipelineOptions::Method::kPaper;
    // One cloud (one camera, or a group missing its other cameras): nothing to merge or
    // register, so it is written unchanged (issue 23), its points and display colours as read.
    if (clouds.size() == 1) {
      t.Time("read", read_s);
      t.Stage("write", out);
      if (!poses.empty()) TransformCloud(poses[0], &clouds[0]);  // into the world frame
      WritePly(out, clouds[0], ascii ? PlyEncoding::kAscii : PlyEncoding::kBinaryLittleEndian);
      MergePipelineResult r;  // the report of a merge that matched nothing
      r.poses = poses;
      r.fuse_stats.points_in = r.fuse_stats.points_out = clouds[0].size();
      r.merge_stats.points_in = r.merge_stats.points_out = clouds[0].size();
      t.report()["parameters"] = tool::MergeParametersReport(options, r, inputs, origin_text);
      t.report()["parameters"]["poses"] = poses_path;
      t.report()["parameters"]["pose_stride"] = pose_stride;
      t.report()["results"] = tool::MergeResultsReport(options, r, inputs, sizes);
      t.report()["results"]["passed_through"] = true;
      return;
    }
    if (refine_icp) {
      if (!(std::isfinite(icp.max_distance_m) && icp.max_distance_m > 0)) {
        throw InputError("--icp-max-distance-m", "must be > 0 metres");
      }
      if (icp.iterations < 0) throw InputError("--icp-iterations", "must be >= 0");
      if (!(icp.lambda_geometric > 0 && icp.lambda_geometric <= 1)) {
        throw InputError("--icp-lambda-geometric", "must be in (0, 1]");
      }
      multiview.max_distance_m = {icp.max_distance_m, 0.4 * icp.max_distance_m,
                                  0.2 * icp.max_distance_m};
    }
    if (max_candidates > 0) f.max_candidates = o.max_candidates = max_candidates;
    f.flying = flying == "drop"   ? FuseCloudsOptions::Flying::kDrop
               : flying == "keep" ? FuseCloudsOptions::Flying::kKeep
                                  : FuseCloudsOptions::Flying::kDownweight;
    multiview.cloud_names = inputs;  // the warnings and errors of --register name the files
    t.Stage(refine_icp ? "register_merge" : "merge");
    MergePipelineResult r = RunMergePipeline(std::move(clouds), rig_path.empty() ? nullptr : &rig,
                                             std::move(origins), options, std::move(poses));
    for (size_t i : r.certainty_was_flat) {
      t.Info(QuoteName(inputs[i]) +
             ": every certainty is 1 (not an hdr3d cloud?): recomputed from the "
             "depth model at each point's range");
    }
    t.Time("read", read_s + r.certainty_s);
    if (refine_icp) {
      for (const std::string& w : r.registration->warnings) t.Warn("registration: " + w);
      t.Time("icp", r.register_s);
    }
    t.Time("merge", r.merge_s);
    t.Stage("write", out);
    const auto write_start = std::chrono::steady_clock::now();
    AssignDisplayColours(&r.merged, colours);
    WritePly(out, r.merged, ascii ? PlyEncoding::kAscii : PlyEncoding::kBinaryLittleEndian);
    t.Time("write",
           std::chrono::duration<double>(std::chrono::steady_clock::now() - write_start).count());
    t.report()["parameters"] = tool::MergeParametersReport(options, r, inputs, origin_text);
    t.report()["parameters"]["poses"] = poses_path;
    t.report()["parameters"]["pose_stride"] = pose_stride;
    t.report()["results"] = tool::MergeResultsReport(options, r, inputs, sizes);
  });
}

int main(int argc, char** argv) { return hdr3d::tool::Main(argc, argv, ToolMain); }

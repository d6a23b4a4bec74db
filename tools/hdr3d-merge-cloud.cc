// hdr3d-merge-cloud: N 7-D clouds of differently exposed cameras, in the rig's reference frame
// -> one cloud. By default the order-free fusion of fuse_clouds.h (anisotropic uncertainty, each
// point moved along its own ray); --method paper: eq. 10-11 as the paper states them (candidates
// within a gate, the best by the joint spatial and tonal score, fused into the first cloud).

#include <cmath>
#include <opencv2/core.hpp>

#include "common/tool.h"
#include "hdr3d/cloud/fuse_clouds.h"
#include "hdr3d/cloud/icp.h"
#include "hdr3d/cloud/merge_cloud.h"
#include "hdr3d/cloud/multiview_registration.h"
#include "hdr3d/core/error.h"
#include "hdr3d/io/ply_io.h"
#include "hdr3d/io/yaml_io.h"

namespace {

// A pose as its 4 x 4 matrix, row by row.
nlohmann::json PoseRows(const hdr3d::Pose& p) {
  const Eigen::Matrix4d m = p.Matrix();
  nlohmann::json rows = nlohmann::json::array();
  for (int r = 0; r < 4; ++r) rows.push_back({m(r, 0), m(r, 1), m(r, 2), m(r, 3)});
  return rows;
}

}  // namespace

int main(int argc, char** argv) {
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
  MergeCloudOptions o;
  FuseCloudsOptions f;
  bool dedupe = false, certainty_from_model = false;
  int max_candidates = -1;
  bool ascii = false;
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
  app.add_option("--depth-model", model_path,
                 "Depth model YAML that produced the clouds' certainties (default: the paper's "
                 "Kinect model, certainty eq. 7)");
  app.add_option("--disparity-sigma-codes", o.disparity_sigma_codes,
                 "Disparity noise incl. quantisation, codes RMS: e(Z) = this / certainty (paper "
                 "certainty); inverse-variance certainties give e = 1/sqrt(c)")
      ->capture_default_str()
      ->check(cli::PositiveNumber);
  app.add_option("--gate-sigmas", o.gate_sigmas,
                 "Gate: |Xa - Xb| <= gate * (e_a + e_b) + 2 * spacing * range")
      ->capture_default_str()
      ->check(cli::PositiveNumber);
  app.add_option("--sample-spacing-rad", o.sample_spacing_rad,
                 "Angular pixel spacing of the depth sensors, radians (1/fx)")
      ->capture_default_str()
      ->check(cli::NonNegativeNumber);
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
  bool refine_icp = false;
  MultiviewOptions multiview;
  IcpOptions& icp = multiview.icp;
  icp.max_distance_m = 0.08;
  app.add_flag("--refine-icp,--register", refine_icp,
               "Before merging, register the clouds' poses together (multi-view: coloured ICP of "
               "every overlapping pair, Park et al. 2017 as Open3D's colored ICP, residuals "
               "weighted by the points' uncertainties from --depth-model; then one pose graph of "
               "all poses, Ceres; the first cloud holds its pose), for approximate poses or a "
               "drifted rig. Three rounds, correspondences within --icp-max-distance-m, then 0.4 "
               "and 0.2 of it. A pair whose ICP stops at its cap is said on stderr");
  app.add_option("--icp-max-distance-m", icp.max_distance_m,
                 "ICP: the first round's correspondence limit, metres")
      ->capture_default_str();
  app.add_option("--icp-iterations", icp.iterations, "ICP: Gauss-Newton steps at most")
      ->capture_default_str();
  app.add_option("--icp-lambda-geometric", icp.lambda_geometric,
                 "ICP: weight of the geometric term (1 - it: the light term; 1 = point-to-plane "
                 "ICP), in (0, 1]")
      ->capture_default_str();
  app.add_flag("--ascii", ascii, "Write ASCII PLY instead of binary little-endian");

  return t.Run(argc, argv, [&] {
    const std::vector<std::string> inputs = tool::ExpandInputs(args, {".ply"});
    if (inputs.size() < 2) throw InputError("inputs", "need at least 2 clouds to merge");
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
    std::vector<std::string> declared = inputs;
    if (!rig_path.empty()) declared.push_back(rig_path);
    if (!model_path.empty()) declared.push_back(model_path);
    t.DeclareIO(declared, {out});
    Rig rig;
    if (!rig_path.empty()) rig = ReadRigYaml(rig_path);
    if (!model_path.empty()) o.depth_model = ReadDepthModelYaml(model_path);
    o.association = association == "projective" ? MergeCloudOptions::Association::kProjective
                                                : MergeCloudOptions::Association::kKdTree;
    std::vector<PointCloud7> clouds;
    auto start = std::chrono::steady_clock::now();
    nlohmann::json recomputed = nlohmann::json::array();
    for (const std::string& in : inputs) {
      clouds.push_back(ReadPly(in));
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
    // Certainties from the depth model where the input has none of its own (all exactly 1).
    for (size_t i = 0; i < clouds.size(); ++i) {
      bool flat = !clouds[i].points.empty();
      for (const Point7& p : clouds[i].points) flat = flat && p.certainty == 1.0f;
      if (!certainty_from_model && !flat) continue;
      for (Point7& p : clouds[i].points) {
        const Eigen::Vector3d x(p.x, p.y, p.z);
        const Eigen::Vector3d at = !rig_path.empty() && p.camera_id < rig.cameras.size()
                                       ? rig.cameras[p.camera_id].ref_from_depth.translation
                                       : (origins.empty() ? Eigen::Vector3d::Zero() : origins[i]);
        p.certainty = o.depth_model.Certainty(static_cast<float>((x - at).norm()));
      }
      recomputed.push_back(inputs[i]);
      if (flat && !certainty_from_model) {
        t.Info(inputs[i] +
               ": every certainty is 1 (not an hdr3d cloud?): recomputed from the "
               "depth model at each point's range");
      }
    }
    t.Time("read", std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
    nlohmann::json refinements = nlohmann::json::array(), registration;
    if (refine_icp) {
      if (!(std::isfinite(icp.max_distance_m) && icp.max_distance_m > 0)) {
        throw InputError("--icp-max-distance-m", "must be > 0 metres");
      }
      if (icp.iterations < 0) throw InputError("--icp-iterations", "must be >= 0");
      if (!(icp.lambda_geometric > 0 && icp.lambda_geometric <= 1)) {
        throw InputError("--icp-lambda-geometric", "must be in (0, 1]");
      }
      icp.depth_model = &o.depth_model;  // residuals weighted by the points' uncertainties
      icp.disparity_sigma_codes = o.disparity_sigma_codes;
      multiview.max_distance_m = {icp.max_distance_m, 0.4 * icp.max_distance_m,
                                  0.2 * icp.max_distance_m};
      start = std::chrono::steady_clock::now();
      std::vector<const PointCloud7*> pointers;
      for (const PointCloud7& c : clouds) pointers.push_back(&c);
      const MultiviewResult r = RegisterMultiview(pointers, multiview);
      for (const std::string& w : r.warnings) t.Warn("registration: " + w);
      // A sensor moves with its cloud: without --rig, each --origin (0,0,0 by default) takes
      // its cloud's correction, so that fusion measures along the corrected rays.
      if (rig_path.empty() && origins.empty()) {
        origins.assign(clouds.size(), Eigen::Vector3d::Zero());
      }
      for (size_t i = 0; i < clouds.size(); ++i) {
        TransformCloud(r.corrections[i], &clouds[i]);
        if (rig_path.empty()) origins[i] = r.corrections[i] * origins[i];
        const Eigen::AngleAxisd aa(r.corrections[i].rotation);
        refinements.push_back({{"input", inputs[i]},
                               {"rotation_deg", aa.angle() * 180 / 3.14159265358979323846},
                               {"translation_m", r.corrections[i].translation.norm()},
                               {"base_from_input", PoseRows(r.corrections[i])}});
      }
      nlohmann::json pairs = nlohmann::json::array();
      for (const PairEdge& e : r.pairs) {
        pairs.push_back({{"target", e.target},
                         {"source", e.source},
                         {"in_graph", e.used},
                         {"iterations", e.icp.iterations},
                         {"converged", e.icp.converged},
                         {"correspondences", e.icp.correspondences},
                         {"fitness", e.icp.fitness},
                         {"initial_rmse_m", e.icp.initial_rmse_m},
                         {"rmse_m", e.icp.rmse_m}});
      }
      registration = {{"rounds", r.rounds},
                      {"graph_converged", r.graph_converged},
                      {"graph_cost", r.final_cost},
                      {"pairs", pairs},
                      {"warnings", r.warnings}};
      t.Time("icp",
             std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
    }
    start = std::chrono::steady_clock::now();
    MergeCloudStats stats;
    FuseCloudsStats fuse_stats;
    PointCloud7 merged;
    if (method == "fuse") {
      f.depth_model = o.depth_model;
      f.disparity_sigma_codes = o.disparity_sigma_codes;
      f.sample_spacing_rad = o.sample_spacing_rad;
      f.gate_sigmas = o.gate_sigmas;
      f.max_radius_m = o.max_radius_m;
      if (max_candidates > 0) f.max_candidates = max_candidates;
      f.drop_redundant = dedupe;
      f.flying = flying == "drop"   ? FuseCloudsOptions::Flying::kDrop
                 : flying == "keep" ? FuseCloudsOptions::Flying::kKeep
                                    : FuseCloudsOptions::Flying::kDownweight;
      std::vector<const PointCloud7*> pointers;
      for (const PointCloud7& c : clouds) pointers.push_back(&c);
      merged = FuseClouds(pointers, f, rig_path.empty() ? nullptr : &rig, origins, &fuse_stats);
    } else {
      if (max_candidates > 0) o.max_candidates = max_candidates;
      merged = MergeClouds(clouds, o, &stats, rig_path.empty() ? nullptr : &rig);
    }
    t.Time("merge",
           std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
    start = std::chrono::steady_clock::now();
    AssignDisplayColours(&merged);
    WritePly(out, merged, ascii ? PlyEncoding::kAscii : PlyEncoding::kBinaryLittleEndian);
    t.Time("write",
           std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
    nlohmann::json per_input = nlohmann::json::array();
    for (size_t i = 0; i < inputs.size(); ++i) {
      per_input.push_back({{"input", inputs[i]}, {"points", clouds[i].size()}});
    }
    const size_t later = stats.points_in - clouds.front().size();
    nlohmann::json origins_used = nlohmann::json::array();  // after --register's corrections
    for (const Eigen::Vector3d& v : origins) origins_used.push_back({v.x(), v.y(), v.z()});
    t.report()["parameters"] = {
        {"method", method},
        {"association", association},
        {"max_move_sigmas", f.max_move_sigmas},
        {"dedupe", dedupe},
        {"flying", flying},
        {"flying_jump_sigmas", f.flying_jump_sigmas},
        {"origins", origin_text},
        {"origins_used_m", origins_used},
        {"certainty_recomputed_for", recomputed},
        {"depth_model", o.depth_model.Describe()},
        {"disparity_sigma_codes", o.disparity_sigma_codes},
        {"gate_sigmas", o.gate_sigmas},
        {"sample_spacing_rad", o.sample_spacing_rad},
        {"max_radius_m", o.max_radius_m},
        {"max_candidates", method == "fuse" ? f.max_candidates : o.max_candidates},
        {"projective_window_px", o.projective_window_px},
        {"s_d_m", o.s_d_m},
        {"s_c", o.s_c},
        {"light_scale_m", o.light_scale_m},
        {"refine_icp", refine_icp}};
    if (refine_icp) {
      t.report()["parameters"]["icp"] = {{"max_distance_m", icp.max_distance_m},
                                         {"iterations", icp.iterations},
                                         {"lambda_geometric", icp.lambda_geometric},
                                         {"neighbours", icp.neighbours},
                                         {"subsample", icp.subsample},
                                         {"light_huber", icp.light_huber}};
    }
    if (method == "fuse") {
      t.report()["results"] = {
          {"inputs", per_input},
          {"points_in", fuse_stats.points_in},
          {"points_out", fuse_stats.points_out},
          {"matched", fuse_stats.matched},
          {"matched_fraction",
           fuse_stats.points_in ? double(fuse_stats.matched) / double(fuse_stats.points_in) : 0.0},
          {"dropped_redundant", fuse_stats.dropped_redundant},
          {"flying", fuse_stats.flying},
          {"median_move_m", fuse_stats.median_move_m},
          {"max_move_sigmas", fuse_stats.max_move_sigmas}};
    } else {
      t.report()["results"] = {
          {"inputs", per_input},
          {"points_in", stats.points_in},
          {"points_out", stats.points_out},
          {"matched", stats.matched},
          {"kept_unmatched", stats.kept_unmatched},
          {"matched_fraction", later ? double(stats.matched) / double(later) : 0.0},
          {"mean_score_m", stats.mean_score_m}};
    }
    if (refine_icp) {
      t.report()["results"]["icp"] = refinements;
      t.report()["results"]["registration"] = registration;
    }
  });
}

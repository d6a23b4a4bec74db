#include "common/merge_cloud_report.h"

namespace hdr3d::tool {
namespace {

// A pose as its 4 x 4 matrix, row by row.
nlohmann::json PoseRows(const Pose& p) {
  const Eigen::Matrix4d m = p.Matrix();
  nlohmann::json rows = nlohmann::json::array();
  for (int r = 0; r < 4; ++r) rows.push_back({m(r, 0), m(r, 1), m(r, 2), m(r, 3)});
  return rows;
}

}  // namespace

nlohmann::json MergeParametersReport(const MergePipelineOptions& options,
                                     const MergePipelineResult& result,
                                     const std::vector<std::string>& inputs,
                                     const std::vector<std::string>& origin_text) {
  const MergeCloudOptions& o = options.merge;
  const FuseCloudsOptions& f = options.fuse;
  const bool fuse = options.method == MergePipelineOptions::Method::kFuse;
  nlohmann::json origins_used = nlohmann::json::array();  // after --register's corrections
  for (const Eigen::Vector3d& v : result.origins) origins_used.push_back({v.x(), v.y(), v.z()});
  nlohmann::json recomputed = nlohmann::json::array();
  for (size_t i : result.certainty_recomputed) recomputed.push_back(inputs[i]);
  nlohmann::json parameters = {
      {"method", fuse ? "fuse" : "paper"},
      {"association",
       o.association == MergeCloudOptions::Association::kProjective ? "projective" : "kdtree"},
      {"max_move_sigmas", f.max_move_sigmas},
      {"dedupe", f.drop_redundant},
      {"flying", f.flying == FuseCloudsOptions::Flying::kDrop   ? "drop"
                 : f.flying == FuseCloudsOptions::Flying::kKeep ? "keep"
                                                                : "downweight"},
      {"flying_jump_sigmas", f.flying_jump_sigmas},
      {"origins", origin_text},
      {"origins_used_m", origins_used},
      {"certainty_recomputed_for", recomputed},
      {"depth_model", o.depth_model.Describe()},
      {"disparity_sigma_codes", o.disparity_sigma_codes},
      {"gate_sigmas", o.gate_sigmas},
      {"sample_spacing_rad", o.sample_spacing_rad},
      {"max_radius_m", o.max_radius_m},
      {"max_candidates", fuse ? f.max_candidates : o.max_candidates},
      {"projective_window_px", o.projective_window_px},
      {"s_d_m", o.s_d_m},
      {"s_c", o.s_c},
      {"light_scale_m", o.light_scale_m},
      {"refine_icp", options.register_first}};
  if (options.register_first) {
    const IcpOptions& icp = options.multiview.icp;
    parameters["icp"] = {{"max_distance_m", icp.max_distance_m},
                         {"iterations", icp.iterations},
                         {"lambda_geometric", icp.lambda_geometric},
                         {"neighbours", icp.neighbours},
                         {"subsample", icp.subsample},
                         {"light_huber", icp.light_huber}};
  }
  return parameters;
}

nlohmann::json MergeResultsReport(const MergePipelineOptions& options,
                                  const MergePipelineResult& result,
                                  const std::vector<std::string>& inputs,
                                  const std::vector<size_t>& sizes) {
  nlohmann::json per_input = nlohmann::json::array();
  for (size_t i = 0; i < inputs.size(); ++i) {
    per_input.push_back({{"input", inputs[i]}, {"points", sizes[i]}});
  }
  nlohmann::json results;
  if (options.method == MergePipelineOptions::Method::kFuse) {
    const FuseCloudsStats& s = result.fuse_stats;
    results = {{"inputs", per_input},
               {"points_in", s.points_in},
               {"points_out", s.points_out},
               {"matched", s.matched},
               {"matched_fraction", s.points_in ? double(s.matched) / double(s.points_in) : 0.0},
               {"dropped_redundant", s.dropped_redundant},
               {"flying", s.flying},
               {"median_move_m", s.median_move_m},
               {"max_move_sigmas", s.max_move_sigmas}};
  } else {
    const MergeCloudStats& s = result.merge_stats;
    const size_t later = s.points_in - sizes.front();
    results = {{"inputs", per_input},
               {"points_in", s.points_in},
               {"points_out", s.points_out},
               {"matched", s.matched},
               {"kept_unmatched", s.kept_unmatched},
               {"matched_fraction", later ? double(s.matched) / double(later) : 0.0},
               {"mean_score_m", s.mean_score_m}};
  }
  if (result.registration) {
    const MultiviewResult& r = *result.registration;
    nlohmann::json refinements = nlohmann::json::array();
    for (size_t i = 0; i < r.corrections.size(); ++i) {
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
    results["icp"] = refinements;
    results["registration"] = {{"rounds", r.rounds},
                               {"graph_converged", r.graph_converged},
                               {"graph_cost", r.final_cost},
                               {"pairs", pairs},
                               {"warnings", r.warnings}};
  }
  return results;
}

}  // namespace hdr3d::tool

#include "common/response_report.h"

namespace hdr3d::tool {

nlohmann::json ResponseResultsReport(const std::string& method,
                                     const ResponsePipelineResult& result,
                                     const std::vector<double>& exposures_given,
                                     bool exposures_estimated) {
  const ResponseEstimate& estimate = result.estimate;
  const std::vector<double>& exposures = result.exposures;
  std::vector<double> ratios;  // k_i / k_0
  for (double k : exposures) ratios.push_back(k / exposures.front());
  nlohmann::json channels = nlohmann::json::array();
  const char* names[] = {"R", "G", "B"};
  const Response& r = estimate.response;
  for (int c = 0; c < r.channels(); ++c) {
    channels.push_back(
        {{"channel", r.channels() == 3 ? names[c] : "Y"},
         {"lowest_observed", estimate.lowest_observed[c]},
         {"highest_observed", estimate.highest_observed[c]},
         {"clip_measured", c < int(estimate.clip_measured.size()) && estimate.clip_measured[c]},
         {"unobserved_codes", estimate.unobserved[c]},
         {"inverse_at_quarter", r.inverse[c][r.levels() / 4]},
         {"inverse_at_three_quarters", r.inverse[c][3 * r.levels() / 4]},
         {"inverse_at_top", r.inverse[c][r.levels() - 1]}});
  }
  return {{"method", method},
          {"iterations", estimate.iterations},
          {"final_change", estimate.final_change},
          {"converged", estimate.converged},
          {"warnings", result.warnings},
          {"noise",
           {{"shot", r.noise.shot},
            {"read", r.noise.read},
            {"relative", r.noise.relative},
            {"source", r.noise.source}}},
          {"white_balance_gains", result.white_balance_gains},
          {"channels", channels},
          {"exposures_given", exposures_given},
          {"exposures", exposures},
          {"exposure_ratios", ratios},
          {"exposures_estimated", exposures_estimated}};
}

nlohmann::json DepthModelFitReport(const DepthModelFit& fit) {
  return {{"model", fit.model.Describe()},
          {"alpha", fit.model.alpha},
          {"beta", fit.model.beta},
          {"units_per_metre", fit.model.units_per_metre},
          {"r_min_m", fit.model.r_min_m},
          {"r_max_m", fit.model.r_max_m},
          {"pairs", fit.pairs},
          {"outliers", fit.outliers},
          {"rms_residual", fit.rms_residual}};
}

}  // namespace hdr3d::tool

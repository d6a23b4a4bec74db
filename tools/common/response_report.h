#pragma once
// The "results" of hdr3d-estimate-response's --report (docs/tools.md): only the JSON, no work.

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "hdr3d/depth/depth_model_fit.h"
#include "hdr3d/photometric/response_pipeline.h"

namespace hdr3d::tool {

// --kind colour. `method`: as given; `exposures_given`: the set's exposures before any
// refinement; `exposures_estimated`: whether they were refined.
nlohmann::json ResponseResultsReport(const std::string& method,
                                     const ResponsePipelineResult& result,
                                     const std::vector<double>& exposures_given,
                                     bool exposures_estimated);

// --kind distance.
nlohmann::json DepthModelFitReport(const DepthModelFit& fit);

}  // namespace hdr3d::tool

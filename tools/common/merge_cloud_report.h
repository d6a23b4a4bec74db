#pragma once
// The "parameters" and "results" of hdr3d-merge-cloud's --report (docs/tools.md) from the
// options and the result of RunMergePipeline: only the JSON, no work.

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "hdr3d/cloud/merge_pipeline.h"

namespace hdr3d::tool {

// `origin_text`: the --origin values as given.
nlohmann::json MergeParametersReport(const MergePipelineOptions& options,
                                     const MergePipelineResult& result,
                                     const std::vector<std::string>& inputs,
                                     const std::vector<std::string>& origin_text);

// `sizes`: the points of each input cloud.
nlohmann::json MergeResultsReport(const MergePipelineOptions& options,
                                  const MergePipelineResult& result,
                                  const std::vector<std::string>& inputs,
                                  const std::vector<size_t>& sizes);

}  // namespace hdr3d::tool

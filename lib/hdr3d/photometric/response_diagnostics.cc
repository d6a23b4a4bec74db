// What a response estimate observed and the checks it is judged by before use
// (RecordObservedCodes, AssessEstimate: response_estimation.h).

#include <string>
#include <vector>

#include "hdr3d/photometric/response_estimation.h"

namespace hdr3d {

void RecordObservedCodes(const std::vector<std::vector<double>>& counts,
                         ResponseEstimate* estimate) {
  Response& r = estimate->response;
  const int levels = r.levels();
  estimate->unobserved.assign(r.channels(), {});
  r.observed_runs.assign(r.channels(), {});
  estimate->lowest_observed.assign(r.channels(), -1);
  estimate->highest_observed.assign(r.channels(), -1);
  for (int c = 0; c < r.channels(); ++c) {
    std::vector<int>& runs = r.observed_runs[c];
    for (int p = 0; p < levels; ++p) {
      const bool seen = counts[c][p] > 0;
      if (!seen) {
        estimate->unobserved[c].push_back(p);
        continue;
      }
      if (estimate->lowest_observed[c] < 0) estimate->lowest_observed[c] = p;
      estimate->highest_observed[c] = p;
      if (!runs.empty() && runs.back() == p - 1) {
        runs.back() = p;
      } else {
        runs.push_back(p);
        runs.push_back(p);
      }
    }
  }
}

std::vector<std::string> AssessEstimate(const ResponseEstimate& estimate) {
  std::vector<std::string> warnings;
  const Response& r = estimate.response;
  const int levels = r.levels(), top = levels - 1;
  if (!estimate.converged) {
    warnings.push_back("the " + r.method + " fit did not converge (" +
                       std::to_string(estimate.iterations) + " iterations, last change " +
                       std::to_string(estimate.final_change) + ")");
  }
  const char* names = r.channels() == 3 ? "RGB" : "Y";
  for (int c = 0; c < r.channels(); ++c) {
    const int lo =
        c < static_cast<int>(estimate.lowest_observed.size()) ? estimate.lowest_observed[c] : -1;
    const int hi =
        c < static_cast<int>(estimate.highest_observed.size()) ? estimate.highest_observed[c] : -1;
    if (lo < 0) continue;
    // Narrow: the set never comes near the clip (the scale and the bright codes are
    // extrapolated), or never reaches the dark codes, or leaves many codes unseen in between.
    const int unseen =
        c < static_cast<int>(estimate.unobserved.size()) ? int(estimate.unobserved[c].size()) : 0;
    if (hi < top - levels / 16 || lo > levels / 8 || unseen > levels / 4) {
      warnings.push_back(std::string("channel ") + names[c] + ": narrow fit, codes " +
                         std::to_string(lo) + ".." + std::to_string(hi) + " observed (" +
                         std::to_string(unseen) + " of " + std::to_string(levels) +
                         " never seen, extrapolated)");
    }
  }
  return warnings;
}

}  // namespace hdr3d

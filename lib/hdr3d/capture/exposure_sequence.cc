#include "hdr3d/capture/exposure_sequence.h"

#include <cmath>
#include <cstdlib>
#include <sstream>

#include "hdr3d/core/error.h"

namespace hdr3d::capture {

double ExposureK(const ExposureSetting& s, double nominal_exposure_ms, double nd_transmission) {
  if (!(nominal_exposure_ms > 0) || !std::isfinite(nominal_exposure_ms)) {
    throw InputError("nominal_exposure_ms", "must be > 0");
  }
  if (!(nd_transmission > 0) || !(nd_transmission <= 1)) {
    throw InputError("nd_transmission", "must be in (0, 1]");
  }
  if (!(s.exposure_ms > 0) || !(s.gain > 0) || !std::isfinite(s.exposure_ms) ||
      !std::isfinite(s.gain)) {
    throw InputError("exposure", "exposure and gain must be > 0");
  }
  return s.exposure_ms / nominal_exposure_ms * (s.gain / 100.0) * nd_transmission;
}

std::vector<double> ParsePositiveList(const std::string& text, const std::string& option) {
  std::vector<double> values;
  std::stringstream s(text);
  std::string item;
  while (std::getline(s, item, ',')) {
    char* end = nullptr;
    const double v = std::strtod(item.c_str(), &end);
    if (item.empty() || end != item.c_str() + item.size() || !std::isfinite(v) || !(v > 0)) {
      throw InputError(option, "'" + item + "' is not a number > 0");
    }
    values.push_back(v);
  }
  if (values.empty()) throw InputError(option, "needs at least one value");
  return values;
}

ExposureSequence::ExposureSequence(std::vector<ExposureSetting> entries, int hold)
    : entries_(std::move(entries)), hold_(hold) {
  if (entries_.empty()) throw InputError("exposure sequence", "needs at least one exposure");
  if (hold_ < 1) throw InputError("exposure sequence", "hold must be >= 1 frame");
  for (const ExposureSetting& e : entries_) {
    if (!(e.exposure_ms > 0) || !(e.gain > 0) || !std::isfinite(e.exposure_ms) ||
        !std::isfinite(e.gain)) {
      throw InputError("exposure sequence", "exposures and gains must be > 0");
    }
  }
}

ExposureSequence ExposureSequence::Parse(const std::string& exposures_ms, const std::string& gains,
                                         int hold, const std::string& option) {
  const std::vector<double> ms = ParsePositiveList(exposures_ms, option);
  std::vector<double> g;
  if (!gains.empty()) g = ParsePositiveList(gains, option + " (gains)");
  if (!g.empty() && g.size() != 1 && g.size() != ms.size()) {
    throw InputError(option, "give one gain, or one per exposure (" + std::to_string(ms.size()) +
                                 "), not " + std::to_string(g.size()));
  }
  std::vector<ExposureSetting> entries;
  for (size_t i = 0; i < ms.size(); ++i) {
    ExposureSetting e;
    e.exposure_ms = ms[i];
    e.gain = g.empty() ? 100.0 : g[g.size() == 1 ? 0 : i];
    entries.push_back(e);
  }
  return ExposureSequence(std::move(entries), hold);
}

const ExposureSetting& ExposureSequence::At(int64_t step) const {
  if (entries_.empty()) throw RuntimeError("exposure sequence", "is empty");
  if (step < 0) step = 0;
  return entries_[static_cast<size_t>((step / hold_) % static_cast<int64_t>(entries_.size()))];
}

}  // namespace hdr3d::capture

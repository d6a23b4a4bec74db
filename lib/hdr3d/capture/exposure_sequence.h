#pragma once
// Manual exposure sequences for live capture (paper §II-C: a Wyckoff set taken by alternating
// light and dark exposures, or a longer list), and the mapping from a device's exposure time and
// gain to the relative exposure k that every later stage uses (docs/capture.md).

#include <cstdint>
#include <string>
#include <vector>

namespace hdr3d::capture {

// What a sensor is told (or reports) for one frame. OpenNI expresses exposure in milliseconds and
// gain in hundredths (100 = unity gain).
struct ExposureSetting {
  double exposure_ms = 0;
  double gain = 100;

  bool operator==(const ExposureSetting& o) const {
    return exposure_ms == o.exposure_ms && gain == o.gain;
  }
  bool operator!=(const ExposureSetting& o) const { return !(*this == o); }
};

// k = (exposure_ms / nominal_exposure_ms) x (gain / 100) x nd_transmission: the exposure relative
// to the nominal one (k = 1), ND filter included (docs/capture-layout.md). Throws InputError for
// non-positive inputs.
double ExposureK(const ExposureSetting& setting, double nominal_exposure_ms,
                 double nd_transmission = 1);

// A cyclic list of settings; each entry is held for `hold` consecutive frames. Step s (the s-th
// recorded frame of a device, from 0) uses entries[(s / hold) mod size].
class ExposureSequence {
 public:
  ExposureSequence() = default;
  // Throws InputError when `entries` is empty, a value is not finite and > 0, or hold < 1.
  ExposureSequence(std::vector<ExposureSetting> entries, int hold);

  // Parses "16,4" (milliseconds) and gains "" (all 100), one value (for all) or one per exposure;
  // `option` names the flag in errors.
  static ExposureSequence Parse(const std::string& exposures_ms, const std::string& gains, int hold,
                                const std::string& option);

  const ExposureSetting& At(int64_t step) const;
  const std::vector<ExposureSetting>& entries() const { return entries_; }
  int hold() const { return hold_; }
  bool empty() const { return entries_.empty(); }

 private:
  std::vector<ExposureSetting> entries_;
  int hold_ = 1;
};

// Comma-separated positive numbers ("16,4", "1/8" is not accepted); throws InputError naming
// `option` otherwise.
std::vector<double> ParsePositiveList(const std::string& text, const std::string& option);

}  // namespace hdr3d::capture

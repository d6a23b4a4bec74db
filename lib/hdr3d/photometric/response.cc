#include "hdr3d/photometric/response.h"

#include <cmath>

#include "hdr3d/core/error.h"

namespace hdr3d {

Response Response::Linear(int bits, int channels) {
  Response r;
  r.bits = bits;
  r.method = "linear";
  const int levels = 1 << bits;
  std::vector<float> inverse(levels), certainty(levels, 1.0f);
  for (int p = 0; p < levels; ++p) inverse[p] = static_cast<float>(p) / (levels - 1);
  certainty.front() = 0;
  certainty.back() = 0;
  r.inverse.assign(channels, inverse);
  r.certainty.assign(channels, certainty);
  return r;
}

void Response::Validate(const std::string& source) const {
  if (bits < 1 || bits > 16) throw InputError(source, "bits", "must be 1..16");
  if (channels() != 1 && channels() != 3) {
    throw InputError(source, "channels", "must be 1 or 3, got " + std::to_string(channels()));
  }
  if (certainty.size() != inverse.size()) {
    throw InputError(source, "certainty", "needs one table per channel of the inverse response");
  }
  const size_t n = static_cast<size_t>(levels());
  for (int c = 0; c < channels(); ++c) {
    const std::string ch = std::to_string(c);
    if (inverse[c].size() != n) {
      throw InputError(source, "inverse[" + ch + "]",
                       "has " + std::to_string(inverse[c].size()) + " entries, expected " +
                           std::to_string(n) + " (2^bits)");
    }
    if (certainty[c].size() != n) {
      throw InputError(source, "certainty[" + ch + "]",
                       "has " + std::to_string(certainty[c].size()) + " entries, expected " +
                           std::to_string(n) + " (2^bits)");
    }
    for (size_t p = 0; p < n; ++p) {
      const float v = inverse[c][p];
      if (!std::isfinite(v) || v < 0) {
        throw InputError(source, "inverse[" + ch + "][" + std::to_string(p) + "]",
                         "must be finite and >= 0");
      }
      if (p > 0 && v < inverse[c][p - 1]) {
        throw InputError(source, "inverse[" + ch + "][" + std::to_string(p) + "]",
                         "inverse response decreases (a response must be monotonic)");
      }
      const float w = certainty[c][p];
      if (!std::isfinite(w) || w < 0) {
        throw InputError(source, "certainty[" + ch + "][" + std::to_string(p) + "]",
                         "must be finite and >= 0");
      }
    }
  }
}

}  // namespace hdr3d

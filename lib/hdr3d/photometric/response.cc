#include "hdr3d/photometric/response.h"

#include <algorithm>
#include <cmath>

#include "hdr3d/core/error.h"
#include "hdr3d/photometric/response_estimation.h"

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

namespace {

// A response from a decoding curve v in [0, 1] -> linear light in [0, 1].
template <typename Decode>
Response FromTransferCurve(int bits, int channels, const std::string& method, Decode decode) {
  Response r;
  r.bits = bits;
  r.method = method;
  const int levels = 1 << bits;
  std::vector<float> inverse(levels);
  std::vector<double> table(levels);
  for (int p = 0; p < levels; ++p) {
    table[p] = decode(static_cast<double>(p) / (levels - 1));
    inverse[p] = static_cast<float>(table[p]);
  }
  const std::vector<float> certainty = LogSlopeCertainty(table);
  r.inverse.assign(channels, inverse);
  r.certainty.assign(channels, certainty);
  return r;
}

}  // namespace

Response Response::Srgb(int bits, int channels) {
  return FromTransferCurve(
      bits, channels, "preset srgb (IEC 61966-2-1 transfer curve)",
      [](double v) { return v <= 0.04045 ? v / 12.92 : std::pow((v + 0.055) / 1.055, 2.4); });
}

Response Response::Rec709(int bits, int channels) {
  return FromTransferCurve(bits, channels, "preset rec709 (ITU-R BT.709 OETF)", [](double v) {
    return v < 0.081 ? v / 4.5 : std::pow((v + 0.099) / 1.099, 1 / 0.45);
  });
}

ResponseNoise Response::EffectiveNoise() const {
  if (noise.known()) return noise;
  double top = 0;
  for (int c = 0; c < channels(); ++c) top = std::max(top, ClipLevel(c));
  if (!(top > 0)) top = 1;
  constexpr double kFullWellE = 5000, kReadNoiseE = 5;
  ResponseNoise n;
  n.shot = top / kFullWellE;
  n.read = (top * kReadNoiseE / kFullWellE) * (top * kReadNoiseE / kFullWellE);
  n.source = "nominal (full well 5000 e-, read noise 5 e-)";
  return n;
}

double Response::CodeWidth(int c, int p) const {
  const std::vector<float>& f = inverse[c];
  const int last = levels() - 1;
  if (last < 1) return 0;
  if (p <= 0) return double(f[1]) - f[0];
  if (p >= last) return double(f[last]) - f[last - 1];
  return 0.5 * (double(f[p + 1]) - f[p - 1]);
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
  if (!std::isfinite(noise.shot) || noise.shot < 0 || !std::isfinite(noise.read) ||
      noise.read < 0 || !std::isfinite(noise.relative) || noise.relative < 0) {
    throw InputError(source, "noise", "shot, read and relative must be finite and >= 0");
  }
  if (!white_balance_gains.empty()) {
    if (static_cast<int>(white_balance_gains.size()) != channels()) {
      throw InputError(source, "white_balance_gains", "needs one gain per channel");
    }
    for (double g : white_balance_gains) {
      if (!std::isfinite(g) || !(g > 0)) {
        throw InputError(source, "white_balance_gains", "must be finite and > 0");
      }
    }
  }
  if (!observed_runs.empty()) {
    if (static_cast<int>(observed_runs.size()) != channels()) {
      throw InputError(source, "observed", "needs one list of runs per channel");
    }
    for (int c = 0; c < channels(); ++c) {
      const std::vector<int>& runs = observed_runs[c];
      if (runs.size() % 2 != 0) {
        throw InputError(source, "observed[" + std::to_string(c) + "]",
                         "runs come in pairs first, last");
      }
      for (size_t i = 0; i < runs.size(); ++i) {
        const int lower = i == 0 ? 0 : runs[i - 1] + (i % 2 == 0 ? 2 : 0);
        if (runs[i] < lower || runs[i] >= levels()) {
          throw InputError(source, "observed[" + std::to_string(c) + "]",
                           "runs must be increasing, apart, and within the codes");
        }
      }
    }
  }
}

}  // namespace hdr3d

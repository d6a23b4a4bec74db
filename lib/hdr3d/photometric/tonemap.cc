#include "hdr3d/photometric/tonemap.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <opencv2/core.hpp>
#include <opencv2/photo.hpp>
#include <utility>
#include <vector>

#include "hdr3d/core/error.h"

namespace hdr3d {
namespace {

double Luminance(const float* q, int channels) {
  return channels == 3 ? 0.0722 * q[0] + 0.7152 * q[1] + 0.2126 * q[2] : double(q[0]);
}

// exp(mean log L) over the pixels with L > 0; 0 when there are none.
double LogAverageLuminance(const cv::Mat& light) {
  const int channels = light.channels();
  double sum_log = 0;
  long long n = 0;
  for (int y = 0; y < light.rows; ++y) {
    const float* q = light.ptr<float>(y);
    for (int x = 0; x < light.cols; ++x) {
      const double l = Luminance(q + x * channels, channels);
      if (l > 0) {
        sum_log += std::log(l);
        ++n;
      }
    }
  }
  return n > 0 ? std::exp(sum_log / n) : 0.0;
}

// v clamped to [0, 1], NaN to 0 (std::clamp passes NaN through, and a NaN must never become a
// table index or a code).
double ClampUnit(double v) { return v > 0 ? (v < 1 ? v : 1.0) : 0.0; }

// The 8-bit sRGB code of a linear value (clamped to [0, 1]): the definition.
uint8_t Srgb8(double v) {
  v = ClampUnit(v);
  const double s = v <= 0.0031308 ? 12.92 * v : 1.055 * std::pow(v, 1 / 2.4) - 0.055;
  return static_cast<uint8_t>(std::lround(s * 255));
}

// Srgb8 without a pow per value, with the same result for every input: Srgb8 is non-decreasing,
// so it is fixed by the smallest double at which each code starts, found by bisection over the
// ordered bit patterns of the doubles in [0, 1]; a coarse table gives the code at the start of
// each 1/4096 bin, and at most a few comparisons step up from there.
class Srgb8Encoder {
 public:
  Srgb8Encoder() {
    const auto bits = [](double v) {
      uint64_t b;
      std::memcpy(&b, &v, sizeof b);
      return b;
    };
    const auto value = [](uint64_t b) {
      double v;
      std::memcpy(&v, &b, sizeof v);
      return v;
    };
    starts_[0] = 0;
    for (int n = 1; n < 256; ++n) {
      uint64_t lo = bits(0.0), hi = bits(1.0);  // Srgb8(lo) < n <= Srgb8(hi)
      while (hi - lo > 1) {
        const uint64_t mid = lo + (hi - lo) / 2;
        (Srgb8(value(mid)) >= n ? hi : lo) = mid;
      }
      starts_[n] = value(hi);
    }
    for (int b = 0; b <= kBins; ++b) bin_codes_[b] = Srgb8(double(b) / kBins);
  }

  uint8_t operator()(double v) const {
    v = ClampUnit(v);
    int code = bin_codes_[static_cast<int>(v * kBins)];
    while (code < 255 && v >= starts_[code + 1]) ++code;
    return static_cast<uint8_t>(code);
  }

 private:
  static constexpr int kBins = 4096;
  double starts_[256];
  uint8_t bin_codes_[kBins + 1];
};

const Srgb8Encoder& SrgbEncoder() {
  static const Srgb8Encoder encoder;  // immutable once built
  return encoder;
}

uint8_t Linear8(double v) { return static_cast<uint8_t>(std::lround(ClampUnit(v) * 255)); }

// Display value linear in log luminance between the 0.1th and 99.9th percentiles.
cv::Mat TonemapLog(const cv::Mat& light) {
  const int channels = light.channels();
  std::vector<double> logs;
  logs.reserve(light.total());
  for (int y = 0; y < light.rows; ++y) {
    const float* q = light.ptr<float>(y);
    for (int x = 0; x < light.cols; ++x) {
      const double l = Luminance(q + x * channels, channels);
      if (l > 0) logs.push_back(std::log(l));
    }
  }
  double lo = 0, hi = 1;
  if (!logs.empty()) {
    const auto at = [&](double f) {
      auto it = logs.begin() + static_cast<long>(std::floor(f * (logs.size() - 1)));
      std::nth_element(logs.begin(), it, logs.end());
      return *it;
    };
    lo = at(0.001);
    hi = at(0.999);
    if (!(hi > lo)) hi = lo + 1;  // a flat image: everything at the bottom of the range
  }
  cv::Mat out(light.size(), channels == 3 ? CV_8UC3 : CV_8UC1);
  for (int y = 0; y < light.rows; ++y) {
    const float* q = light.ptr<float>(y);
    uint8_t* o = out.ptr<uint8_t>(y);
    for (int x = 0; x < light.cols; ++x) {
      const double l = Luminance(q + x * channels, channels);
      const double v = l > 0 ? std::clamp((std::log(l) - lo) / (hi - lo), 0.0, 1.0) : 0.0;
      for (int c = 0; c < channels; ++c)
        o[x * channels + c] = Linear8(l > 0 ? v * q[x * channels + c] / l : 0.0);
    }
  }
  return out;
}

// OpenCV's operators take B G R float light; they take logarithms, so non-positive light is
// raised to a floor far below the darkest positive pixel. A fresh operator per call: OpenCV's
// TonemapReinhard changes its own intensity parameter in process(). Their parallel parts are
// per pixel and their sums serial, so the result does not depend on the thread count.
cv::Mat TonemapOpenCv(const cv::Mat& light, const TonemapOptions& options) {
  cv::Mat bgr;
  if (light.channels() == 3) {
    bgr = light.clone();
  } else {
    cv::merge(std::vector<cv::Mat>{light, light, light}, bgr);
  }
  // (Light from a reader is finite; NaN becomes 0 and infinities the float limit here, so that
  // OpenCV's operators see numbers.)
  cv::patchNaNs(bgr, 0);
  cv::min(bgr, std::numeric_limits<float>::max(), bgr);
  double min_positive = 0;
  for (int y = 0; y < bgr.rows; ++y) {
    const float* q = bgr.ptr<float>(y);
    for (int i = 0; i < bgr.cols * 3; ++i) {
      if (q[i] > 0 && (min_positive == 0 || q[i] < min_positive)) min_positive = q[i];
    }
  }
  const float floor_value = static_cast<float>(min_positive > 0 ? min_positive / 16 : 1e-6);
  cv::max(bgr, floor_value, bgr);
  const float gamma = static_cast<float>(options.gamma);
  const float saturation = static_cast<float>(options.saturation);
  cv::Ptr<cv::Tonemap> op;
  switch (options.op) {
    case TonemapOptions::Operator::kDrago:
      op = cv::createTonemapDrago(gamma, saturation, 0.85f);
      break;
    case TonemapOptions::Operator::kMantiuk:
      op = cv::createTonemapMantiuk(gamma, 0.7f, saturation);
      break;
    default:
      op = cv::createTonemapReinhard(gamma, 0.0f, 1.0f, 0.0f);
      break;
  }
  cv::Mat mapped;
  try {
    op->process(bgr, mapped);
  } catch (const cv::Exception&) {
    // The operators assert on images without contrast: Mantiuk's solver on a uniform luminance
    // or a single pixel, Drago on a normalised luminance with no positive maximum (found by the
    // numeric fuzz target: fuzz/regressions/numeric/drago-no-positive-maximum). There their
    // mapping is the identity, which leaves OpenCV's plain min-max normalisation and gamma
    // (cv::Tonemap), which does not assert.
    cv::createTonemap(gamma)->process(bgr, mapped);
  }
  // The operators first normalise by the image's minimum and maximum and later divide each
  // channel by the luminance: 0 / 0 at a pixel whose every channel is the minimum. Such a pixel
  // gets the operators' limit there, the bottom of the display range.
  double darkest = 0;
  cv::minMaxLoc(bgr.reshape(1), &darkest);
  cv::Mat out(light.size(), CV_8UC3);
  for (int y = 0; y < mapped.rows; ++y) {
    const float* m = mapped.ptr<float>(y);
    const float* q = bgr.ptr<float>(y);
    uint8_t* o = out.ptr<uint8_t>(y);
    for (int x = 0; x < mapped.cols; ++x) {
      const int i = 3 * x;
      const bool singular = q[i] == darkest && q[i + 1] == darkest && q[i + 2] == darkest;
      for (int c = 0; c < 3; ++c) {
        o[i + c] = singular || !std::isfinite(m[i + c]) ? 0 : Linear8(m[i + c]);
      }
    }
  }
  if (light.channels() == 1) {
    cv::Mat grey;
    cv::extractChannel(out, grey, 1);
    return grey;
  }
  return out;
}

}  // namespace

namespace {
const std::pair<TonemapOptions::Operator, const char*> kOperatorNames[] = {
    {TonemapOptions::Operator::kReinhardGlobal, "reinhard"},
    {TonemapOptions::Operator::kLinear, "linear"},
    {TonemapOptions::Operator::kLog, "log"},
    {TonemapOptions::Operator::kDrago, "drago"},
    {TonemapOptions::Operator::kMantiuk, "mantiuk"},
    {TonemapOptions::Operator::kReinhardDevlin, "reinhard-devlin"},
};
}  // namespace

TonemapOptions::Operator ParseTonemapOperator(const std::string& name, const std::string& source) {
  std::string known;
  for (const auto& [op, text] : kOperatorNames) {
    if (name == text) return op;
    known += std::string(known.empty() ? "" : ", ") + text;
  }
  throw InputError(source, "unknown tonemap operator '" + name + "' (known: " + known + ")");
}

const char* ToString(TonemapOptions::Operator op) {
  for (const auto& [o, text] : kOperatorNames) {
    if (o == op) return text;
  }
  return "?";
}

cv::Mat Tonemap(const RadianceImage& radiance, double key) {
  TonemapOptions options;
  options.key = key;
  return Tonemap(radiance, options);
}

cv::Mat Tonemap(const RadianceImage& radiance, const TonemapOptions& options) {
  const cv::Mat& light = radiance.light;
  if (light.empty() || light.depth() != CV_32F ||
      (light.channels() != 1 && light.channels() != 3)) {
    throw InputError("radiance", "light must be float with 1 or 3 channels");
  }
  if (!std::isfinite(options.key) || !(options.key > 0) || !std::isfinite(options.gamma) ||
      !(options.gamma > 0) || !std::isfinite(options.saturation) || !(options.saturation >= 0)) {
    throw InputError("tonemap", "key and gamma must be > 0, saturation >= 0");
  }
  using Op = TonemapOptions::Operator;
  if (options.op == Op::kLog) return TonemapLog(light);
  if (options.op == Op::kDrago || options.op == Op::kMantiuk || options.op == Op::kReinhardDevlin) {
    return TonemapOpenCv(light, options);
  }
  const int channels = light.channels();
  const double average = LogAverageLuminance(light);
  const double scale = average > 0 ? options.key / average : 1.0;
  const bool linear = options.op == Op::kLinear;
  const Srgb8Encoder& srgb = SrgbEncoder();
  cv::Mat out(light.size(), channels == 3 ? CV_8UC3 : CV_8UC1);
  for (int y = 0; y < light.rows; ++y) {
    const float* q = light.ptr<float>(y);
    uint8_t* o = out.ptr<uint8_t>(y);
    for (int x = 0; x < light.cols; ++x) {
      double ratio = scale;
      if (!linear) {
        const double l = Luminance(q + x * channels, channels) * scale;
        ratio = l > 0 ? (l / (1 + l)) / l * scale : 0;
      }
      for (int c = 0; c < channels; ++c) o[x * channels + c] = srgb(q[x * channels + c] * ratio);
    }
  }
  return out;
}

}  // namespace hdr3d

#include "hdr3d/photometric/colour_map.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "hdr3d/core/error.h"
#include "hdr3d/photometric/plot_axes.h"

namespace hdr3d {
namespace {

int OpenCvMap(ColourMapName name) {
  switch (name) {
    case ColourMapName::kTurbo:
      return cv::COLORMAP_TURBO;
    case ColourMapName::kViridis:
      return cv::COLORMAP_VIRIDIS;
    case ColourMapName::kInferno:
      return cv::COLORMAP_INFERNO;
    case ColourMapName::kGrey:
      break;
  }
  return -1;
}

// 0..255 codes -> BGR through the map.
cv::Mat Apply(const cv::Mat1b& codes, ColourMapName name) {
  cv::Mat out;
  if (name == ColourMapName::kGrey) {
    cv::cvtColor(codes, out, cv::COLOR_GRAY2BGR);
  } else {
    cv::applyColorMap(codes, out, OpenCvMap(name));
  }
  return out;
}

}  // namespace

ColourMapName ParseColourMapName(const std::string& name, const std::string& option) {
  if (name == "turbo") return ColourMapName::kTurbo;
  if (name == "viridis") return ColourMapName::kViridis;
  if (name == "inferno") return ColourMapName::kInferno;
  if (name == "grey" || name == "gray") return ColourMapName::kGrey;
  throw InputError(option,
                   "unknown colour map '" + name + "' (expected turbo, viridis, inferno, grey)");
}

ColourMapResult ColourMap(const cv::Mat1f& values, const cv::Mat1b& valid_in,
                          const ColourMapOptions& options, const std::string& source) {
  if (values.empty()) throw InputError(source, "empty image");
  if (!valid_in.empty() && valid_in.size() != values.size()) {
    throw InputError(source, "mask size differs from the image's");
  }
  // What is drawn: valid, finite, and positive on a log scale.
  cv::Mat1b valid(values.size(), uchar{0});
  std::vector<float> samples;
  samples.reserve(values.total());
  for (int y = 0; y < values.rows; ++y) {
    for (int x = 0; x < values.cols; ++x) {
      const float v = values(y, x);
      if ((!valid_in.empty() && valid_in(y, x) == 0) || !std::isfinite(v) ||
          (options.log10 && !(v > 0))) {
        continue;
      }
      valid(y, x) = 255;
      samples.push_back(options.log10 ? std::log10(v) : v);
    }
  }
  if (samples.empty()) throw InputError(source, "no valid pixel to draw");
  ColourMapResult result;
  result.valid = static_cast<long long>(samples.size());
  double lo, hi;  // on the mapped (maybe log) scale
  if (options.lo == options.hi) {
    const size_t n = samples.size();
    const size_t a = n >= 100 ? n / 100 : 0, b = n >= 100 ? n - 1 - n / 100 : n - 1;
    std::nth_element(samples.begin(), samples.begin() + a, samples.end());
    lo = samples[a];
    std::nth_element(samples.begin(), samples.begin() + b, samples.end());
    hi = samples[b];
    if (!(hi > lo)) hi = lo + (lo != 0 ? std::abs(lo) * 1e-3 : 1e-3);  // a flat image
  } else {
    if (options.log10 && !(options.lo > 0 && options.hi > 0)) {
      throw InputError("--range", "a log colour scale needs a range above 0");
    }
    lo = options.log10 ? std::log10(options.lo) : options.lo;
    hi = options.log10 ? std::log10(options.hi) : options.hi;
  }
  if (!std::isfinite(lo) || !std::isfinite(hi) || !(hi > lo)) {
    throw InputError("--range", "the range must be finite with lo < hi");
  }
  result.lo = options.log10 ? std::pow(10.0, lo) : lo;
  result.hi = options.log10 ? std::pow(10.0, hi) : hi;

  cv::Mat1b codes(values.size(), uchar{0});
  for (int y = 0; y < values.rows; ++y) {
    for (int x = 0; x < values.cols; ++x) {
      if (valid(y, x) == 0) continue;
      const double v = options.log10 ? std::log10(values(y, x)) : values(y, x);
      double t = std::clamp((v - lo) / (hi - lo), 0.0, 1.0);
      if (options.reverse) t = 1 - t;
      codes(y, x) = static_cast<uchar>(std::lround(255 * t));
    }
  }
  cv::Mat image = Apply(codes, options.map);
  image.setTo(cv::Scalar(0, 0, 0), valid == 0);
  if (!options.colour_bar) {
    result.picture = image;
    return result;
  }
  // The image, then a bar 20 px wide beside it with ticks and the label.
  const int bar_width = 20, gap = 12, axis_room = 90, top = 10, bottom = 10;
  const int bar_height = std::max(image.rows - top - bottom, 60);
  const int height = std::max(image.rows, bar_height + top + bottom);
  cv::Mat canvas(height, image.cols + gap + bar_width + axis_room, CV_8UC3,
                 cv::Scalar(255, 255, 255));
  image.copyTo(canvas(cv::Rect(0, 0, image.cols, image.rows)));
  cv::Mat1b ramp(bar_height, 1);
  for (int y = 0; y < bar_height; ++y) {
    const double t = 1.0 - double(y) / (bar_height - 1);
    ramp(y, 0) = static_cast<uchar>(std::lround(255 * (options.reverse ? 1 - t : t)));
  }
  cv::Mat bar;
  cv::resize(Apply(ramp, options.map), bar, {bar_width, bar_height}, 0, 0, cv::INTER_NEAREST);
  const cv::Rect bar_area(image.cols + gap, top, bar_width, bar_height);
  bar.copyTo(canvas(bar_area));
  // Ticks on the bar's right edge only (an empty range draws no ticks).
  DrawPlotAxes(canvas, bar_area, {0, 0, false, ""}, {0, 0, false, ""},
               {result.lo, result.hi, options.log10, options.label.empty() ? " " : options.label});
  result.picture = canvas;
  return result;
}

}  // namespace hdr3d

#include "hdr3d/photometric/comparagram.h"

#include <algorithm>
#include <cmath>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "hdr3d/core/error.h"
#include "hdr3d/photometric/plot_axes.h"

namespace hdr3d {
namespace {

double Value(const cv::Mat& m, int idx) {
  switch (m.depth()) {
    case CV_8U:
      return m.ptr<uint8_t>()[idx];
    case CV_16U:
      return m.ptr<uint16_t>()[idx];
    default:
      return m.ptr<float>()[idx];
  }
}

void CheckPair(const cv::Mat& a, const cv::Mat& b, const cv::Mat1b& mask) {
  if (a.empty() || b.empty()) throw InputError("images", "an image is empty");
  if (a.size() != b.size() || a.type() != b.type()) {
    throw InputError("images", "the two images differ in size or type");
  }
  if (a.depth() != CV_8U && a.depth() != CV_16U && a.depth() != CV_32F) {
    throw InputError("images", "must be 8-bit, 16-bit or 32-bit float");
  }
  if (a.channels() != 1 && a.channels() != 3) throw InputError("images", "need 1 or 3 channels");
  if (!mask.empty() && mask.size() != a.size()) throw InputError("mask", "size differs");
}

}  // namespace

Comparagram ComputeComparagram(const cv::Mat& in1, const cv::Mat& in2, const cv::Mat1b& mask,
                               const ComparagramOptions& options) {
  CheckPair(in1, in2, mask);
  const cv::Mat a = in1.isContinuous() ? in1 : in1.clone();
  const cv::Mat b = in2.isContinuous() ? in2 : in2.clone();
  Comparagram c;
  const bool is_float = a.depth() == CV_32F;
  c.bins = options.bins > 0 ? options.bins : (a.depth() == CV_16U ? 1024 : 256);
  if (c.bins > 8192) throw InputError("--bins", "at most 8192");
  if (options.max_value > 0) {
    c.max_value = options.max_value;
  } else if (!is_float) {
    c.max_value = a.depth() == CV_8U ? 255 : 65535;
  } else {
    double hi1, hi2;
    cv::minMaxLoc(a.reshape(1), nullptr, &hi1);
    cv::minMaxLoc(b.reshape(1), nullptr, &hi2);
    c.max_value = std::max({hi1, hi2, 1e-9});
  }
  const int n = a.channels();
  const int pixels = a.rows * a.cols;
  const double top =
      is_float ? std::numeric_limits<double>::infinity() : (a.depth() == CV_8U ? 255.0 : 65535.0);
  // One buffer per channel (assign() would share one Mat between all of them).
  for (int ch = 0; ch < n; ++ch) c.counts.emplace_back(c.bins, c.bins, 0.0);
  std::vector<std::vector<std::vector<float>>> column(n, std::vector<std::vector<float>>(c.bins));
  auto bin_of = [&](double v) {
    return std::clamp(static_cast<int>(v / c.max_value * c.bins), 0, c.bins - 1);
  };
  for (int p = 0; p < pixels; ++p) {
    if (!mask.empty() && !mask.ptr<uint8_t>()[p]) continue;
    bool fill = false;
    if (options.use_fill_colour) {
      for (const cv::Mat* m : {&a, &b}) {
        bool same = true;
        for (int ch = 0; ch < n; ++ch)
          same = same && Value(*m, p * n + ch) == options.fill_colour[ch];
        fill = fill || same;
      }
    }
    if (fill) continue;
    bool valid = true;
    for (int ch = 0; ch < n && valid; ++ch) {
      const double va = Value(a, p * n + ch), vb = Value(b, p * n + ch);
      if (!std::isfinite(va) || !std::isfinite(vb)) valid = false;
      if (options.exclude_zero && (va == 0 || vb == 0)) valid = false;
      if (options.exclude_saturated && (va >= top || vb >= top)) valid = false;
    }
    if (!valid) continue;
    ++c.pixels_used;
    for (int ch = 0; ch < n; ++ch) {
      const double va = Value(a, p * n + ch), vb = Value(b, p * n + ch);
      const int out = n == 3 ? 2 - ch : 0;  // R G B order
      c.counts[out](bin_of(vb), bin_of(va)) += 1;
      column[out][bin_of(va)].push_back(static_cast<float>(vb));
    }
  }
  if (c.pixels_used == 0) throw InputError("images", "no pixel is valid in both images");
  c.ridge.assign(n, std::vector<double>(c.bins, std::nan("")));
  for (int ch = 0; ch < n; ++ch) {
    for (int bin = 0; bin < c.bins; ++bin) {
      std::vector<float>& v = column[ch][bin];
      if (static_cast<int>(v.size()) < options.min_count) continue;
      std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
      c.ridge[ch][bin] = v[v.size() / 2];
    }
  }
  return c;
}

RatioEstimate EstimateExposureRatio(const cv::Mat& in1, const cv::Mat& in2, const cv::Mat1b& mask,
                                    const Response& response, double clip_sigmas) {
  CheckPair(in1, in2, mask);
  if (in1.depth() == CV_32F) throw InputError("images", "exposure ratios need integer codes");
  if (!std::isfinite(clip_sigmas) || clip_sigmas < 0) {
    throw InputError("clip_sigmas", "must be finite and >= 0");
  }
  const cv::Mat a = in1.isContinuous() ? in1 : in1.clone();
  const cv::Mat b = in2.isContinuous() ? in2 : in2.clone();
  const int n = a.channels();
  if (response.channels() != n) {
    throw InputError("--response", "has " + std::to_string(response.channels()) +
                                       " channel(s), the images " + std::to_string(n));
  }
  const int levels = response.levels(), top = levels - 1;
  const ResponseNoise noise = response.EffectiveNoise();
  // Per channel and code: x = f^-1(p), its standard deviation, and whether a brighter-image
  // sample at p may be used (not clipped, its noise band below the clip level).
  std::vector<std::vector<double>> x(n, std::vector<double>(levels)), sd = x;
  std::vector<std::vector<char>> usable(n, std::vector<char>(levels));
  for (int ch = 0; ch < n; ++ch) {
    const int c = response.ChannelForBgrIndex(ch);
    for (int p = 0; p < levels; ++p) {
      x[ch][p] = response.inverse[c][p];
      sd[ch][p] = std::sqrt(noise.Variance(x[ch][p], response.CodeWidth(c, p)));
      usable[ch][p] =
          p > 0 && p < top && x[ch][p] + clip_sigmas * sd[ch][p] < response.ClipLevel(c);
    }
  }
  const int pixels = a.rows * a.cols;
  double sum_a = 0, sum_b = 0;
  for (int p = 0; p < pixels; ++p) {
    if (!mask.empty() && !mask.ptr<uint8_t>()[p]) continue;
    for (int ch = 0; ch < n; ++ch) {
      const int za = static_cast<int>(Value(a, p * n + ch)),
                zb = static_cast<int>(Value(b, p * n + ch));
      if (za >= levels || zb >= levels) {
        throw InputError("--response",
                         "codes exceed its " + std::to_string(response.bits) + " bits");
      }
      sum_a += x[ch][za];
      sum_b += x[ch][zb];
    }
  }
  // Samples are chosen by the brighter image alone: selecting by the darker image's own codes
  // keeps only the dark samples that noise lifted and biases the ratio up.
  const bool a_brighter = sum_a >= sum_b;
  const cv::Mat& bright = a_brighter ? a : b;
  const cv::Mat& dark = a_brighter ? b : a;
  // ratio = dark / bright light. Each round keeps the samples
  // whose brighter code is usable and whose darker light, predicted from it, stands clip_sigmas
  // standard deviations above zero (so that the clamp at code 0 cannot bias it), above the
  // darker image's floor (where a film's fog or a sensor's offset rules) and below the clip; the
  // ratio of their sums of light is the estimate (unbiased: both sums are of unclamped samples,
  // chosen without looking at the darker sample). Samples off the fit by more than 5 standard
  // deviations (a moving object, a misregistered edge) are dropped as outliers.
  if (!(sum_a > 0) || !(sum_b > 0))
    throw InputError("images", "an image is black: no light to compare");
  // The start: the median ratio over samples well inside the code range in both images (biased
  // in a dark pair, but close enough to choose the samples by).
  std::vector<double> logs;
  for (int p = 0; p < pixels; ++p) {
    if (!mask.empty() && !mask.ptr<uint8_t>()[p]) continue;
    for (int ch = 0; ch < n; ++ch) {
      const int zb = static_cast<int>(Value(bright, p * n + ch));
      const int zd = static_cast<int>(Value(dark, p * n + ch));
      if (zb < levels / 8 || zd < levels / 8 || !usable[ch][zb] || !usable[ch][zd]) continue;
      if (x[ch][zb] > 0 && x[ch][zd] > 0) logs.push_back(std::log(x[ch][zd] / x[ch][zb]));
    }
  }
  double ratio = a_brighter ? sum_b / sum_a : sum_a / sum_b;
  if (!logs.empty()) {
    std::nth_element(logs.begin(), logs.begin() + logs.size() / 2, logs.end());
    ratio = std::exp(logs[logs.size() / 2]);
  }
  // The darker image's floor per channel: its 5th-percentile code (a film's fog or a sensor's
  // offset shows as a pile of pixels there) plus 1/16 of the codes.
  std::vector<double> floor_x(n);
  {
    std::vector<std::vector<long long>> histogram(n, std::vector<long long>(levels, 0));
    long long counted = 0;
    for (int p = 0; p < pixels; ++p) {
      if (!mask.empty() && !mask.ptr<uint8_t>()[p]) continue;
      ++counted;
      for (int ch = 0; ch < n; ++ch) ++histogram[ch][static_cast<int>(Value(dark, p * n + ch))];
    }
    for (int ch = 0; ch < n; ++ch) {
      long long seen = 0;
      int p5 = 0;
      while (p5 < top && (seen += histogram[ch][p5]) < counted / 20) ++p5;
      floor_x[ch] = x[ch][std::min(top, p5 + levels / 16)];
    }
  }
  RatioEstimate r;
  for (int round = 0; round < 3; ++round) {
    double sb = 0, sd_sum = 0;
    long long used = 0;
    logs.clear();
    for (int p = 0; p < pixels; ++p) {
      if (!mask.empty() && !mask.ptr<uint8_t>()[p]) continue;
      for (int ch = 0; ch < n; ++ch) {
        const int zb = static_cast<int>(Value(bright, p * n + ch));
        if (!usable[ch][zb]) continue;
        const int c = response.ChannelForBgrIndex(ch);
        const double predicted = ratio * x[ch][zb];
        const double sigma = std::sqrt(noise.Variance(predicted, 0));
        if (!(predicted > clip_sigmas * sigma) || !(predicted >= floor_x[ch]) ||
            !(predicted + clip_sigmas * sigma < response.ClipLevel(c))) {
          continue;
        }
        const int zd = static_cast<int>(Value(dark, p * n + ch));
        const double xd = x[ch][zd];
        const double spread = std::sqrt(sigma * sigma + ratio * ratio * sd[ch][zb] * sd[ch][zb] +
                                        noise.Variance(xd, response.CodeWidth(c, zd)));
        if (round > 0 && std::abs(xd - predicted) > 5 * spread) continue;
        sb += x[ch][zb];
        sd_sum += xd;
        ++used;
        if (xd > 0) logs.push_back(std::log(xd / x[ch][zb]));
      }
    }
    if (used == 0 || !(sb > 0) || !(sd_sum > 0)) {
      throw InputError("images",
                       "no pixel is well exposed in the brighter image with light "
                       "above the noise in the darker one");
    }
    ratio = sd_sum / sb;
    r.pixels = used;
  }
  r.ratio = a_brighter ? ratio : 1 / ratio;
  if (!logs.empty()) {
    std::nth_element(logs.begin(), logs.begin() + logs.size() / 2, logs.end());
    const double median = logs[logs.size() / 2];
    for (double& v : logs) v = std::abs(v - median);
    std::nth_element(logs.begin(), logs.begin() + logs.size() / 2, logs.end());
    r.spread = logs[logs.size() / 2];
  }
  return r;
}

std::vector<double> PredictedComparametric(const Comparagram& c, const Response& response,
                                           int channel, double ratio) {
  const std::vector<float>& f = response.inverse[channel];
  const int levels = response.levels();
  std::vector<double> g(c.bins, std::nan(""));
  for (int bin = 0; bin < c.bins; ++bin) {
    const double a = c.BinCentre(bin) * (levels - 1) / c.max_value;  // as a code
    const int ai = std::clamp(static_cast<int>(a), 0, levels - 2);
    const double fa = f[ai] + (f[ai + 1] - f[ai]) * (a - ai);
    const double target = ratio * fa;
    if (!(target >= f.front()) || !(target <= f.back())) continue;
    const int b = static_cast<int>(
        std::lower_bound(f.begin(), f.end(), static_cast<float>(target)) - f.begin());
    double code = b;
    if (b > 0 && f[b] > f[b - 1]) code = b - 1 + (target - f[b - 1]) / (f[b] - f[b - 1]);
    g[bin] = code * c.max_value / (levels - 1);
  }
  return g;
}

DepthAgreement CompareDepths(const cv::Mat1f& d1, const cv::Mat1f& d2, double tolerance_m,
                             double relative_tolerance) {
  if (d1.size() != d2.size() || d1.empty()) throw InputError("depth", "sizes differ or empty");
  DepthAgreement r;
  std::vector<float> diffs;
  long long off = 0;
  for (int y = 0; y < d1.rows; ++y) {
    for (int x = 0; x < d1.cols; ++x) {
      const float a = d1(y, x), b = d2(y, x);
      if (!(a > 0) || !(b > 0)) continue;
      const float diff = std::abs(a - b);
      diffs.push_back(diff);
      if (diff > tolerance_m + relative_tolerance * std::max(a, b)) ++off;
    }
  }
  r.joint_pixels = static_cast<long long>(diffs.size());
  if (diffs.empty()) return r;
  r.off_diagonal_fraction = double(off) / diffs.size();
  std::nth_element(diffs.begin(), diffs.begin() + diffs.size() / 2, diffs.end());
  r.median_abs_difference_m = diffs[diffs.size() / 2];
  return r;
}

cv::Mat DrawComparagram(const Comparagram& c, int channel, const std::vector<double>& curve,
                        const std::vector<double>& predicted) {
  cv::Mat1d logc;
  cv::log(c.counts[channel] + 1.0, logc);
  double hi;
  cv::minMaxLoc(logc, nullptr, &hi);
  cv::Mat1b grey;
  logc.convertTo(grey, CV_8U, hi > 0 ? 255.0 / hi : 1.0);
  cv::flip(grey, grey, 0);  // image-2 values grow upwards
  cv::Mat picture;
  cv::cvtColor(grey, picture, cv::COLOR_GRAY2BGR);
  const int size = std::max(512, c.bins);
  cv::resize(picture, picture, {size, size}, 0, 0, cv::INTER_NEAREST);
  const double s = double(size) / c.bins;
  cv::Point previous(-1, -1);
  for (int bin = 0; bin < c.bins && bin < static_cast<int>(curve.size()); ++bin) {
    if (!std::isfinite(curve[bin])) {
      previous = {-1, -1};
      continue;
    }
    const cv::Point p(static_cast<int>((bin + 0.5) * s),
                      static_cast<int>(size - curve[bin] / c.max_value * size));
    if (previous.x >= 0) cv::line(picture, previous, p, {0, 0, 255}, 2, cv::LINE_AA);
    previous = p;
  }
  previous = {-1, -1};
  for (int bin = 0; bin < c.bins && bin < static_cast<int>(predicted.size()); ++bin) {
    if (!std::isfinite(predicted[bin])) {
      previous = {-1, -1};
      continue;
    }
    const cv::Point p(static_cast<int>((bin + 0.5) * s),
                      static_cast<int>(size - predicted[bin] / c.max_value * size));
    if (previous.x >= 0) cv::line(picture, previous, p, {255, 160, 0}, 2, cv::LINE_AA);
    previous = p;
  }
  // The diagonal g(f) = f, for reference.
  cv::line(picture, {0, size - 1}, {size - 1, 0}, {0, 160, 0}, 1, cv::LINE_AA);
  // On a canvas with axes in the images' units.
  const int left = 84, top = 34, right_margin = 24, bottom_margin = 60;
  cv::Mat canvas(size + top + bottom_margin, size + left + right_margin, CV_8UC3,
                 cv::Scalar(255, 255, 255));
  const cv::Rect area(left, top, size, size);
  picture.copyTo(canvas(area));
  const char* names[] = {"R", "G", "B"};
  const std::string channel_name = c.counts.size() == 3 ? names[channel] : "Y";
  DrawPlotAxes(canvas, area, {0, c.max_value, false, "image 1 value (" + channel_name + ")"},
               {0, c.max_value, false, "image 2 value (" + channel_name + ")"});
  cv::putText(canvas, "comparagram: log pixel count; red ridge, blue predicted, green diagonal",
              {left, 20}, cv::FONT_HERSHEY_SIMPLEX, 0.45, {0, 0, 0}, 1, cv::LINE_AA);
  return canvas;
}

}  // namespace hdr3d

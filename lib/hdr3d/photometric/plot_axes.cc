#include "hdr3d/photometric/plot_axes.h"

#include <cmath>
#include <cstdio>
#include <opencv2/imgproc.hpp>
#include <vector>

namespace hdr3d {
namespace {

const cv::Scalar kInk(0, 0, 0);
constexpr double kFontScale = 0.4;
constexpr int kTick = 5;

// Round tick values in [lo, hi]: about `target` of them at 1, 2 or 5 times a power of ten, or
// the decades for a log axis (with 2 and 5 between when there are few decades).
std::vector<double> Ticks(const PlotAxis& a, int target) {
  std::vector<double> ticks;
  if (!(a.hi > a.lo) || !std::isfinite(a.lo) || !std::isfinite(a.hi)) return ticks;
  if (a.log10) {
    if (!(a.lo > 0)) return ticks;
    const int first = static_cast<int>(std::ceil(std::log10(a.lo) - 1e-9));
    const int last = static_cast<int>(std::floor(std::log10(a.hi) + 1e-9));
    const bool fill = last - first < 3;
    for (int e = first - 1; e <= last; ++e) {
      for (double m : fill ? std::vector<double>{1, 2, 5} : std::vector<double>{1}) {
        const double v = m * std::pow(10.0, e);
        if (v >= a.lo * (1 - 1e-9) && v <= a.hi * (1 + 1e-9)) ticks.push_back(v);
      }
    }
    return ticks;
  }
  const double raw = (a.hi - a.lo) / target;
  const double power = std::pow(10.0, std::floor(std::log10(raw)));
  double step = power;
  for (double m : {1.0, 2.0, 5.0, 10.0}) {
    step = m * power;
    if (step >= raw) break;
  }
  for (double v = std::ceil(a.lo / step - 1e-9) * step; v <= a.hi + 1e-9 * step; v += step) {
    ticks.push_back(std::abs(v) < 1e-12 * step ? 0.0 : v);
  }
  return ticks;
}

// 0..1 along the axis.
double Fraction(const PlotAxis& a, double v) {
  return a.log10 ? (std::log10(v) - std::log10(a.lo)) / (std::log10(a.hi) - std::log10(a.lo))
                 : (v - a.lo) / (a.hi - a.lo);
}

std::string Number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%g", v);
  return buf;
}

cv::Size TextSize(const std::string& text) {
  int baseline = 0;
  return cv::getTextSize(text, cv::FONT_HERSHEY_SIMPLEX, kFontScale, 1, &baseline);
}

void Text(cv::Mat& picture, const std::string& text, cv::Point at) {
  cv::putText(picture, text, at, cv::FONT_HERSHEY_SIMPLEX, kFontScale, kInk, 1, cv::LINE_AA);
}

// A y axis along the area's left (side = -1) or right (side = +1) edge.
void YAxis(cv::Mat& picture, const cv::Rect& area, const PlotAxis& y, int side) {
  const int edge = side < 0 ? area.x : area.x + area.width - 1;
  int widest = 0;
  for (double v : Ticks(y, 6)) {
    const int py = area.y + area.height - 1 -
                   static_cast<int>(std::lround(Fraction(y, v) * (area.height - 1)));
    cv::line(picture, {edge, py}, {edge + side * kTick, py}, kInk, 1);
    const std::string text = Number(v);
    const cv::Size size = TextSize(text);
    widest = std::max(widest, size.width);
    const int x = side < 0 ? edge - kTick - 3 - size.width : edge + kTick + 3;
    Text(picture, text, {x, py + size.height / 2});
  }
  // The label, rotated to run up the axis, beyond the numbers.
  if (y.label.empty()) return;
  const cv::Size size = TextSize(y.label);
  cv::Mat label(size.height + 6, size.width + 2, picture.type(), cv::Scalar(255, 255, 255));
  Text(label, y.label, {1, size.height + 1});
  cv::Mat turned;
  cv::rotate(label, turned, side < 0 ? cv::ROTATE_90_COUNTERCLOCKWISE : cv::ROTATE_90_CLOCKWISE);
  const int x = side < 0 ? edge - kTick - 8 - widest - turned.cols : edge + kTick + 8 + widest;
  const int top = area.y + (area.height - turned.rows) / 2;
  const cv::Rect where(x, top, turned.cols, turned.rows);
  if ((where & cv::Rect(0, 0, picture.cols, picture.rows)) == where) turned.copyTo(picture(where));
}

}  // namespace

void DrawPlotAxes(cv::Mat& picture, const cv::Rect& area, const PlotAxis& x, const PlotAxis& y,
                  const PlotAxis& y_right) {
  cv::rectangle(picture, area, kInk, 1);
  const int bottom = area.y + area.height - 1;
  int tallest = 0;
  for (double v : Ticks(x, 8)) {
    const int px = area.x + static_cast<int>(std::lround(Fraction(x, v) * (area.width - 1)));
    cv::line(picture, {px, bottom}, {px, bottom + kTick}, kInk, 1);
    const std::string text = Number(v);
    const cv::Size size = TextSize(text);
    tallest = std::max(tallest, size.height);
    Text(picture, text, {px - size.width / 2, bottom + kTick + 3 + size.height});
  }
  const cv::Size label = TextSize(x.label);
  Text(picture, x.label,
       {area.x + (area.width - label.width) / 2, bottom + kTick + 10 + tallest + label.height});
  YAxis(picture, area, y, -1);
  if (!y_right.label.empty()) YAxis(picture, area, y_right, +1);
}

}  // namespace hdr3d

#include "hdr3d/calib/residual_plot.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/imgproc.hpp>

namespace hdr3d::calib {
namespace {

constexpr int kPanelWidth = 480;
constexpr int kBarHeight = 150;
constexpr int kTitleHeight = 24;
constexpr int kGap = 10;

// A distinct colour per view (golden-angle hues, no reds: red marks outliers), B G R.
cv::Scalar ViewColour(int view) {
  const double hue = 40 + std::fmod(view * 137.50776, 260.0);
  cv::Mat3b hsv(1, 1, cv::Vec3b(static_cast<uchar>(hue / 2), 200, 220)), bgr;
  cv::cvtColor(hsv, bgr, cv::COLOR_HSV2BGR);
  return cv::Scalar(bgr(0, 0)[0], bgr(0, 0)[1], bgr(0, 0)[2]);
}

std::string Format(const char* fmt, double v) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), fmt, v);
  return buf;
}

void DrawText(cv::Mat3b& image, const std::string& text, cv::Point at, double scale = 0.45,
              cv::Scalar colour = cv::Scalar(20, 20, 20)) {
  cv::putText(image, text, at, cv::FONT_HERSHEY_SIMPLEX, scale, colour, 1, cv::LINE_AA);
}

void DrawPanel(cv::Mat3b& canvas, cv::Point origin, int image_height, const SensorFit& sensor,
               double magnification) {
  const double scale = static_cast<double>(kPanelWidth) / std::max(1, sensor.model.width());
  cv::Mat3b panel = canvas(
      cv::Rect(origin.x, origin.y, kPanelWidth, kTitleHeight + image_height + kGap + kBarHeight));
  DrawText(panel,
           sensor.name + "  rms " + Format("%.3f px", sensor.rms_px) + "  residuals x" +
               Format("%.0f", magnification),
           {4, 17}, 0.5);
  // Residual vectors over the image frame.
  cv::Mat3b frame = panel(cv::Rect(0, kTitleHeight, kPanelWidth, image_height));
  frame.setTo(cv::Vec3b(250, 250, 250));
  cv::rectangle(frame, cv::Rect(0, 0, kPanelWidth, image_height), cv::Scalar(160, 160, 160));
  for (const ViewError& view : sensor.views) {
    const cv::Scalar colour = view.outlier ? cv::Scalar(0, 0, 230) : ViewColour(view.view);
    for (size_t i = 0; i < view.observed.size(); ++i) {
      const Eigen::Vector2d& p = view.observed[i];
      const Eigen::Vector2d& r = view.residuals_px[i];
      if (!std::isfinite(r.x()) || !std::isfinite(r.y())) continue;
      const cv::Point2d a((p.x() + 0.5) * scale, (p.y() + 0.5) * scale);
      const cv::Point2d b = a + cv::Point2d(r.x(), r.y()) * magnification * scale;
      cv::line(frame, a, b, colour, 1, cv::LINE_AA);
      cv::circle(frame, a, 1, cv::Scalar(90, 90, 90), cv::FILLED);
    }
  }
  // Per-view RMS bars.
  cv::Mat3b bars = panel(cv::Rect(0, kTitleHeight + image_height + kGap, kPanelWidth, kBarHeight));
  bars.setTo(cv::Vec3b(255, 255, 255));
  double top = sensor.rms_px * 2;
  for (const ViewError& view : sensor.views) top = std::max(top, view.rms_px * 1.1);
  if (!(top > 0)) top = 1;
  const int left = 44, bottom = kBarHeight - 18, height = bottom - 8;
  cv::line(bars, {left, 8}, {left, bottom}, cv::Scalar(60, 60, 60));
  cv::line(bars, {left, bottom}, {kPanelWidth - 4, bottom}, cv::Scalar(60, 60, 60));
  DrawText(bars, Format("%.2f", top), {2, 16}, 0.38);
  DrawText(bars, "0 px", {8, bottom + 4}, 0.38);
  const int n = std::max<int>(1, static_cast<int>(sensor.views.size()));
  const double step = static_cast<double>(kPanelWidth - left - 8) / n;
  for (int i = 0; i < static_cast<int>(sensor.views.size()); ++i) {
    const ViewError& view = sensor.views[i];
    const int x0 = left + 2 + static_cast<int>(i * step);
    const int x1 = std::max(x0 + 1, left + static_cast<int>((i + 1) * step) - 1);
    const int y = bottom - static_cast<int>(std::lround(height * std::min(1.0, view.rms_px / top)));
    cv::rectangle(bars, cv::Point(x0, y), cv::Point(x1, bottom - 1),
                  view.outlier ? cv::Scalar(0, 0, 230) : ViewColour(view.view), cv::FILLED);
    if (n <= 40 || i % 5 == 0) {
      DrawText(bars, std::to_string(view.view), {x0, bottom + 13}, 0.3);
    }
  }
  const int y_rms =
      bottom - static_cast<int>(std::lround(height * std::min(1.0, sensor.rms_px / top)));
  for (int x = left; x < kPanelWidth - 4; x += 8) {
    cv::line(bars, {x, y_rms}, {std::min(x + 4, kPanelWidth - 4), y_rms}, cv::Scalar(0, 0, 0));
  }
  DrawText(bars, "per-view rms (px)", {left + 6, 20}, 0.38);
}

}  // namespace

cv::Mat3b DrawResiduals(const std::vector<SensorFit>& sensors, double magnification) {
  if (!(magnification > 0)) {
    std::vector<double> norms;
    for (const SensorFit& s : sensors) {
      for (const ViewError& v : s.views) {
        for (const Eigen::Vector2d& r : v.residuals_px) {
          if (std::isfinite(r.norm())) norms.push_back(r.norm());
        }
      }
    }
    double p95 = 0;
    if (!norms.empty()) {
      const size_t k = std::min(norms.size() - 1, static_cast<size_t>(0.95 * norms.size()));
      std::nth_element(norms.begin(), norms.begin() + k, norms.end());
      p95 = norms[k];
    }
    // 25 panel pixels for the 95th percentile (the panel is kPanelWidth / width of the image).
    const double width = sensors.empty() ? kPanelWidth : std::max(1, sensors[0].model.width());
    magnification = p95 > 0 ? std::max(1.0, std::round(25.0 / (p95 * kPanelWidth / width))) : 1;
  }
  int image_height = 0;
  for (const SensorFit& s : sensors) {
    image_height =
        std::max(image_height,
                 static_cast<int>(std::lround(kPanelWidth * static_cast<double>(s.model.height()) /
                                              std::max(1, s.model.width()))));
  }
  image_height = std::clamp(image_height, 40, 4 * kPanelWidth);
  const int columns = std::clamp(static_cast<int>(sensors.size()), 1, 4);
  const int rows = std::max(1, (static_cast<int>(sensors.size()) + columns - 1) / columns);
  const int panel_height = kTitleHeight + image_height + kGap + kBarHeight;
  cv::Mat3b canvas(rows * (panel_height + kGap) + kGap, columns * (kPanelWidth + kGap) + kGap,
                   cv::Vec3b(235, 235, 235));
  for (size_t i = 0; i < sensors.size(); ++i) {
    const cv::Point origin(kGap + static_cast<int>(i % columns) * (kPanelWidth + kGap),
                           kGap + static_cast<int>(i / columns) * (panel_height + kGap));
    DrawPanel(canvas, origin, image_height, sensors[i], magnification);
  }
  return canvas;
}

}  // namespace hdr3d::calib

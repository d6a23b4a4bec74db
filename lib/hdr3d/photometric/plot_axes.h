#pragma once
// Axes for the diagnostic plots (response curves, comparagrams): a frame around the plot area,
// ticks at round values with their numbers, and the axis labels. Internal to lib/.

#include <opencv2/core/mat.hpp>
#include <string>

namespace hdr3d {

struct PlotAxis {
  double lo = 0, hi = 1;  // the values at the area's left/bottom and right/top edges
  bool log10 = false;     // ticks at decades (lo, hi > 0)
  std::string label;
};

// Draws on `picture` (8-bit BGR): the frame of `area`, ticks and numbers below (x) and left of
// (y) it, and on the right edge for `y_right` when it has a label; the labels outside. The plot
// itself is the caller's, inside `area`.
void DrawPlotAxes(cv::Mat& picture, const cv::Rect& area, const PlotAxis& x, const PlotAxis& y,
                  const PlotAxis& y_right = {});

}  // namespace hdr3d

// The diagnostic plots' axes: ticks at round values where the values fall, on linear and log
// axes; the response and comparagram pictures carry them.

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/core.hpp>

#include "hdr3d/photometric/comparagram.h"
#include "hdr3d/photometric/plot_axes.h"
#include "hdr3d/photometric/response_estimation.h"

namespace hdr3d {
namespace {

bool Ink(const cv::Mat& picture, int x, int y) {
  const cv::Vec3b p = picture.at<cv::Vec3b>(y, x);
  return p[0] < 128 && p[1] < 128 && p[2] < 128;
}

TEST(PlotAxes, TicksFallOnTheirValues) {
  cv::Mat picture(400, 640, CV_8UC3, cv::Scalar(255, 255, 255));
  const cv::Rect area(80, 20, 501, 301);
  DrawPlotAxes(picture, area, {0, 250, false, "x"}, {0.01, 1, true, "y"});
  const int bottom = area.y + area.height - 1;
  // x: ticks every 50 (about 8 wanted over 250: step 50 of 1, 2, 5 x 10^k), 2 px per unit.
  for (int v = 0; v <= 250; v += 50) {
    EXPECT_TRUE(Ink(picture, area.x + 2 * v, bottom + 3)) << v;
    if (v < 250) {
      EXPECT_FALSE(Ink(picture, area.x + 2 * v + 50, bottom + 3)) << v + 25;
    }
  }
  // y: decades 0.01, 0.1, 1 at halves of the height, with 2 and 5 between (few decades).
  for (int d = 0; d <= 2; ++d) EXPECT_TRUE(Ink(picture, area.x - 3, bottom - d * 150)) << d;
  for (double m : {2.0, 5.0}) {
    EXPECT_TRUE(
        Ink(picture, area.x - 3, bottom - static_cast<int>(std::lround(150 * std::log10(m)))))
        << m;
  }
  EXPECT_FALSE(Ink(picture, area.x - 3, bottom - 75));  // 10^-1.5 is no tick
}

TEST(PlotAxes, ResponseAndComparagramPicturesHaveAxes) {
  Response r = Response::Linear(8, 3);
  const cv::Mat response = DrawResponse(r);
  ASSERT_EQ(response.type(), CV_8UC3);
  // Numbers left of the plot (x < 84) and below it: ink there.
  EXPECT_GT(cv::countNonZero(response(cv::Rect(0, 34, 80, 340)).reshape(1) < 128), 100);
  EXPECT_GT(cv::countNonZero(response(cv::Rect(84, 390, 550, 45)).reshape(1) < 128), 100);
  Comparagram c;
  c.bins = 256;
  c.max_value = 255;
  c.counts = {cv::Mat1d(256, 256, 0.0)};
  for (int i = 0; i < 256; ++i) c.counts[0](i / 2, i) = 10;
  const cv::Mat cg = DrawComparagram(c, 0, std::vector<double>(256, 0.0));
  EXPECT_GT(cg.cols, 512);
  EXPECT_GT(cv::countNonZero(cg(cv::Rect(0, 34, 80, 512)).reshape(1) < 128), 100);
}

}  // namespace
}  // namespace hdr3d

#pragma once
// How much of a display image is clipped: the test of a camera image (or a tonemapped render)
// for lost highlights and shadows.

#include <opencv2/core/mat.hpp>

namespace hdr3d {

// How much of an 8-bit display image (CV_8UC3 or CV_8UC1) is clipped, over the pixels `mask`
// selects (CV_8UC1 of the same size; empty = all pixels): with `all_channels` false the fraction
// with any channel at 0 or 255 (the usual test for a camera image: that channel lost
// information), with true the fraction washed out to pure white or pure black (every channel at
// 255, or every channel at 0). 0 when the mask selects nothing.
double ClippedFraction(const cv::Mat& image, const cv::Mat& mask, bool all_channels = false);

}  // namespace hdr3d

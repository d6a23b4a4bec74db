#include "hdr3d/photometric/clipping.h"

#include <opencv2/core.hpp>

#include "hdr3d/core/error.h"

namespace hdr3d {

double ClippedFraction(const cv::Mat& image, const cv::Mat& mask, bool all_channels) {
  if (image.depth() != CV_8U || (image.channels() != 1 && image.channels() != 3)) {
    throw InputError("image", "ClippedFraction needs an 8-bit, 1- or 3-channel image");
  }
  if (!mask.empty() && (mask.type() != CV_8UC1 || mask.size() != image.size())) {
    throw InputError("mask", "must be 8-bit, one channel, the image's size");
  }
  const int channels = image.channels();
  size_t selected = 0, clipped = 0;
  for (int y = 0; y < image.rows; ++y) {
    const uint8_t* p = image.ptr<uint8_t>(y);
    const uint8_t* m = mask.empty() ? nullptr : mask.ptr<uint8_t>(y);
    for (int x = 0; x < image.cols; ++x, p += channels) {
      if (m != nullptr && m[x] == 0) continue;
      ++selected;
      int low = 0, high = 0;
      for (int c = 0; c < channels; ++c) {
        low += p[c] == 0;
        high += p[c] == 255;
      }
      clipped += all_channels ? (low == channels || high == channels) : (low + high > 0);
    }
  }
  return selected > 0 ? static_cast<double>(clipped) / selected : 0.0;
}

}  // namespace hdr3d

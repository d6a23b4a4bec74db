// White balance of a response (response_estimation.h): grey-world or grey-card gains, applied to
// f^-1.

#include <cmath>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "hdr3d/core/error.h"
#include "hdr3d/photometric/response_estimation.h"

namespace hdr3d {

std::vector<double> WhiteBalanceGains(const cv::Mat& light, const cv::Mat1f& certainty,
                                      const cv::Rect& patch) {
  if (light.empty() || light.depth() != CV_32F || light.channels() != 3) {
    throw InputError("white balance", "needs a 3-channel radiance image");
  }
  const cv::Rect all(0, 0, light.cols, light.rows);
  const cv::Rect area = patch.area() > 0 ? (patch & all) : all;
  if (area.area() <= 0) throw InputError("--grey-patch", "lies outside the image");
  // Geometric means of each channel over the area's certain pixels (grey-world over the whole
  // image; a grey card's patch: its own mean), then gains making them equal, green kept.
  double sum[3] = {0, 0, 0};
  long long n = 0;
  for (int y = area.y; y < area.y + area.height; ++y) {
    const cv::Vec3f* q = light.ptr<cv::Vec3f>(y);
    for (int x = area.x; x < area.x + area.width; ++x) {
      if (!certainty.empty() && !(certainty(y, x) > 0)) continue;
      const cv::Vec3f v = q[x];
      if (!(v[0] > 0 && v[1] > 0 && v[2] > 0)) continue;
      for (int c = 0; c < 3; ++c) sum[c] += std::log(v[c]);
      ++n;
    }
  }
  if (n == 0) throw InputError("white balance", "no certain pixel with light in every channel");
  // B G R in memory; gains in R G B order.
  const double mean_b = sum[0] / n, mean_g = sum[1] / n, mean_r = sum[2] / n;
  return {std::exp(mean_g - mean_r), 1.0, std::exp(mean_g - mean_b)};
}

void ApplyWhiteBalance(Response* response, const std::vector<double>& gains,
                       const std::string& method) {
  if (static_cast<int>(gains.size()) != response->channels()) {
    throw InputError("white balance", "needs one gain per channel");
  }
  for (int c = 0; c < response->channels(); ++c) {
    if (!(gains[c] > 0) || !std::isfinite(gains[c])) {
      throw InputError("white balance", "gains must be finite and > 0");
    }
    for (float& v : response->inverse[c]) v = static_cast<float>(v * gains[c]);
  }
  if (response->white_balance_gains.empty()) {
    response->white_balance_gains = gains;
  } else {
    for (int c = 0; c < response->channels(); ++c) response->white_balance_gains[c] *= gains[c];
  }
  response->white_balance = method;
}

}  // namespace hdr3d

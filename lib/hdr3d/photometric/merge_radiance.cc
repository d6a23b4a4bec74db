#include "hdr3d/photometric/merge_radiance.h"

#include <algorithm>
#include <cmath>
#include <opencv2/core.hpp>

#include "hdr3d/core/error.h"

namespace hdr3d {

RadianceImage MergeRadiance(const std::vector<cv::Mat>& images,
                            const std::vector<double>& exposures, const Response& response) {
  if (images.empty() || images.size() != exposures.size()) {
    throw InputError("images", "need one exposure per image, at least one image");
  }
  const cv::Mat& first = images[0];
  const int channels = first.channels();
  if ((first.depth() != CV_8U && first.depth() != CV_16U) || (channels != 1 && channels != 3)) {
    throw InputError("images", "must be 8- or 16-bit with 1 or 3 channels");
  }
  if (response.channels() != channels) {
    throw InputError("--response", "has " + std::to_string(response.channels()) +
                                       " channel(s), the images " + std::to_string(channels));
  }
  for (size_t i = 0; i < images.size(); ++i) {
    if (images[i].size() != first.size() || images[i].type() != first.type()) {
      throw InputError("images", "image " + std::to_string(i) + " differs in size or type");
    }
    if (!std::isfinite(exposures[i]) || !(exposures[i] > 0)) {
      throw InputError("exposures", "exposure " + std::to_string(i) + " must be finite and > 0");
    }
  }
  const size_t n = images.size();
  const int levels = response.levels();
  const double k_max = *std::max_element(exposures.begin(), exposures.end());
  // Per image and code: weight and weight * q, so a sample is two lookups.
  std::vector<std::vector<float>> wq(n * channels), w(n * channels), cert(n * channels);
  for (size_t i = 0; i < n; ++i) {
    for (int c = 0; c < channels; ++c) {
      const int rc = response.ChannelForBgrIndex(c);
      auto& a = w[i * channels + c];
      auto& b = wq[i * channels + c];
      auto& d = cert[i * channels + c];
      a.resize(levels);
      b.resize(levels);
      d.resize(levels);
      const double k = exposures[i];
      for (int p = 0; p < levels; ++p) {
        const double ct = response.certainty[rc][p];
        a[p] = static_cast<float>(ct * k * k);
        b[p] = static_cast<float>(ct * k * k * response.inverse[rc][p] / k);
        d[p] = static_cast<float>(ct * (k / k_max) * (k / k_max));
      }
    }
  }
  // Fallback order for fully clipped pixels: darkest exposure first for bright pixels.
  const size_t darkest = std::min_element(exposures.begin(), exposures.end()) - exposures.begin();
  const size_t brightest = std::max_element(exposures.begin(), exposures.end()) - exposures.begin();
  RadianceImage out;
  out.light.create(first.size(), channels == 3 ? CV_32FC3 : CV_32FC1);
  out.certainty.create(first.size());
  const bool wide = first.depth() == CV_16U;
  for (int y = 0; y < first.rows; ++y) {
    float* q = out.light.ptr<float>(y);
    float* oc = out.certainty[y];
    for (int x = 0; x < first.cols; ++x) {
      float pixel_cert = 0;
      for (int c = 0; c < channels; ++c) {
        float sw = 0, swq = 0, sc = 0;
        for (size_t i = 0; i < n; ++i) {
          const int idx = x * channels + c;
          const int code = wide ? images[i].ptr<uint16_t>(y)[idx] : images[i].ptr<uint8_t>(y)[idx];
          if (code >= levels) throw InputError("images", "code exceeds the response's bits");
          sw += w[i * channels + c][code];
          swq += wq[i * channels + c][code];
          sc += cert[i * channels + c][code];
        }
        if (sw > 0) {
          q[x * channels + c] = swq / sw;
        } else {
          // Clipped everywhere: a bound from the exposure nearest to unclipped.
          const int rc = response.ChannelForBgrIndex(c);
          const int idx = x * channels + c;
          const auto code_of = [&](size_t i) {
            return wide ? images[i].ptr<uint16_t>(y)[idx] : images[i].ptr<uint8_t>(y)[idx];
          };
          const size_t i = code_of(darkest) >= levels / 2 ? darkest : brightest;
          q[x * channels + c] = static_cast<float>(response.inverse[rc][code_of(i)] / exposures[i]);
        }
        pixel_cert += sc;
      }
      oc[x] = pixel_cert / channels;
    }
  }
  return out;
}

cv::Mat Tonemap(const RadianceImage& radiance, double key) {
  const cv::Mat& light = radiance.light;
  const int channels = light.channels();
  auto luminance = [&](const float* q) {
    return channels == 3 ? 0.0722 * q[0] + 0.7152 * q[1] + 0.2126 * q[2] : double(q[0]);
  };
  double sum_log = 0;
  long long n = 0;
  for (int y = 0; y < light.rows; ++y) {
    const float* q = light.ptr<float>(y);
    for (int x = 0; x < light.cols; ++x) {
      const double l = luminance(q + x * channels);
      if (l > 0) {
        sum_log += std::log(l);
        ++n;
      }
    }
  }
  const double scale = n > 0 ? key / std::exp(sum_log / n) : 1.0;
  cv::Mat out(light.size(), channels == 3 ? CV_8UC3 : CV_8UC1);
  for (int y = 0; y < light.rows; ++y) {
    const float* q = light.ptr<float>(y);
    uint8_t* o = out.ptr<uint8_t>(y);
    for (int x = 0; x < light.cols; ++x) {
      const double l = luminance(q + x * channels) * scale;
      const double ratio = l > 0 ? (l / (1 + l)) / l * scale : 0;
      for (int c = 0; c < channels; ++c) {
        const double v = std::clamp(q[x * channels + c] * ratio, 0.0, 1.0);
        const double s = v <= 0.0031308 ? 12.92 * v : 1.055 * std::pow(v, 1 / 2.4) - 0.055;
        o[x * channels + c] = static_cast<uint8_t>(std::lround(s * 255));
      }
    }
  }
  return out;
}

}  // namespace hdr3d

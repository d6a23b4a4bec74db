#pragma once
// Camera response (paper §II-C.2, §IV-A): a pixel value p = f(k * q), with q the light quantity,
// k the exposure (time x gain x ND transmission) and f the camera's response.

#include <string>
#include <vector>

namespace hdr3d {

// The inverse response f^-1 tabulated at every code value, per channel, with the certainty of
// each code (Mann & Picard: the derivative of the response, low near 0 and near saturation).
// One exposure's light estimate is q = f^-1(p) / k.
//
// Channels are 1 (grey, IR) or 3, in the order R, G, B (note: OpenCV images are B, G, R in
// memory; use ChannelForBgrIndex() when indexing with an OpenCV channel).
struct Response {
  int bits = 8;                               // code values 0 .. 2^bits - 1
  std::vector<std::vector<float>> inverse;    // [channel][code]: f^-1(code), relative units
  std::vector<std::vector<float>> certainty;  // [channel][code]: >= 0, relative units
  std::string method;                         // how it was obtained (provenance)

  int levels() const { return 1 << bits; }
  int channels() const { return static_cast<int>(inverse.size()); }
  // Maps an OpenCV channel index (B=0, G=1, R=2) of a 3-channel image to ours (R=0, G=1, B=2).
  int ChannelForBgrIndex(int bgr) const { return channels() == 3 ? 2 - bgr : 0; }

  // f^-1 of a linear camera with `channels` channels: f^-1(p) = p / (levels - 1), certainty 1
  // except 0 at code 0 and at the top code (clipped: the response's derivative vanishes there).
  static Response Linear(int bits, int channels);

  // Throws InputError naming `source` when: bits outside 1..16, a channel count other than 1 or
  // 3, a table of the wrong length, non-finite or negative values, or an inverse response that
  // decreases anywhere (a response is monotonic; fill unobserved codes before storing).
  void Validate(const std::string& source) const;
};

}  // namespace hdr3d

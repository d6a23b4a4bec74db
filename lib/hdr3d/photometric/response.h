#pragma once
// Camera response (paper §II-C.2, §IV-A): a pixel value p = f(k * q), with q the light quantity,
// k the exposure (time x gain x ND transmission) and f the camera's response.

#include <string>
#include <vector>

namespace hdr3d {

// The sensor noise behind a response, in the units of its f^-1: the variance of the linear value
// x = f^-1(p) of one sample is
//   var(x) = shot * x + read + relative * x^2 + width(p)^2 / 12
// (photon shot noise, read noise, a noise floor proportional to the signal, and the
// quantisation of code p, whose width in x follows from the table). Hasinoff et al. 2010;
// Granados et al. 2010. The relative term stands for what does not average out between
// exposures of one pixel and grows with the light: film grain, a scanner's or a demosaicker's
// error, small misregistration; it is 0 for an ideal sensor.
struct ResponseNoise {
  double shot = 0;      // >= 0: for a sensor whose full well is N electrons at x = x_top, x_top / N
  double read = 0;      // >= 0: variance of x with no light
  double relative = 0;  // >= 0: squared relative noise floor
  std::string source;   // where the values come from; empty = not known
  bool known() const { return !source.empty(); }
  double Variance(double x, double width) const {
    return shot * x + read + relative * x * x + width * width / 12;
  }
};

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
  ResponseNoise noise;                        // optional: the sensor's noise in f^-1 units
  std::string normalisation;                  // optional: how the scale of f^-1 was fixed
  // Optional white balance (R G B or one gain): already multiplied into `inverse`; recorded so
  // that it can be undone. Empty = none applied.
  std::vector<double> white_balance_gains;
  std::string white_balance;  // how the gains were found (e.g. grey-world), empty = none
  // Optional: the codes the estimate observed, per channel, as runs [first, last] flattened
  // (first_1, last_1, first_2, last_2, ...). Empty = not recorded (e.g. a hand-made table).
  std::vector<std::vector<int>> observed_runs;

  int levels() const { return 1 << bits; }
  int channels() const { return static_cast<int>(inverse.size()); }
  // Maps an OpenCV channel index (B=0, G=1, R=2) of a 3-channel image to ours (R=0, G=1, B=2).
  int ChannelForBgrIndex(int bgr) const { return channels() == 3 ? 2 - bgr : 0; }

  // f^-1 of a linear camera with `channels` channels: f^-1(p) = p / (levels - 1), certainty 1
  // except 0 at code 0 and at the top code (clipped: the response's derivative vanishes there).
  static Response Linear(int bits, int channels);
  // A camera whose output is a standard transfer curve of the light (an ordinary 8-bit JPEG or
  // PNG): f^-1 decodes the curve, sRGB (IEC 61966-2-1) or Rec. 709 (ITU-R BT.709's OETF),
  // f^-1 = 1 at the top code; certainty LogSlopeCertainty's (the response's slope in the log
  // domain, dp/d(ln q), the rule FinishResponse applies to estimated responses).
  static Response Srgb(int bits, int channels);
  static Response Rec709(int bits, int channels);

  // The noise model a merge uses: `noise` when known, else a nominal consumer sensor (a full
  // well of 5000 electrons at the top code's value, 5 electrons of read noise).
  ResponseNoise EffectiveNoise() const;
  // The width in x of code p of channel c: half the distance between its neighbours' f^-1 (one
  // side at the ends).
  double CodeWidth(int c, int p) const;
  // The clip level of channel c: f^-1 at the top code.
  double ClipLevel(int c) const { return inverse[c].back(); }

  // Throws InputError naming `source` when: bits outside 1..16, a channel count other than 1 or
  // 3, a table of the wrong length, non-finite or negative values, or an inverse response that
  // decreases anywhere (a response is monotonic; fill unobserved codes before storing), negative
  // or non-finite noise, non-positive gains, or observed runs out of range or out of order.
  void Validate(const std::string& source) const;
};

}  // namespace hdr3d

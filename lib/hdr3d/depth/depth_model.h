#pragma once
// The depth sensor's distance response and certainty (paper §III-B, eq. 6-7).

#include <cstdint>
#include <string>

namespace hdr3d {

// How raw depth codes become distances and how certain each distance is.
//
// Distances are the Z coordinate in the depth sensor's frame, in metres (what Kinect-style
// sensors and TUM/OpenNI depth images report), not the Euclidean range along the ray.
struct DepthModel {
  enum class Encoding {
    kDisparity,  // raw disparity d: r = 1 / (alpha * d + beta)  (eq. 6)
    kMetric,     // raw code / units_per_metre = r (1000: OpenNI millimetres, 5000: TUM)
  };
  enum class CertaintyModel {
    kPaper,            // c(r) = -1 / (alpha * r^2) = |dg/dr|, g the distance->disparity map (eq. 7)
    kInverseVariance,  // c(r) = 1 / sigma(r)^2 with sigma(r) = sigma_at_1m_m * r^2 (quadratic
                       // noise)
  };

  Encoding encoding = Encoding::kDisparity;
  CertaintyModel certainty_model = CertaintyModel::kPaper;
  double alpha = -0.0030711016;   // 1/(m * code), disparity only; a per-camera calibration result
  double beta = 3.3309495161;     // 1/m, disparity only
  double units_per_metre = 1000;  // metric only
  uint32_t invalid_code = 2047;   // raw code meaning "no depth" (Kinect 2047; metric sensors 0)
  double r_min_m = 0.3;           // eq. 7: certainty is 0 outside [r_min, r_max]
  double r_max_m = 5.3;
  double sigma_at_1m_m = 0.0015;  // inverse-variance model: noise standard deviation at 1 m

  // The paper's Kinect model: alpha, beta of eq. 6, r in [0.3, 5.3] m, certainty eq. 7.
  static DepthModel KinectDisparity();
  // 16-bit depth in millimetres (OpenNI, Kinect through libfreenect2, RealSense at 1 mm units).
  static DepthModel MetricMillimetres();
  // TUM RGB-D: 16-bit depth, 5000 codes per metre.
  static DepthModel MetricTum();
  // NYU Depth v2's raw Kinect disparity as its toolbox (depth_rel2depth_abs) and Open3D decode
  // it: r = 351.3 / (1092.5 - d), i.e. alpha = -1/351.3, beta = 1092.5/351.3; 2047 = no depth;
  // 0.3-10 m (the toolbox's maxDepth); certainty eq. 7.
  static DepthModel NyuDisparity();
  // The model called `name`: "kinect" (KinectDisparity), "mm" (MetricMillimetres), "tum"
  // (MetricTum), "nyu" (NyuDisparity). Throws InputError naming `option` otherwise.
  static DepthModel Preset(const std::string& name, const std::string& option);

  // Raw code -> Z in metres, or 0 when the code is invalid, behind the model's pole, or outside
  // [r_min_m, r_max_m].
  float DistanceM(uint32_t raw) const;
  // Certainty of a distance (eq. 7 or inverse variance); 0 for r outside [r_min_m, r_max_m].
  float Certainty(float r_m) const;
  // Distance -> raw disparity code (eq. 6 inverted: g(r) = (1/r - beta) / alpha), real-valued.
  double DisparityForDistance(double r_m) const { return (1.0 / r_m - beta) / alpha; }

  // The noise model: one distance estimate's standard deviation is sigma(r) = s * r^2 (metres),
  //   disparity models: s = disparity_sigma_codes * |alpha|, since |dr/dd| = |alpha| r^2 (eq. 6)
  //                     and a disparity code is off by disparity_sigma_codes RMS (noise and
  //                     quantisation);
  //   metric models:    s = sigma_at_1m_m.
  // Every stage that compares two estimates (the surface guard of eq. 8, the temporal filter,
  // hole filling) takes sigma from here.
  double SigmaAt1mM(double disparity_sigma_codes) const;
  double DistanceSigmaM(double r_m, double disparity_sigma_codes) const {
    return SigmaAt1mM(disparity_sigma_codes) * r_m * r_m;
  }
  // Certainty <-> position uncertainty e (metres, one standard deviation), in this model's
  // certainty units:
  //   paper certainty c = -1/(alpha r^2) = |dg/dr| (eq. 7):  e = disparity_sigma_codes / c
  //   inverse variance c = 1/sigma^2:                       e = 1 / sqrt(c)
  // SigmaFromCertaintyM returns +inf for c <= 0 (no information); CertaintyFromSigma inverts it.
  double SigmaFromCertaintyM(double certainty, double disparity_sigma_codes) const;
  double CertaintyFromSigma(double sigma_m, double disparity_sigma_codes) const;

  // One-line description for provenance, e.g. "disparity alpha=-0.0030711016 beta=3.3309495161
  // invalid=2047 r=[0.3,5.3]m certainty=paper".
  std::string Describe() const;

  // Throws InputError naming `source`: non-finite values; alpha >= 0 with the paper certainty
  // (eq. 7 needs alpha < 0 for a positive certainty); units_per_metre <= 0; r_min_m < 0 or
  // r_min_m >= r_max_m; sigma_at_1m_m <= 0 with the inverse-variance certainty.
  void Validate(const std::string& source) const;
};

const char* ToString(DepthModel::Encoding encoding);
const char* ToString(DepthModel::CertaintyModel model);

}  // namespace hdr3d

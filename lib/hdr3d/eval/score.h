#pragma once
// Ground-truth scoring: how far an estimate (depth map, radiance image, rig, response, point
// cloud) is from the truth it should reproduce. Pure functions: no file I/O, no printing.
//
// Conventions shared by every score:
// - Errors are estimate - truth; "abs" errors are |estimate - truth|.
// - Percentiles (median, p90) interpolate linearly between order statistics: the q-quantile of
//   n sorted values v[0..n-1] is v at position q * (n - 1) (numpy's default).
// - A metric over an empty set is undefined and is quiet NaN (null in a JSON report); the counts
//   next to it say why.
// - Both inputs are validated first (their Validate()); an invalid one throws InputError naming
//   "estimate" or "truth" (a tool re-labels it with the file name).

#include <array>
#include <opencv2/core/mat.hpp>
#include <string>
#include <vector>

#include "hdr3d/camera/rig.h"
#include "hdr3d/cloud/point_cloud7.h"
#include "hdr3d/depth/depth_map.h"
#include "hdr3d/photometric/radiance_image.h"
#include "hdr3d/photometric/response.h"

namespace hdr3d {

// ---- Depth ----------------------------------------------------------------------------------

struct DepthScore {
  long long truth_pixels = 0;     // pixels (in the mask) where the truth has depth (Z > 0)
  long long joint_pixels = 0;     // of those, pixels where the estimate has depth too
  long long spurious_pixels = 0;  // pixels where the estimate has depth but the truth has none
  double coverage = 0;            // joint_pixels / truth_pixels, in [0, 1]
  // Over the joint pixels, err = Z_estimate - Z_truth in metres:
  double mean_error_m = 0;        // mean err (signed: > 0 means the estimate is too far), m
  double mean_abs_error_m = 0;    // mean |err|, m
  double median_abs_error_m = 0;  // median |err|, m
  double rmse_m = 0;              // sqrt(mean err^2), m
  double p90_abs_error_m = 0;     // 90th percentile of |err|, m
  double outlier_fraction = 0;    // fraction of joint pixels with |err| > outlier_m, in [0, 1]
  double outlier_m = 0;           // the threshold used, m
};

// Compares two depth maps of the same sensor pixel by pixel, over the pixels where `mask` is
// non-zero (an empty mask selects every pixel; else CV_8UC1 of the maps' size): e.g. synth's
// gt/<camera>.measurable.png, the pixels structured light can measure at all. Throws InputError
// when the sizes differ, when outlier_m is not finite or < 0, or when the truth has no valid
// pixel in the mask.
DepthScore ScoreDepth(const DepthMap& estimate, const DepthMap& truth, double outlier_m = 0.05,
                      const cv::Mat1b& mask = cv::Mat1b());

// ---- Radiance -------------------------------------------------------------------------------

struct RadianceScore {
  // The global scale s that best maps the estimate onto the truth, s * q_estimate ~ q_truth
  // (light is relative, so this scale is not an error): s = exp(median of ln(q_truth /
  // q_estimate)) over the samples used. An estimate 3.7 times too bright gives s = 1 / 3.7.
  double scale = 0;
  // Residuals r = ln(q_truth) - ln(s * q_estimate), natural log, all channels pooled:
  double log_rmse = 0;              // sqrt(mean r^2); 0.01 is about 1% relative error
  double median_abs_log_error = 0;  // median |r|
  long long pixels_used = 0;        // pixels with at least one channel sample used
  long long samples_used = 0;       // (pixel, channel) samples used
};

// Compares two radiance images of the same size and channel count. A (pixel, channel) sample is
// used where `mask` is non-zero (an empty mask selects every pixel; else CV_8UC1 of the image
// size), the estimate's certainty is > 0, and both lights are > 0. Throws InputError when the
// sizes, channel counts or the mask do not fit.
RadianceScore ScoreRadiance(const RadianceImage& estimate, const RadianceImage& truth,
                            const cv::Mat1b& mask = cv::Mat1b());

// ---- Rig ------------------------------------------------------------------------------------

struct SensorScore {
  // |estimate - truth| of the intrinsics, pixels.
  double dfx_px = 0, dfy_px = 0, dcx_px = 0, dcy_px = 0, dskew_px = 0;
  // |estimate - truth| of k1 k2 p1 p2 k3 (unitless), in that order.
  std::array<double, 5> ddistortion = {0, 0, 0, 0, 0};
};

// The difference between two poses A (estimate) and B (truth) of the same transform.
struct PoseScore {
  double rotation_error_deg = 0;   // angle of R_A^T * R_B, degrees, in [0, 180]
  double translation_error_m = 0;  // |t_A - t_B|, metres
};

struct RigCameraScore {
  std::string name;
  SensorScore colour, depth;
  PoseScore colour_from_depth, ref_from_depth;
};

struct RigScore {
  std::vector<RigCameraScore> cameras;  // in rig order
  // The largest pose errors over all cameras and both poses.
  double max_rotation_error_deg = 0;
  double max_translation_error_m = 0;
};

// Compares two rigs camera by camera (same order, same names). Throws InputError when the camera
// counts or names differ, or a sensor's image size differs (pixel errors would be meaningless).
RigScore ScoreRig(const Rig& estimate, const Rig& truth);

// ---- Response -------------------------------------------------------------------------------

struct ResponseChannelScore {
  // Relative errors e(p) = g_est(p) / g_true(p) - 1 of the normalised inverse responses
  // g(p) = f^-1(p) / f^-1(middle code), unitless (0.01 = 1%):
  double rms_relative_error = 0;  // sqrt(mean e^2) over the codes used
  double max_relative_error = 0;  // max |e| over the codes used
  // Errors in units of f^-1 at the middle code, d(p) = g_est(p) - g_true(p): the figure that
  // stays meaningful near code 0, where g_true ~ 0 makes relative errors explode.
  double rms_normalised_error = 0;
  double max_normalised_error = 0;
  long long codes_used = 0;
};

struct ResponseScore {
  int middle_code = 0;                         // the code where both are normalised to 1
  std::vector<ResponseChannelScore> channels;  // R, G, B (or one for grey/IR)
  double rms_relative_error = 0;               // sqrt(mean e^2), all channels pooled
  double max_relative_error = 0;               // max |e| over all channels
  double rms_normalised_error = 0;             // sqrt(mean d^2), all channels pooled
  double max_normalised_error = 0;             // max |d| over all channels
  long long codes_used = 0;                    // all channels
};

// Compares two inverse responses up to their arbitrary scale: each channel of each is divided
// by its value at the middle code 2^(bits-1). Codes used: observed (when `observed` is given:
// one flag per code, true = the estimator saw that code), not code 0, not the top code, and with
// g_true(p) > 0. Throws InputError when the bits or channel counts differ, `observed` has the
// wrong length, or f^-1 at the middle code is 0.
ResponseScore ScoreResponse(const Response& estimate, const Response& truth,
                            const std::vector<bool>* observed = nullptr);

// ---- Point cloud ----------------------------------------------------------------------------

struct CloudScore {
  long long estimate_points = 0, truth_points = 0;
  double threshold_m = 0;  // the distance threshold used, metres
  // Distance from each estimate point to its nearest truth point, metres:
  double accuracy_median_m = 0;
  double accuracy_mean_m = 0;
  // Fraction of truth points with an estimate point within threshold_m (distance <= threshold).
  double completeness = 0;
  // Fraction of estimate points with a truth point within threshold_m.
  double precision = 0;
  // Harmonic mean of precision and completeness (0 when both are 0).
  double f_score = 0;
  // Light, over the estimate points with light_certainty > 0 whose nearest truth point is within
  // threshold_m: e = ln(Y_est / (scale * Y_true)) of the luminance Y = 0.2126 R + 0.7152 G +
  // 0.0722 B, with `light_scale` = exp(median of ln(Y_est / Y_true)) fitted (q has one unknown
  // global scale; 1 when the response is the true one). Points with Y_true <= 0 or Y_est <= 0
  // are not scored. NaN when nothing is scored.
  long long light_points = 0;
  double light_scale = 0;
  double light_log_median_abs = 0;
  double light_log_p90_abs = 0;
  double light_within_5pc = 0;  // fraction with |e| <= ln(1.05)
};

// Compares two point clouds by nearest neighbours in 3-D (positions only; light is not scored).
// Exact nearest neighbours through KD-trees (nanoflann), queried in parallel on OpenCV's thread
// pool (the result does not depend on the thread count): 300k x 300k points take about 0.6 s on
// one core of the project's 2-core machine, 0.3 s on both.
// Throws InputError when threshold_m is not finite or <= 0, or the truth is empty; an empty
// estimate scores completeness 0 and NaN accuracy and precision.
CloudScore ScoreCloud(const PointCloud7& estimate, const PointCloud7& truth,
                      double threshold_m = 0.01);

// Duplicated surfaces: the fraction of points whose nearest point with a different camera_id is
// closer than `distance_m` (0 when the cloud has one camera id only). After a merge, a surface
// seen by two cameras should be there once, so this should be near 0; the plain union of two
// clouds of the same surface scores near 1 for a distance of about the sample spacing.
double CrossCameraDuplicateFraction(const PointCloud7& cloud, double distance_m);

}  // namespace hdr3d

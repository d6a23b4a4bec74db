#include "hdr3d/eval/score.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <opencv2/core/utility.hpp>

#include "hdr3d/cloud/packed_points.h"
#include "hdr3d/core/error.h"

namespace hdr3d {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string SizeText(const cv::Mat& m) {
  return std::to_string(m.cols) + "x" + std::to_string(m.rows);
}

// The q-quantile of `values` (linear interpolation between order statistics, numpy's default);
// NaN when empty. Reorders `values`.
double Quantile(std::vector<double>* values, double q) {
  std::vector<double>& v = *values;
  if (v.empty()) return kNaN;
  const double pos = q * static_cast<double>(v.size() - 1);
  const size_t lo = static_cast<size_t>(std::floor(pos));
  std::nth_element(v.begin(), v.begin() + lo, v.end());
  const double a = v[lo];
  if (lo + 1 >= v.size()) return a;
  const double b = *std::min_element(v.begin() + lo + 1, v.end());
  return a + (pos - static_cast<double>(lo)) * (b - a);
}

double Mean(const std::vector<double>& v) {
  if (v.empty()) return kNaN;
  double sum = 0;
  for (double x : v) sum += x;
  return sum / static_cast<double>(v.size());
}

double RootMeanSquare(const std::vector<double>& v) {
  if (v.empty()) return kNaN;
  double sum = 0;
  for (double x : v) sum += x * x;
  return std::sqrt(sum / static_cast<double>(v.size()));
}

double MaxAbs(const std::vector<double>& v) {
  if (v.empty()) return kNaN;
  double m = 0;
  for (double x : v) m = std::max(m, std::abs(x));
  return m;
}

SensorScore ScoreSensor(const CameraModel& estimate, const CameraModel& truth,
                        const std::string& field) {
  const Intrinsics& e = estimate.intrinsics();
  const Intrinsics& t = truth.intrinsics();
  if (e.width != t.width || e.height != t.height) {
    throw InputError("estimate", field,
                     "image size " + std::to_string(e.width) + "x" + std::to_string(e.height) +
                         " differs from the truth's " + std::to_string(t.width) + "x" +
                         std::to_string(t.height));
  }
  SensorScore s;
  s.dfx_px = std::abs(e.fx - t.fx);
  s.dfy_px = std::abs(e.fy - t.fy);
  s.dcx_px = std::abs(e.cx - t.cx);
  s.dcy_px = std::abs(e.cy - t.cy);
  s.dskew_px = std::abs(e.skew - t.skew);
  const auto de = estimate.distortion().AsArray();
  const auto dt = truth.distortion().AsArray();
  for (size_t i = 0; i < de.size(); ++i) s.ddistortion[i] = std::abs(de[i] - dt[i]);
  return s;
}

PoseScore ScorePose(const Pose& estimate, const Pose& truth) {
  // The angle of D = R_est^T R_true from sin and cos together, accurate at every angle (acos of
  // the trace alone loses half the digits near 0).
  const Eigen::Matrix3d d = estimate.rotation.transpose() * truth.rotation;
  const Eigen::Vector3d axis_sin(d(2, 1) - d(1, 2), d(0, 2) - d(2, 0), d(1, 0) - d(0, 1));
  const double angle = std::atan2(0.5 * axis_sin.norm(), 0.5 * (d.trace() - 1.0));
  PoseScore s;
  s.rotation_error_deg = angle * 180.0 / M_PI;
  s.translation_error_m = (estimate.translation - truth.translation).norm();
  return s;
}

// For every point of `queries`, the Euclidean distance (metres, computed in double) to its
// nearest point of `reference` (which must not be empty). Queries run in parallel through
// OpenCV's thread pool; each writes only its own slot, so the result does not depend on it.
std::vector<double> NearestDistances(const PackedPoints& queries, const PackedPoints& reference,
                                     std::vector<uint32_t>* nearest = nullptr) {
  PackedKdTree tree(3, reference, nanoflann::KDTreeSingleIndexAdaptorParams(10));
  std::vector<double> distances(queries.size());
  if (nearest) nearest->assign(queries.size(), 0);
  constexpr int kBlock = 4096;
  const int blocks = static_cast<int>((queries.size() + kBlock - 1) / kBlock);
  cv::parallel_for_(cv::Range(0, blocks), [&](const cv::Range& range) {
    for (int b = range.start; b < range.end; ++b) {
      const size_t end = std::min(queries.size(), size_t{kBlock} * (b + 1));
      for (size_t i = size_t{kBlock} * b; i < end; ++i) {
        uint32_t index = 0;
        float distance_sq = 0;
        const float* q = queries.at(i);
        tree.knnSearch(q, 1, &index, &distance_sq);
        const float* r = reference.at(index);
        const double dx = double{q[0]} - r[0], dy = double{q[1]} - r[1], dz = double{q[2]} - r[2];
        distances[i] = std::sqrt(dx * dx + dy * dy + dz * dz);
        if (nearest) (*nearest)[i] = index;
      }
    }
  });
  return distances;
}

}  // namespace

DepthScore ScoreDepth(const DepthMap& estimate, const DepthMap& truth, double outlier_m,
                      const cv::Mat1b& mask) {
  estimate.Validate("estimate");
  truth.Validate("truth");
  if (!std::isfinite(outlier_m) || outlier_m < 0) {
    throw InputError("outlier_m", "must be a finite distance >= 0 metres");
  }
  if (estimate.depth_m.size() != truth.depth_m.size()) {
    throw InputError("estimate", "size " + SizeText(estimate.depth_m) +
                                     " differs from the truth's " + SizeText(truth.depth_m));
  }
  if (!mask.empty() && mask.size() != truth.depth_m.size()) {
    throw InputError(
        "mask", "size " + SizeText(mask) + " differs from the maps' " + SizeText(truth.depth_m));
  }
  DepthScore s;
  s.outlier_m = outlier_m;
  std::vector<double> errors;
  for (int y = 0; y < truth.depth_m.rows; ++y) {
    const float* e = estimate.depth_m[y];
    const float* t = truth.depth_m[y];
    const uint8_t* m = mask.empty() ? nullptr : mask[y];
    for (int x = 0; x < truth.depth_m.cols; ++x) {
      if (m && m[x] == 0) continue;
      if (t[x] > 0) {
        ++s.truth_pixels;
        if (e[x] > 0) errors.push_back(double{e[x]} - double{t[x]});
      } else if (e[x] > 0) {
        ++s.spurious_pixels;
      }
    }
  }
  if (s.truth_pixels == 0) {
    throw InputError("truth", "Z",
                     mask.empty() ? "has no valid depth to score against"
                                  : "has no valid depth inside the mask to score against");
  }
  s.joint_pixels = static_cast<long long>(errors.size());
  s.coverage = static_cast<double>(s.joint_pixels) / static_cast<double>(s.truth_pixels);
  s.mean_error_m = Mean(errors);
  s.rmse_m = RootMeanSquare(errors);
  long long outliers = 0;
  for (double& err : errors) {
    err = std::abs(err);
    if (err > outlier_m) ++outliers;
  }
  s.mean_abs_error_m = Mean(errors);
  s.outlier_fraction =
      errors.empty() ? kNaN : static_cast<double>(outliers) / static_cast<double>(errors.size());
  s.median_abs_error_m = Quantile(&errors, 0.5);
  s.p90_abs_error_m = Quantile(&errors, 0.9);
  return s;
}

RadianceScore ScoreRadiance(const RadianceImage& estimate, const RadianceImage& truth,
                            const cv::Mat1b& mask) {
  estimate.Validate("estimate");
  truth.Validate("truth");
  if (estimate.light.size() != truth.light.size()) {
    throw InputError("estimate", "size " + SizeText(estimate.light) + " differs from the truth's " +
                                     SizeText(truth.light));
  }
  if (estimate.light.channels() != truth.light.channels()) {
    throw InputError("estimate", std::to_string(estimate.light.channels()) +
                                     " channel(s) but the truth has " +
                                     std::to_string(truth.light.channels()));
  }
  if (!mask.empty() && mask.size() != truth.light.size()) {
    throw InputError(
        "mask", "size " + SizeText(mask) + " differs from the images' " + SizeText(truth.light));
  }
  const int channels = truth.light.channels();
  std::vector<double> log_ratios;  // ln(q_truth / q_estimate) per sample used
  RadianceScore s;
  for (int y = 0; y < truth.light.rows; ++y) {
    const float* e = estimate.light.ptr<float>(y);
    const float* t = truth.light.ptr<float>(y);
    const float* c = estimate.certainty[y];
    const uint8_t* m = mask.empty() ? nullptr : mask[y];
    for (int x = 0; x < truth.light.cols; ++x) {
      if ((m && m[x] == 0) || !(c[x] > 0)) continue;
      bool used = false;
      for (int k = 0; k < channels; ++k) {
        const double qe = e[x * channels + k], qt = t[x * channels + k];
        if (qe > 0 && qt > 0) {
          log_ratios.push_back(std::log(qt) - std::log(qe));
          used = true;
        }
      }
      if (used) ++s.pixels_used;
    }
  }
  s.samples_used = static_cast<long long>(log_ratios.size());
  if (log_ratios.empty()) {
    s.scale = s.log_rmse = s.median_abs_log_error = kNaN;
    return s;
  }
  std::vector<double> work = log_ratios;
  const double log_scale = Quantile(&work, 0.5);
  s.scale = std::exp(log_scale);
  for (double& r : log_ratios) r -= log_scale;
  s.log_rmse = RootMeanSquare(log_ratios);
  for (double& r : log_ratios) r = std::abs(r);
  s.median_abs_log_error = Quantile(&log_ratios, 0.5);
  return s;
}

RigScore ScoreRig(const Rig& estimate, const Rig& truth) {
  estimate.Validate("estimate");
  truth.Validate("truth");
  if (estimate.cameras.size() != truth.cameras.size()) {
    throw InputError("estimate", "cameras",
                     "has " + std::to_string(estimate.cameras.size()) +
                         " camera(s) but the truth has " + std::to_string(truth.cameras.size()));
  }
  RigScore s;
  for (size_t i = 0; i < truth.cameras.size(); ++i) {
    const RigCamera& e = estimate.cameras[i];
    const RigCamera& t = truth.cameras[i];
    const std::string field = "cameras[" + std::to_string(i) + "]";
    if (e.name != t.name) {
      throw InputError("estimate", field + ".name",
                       "is '" + e.name + "' but the truth's is '" + t.name + "'");
    }
    RigCameraScore c;
    c.name = t.name;
    c.colour = ScoreSensor(e.colour, t.colour, field + ".colour");
    c.depth = ScoreSensor(e.depth, t.depth, field + ".depth");
    c.colour_from_depth = ScorePose(e.colour_from_depth, t.colour_from_depth);
    c.ref_from_depth = ScorePose(e.ref_from_depth, t.ref_from_depth);
    for (const PoseScore* p : {&c.colour_from_depth, &c.ref_from_depth}) {
      s.max_rotation_error_deg = std::max(s.max_rotation_error_deg, p->rotation_error_deg);
      s.max_translation_error_m = std::max(s.max_translation_error_m, p->translation_error_m);
    }
    s.cameras.push_back(c);
  }
  return s;
}

ResponseScore ScoreResponse(const Response& estimate, const Response& truth,
                            const std::vector<bool>* observed) {
  estimate.Validate("estimate");
  truth.Validate("truth");
  if (estimate.bits != truth.bits) {
    throw InputError("estimate", "bits",
                     "is " + std::to_string(estimate.bits) + " but the truth's is " +
                         std::to_string(truth.bits));
  }
  if (estimate.channels() != truth.channels()) {
    throw InputError("estimate", "channels",
                     "has " + std::to_string(estimate.channels()) +
                         " channel(s) but the truth has " + std::to_string(truth.channels()));
  }
  const int levels = truth.levels();
  if (observed && static_cast<int>(observed->size()) != levels) {
    throw InputError("observed", "has " + std::to_string(observed->size()) + " flags for " +
                                     std::to_string(levels) + " codes");
  }
  ResponseScore s;
  s.middle_code = levels / 2;
  std::vector<double> pooled, pooled_differences;
  for (int c = 0; c < truth.channels(); ++c) {
    const double e_mid = estimate.inverse[c][s.middle_code];
    const double t_mid = truth.inverse[c][s.middle_code];
    for (const auto& [name, mid] : {std::pair{"estimate", e_mid}, std::pair{"truth", t_mid}}) {
      if (!(mid > 0)) {
        throw InputError(name, "inverse",
                         "f^-1 of channel " + std::to_string(c) + " is 0 at the middle code " +
                             std::to_string(s.middle_code) + ": cannot normalise its scale");
      }
    }
    std::vector<double> errors, differences;
    for (int p = 1; p < levels - 1; ++p) {
      if (observed && !(*observed)[p]) continue;
      const double g_true = truth.inverse[c][p] / t_mid;
      if (!(g_true > 0)) continue;
      errors.push_back((estimate.inverse[c][p] / e_mid) / g_true - 1.0);
      differences.push_back(estimate.inverse[c][p] / e_mid - g_true);
    }
    ResponseChannelScore cs;
    cs.codes_used = static_cast<long long>(errors.size());
    cs.rms_relative_error = RootMeanSquare(errors);
    cs.max_relative_error = MaxAbs(errors);
    cs.rms_normalised_error = RootMeanSquare(differences);
    cs.max_normalised_error = MaxAbs(differences);
    s.channels.push_back(cs);
    pooled.insert(pooled.end(), errors.begin(), errors.end());
    pooled_differences.insert(pooled_differences.end(), differences.begin(), differences.end());
  }
  s.codes_used = static_cast<long long>(pooled.size());
  s.rms_relative_error = RootMeanSquare(pooled);
  s.max_relative_error = MaxAbs(pooled);
  s.rms_normalised_error = RootMeanSquare(pooled_differences);
  s.max_normalised_error = MaxAbs(pooled_differences);
  return s;
}

CloudScore ScoreCloud(const PointCloud7& estimate, const PointCloud7& truth, double threshold_m) {
  estimate.Validate("estimate");
  truth.Validate("truth");
  if (!std::isfinite(threshold_m) || threshold_m <= 0) {
    throw InputError("threshold_m", "must be a finite distance > 0 metres");
  }
  if (truth.points.empty()) throw InputError("truth", "has no points to score against");
  CloudScore s;
  s.estimate_points = static_cast<long long>(estimate.size());
  s.truth_points = static_cast<long long>(truth.size());
  s.threshold_m = threshold_m;
  if (estimate.points.empty()) {
    s.accuracy_median_m = s.accuracy_mean_m = s.precision = kNaN;
    s.completeness = s.f_score = 0;
    return s;
  }
  const PackedPoints est(estimate), tru(truth);
  std::vector<uint32_t> nearest_truth;
  std::vector<double> to_truth = NearestDistances(est, tru, &nearest_truth);
  std::vector<double> log_ratio;
  const auto luminance = [](const Point7& p) {
    return 0.2126 * p.light_r + 0.7152 * p.light_g + 0.0722 * p.light_b;
  };
  for (size_t i = 0; i < estimate.size(); ++i) {
    const Point7& p = estimate.points[i];
    if (!(p.light_certainty > 0) || to_truth[i] > threshold_m) continue;
    const double y_est = luminance(p), y_true = luminance(truth.points[nearest_truth[i]]);
    if (y_est > 0 && y_true > 0) log_ratio.push_back(std::log(y_est / y_true));
  }
  s.light_points = static_cast<long long>(log_ratio.size());
  if (log_ratio.empty()) {
    s.light_scale = s.light_log_median_abs = s.light_log_p90_abs = s.light_within_5pc = kNaN;
  } else {
    std::vector<double> sorted = log_ratio;
    const double log_scale = Quantile(&sorted, 0.5);
    s.light_scale = std::exp(log_scale);
    long long within = 0;
    for (double& e : log_ratio) {
      e = std::abs(e - log_scale);
      if (e <= std::log(1.05)) ++within;
    }
    s.light_within_5pc = static_cast<double>(within) / static_cast<double>(log_ratio.size());
    s.light_log_median_abs = Quantile(&log_ratio, 0.5);
    s.light_log_p90_abs = Quantile(&log_ratio, 0.9);
  }
  const std::vector<double> to_estimate = NearestDistances(tru, est);
  const auto within = [threshold_m](const std::vector<double>& d) {
    const auto n = std::count_if(d.begin(), d.end(), [&](double x) { return x <= threshold_m; });
    return static_cast<double>(n) / static_cast<double>(d.size());
  };
  s.precision = within(to_truth);
  s.completeness = within(to_estimate);
  s.f_score = s.precision + s.completeness > 0
                  ? 2 * s.precision * s.completeness / (s.precision + s.completeness)
                  : 0;
  s.accuracy_mean_m = Mean(to_truth);
  s.accuracy_median_m = Quantile(&to_truth, 0.5);
  return s;
}

double CrossCameraDuplicateFraction(const PointCloud7& cloud, double distance_m) {
  if (!std::isfinite(distance_m) || distance_m <= 0) {
    throw InputError("distance_m", "must be a finite distance > 0 metres");
  }
  std::vector<uint16_t> ids;
  for (const Point7& p : cloud.points) {
    if (std::find(ids.begin(), ids.end(), p.camera_id) == ids.end()) ids.push_back(p.camera_id);
  }
  if (ids.size() < 2) return 0;
  std::sort(ids.begin(), ids.end());
  // Per camera: its points, and the points of every other camera as the reference.
  std::vector<char> duplicate(cloud.size(), 0);
  for (uint16_t id : ids) {
    PointCloud7 own, others;
    std::vector<size_t> own_index;
    for (size_t i = 0; i < cloud.size(); ++i) {
      if (cloud.points[i].camera_id == id) {
        own.points.push_back(cloud.points[i]);
        own_index.push_back(i);
      } else {
        others.points.push_back(cloud.points[i]);
      }
    }
    const std::vector<double> d = NearestDistances(PackedPoints(own), PackedPoints(others));
    for (size_t j = 0; j < d.size(); ++j) duplicate[own_index[j]] = d[j] < distance_m;
  }
  const auto n = std::count(duplicate.begin(), duplicate.end(), 1);
  return cloud.size() ? static_cast<double>(n) / static_cast<double>(cloud.size()) : 0;
}

}  // namespace hdr3d

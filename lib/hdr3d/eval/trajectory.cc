#include "hdr3d/eval/trajectory.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "hdr3d/core/error.h"
#include "hdr3d/core/time_association.h"

namespace hdr3d {
namespace {

constexpr double kDegPerRad = 180.0 / 3.14159265358979323846;

double AngleDeg(const Eigen::Matrix3d& r) {
  const double c = std::clamp((r.trace() - 1) / 2, -1.0, 1.0);
  return std::acos(c) * kDegPerRad;
}

double Rms(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x * x;
  return v.empty() ? 0 : std::sqrt(s / v.size());
}

double Mean(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return v.empty() ? 0 : s / v.size();
}

}  // namespace

TrajectoryScore ScoreTrajectory(const std::vector<StampedPose>& estimate,
                                const std::vector<StampedPose>& truth,
                                const TrajectoryScoreOptions& options) {
  if (!(options.max_difference_s > 0) || !(options.rpe_delta > 0) ||
      !std::isfinite(options.time_offset_s)) {
    throw InputError("options", "max_difference_s and rpe_delta must be positive");
  }
  TrajectoryScore s;
  s.estimate_poses = estimate.size();
  s.truth_poses = truth.size();
  std::vector<double> te, tt;
  for (const StampedPose& p : estimate) te.push_back(p.time_s + options.time_offset_s);
  for (const StampedPose& p : truth) tt.push_back(p.time_s);
  const std::vector<TimePair> pairs = AssociateTimes(te, tt, options.max_difference_s);
  s.matched = pairs.size();
  if (pairs.size() < 3) {
    throw InputError("estimate", std::to_string(pairs.size()) +
                                     " pose(s) match the truth's within " +
                                     std::to_string(options.max_difference_s) +
                                     " s (need 3 to align; check the timestamps, or "
                                     "--max-difference-s and --time-offset-s)");
  }
  // ATE: align the positions (Horn / Umeyama), then the residual distances.
  Eigen::Matrix3Xd pe(3, pairs.size()), pt(3, pairs.size());
  for (size_t i = 0; i < pairs.size(); ++i) {
    pe.col(i) = estimate[pairs[i].a].world_from_camera.translation;
    pt.col(i) = truth[pairs[i].b].world_from_camera.translation;
  }
  const Eigen::Matrix4d align = Eigen::umeyama(pe, pt, options.scale);
  const Eigen::Matrix3d sr = align.topLeftCorner<3, 3>();
  s.alignment_scale = options.scale ? std::cbrt(sr.determinant()) : 1.0;
  s.truth_from_estimate.rotation = sr / s.alignment_scale;
  s.truth_from_estimate.translation = align.topRightCorner<3, 1>();
  std::vector<double> ate(pairs.size());
  for (size_t i = 0; i < pairs.size(); ++i) {
    ate[i] = (sr * pe.col(i) + align.topRightCorner<3, 1>() - pt.col(i)).norm();
  }
  s.ate_rmse_m = Rms(ate);
  s.ate_mean_m = Mean(ate);
  double var = 0;
  for (double e : ate) var += (e - s.ate_mean_m) * (e - s.ate_mean_m);
  s.ate_std_m = std::sqrt(var / ate.size());
  s.ate_max_m = *std::max_element(ate.begin(), ate.end());
  std::vector<double> sorted = ate;
  std::sort(sorted.begin(), sorted.end());
  const size_t n = sorted.size();
  s.ate_median_m = n % 2 ? sorted[n / 2] : 0.5 * (sorted[n / 2 - 1] + sorted[n / 2]);

  std::vector<double> along(pairs.size(), 0);  // the matched truth's path length
  for (size_t i = 1; i < pairs.size(); ++i) {
    along[i] = along[i - 1] + (pt.col(i) - pt.col(i - 1)).norm();
  }
  s.truth_length_m = along.back();

  // RPE as evaluate_rpe.py's fixed-delta mode computes it: over the estimate's poses in time
  // order, pose i with pose j = i + delta (frames), or the pose whose time (seconds) or distance
  // along the estimate's path (metres) is nearest to i's plus delta; each of the two looked up in
  // the truth by nearest time, the pair skipped when either is more than max_difference_s away.
  std::vector<size_t> order(estimate.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return te[a] < te[b]; });
  std::vector<double> index(order.size());  // the estimate's time, or distance, in order
  for (size_t k = 0; k < order.size(); ++k) {
    index[k] = options.rpe_unit == RpeUnit::kSeconds ? te[order[k]]
               : options.rpe_unit == RpeUnit::kMetres && k > 0
                   ? index[k - 1] + (estimate[order[k]].world_from_camera.translation -
                                     estimate[order[k - 1]].world_from_camera.translation)
                                        .norm()
                   : 0.0;
  }
  auto closest = [](const std::vector<double>& sorted, double v) {  // find_closest_index
    const auto it = std::lower_bound(sorted.begin(), sorted.end(), v);
    if (it == sorted.begin()) return size_t{0};
    if (it == sorted.end()) return sorted.size() - 1;
    const size_t hi = static_cast<size_t>(it - sorted.begin());
    return v - sorted[hi - 1] <= sorted[hi] - v ? hi - 1 : hi;
  };
  std::vector<size_t> truth_order(truth.size());
  for (size_t i = 0; i < truth_order.size(); ++i) truth_order[i] = i;
  std::stable_sort(truth_order.begin(), truth_order.end(),
                   [&](size_t a, size_t b) { return tt[a] < tt[b]; });
  std::vector<double> truth_sorted(truth_order.size());
  for (size_t k = 0; k < truth_order.size(); ++k) truth_sorted[k] = tt[truth_order[k]];
  auto truth_at = [&](double t, const Pose** pose) {
    const size_t k = closest(truth_sorted, t);
    if (std::abs(truth_sorted[k] - t) > options.max_difference_s) return false;
    *pose = &truth[truth_order[k]].world_from_camera;
    return true;
  };
  std::vector<double> trans, rot, motion;
  const size_t frames = static_cast<size_t>(std::llround(options.rpe_delta));
  for (size_t i = 0; i < order.size(); ++i) {
    size_t j;
    if (options.rpe_unit == RpeUnit::kFrames) {
      if (i + frames >= order.size()) break;
      j = i + frames;
    } else {
      j = closest(index, index[i] + options.rpe_delta);
    }
    const Pose *q0 = nullptr, *q1 = nullptr;
    if (!truth_at(te[order[i]], &q0) || !truth_at(te[order[j]], &q1)) continue;
    const Pose& p0 = estimate[order[i]].world_from_camera;
    const Pose& p1 = estimate[order[j]].world_from_camera;
    Pose rel_e = p0.Inverse() * p1;
    rel_e.translation *= s.alignment_scale;
    const Pose rel_t = q0->Inverse() * *q1;
    const Pose e = rel_t.Inverse() * rel_e;
    trans.push_back(e.translation.norm());
    rot.push_back(AngleDeg(e.rotation));
    motion.push_back(rel_t.translation.norm());
  }
  if (trans.empty()) {
    throw InputError("options",
                     "no pose pair for the RPE: the estimate holds fewer poses than "
                     "--rpe-delta frames, or none is within --max-difference-s of "
                     "the truth");
  }
  s.rpe_pairs = trans.size();
  s.rpe_translation_rmse_m = Rms(trans);
  s.rpe_translation_mean_m = Mean(trans);
  s.rpe_rotation_rmse_deg = Rms(rot);
  s.rpe_rotation_mean_deg = Mean(rot);
  s.rpe_mean_true_motion_m = Mean(motion);
  s.rpe_rotation_deg_per_m =
      s.rpe_mean_true_motion_m > 0 ? s.rpe_rotation_rmse_deg / s.rpe_mean_true_motion_m : 0;
  return s;
}

}  // namespace hdr3d

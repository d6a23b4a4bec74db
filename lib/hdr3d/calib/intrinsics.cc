#include "hdr3d/calib/intrinsics.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

#include "hdr3d/core/error.h"

namespace hdr3d::calib {
namespace {

std::vector<cv::Point3f> ObjectPointsCv(const Checkerboard& board) {
  std::vector<cv::Point3f> points;
  for (const Eigen::Vector3d& p : board.ObjectPoints()) {
    points.emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()),
                        static_cast<float>(p.z()));
  }
  return points;
}

std::vector<cv::Point2f> ImagePointsCv(const Corners& corners) {
  std::vector<cv::Point2f> points;
  points.reserve(corners.size());
  for (const Eigen::Vector2d& p : corners) {
    points.emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()));
  }
  return points;
}

cv::Matx33d CameraMatrixCv(const CameraModel& model) {
  const Intrinsics& k = model.intrinsics();
  return {k.fx, k.skew, k.cx, 0, k.fy, k.cy, 0, 0, 1};
}

cv::Mat DistortionCv(const CameraModel& model) {
  const std::array<double, 5> d = model.distortion().AsArray();
  cv::Mat1d m(1, 5);
  for (int i = 0; i < 5; ++i) m(0, i) = d[i];
  return cv::Mat(m);
}

Pose PoseFromCv(const cv::Mat& rvec, const cv::Mat& tvec) {
  cv::Mat r;
  cv::Rodrigues(rvec, r);
  Pose p;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) p.rotation(i, j) = r.at<double>(i, j);
    p.translation(i) = tvec.at<double>(i);
  }
  // Re-orthonormalise (Rodrigues is exact to rounding; keep HasValidRotation happy).
  p.rotation = Eigen::Quaterniond(p.rotation).normalized().toRotationMatrix();
  return p;
}

void CheckViews(const std::string& name, const Checkerboard& board,
                const std::vector<Corners>& views) {
  for (size_t v = 0; v < views.size(); ++v) {
    if (!views[v].empty() && static_cast<int>(views[v].size()) != board.CornerCount()) {
      throw InputError(name, "view " + std::to_string(v) + " has " +
                                 std::to_string(views[v].size()) + " corners, the board " +
                                 std::to_string(board.CornerCount()));
    }
  }
}

double AngleBetween(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return Eigen::AngleAxisd(a.transpose() * b).angle();
}

}  // namespace

Pose AverageRelativePose(const std::vector<Pose>& a_from_board, const std::vector<Corners>& a_views,
                         const std::vector<Pose>& b_from_board, const std::vector<Corners>& b_views,
                         int* common_views) {
  std::vector<Pose> samples;
  for (size_t v = 0; v < std::min(a_views.size(), b_views.size()); ++v) {
    if (a_views[v].empty() || b_views[v].empty()) continue;
    samples.push_back(b_from_board[v] * a_from_board[v].Inverse());
  }
  if (common_views) *common_views = static_cast<int>(samples.size());
  if (samples.empty()) return Pose::Identity();
  // Medoid by rotation, then the mean of the quaternions within 5 degrees of it.
  size_t medoid = 0;
  double best = 1e300;
  for (size_t i = 0; i < samples.size(); ++i) {
    double sum = 0;
    for (const Pose& p : samples) sum += AngleBetween(samples[i].rotation, p.rotation);
    if (sum < best) {
      best = sum;
      medoid = i;
    }
  }
  const Eigen::Quaterniond q0(samples[medoid].rotation);
  Eigen::Vector4d sum = Eigen::Vector4d::Zero();
  std::vector<double> tx, ty, tz;
  for (const Pose& p : samples) {
    if (AngleBetween(samples[medoid].rotation, p.rotation) > 5 * 3.14159265358979323846 / 180) {
      continue;
    }
    Eigen::Quaterniond q(p.rotation);
    if (q.coeffs().dot(q0.coeffs()) < 0) q.coeffs() *= -1;
    sum += q.coeffs();
    tx.push_back(p.translation.x());
    ty.push_back(p.translation.y());
    tz.push_back(p.translation.z());
  }
  auto median = [](std::vector<double> v) {
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    return v[v.size() / 2];
  };
  Pose mean;
  mean.rotation =
      Eigen::Quaterniond(sum(3), sum(0), sum(1), sum(2)).normalized().toRotationMatrix();
  mean.translation = Eigen::Vector3d(median(tx), median(ty), median(tz));
  return mean;
}

SensorFit CalibrateIntrinsicsOpenCV(const std::string& name, const Checkerboard& board, int width,
                                    int height, const std::vector<Corners>& views,
                                    const IntrinsicsOptions& options) {
  board.Validate(name);
  CheckViews(name, board, views);
  std::vector<std::vector<cv::Point3f>> object_points;
  std::vector<std::vector<cv::Point2f>> image_points;
  std::vector<int> used;
  const std::vector<cv::Point3f> object = ObjectPointsCv(board);
  for (size_t v = 0; v < views.size(); ++v) {
    if (views[v].empty()) continue;
    object_points.push_back(object);
    image_points.push_back(ImagePointsCv(views[v]));
    used.push_back(static_cast<int>(v));
  }
  if (used.size() < 3) {
    throw InputError(name, "the board was found in " + std::to_string(used.size()) +
                               " view(s); intrinsic calibration needs at least 3");
  }
  int flags = 0;
  if (options.fix_aspect) flags |= cv::CALIB_FIX_ASPECT_RATIO;
  if (options.fix_k3) flags |= cv::CALIB_FIX_K3;
  if (options.zero_tangential) flags |= cv::CALIB_ZERO_TANGENT_DIST;
  if (options.fix_principal_point) flags |= cv::CALIB_FIX_PRINCIPAL_POINT;
  // Without CALIB_USE_INTRINSIC_GUESS only the ratio fx / fy of this matrix is used (1).
  cv::Mat camera_matrix = cv::Mat::eye(3, 3, CV_64F);
  cv::Mat distortion = cv::Mat::zeros(1, 5, CV_64F);
  std::vector<cv::Mat> rvecs, tvecs;
  cv::Mat std_intrinsics, std_extrinsics, per_view;
  cv::calibrateCamera(object_points, image_points, cv::Size(width, height), camera_matrix,
                      distortion, rvecs, tvecs, std_intrinsics, std_extrinsics, per_view, flags,
                      {cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 100, DBL_EPSILON});

  Intrinsics k;
  k.fx = camera_matrix.at<double>(0, 0);
  k.fy = camera_matrix.at<double>(1, 1);
  k.cx = camera_matrix.at<double>(0, 2);
  k.cy = camera_matrix.at<double>(1, 2);
  k.width = width;
  k.height = height;
  const double* dd = distortion.ptr<double>();
  Distortion dist{dd[0], dd[1], dd[2], dd[3], dd[4]};
  SensorFit fit;
  fit.name = name;
  fit.model = CameraModel(k, dist);
  fit.model.Validate(name);
  fit.sensor_from_board.assign(views.size(), Pose::Identity());
  for (size_t i = 0; i < used.size(); ++i) {
    fit.sensor_from_board[used[i]] = PoseFromCv(rvecs[i], tvecs[i]);
  }
  const double* s = std_intrinsics.ptr<double>();
  if (std_intrinsics.total() >= 9) {
    fit.sigma = {s[0], s[1], s[2], s[3], s[4], s[5], s[6], s[7], s[8]};
    fit.has_sigma = true;
    for (int i = 0; i < 9; ++i) fit.has_sigma = fit.has_sigma && std::isfinite(s[i]);
    // With CALIB_FIX_ASPECT_RATIO OpenCV estimates fy alone (fx = fy * the fixed ratio) and
    // reports 0 for fx's deviation; fx's follows from fy's.
    if (options.fix_aspect) fit.sigma.fx = fit.sigma.fy * k.fx / k.fy;
  }
  fit.views =
      ReprojectionErrors(board, fit.model, fit.sensor_from_board, views, &fit.rms_px, &fit.corners);
  return fit;
}

Pose StereoCalibrateFixedIntrinsics(const Checkerboard& board, const CameraModel& first,
                                    const std::vector<Corners>& first_views,
                                    const CameraModel& second,
                                    const std::vector<Corners>& second_views, double* rms_px,
                                    int* common_views) {
  std::vector<std::vector<cv::Point3f>> object_points;
  std::vector<std::vector<cv::Point2f>> points1, points2;
  const std::vector<cv::Point3f> object = ObjectPointsCv(board);
  for (size_t v = 0; v < std::min(first_views.size(), second_views.size()); ++v) {
    if (first_views[v].empty() || second_views[v].empty()) continue;
    object_points.push_back(object);
    points1.push_back(ImagePointsCv(first_views[v]));
    points2.push_back(ImagePointsCv(second_views[v]));
  }
  if (common_views) *common_views = static_cast<int>(object_points.size());
  if (object_points.empty()) {
    throw InputError("stereo", "the two sensors never saw the board in the same view");
  }
  // Start from the mean of the per-view relative poses: OpenCV's own start (the median of the
  // per-view rotation vectors) breaks down for sensors rolled by about 180 degrees, where the
  // rotation vectors flip between +axis and -axis.
  std::vector<Pose> first_from_board(first_views.size()), second_from_board(second_views.size());
  for (size_t v = 0; v < std::min(first_views.size(), second_views.size()); ++v) {
    if (first_views[v].empty() || second_views[v].empty()) continue;
    first_from_board[v] = EstimateBoardPose(board, first, first_views[v]);
    second_from_board[v] = EstimateBoardPose(board, second, second_views[v]);
  }
  const Pose guess =
      AverageRelativePose(first_from_board, first_views, second_from_board, second_views, nullptr);
  cv::Mat r(3, 3, CV_64F), t(3, 1, CV_64F);
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) r.at<double>(i, j) = guess.rotation(i, j);
    t.at<double>(i) = guess.translation(i);
  }
  cv::Mat k1(CameraMatrixCv(first)), k2(CameraMatrixCv(second));
  cv::Mat d1 = DistortionCv(first), d2 = DistortionCv(second);
  cv::Mat e, f, per_view;
  // (The overload with per-view errors is the one that accepts CALIB_USE_EXTRINSIC_GUESS.)
  const double rms = cv::stereoCalibrate(
      object_points, points1, points2, k1, d1, k2, d2, cv::Size(first.width(), first.height()), r,
      t, e, f, per_view, cv::CALIB_FIX_INTRINSIC | cv::CALIB_USE_EXTRINSIC_GUESS,
      {cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 100, 1e-10});
  if (rms_px) *rms_px = rms;
  cv::Mat rvec;
  cv::Rodrigues(r, rvec);
  return PoseFromCv(rvec, t);
}

Pose EstimateBoardPose(const Checkerboard& board, const CameraModel& model,
                       const Corners& corners) {
  cv::Mat rvec, tvec;
  cv::solvePnP(ObjectPointsCv(board), ImagePointsCv(corners), cv::Mat(CameraMatrixCv(model)),
               DistortionCv(model), rvec, tvec, false, cv::SOLVEPNP_ITERATIVE);
  return PoseFromCv(rvec, tvec);
}

std::vector<ViewError> ReprojectionErrors(const Checkerboard& board, const CameraModel& model,
                                          const std::vector<Pose>& sensor_from_board,
                                          const std::vector<Corners>& views, double* rms_px,
                                          int* corners) {
  const std::vector<Eigen::Vector3d> object = board.ObjectPoints();
  std::vector<ViewError> errors;
  double total_sq = 0;
  int total = 0;
  for (size_t v = 0; v < views.size(); ++v) {
    if (views[v].empty()) continue;
    ViewError e;
    e.view = static_cast<int>(v);
    e.observed = views[v];
    double sq = 0;
    for (size_t i = 0; i < views[v].size(); ++i) {
      Eigen::Vector2d px;
      Eigen::Vector2d r(std::nan(""), std::nan(""));
      if (model.Project(sensor_from_board[v] * object[i], &px)) r = px - views[v][i];
      e.residuals_px.push_back(r);
      const double d2 = std::isfinite(r.squaredNorm()) ? r.squaredNorm() : 1e12;
      sq += d2;
      e.max_px = std::max(e.max_px, std::sqrt(d2));
    }
    e.corners = static_cast<int>(views[v].size());
    e.rms_px = std::sqrt(sq / e.corners);
    total_sq += sq;
    total += e.corners;
    errors.push_back(std::move(e));
  }
  if (rms_px) *rms_px = total > 0 ? std::sqrt(total_sq / total) : 0;
  if (corners) *corners = total;
  return errors;
}

void FlagOutlierViews(std::vector<SensorFit>* sensors, double factor, double min_px) {
  std::vector<double> rms;
  for (const SensorFit& s : *sensors) {
    for (const ViewError& e : s.views) rms.push_back(e.rms_px);
  }
  if (rms.empty()) return;
  std::nth_element(rms.begin(), rms.begin() + rms.size() / 2, rms.end());
  const double median = rms[rms.size() / 2];
  for (SensorFit& s : *sensors) {
    for (ViewError& e : s.views) e.outlier = e.rms_px > factor * median && e.rms_px > min_px;
  }
}

}  // namespace hdr3d::calib

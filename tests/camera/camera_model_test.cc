// CameraModel against OpenCV's own projection and undistortion (the independent reference).

#include "hdr3d/camera/camera_model.h"

#include <gtest/gtest.h>

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

#include "hdr3d/camera/pose.h"
#include "hdr3d/camera/rig.h"
#include "hdr3d/core/error.h"

namespace hdr3d {
namespace {

// The reference left camera of OpenCV's stereo sample (strong barrel distortion, k3 != 0) and
// a Kinect-like colour camera with tangential terms.
std::vector<CameraModel> TestModels() {
  return {CameraModel({535.9157, 535.9157, 0, 342.2832, 235.5708, 640, 480},
                      {-0.266373, -0.038589, 0.001783, -0.000281, 0.238392}),
          CameraModel({520.9, 521.0, 0, 325.1, 249.7, 640, 480},
                      {0.2312, -0.7849, -0.0033, -0.0001, 0.9172}),
          CameraModel({580, 582, 0, 319.5, 239.5, 640, 480}, {0, 0, 0, 0, 0})};
}

cv::Mat CameraMatrix(const CameraModel& m) {
  const Intrinsics& k = m.intrinsics();
  return (cv::Mat1d(3, 3) << k.fx, k.skew, k.cx, 0, k.fy, k.cy, 0, 0, 1);
}

cv::Mat DistCoeffs(const CameraModel& m) {
  const Distortion& d = m.distortion();
  return (cv::Mat1d(1, 5) << d.k1, d.k2, d.p1, d.p2, d.k3);
}

TEST(CameraModel, ProjectMatchesCvProjectPoints) {
  for (const CameraModel& model : TestModels()) {
    // Points whose ideal projections cover the whole image, at several depths.
    std::vector<cv::Point3d> points;
    for (double y = -0.45; y <= 0.45; y += 0.05) {
      for (double x = -0.6; x <= 0.6; x += 0.05) {
        for (double z : {0.4, 1.7, 6.0}) points.emplace_back(x * z, y * z, z);
      }
    }
    std::vector<cv::Point2d> expected;
    cv::projectPoints(points, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), CameraMatrix(model),
                      DistCoeffs(model), expected);
    for (size_t i = 0; i < points.size(); ++i) {
      Eigen::Vector2d pixel;
      ASSERT_TRUE(model.Project({points[i].x, points[i].y, points[i].z}, &pixel));
      EXPECT_NEAR(pixel.x(), expected[i].x, 1e-6);
      EXPECT_NEAR(pixel.y(), expected[i].y, 1e-6);
    }
  }
}

TEST(CameraModel, UnprojectRoundTripsEveryPixelAndMatchesCvUndistortPoints) {
  for (const CameraModel& model : TestModels()) {
    std::vector<cv::Point2d> pixels;
    for (int v = 0; v < model.height(); v += 4) {
      for (int u = 0; u < model.width(); u += 4) pixels.emplace_back(u, v);
    }
    pixels.emplace_back(model.width() - 1, model.height() - 1);  // the far corner
    std::vector<cv::Point2d> reference;
    cv::undistortPoints(
        pixels, reference, CameraMatrix(model), DistCoeffs(model), cv::noArray(), cv::noArray(),
        cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 200, 1e-15));
    double worst_round_trip = 0, worst_vs_opencv = 0;
    for (size_t i = 0; i < pixels.size(); ++i) {
      Eigen::Vector3d ray;
      ASSERT_TRUE(model.Unproject({pixels[i].x, pixels[i].y}, &ray));
      EXPECT_EQ(ray.z(), 1.0);
      Eigen::Vector2d back;
      ASSERT_TRUE(model.Project(2.5 * ray, &back));
      worst_round_trip =
          std::max(worst_round_trip, (back - Eigen::Vector2d(pixels[i].x, pixels[i].y)).norm());
      // Compare in pixels: scale the normalised difference by the focal length.
      const double dx = (ray.x() - reference[i].x) * model.intrinsics().fx;
      const double dy = (ray.y() - reference[i].y) * model.intrinsics().fy;
      worst_vs_opencv = std::max(worst_vs_opencv, std::hypot(dx, dy));
    }
    EXPECT_LT(worst_round_trip, 1e-6);
    EXPECT_LT(worst_vs_opencv, 1e-6);
  }
}

TEST(CameraModel, SkewRoundTrips) {
  CameraModel model({500, 505, 2.5, 320, 240, 640, 480}, {0.1, -0.05, 0.001, 0.002, 0.01});
  for (double v = 0; v < 480; v += 37) {
    for (double u = 0; u < 640; u += 41) {
      Eigen::Vector3d ray;
      ASSERT_TRUE(model.Unproject({u, v}, &ray));
      Eigen::Vector2d back;
      ASSERT_TRUE(model.Project(ray, &back));
      EXPECT_NEAR(back.x(), u, 1e-6);
      EXPECT_NEAR(back.y(), v, 1e-6);
    }
  }
  // Skew shifts u by skew * y_normalised, and nothing else.
  Eigen::Vector2d p;
  CameraModel no_skew({500, 505, 0, 320, 240, 640, 480}, {});
  CameraModel skewed({500, 505, 2.5, 320, 240, 640, 480}, {});
  Eigen::Vector2d q;
  ASSERT_TRUE(no_skew.Project({0.1, 0.2, 1}, &p));
  ASSERT_TRUE(skewed.Project({0.1, 0.2, 1}, &q));
  EXPECT_NEAR(q.x() - p.x(), 2.5 * 0.2, 1e-12);
  EXPECT_NEAR(q.y(), p.y(), 1e-12);
}

TEST(CameraModel, DistortionJacobianMatchesFiniteDifferences) {
  const CameraModel model = TestModels()[1];
  for (const Eigen::Vector2d& x : {Eigen::Vector2d(0.3, -0.2), Eigen::Vector2d(-0.5, 0.4)}) {
    Eigen::Matrix2d j;
    model.Distort(x, &j);
    const double h = 1e-7;
    for (int c = 0; c < 2; ++c) {
      Eigen::Vector2d dx = Eigen::Vector2d::Zero();
      dx(c) = h;
      const Eigen::Vector2d numeric = (model.Distort(x + dx) - model.Distort(x - dx)) / (2 * h);
      EXPECT_NEAR(j(0, c), numeric(0), 1e-6);
      EXPECT_NEAR(j(1, c), numeric(1), 1e-6);
    }
  }
}

TEST(CameraModel, ProjectRejectsPointsBehindTheCamera) {
  const CameraModel model = TestModels()[0];
  Eigen::Vector2d pixel;
  EXPECT_FALSE(model.Project({0, 0, 0}, &pixel));
  EXPECT_FALSE(model.Project({0.1, 0, -1}, &pixel));
}

TEST(CameraModel, ValidateNamesTheBadField) {
  auto field_of = [](const CameraModel& m) {
    try {
      m.Validate("cam.yaml");
    } catch (const Error& e) {
      EXPECT_EQ(e.source(), "cam.yaml");
      return e.field();
    }
    return std::string("(valid)");
  };
  EXPECT_EQ(field_of(CameraModel({500, 500, 0, 320, 240, 640, 480}, {})), "(valid)");
  EXPECT_EQ(field_of(CameraModel({0, 500, 0, 320, 240, 640, 480}, {})), "fx");
  EXPECT_EQ(field_of(CameraModel({500, -1, 0, 320, 240, 640, 480}, {})), "fy");
  EXPECT_EQ(field_of(CameraModel({500, 500, 0, 320, 240, 0, 480}, {})), "width/height");
  EXPECT_EQ(field_of(CameraModel({500, 500, 0, NAN, 240, 640, 480}, {})), "cx");
  EXPECT_EQ(field_of(CameraModel({500, 500, 0, 320, 240, 640, 480}, {INFINITY, 0, 0, 0, 0})), "k1");
  EXPECT_EQ(field_of(CameraModel({500, 500, 0, 5000, 240, 640, 480}, {})), "cx/cy");
}

TEST(Pose, ComposeAndInvert) {
  Pose b_from_a;
  b_from_a.rotation =
      Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  b_from_a.translation = {0.05, -0.02, 0.1};
  Pose c_from_b;
  c_from_b.rotation = Eigen::AngleAxisd(-1.1, Eigen::Vector3d(0, 1, 0)).toRotationMatrix();
  c_from_b.translation = {-0.3, 0, 0.2};
  const Eigen::Vector3d p_a(0.4, -0.7, 2.0);
  const Pose c_from_a = c_from_b * b_from_a;
  EXPECT_LT((c_from_a * p_a - c_from_b * (b_from_a * p_a)).norm(), 1e-12);
  EXPECT_LT((c_from_a.Inverse() * (c_from_a * p_a) - p_a).norm(), 1e-12);
  EXPECT_TRUE((c_from_a.Matrix() * p_a.homogeneous()).head<3>().isApprox(c_from_a * p_a, 1e-12));
  EXPECT_TRUE(c_from_a.HasValidRotation());
  Pose bad = c_from_a;
  bad.rotation(0, 0) += 0.01;
  EXPECT_FALSE(bad.HasValidRotation());
  Pose mirror;
  mirror.rotation = Eigen::Vector3d(1, 1, -1).asDiagonal();
  EXPECT_FALSE(mirror.HasValidRotation());  // a reflection is not a rotation
}

TEST(Rig, ValidateCatchesStructuralErrors) {
  RigCamera cam;
  cam.name = "kinect0";
  cam.colour = CameraModel({525, 525, 0, 319.5, 239.5, 640, 480}, {});
  cam.depth = CameraModel({580, 580, 0, 314.5, 235.5, 640, 480}, {});
  cam.colour_from_depth.translation = {0.025, 0, 0};
  Rig rig;
  rig.cameras = {cam, cam};
  rig.cameras[1].name = "kinect1";
  rig.cameras[1].ref_from_depth.translation = {0, 0.06, 0};
  EXPECT_NO_THROW(rig.Validate("rig.yaml"));
  Rig dup = rig;
  dup.cameras[1].name = "kinect0";
  EXPECT_THROW(dup.Validate("rig.yaml"), InputError);
  Rig moved_ref = rig;
  moved_ref.cameras[0].ref_from_depth.translation = {0.1, 0, 0};
  EXPECT_THROW(moved_ref.Validate("rig.yaml"), InputError);
  EXPECT_THROW(Rig{}.Validate("rig.yaml"), InputError);
  // ref_from_colour composes through the depth frame.
  const Eigen::Vector3d p_colour(0.1, 0.2, 1.5);
  const Pose ref_from_colour = rig.cameras[1].ref_from_colour();
  EXPECT_LT(
      (ref_from_colour * p_colour -
       rig.cameras[1].ref_from_depth * (rig.cameras[1].colour_from_depth.Inverse() * p_colour))
          .norm(),
      1e-12);
  EXPECT_EQ(rig.Find("kinect1"), 1);
  EXPECT_EQ(rig.Find("nope"), -1);
}

}  // namespace
}  // namespace hdr3d

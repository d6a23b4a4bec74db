// Geometric calibration against ground truth: board detection (sub-pixel, numbering that rotated
// sensors agree on), the joint rig refinement on exact projections with noise and with a bad
// view, OpenCV's real stereo images against OpenCV's reference numbers, and a rig rendered by
// hdr3d-synth, where the joint refinement must be at least as accurate as chained pairwise
// stereo.

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <random>

#include "calib/calib_test_util.h"
#include "hdr3d/calib/calibration_input.h"
#include "hdr3d/calib/calibration_run.h"
#include "hdr3d/calib/checkerboard.h"
#include "hdr3d/calib/residual_plot.h"
#include "hdr3d/calib/rig_calibration.h"
#include "hdr3d/core/error.h"
#include "hdr3d/eval/score.h"
#include "hdr3d/io/frame_io.h"
#include "hdr3d/io/image_io.h"
#include "hdr3d/io/yaml_io.h"
#include "hdr3d/synth/boards.h"
#include "hdr3d/synth/simulate.h"
#include "test_util.h"

namespace hdr3d {
namespace {

const std::string kExamples = std::string(HDR3D_SOURCE_DIR) + "/examples";

Rig TwoKinects() { return ReadRigYaml(kExamples + "/rig-two-kinects.yaml"); }

Eigen::Matrix3d PinholeK() {
  Eigen::Matrix3d k;
  k << 600, 0, 319.5, 0, 600, 239.5, 0, 0, 1;
  return k;
}

double MaxAbs(const SensorScore& s, bool focal) {
  return focal ? std::max(s.dfx_px, s.dfy_px) : std::max(s.dcx_px, s.dcy_px);
}

// Largest focal and principal-point errors over every sensor of a rig score.
void WorstIntrinsics(const RigScore& score, double* focal_px, double* centre_px) {
  *focal_px = *centre_px = 0;
  for (const RigCameraScore& c : score.cameras) {
    for (const SensorScore* s : {&c.colour, &c.depth}) {
      *focal_px = std::max(*focal_px, MaxAbs(*s, true));
      *centre_px = std::max(*centre_px, MaxAbs(*s, false));
    }
  }
}

void PrintScore(const std::string& label, const RigScore& score) {
  for (const RigCameraScore& c : score.cameras) {
    for (int k = 0; k < 2; ++k) {
      const SensorScore& s = k == 0 ? c.colour : c.depth;
      std::cout << label << " " << c.name << (k == 0 ? "/colour" : "/depth") << ": dfx " << s.dfx_px
                << " dfy " << s.dfy_px << " dcx " << s.dcx_px << " dcy " << s.dcy_px << " px, dk1 "
                << s.ddistortion[0] << "\n";
    }
    std::cout << label << " " << c.name
              << " colour_from_depth: " << c.colour_from_depth.rotation_error_deg << " deg "
              << c.colour_from_depth.translation_error_m * 1000
              << " mm; ref_from_depth: " << c.ref_from_depth.rotation_error_deg << " deg "
              << c.ref_from_depth.translation_error_m * 1000 << " mm\n";
  }
}

// ---- Board and detection --------------------------------------------------------------------

TEST(Checkerboard, ObjectPointsAndParsing) {
  const calib::Checkerboard board = calib::ParseBoardSize("9x6", 0.025, "--board");
  EXPECT_EQ(board.cols, 9);
  EXPECT_EQ(board.rows, 6);
  EXPECT_TRUE(board.Asymmetric());
  const std::vector<Eigen::Vector3d> p = board.ObjectPoints();
  ASSERT_EQ(p.size(), 54u);
  EXPECT_EQ(p[1], Eigen::Vector3d(0.025, 0, 0));
  EXPECT_EQ(p[9], Eigen::Vector3d(0, 0.025, 0));
  EXPECT_THROW(calib::ParseBoardSize("9by6", 0.025, "--board"), InputError);
  EXPECT_THROW(calib::ParseBoardSize("9x6x", 0.025, "--board"), InputError);
  EXPECT_THROW(calib::ParseBoardSize("1x6", 0.025, "--board"), InputError);
  EXPECT_THROW(calib::ParseBoardSize("9x6", 0, "--board"), InputError);
  EXPECT_FALSE(calib::ParseBoardSize("8x6", 0.02, "--board").Asymmetric());
}

TEST(Detect, FindsADrawnBoardToSubPixelAccuracyInBoardOrder) {
  calib::Checkerboard board;
  board.square_m = 0.03;
  const Eigen::Matrix3d k = PinholeK();
  const CameraModel model({600, 600, 0, 319.5, 239.5, 640, 480}, {});
  double sum_sq = 0;
  int n = 0;
  for (const Pose& pose : test::VariedBoardPoses(board, 6)) {
    const cv::Mat1b image = test::DrawBoard(board, k, pose, {640, 480});
    const calib::Detection d = calib::DetectCorners(image, board, {});
    ASSERT_TRUE(d.found) << d.reason;
    EXPECT_TRUE(d.orientation_from_pattern);
    ASSERT_EQ(d.corners.size(), 54u);
    const std::vector<Eigen::Vector3d> object = board.ObjectPoints();
    for (size_t i = 0; i < object.size(); ++i) {
      Eigen::Vector2d px;
      ASSERT_TRUE(model.Project(pose * object[i], &px));
      const double e = (d.corners[i] - px).norm();
      ASSERT_LT(e, 0.5) << "corner " << i << " is not in board order";
      sum_sq += e * e;
      ++n;
    }
  }
  const double rms = std::sqrt(sum_sq / n);
  std::cout << "drawn-board corner error: rms " << rms << " px over " << n << " corners\n";
  EXPECT_LT(rms, 0.08);
}

TEST(Detect, RotatedSensorsAgreeOnTheNumbering) {
  calib::Checkerboard board;
  board.square_m = 0.03;
  const Pose pose = test::VariedBoardPoses(board, 3)[1];
  const cv::Mat1b image = test::DrawBoard(board, PinholeK(), pose, {640, 480});
  const calib::Detection upright = calib::DetectCorners(image, board, {});
  ASSERT_TRUE(upright.found);
  for (const cv::RotateFlags flag : {cv::ROTATE_180, cv::ROTATE_90_CLOCKWISE}) {
    cv::Mat rotated;
    cv::rotate(image, rotated, flag);
    const calib::Detection d = calib::DetectCorners(rotated, board, {});
    ASSERT_TRUE(d.found);
    for (size_t i = 0; i < d.corners.size(); ++i) {
      const Eigen::Vector2d& p = upright.corners[i];
      // Where corner i of the upright image lands in the rotated one.
      const Eigen::Vector2d expected = flag == cv::ROTATE_180
                                           ? Eigen::Vector2d(639 - p.x(), 479 - p.y())
                                           : Eigen::Vector2d(479 - p.y(), p.x());
      ASSERT_LT((d.corners[i] - expected).norm(), 0.05) << "corner " << i << " flag " << flag;
    }
  }
}

TEST(Detect, TenBitIrCodesInSixteenBitImages) {
  calib::Checkerboard board;
  board.square_m = 0.03;
  const Pose pose = test::VariedBoardPoses(board, 3)[2];
  const cv::Mat1b image = test::DrawBoard(board, PinholeK(), pose, {640, 480});
  const calib::Detection d8 = calib::DetectCorners(image, board, {});
  // A dim IR image: white at ~300 of 1023.
  cv::Mat1w ir;
  image.convertTo(ir, CV_16U, 300.0 / 255.0);
  for (const int max_code : {0, 1023}) {
    calib::DetectOptions options;
    options.max_code = max_code;
    const calib::Detection d = calib::DetectCorners(ir, board, options);
    ASSERT_TRUE(d.found) << d.reason;
    for (size_t i = 0; i < d.corners.size(); ++i) {
      EXPECT_LT((d.corners[i] - d8.corners[i]).norm(), 0.05);
    }
  }
  // Colour 16-bit with 3 channels works the same way.
  cv::Mat colour;
  cv::cvtColor(ir, colour, cv::COLOR_GRAY2BGR);
  EXPECT_TRUE(calib::DetectCorners(colour, board, {}).found);
}

TEST(Detect, ReportsBoardsItCannotUse) {
  calib::Checkerboard board;
  board.square_m = 0.03;
  const calib::Detection blank = calib::DetectCorners(cv::Mat1b(480, 640, uchar(128)), board, {});
  EXPECT_FALSE(blank.found);
  EXPECT_NE(blank.reason.find("no 9x6 board"), std::string::npos) << blank.reason;
  // Half out of view.
  Pose pose = test::VariedBoardPoses(board, 1)[0];
  pose.translation.x() += 0.2;
  const calib::Detection cut =
      calib::DetectCorners(test::DrawBoard(board, PinholeK(), pose, {640, 480}), board, {});
  EXPECT_FALSE(cut.found);
  EXPECT_FALSE(cut.reason.empty());
  EXPECT_THROW(calib::DetectCorners(cv::Mat1f(10, 10, 0.f), board, {}), InputError);
  // Many at once: one result per image, in order.
  const std::vector<calib::Detection> many = calib::DetectCornersMany(
      {cv::Mat1b(480, 640, uchar(128)),
       test::DrawBoard(board, PinholeK(), test::VariedBoardPoses(board, 2)[1], {640, 480})},
      board, {});
  ASSERT_EQ(many.size(), 2u);
  EXPECT_FALSE(many[0].found);
  EXPECT_TRUE(many[1].found);
}

// ---- Joint refinement on exact projections --------------------------------------------------

struct RigErrors {
  double focal_px, centre_px, rotation_deg, translation_m;
};

RigErrors Errors(const Rig& estimate, const Rig& truth) {
  const RigScore score = ScoreRig(estimate, truth);
  RigErrors e;
  WorstIntrinsics(score, &e.focal_px, &e.centre_px);
  e.rotation_deg = score.max_rotation_error_deg;
  e.translation_m = score.max_translation_error_m;
  return e;
}

// Every intrinsic (fx fy cx cy k1) and every extrinsic (translation per axis, rotation angle) of
// `fit` within `k` of its one-sigma uncertainty from the truth.
void ExpectWithinSigma(const calib::RigCalibration& fit, const Rig& truth, double k) {
  for (const calib::SensorFit& s : fit.sensors) {
    ASSERT_TRUE(s.has_sigma) << s.name;
    const std::string cam = s.name.substr(0, s.name.find('/'));
    const RigCamera& t = truth.cameras[truth.Find(cam)];
    const CameraModel& m = s.name.find("colour") != std::string::npos ? t.colour : t.depth;
    const Intrinsics &a = s.model.intrinsics(), &b = m.intrinsics();
    EXPECT_LT(std::abs(a.fx - b.fx), k * s.sigma.fx) << s.name;
    EXPECT_LT(std::abs(a.fy - b.fy), k * s.sigma.fy) << s.name;
    EXPECT_LT(std::abs(a.cx - b.cx), k * s.sigma.cx) << s.name;
    EXPECT_LT(std::abs(a.cy - b.cy), k * s.sigma.cy) << s.name;
    EXPECT_LT(std::abs(s.model.distortion().k1 - m.distortion().k1), k * s.sigma.k1) << s.name;
  }
  for (size_t c = 0, e = 0; c < truth.cameras.size(); ++c) {
    for (int which = 0; which < (c == 0 ? 1 : 2); ++which, ++e) {
      const calib::ExtrinsicFit& x = fit.extrinsics[e];
      ASSERT_TRUE(x.has_sigma) << x.name;
      const Pose& truth_pose =
          which == 0 ? truth.cameras[c].colour_from_depth : truth.cameras[c].ref_from_depth;
      const Eigen::Vector3d dt = x.pose.translation - truth_pose.translation;
      for (int i = 0; i < 3; ++i) {
        EXPECT_LT(std::abs(dt(i)), k * x.sigma.translation_m(i)) << x.name << " t" << i;
      }
      const double angle_deg =
          Eigen::AngleAxisd(x.pose.rotation * truth_pose.rotation.transpose()).angle() * 180 / M_PI;
      EXPECT_LT(angle_deg, k * x.sigma.rotation_deg.norm()) << x.name;
    }
  }
}

// With 0.2 px of noise per coordinate the errors are limited by the views' geometry (9x6 board
// fully inside all four sensors): about 1 px of principal point, 0.1 degrees of rotation. The
// joint solution must beat the chained pairs and its uncertainties must describe its errors.
TEST(RigCalibration, JointRecoversTheRigFromNoisyProjections) {
  const Rig truth = TwoKinects();
  calib::Checkerboard board;
  board.square_m = 0.04;
  const synth::Board synth_board{board.cols, board.rows, board.square_m};
  const std::vector<Pose> poses = synth::SampleBoardPoses(truth, synth_board, 20, 3);
  const calib::RigObservations obs = test::ProjectRigViews(truth, board, poses, 0.2, 17);
  calib::SolveOptions options;
  const calib::RigCalibration joint = calib::CalibrateRig(obs, calib::Method::kJoint, options);
  const calib::RigCalibration pairwise =
      calib::CalibrateRig(obs, calib::Method::kPairwise, options);
  PrintScore("exact+0.2px joint", ScoreRig(joint.rig, truth));
  PrintScore("exact+0.2px pairwise", ScoreRig(pairwise.rig, truth));
  const RigErrors j = Errors(joint.rig, truth), p = Errors(pairwise.rig, truth);
  std::cout << "joint: rms " << joint.rms_px << " px, sigma0 " << joint.sigma0_px
            << " px; pairwise rms " << pairwise.rms_px << ", as a rig " << pairwise.rig_rms_px
            << " px\n";
  EXPECT_NEAR(joint.rms_px, 0.2 * std::sqrt(2.0), 0.03);  // 2-D error of 0.2 px per coordinate
  EXPECT_NEAR(joint.sigma0_px, 0.2, 0.02);
  EXPECT_LE(j.focal_px, p.focal_px);
  EXPECT_LE(j.centre_px, p.centre_px);
  EXPECT_LE(j.rotation_deg, p.rotation_deg);
  EXPECT_LE(j.translation_m, p.translation_m);
  EXPECT_LE(joint.rig_rms_px, pairwise.rig_rms_px);
  ExpectWithinSigma(joint, truth, 4);
  for (const calib::SensorFit& s : joint.sensors) {
    for (const calib::ViewError& v : s.views) EXPECT_FALSE(v.outlier);
  }
  for (const calib::ExtrinsicFit& e : joint.extrinsics) EXPECT_EQ(e.common_views, 20);
  EXPECT_NE(joint.gauge.find("kinect0"), std::string::npos);
}

// The run of a capture's input is CalibrateRig on its sensors (depth, colour per camera), and a
// stereo input gives the left camera at the identity and the right one at left_from_right.
TEST(CalibrationRun, AssemblesTheRigOrTheStereoPairFromTheInput) {
  const Rig truth = TwoKinects();
  const calib::Checkerboard board{9, 6, 0.04};
  const calib::RigObservations obs = test::ProjectRigViews(
      truth, board, synth::SampleBoardPoses(truth, synth::Board{9, 6, 0.04}, 12, 5), 0.1, 3);
  calib::CalibrationInput input;
  input.rig = truth;
  for (const calib::RigCameraObservations& cam : obs.cameras) {
    input.sensors.push_back({cam.name + "/depth", 0, 0, {}, cam.depth});
    input.sensors.push_back({cam.name + "/colour", 0, 0, {}, cam.colour});
  }
  const calib::SolveOptions options;
  const calib::Calibration run = calib::Calibrate(board, input, calib::Method::kPairwise, options);
  const calib::RigCalibration direct = calib::CalibrateRig(obs, calib::Method::kPairwise, options);
  EXPECT_EQ(run.mode, "capture");
  EXPECT_EQ(run.rms_px, direct.rms_px);
  ASSERT_TRUE(run.rig_rms_px);
  EXPECT_EQ(*run.rig_rms_px, direct.rig_rms_px);
  ASSERT_EQ(run.sensors.size(), 4u);
  for (size_t s = 0; s < run.sensors.size(); ++s)
    EXPECT_EQ(run.sensors[s].name, input.sensors[s].name);
  EXPECT_EQ(run.rig.cameras.size(), 2u);
  EXPECT_TRUE(run.cameras.empty());
  EXPECT_FALSE(run.baseline_m);

  calib::CalibrationInput stereo;
  stereo.sensors = {input.sensors[0], input.sensors[2]};  // the two depth sensors
  const calib::Calibration pair =
      calib::Calibrate(board, stereo, calib::Method::kPairwise, options);
  EXPECT_EQ(pair.mode, "stereo");
  ASSERT_EQ(pair.cameras.size(), 2u);
  EXPECT_EQ(pair.cameras[0].name, "left");
  EXPECT_EQ(pair.cameras[1].name, "right");
  EXPECT_TRUE(pair.cameras[0].ref_from_camera.translation.isZero());
  ASSERT_EQ(pair.extrinsics.size(), 1u);
  ASSERT_TRUE(pair.baseline_m);
  EXPECT_DOUBLE_EQ(*pair.baseline_m, pair.cameras[1].ref_from_camera.translation.norm());
  const Pose truth_ref_from_depth1 = truth.cameras[1].ref_from_depth;
  EXPECT_NEAR(*pair.baseline_m, truth_ref_from_depth1.translation.norm(), 0.005);
}

TEST(CalibrationRun, ImageListsArePairedByPosition) {
  const calib::CalibrationInput one =
      calib::CalibrationImageLists({"a.png", "b.png"}, {}, "--i", "--r");
  ASSERT_EQ(one.sensors.size(), 1u);
  EXPECT_EQ(one.sensors[0].name, "camera");
  EXPECT_EQ(one.frame_of_view, (std::vector<int>{0, 1}));
  EXPECT_FALSE(one.rig);
  const calib::CalibrationInput two =
      calib::CalibrationImageLists({"a.png", "b.png"}, {"c.png", "d.png"}, "--i", "--r");
  ASSERT_EQ(two.sensors.size(), 2u);
  EXPECT_EQ(two.sensors[0].name, "left");
  EXPECT_EQ(two.sensors[1].name, "right");
  EXPECT_EQ(two.files, (std::vector<std::string>{"c.png", "d.png", "a.png", "b.png"}));
  try {
    calib::CalibrationImageLists({"a.png", "b.png"}, {"c.png"}, "--i", "--r");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("--r"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("1 images, but --i has 2"), std::string::npos) << e.what();
  }
}

TEST(RigCalibration, RobustLossKeepsOneBadViewFromSpoilingTheRest) {
  const Rig truth = TwoKinects();
  calib::Checkerboard board;
  board.square_m = 0.04;
  const std::vector<Pose> poses =
      synth::SampleBoardPoses(truth, synth::Board{board.cols, board.rows, board.square_m}, 16, 5);
  const calib::RigObservations clean = test::ProjectRigViews(truth, board, poses, 0.1, 23);
  calib::RigObservations bad = clean;
  // View 3 of kinect1's colour sensor: a mis-detection, two rows of corners 5 px off.
  for (int i = 9; i < 27; ++i) bad.cameras[1].colour.views[3][i] += Eigen::Vector2d(4.0, -3.0);
  calib::SolveOptions robust;
  robust.loss = calib::RobustLoss::kCauchy;
  robust.loss_scale_px = 0.5;
  calib::SolveOptions plain = robust;
  plain.loss = calib::RobustLoss::kNone;
  const calib::RigCalibration reference = calib::CalibrateRig(clean, calib::Method::kJoint, plain);
  const calib::RigCalibration with = calib::CalibrateRig(bad, calib::Method::kJoint, robust);
  const calib::RigCalibration without = calib::CalibrateRig(bad, calib::Method::kJoint, plain);
  // How far the bad view moves the solution away from the clean one.
  const RigErrors r = Errors(with.rig, reference.rig), n = Errors(without.rig, reference.rig);
  std::cout << "bad view moves: robust focal " << r.focal_px << " px, centre " << r.centre_px
            << " px, rotation " << r.rotation_deg << " deg; least squares focal " << n.focal_px
            << " px, centre " << n.centre_px << " px, rotation " << n.rotation_deg << " deg\n";
  EXPECT_LT(r.focal_px, 0.2 * n.focal_px);
  EXPECT_LT(r.centre_px, 0.2 * n.centre_px);
  EXPECT_LT(r.rotation_deg, 0.2 * n.rotation_deg);
  EXPECT_LT(r.focal_px, 0.2);
  int outliers = 0;
  for (const calib::SensorFit& s : with.sensors) {
    for (const calib::ViewError& v : s.views) {
      if (!v.outlier) continue;
      ++outliers;
      EXPECT_EQ(s.name, "kinect1/colour");
      EXPECT_EQ(v.view, 3);
    }
  }
  EXPECT_EQ(outliers, 1);
}

TEST(RigCalibration, FixedParametersStayFixed) {
  Rig truth = TwoKinects();
  for (RigCamera& c : truth.cameras) {
    for (CameraModel* m : {&c.colour, &c.depth}) {
      Intrinsics k = m->intrinsics();
      k.fy = k.fx;
      Distortion d = m->distortion();
      d.p1 = d.p2 = d.k3 = 0;
      *m = CameraModel(k, d);
    }
  }
  calib::Checkerboard board;
  board.square_m = 0.04;
  const std::vector<Pose> poses =
      synth::SampleBoardPoses(truth, synth::Board{board.cols, board.rows, board.square_m}, 12, 9);
  const calib::RigObservations obs = test::ProjectRigViews(truth, board, poses, 0.1, 5);
  calib::SolveOptions options;
  options.intrinsics.fix_aspect = options.intrinsics.fix_k3 = options.intrinsics.zero_tangential =
      true;
  for (const calib::Method method : {calib::Method::kJoint, calib::Method::kPairwise}) {
    const calib::RigCalibration r = calib::CalibrateRig(obs, method, options);
    for (const calib::SensorFit& s : r.sensors) {
      EXPECT_DOUBLE_EQ(s.model.intrinsics().fy, s.model.intrinsics().fx) << s.name;
      EXPECT_EQ(s.model.distortion().p1, 0);
      EXPECT_EQ(s.model.distortion().p2, 0);
      EXPECT_EQ(s.model.distortion().k3, 0);
      if (method == calib::Method::kJoint) {
        EXPECT_EQ(s.sigma.k3, 0);
        EXPECT_EQ(s.sigma.p1, 0);
        EXPECT_GT(s.sigma.k1, 0);
      }
    }
  }
}

TEST(RigCalibration, BadObservationsAreInputErrors) {
  const Rig truth = TwoKinects();
  calib::Checkerboard board;
  board.square_m = 0.04;
  const std::vector<Pose> poses =
      synth::SampleBoardPoses(truth, synth::Board{board.cols, board.rows, board.square_m}, 5, 2);
  calib::RigObservations obs = test::ProjectRigViews(truth, board, poses, 0.1, 5);
  // kinect1's IR saw the board twice only.
  for (int v = 2; v < 5; ++v) obs.cameras[1].depth.views[v].clear();
  try {
    calib::CalibrateRig(obs, calib::Method::kJoint, {});
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(e.source(), "kinect1/depth");
    EXPECT_NE(e.reason().find("at least 3"), std::string::npos) << e.what();
  }
  calib::SolveOptions bad;
  bad.loss_scale_px = -1;
  EXPECT_THROW(calib::CalibrateRig(obs, calib::Method::kJoint, bad), InputError);
}

TEST(ResidualPlot, DrawsOnePanelPerSensor) {
  const Rig truth = TwoKinects();
  calib::Checkerboard board;
  board.square_m = 0.04;
  const std::vector<Pose> poses =
      synth::SampleBoardPoses(truth, synth::Board{board.cols, board.rows, board.square_m}, 4, 2);
  const calib::RigCalibration r = calib::CalibrateRig(
      test::ProjectRigViews(truth, board, poses, 0.2, 5), calib::Method::kJoint, {});
  const cv::Mat3b image = calib::DrawResiduals(r.sensors);
  EXPECT_GT(image.cols, 4 * 480);
  EXPECT_GT(image.rows, 360);
  // Something was drawn in every panel (not just the background).
  for (int p = 0; p < 4; ++p) {
    const cv::Mat3b panel = image(cv::Rect(10 + p * 490, 40, 480, 350));
    cv::Mat grey;
    cv::cvtColor(panel, grey, cv::COLOR_BGR2GRAY);
    EXPECT_GT(cv::countNonZero(grey < 200), 100) << "panel " << p;
  }
}

// ---- Real data: OpenCV's stereo chessboard images -------------------------------------------

const char* kOpenCvSet = "opencv_stereo_chessboard";

calib::SensorObservations DetectAll(const std::string& prefix, int half_window) {
  const std::string dir = test::DevDataDir() + "/" + kOpenCvSet;
  calib::Checkerboard board;
  calib::DetectOptions options;
  options.subpix_half_window_px = half_window;
  calib::SensorObservations obs;
  for (int i : {1, 2, 3, 4, 5, 6, 7, 8, 9, 11, 12, 13, 14}) {
    char name[32];
    std::snprintf(name, sizeof(name), "%s%02d.jpg", prefix.c_str(), i);
    const cv::Mat image = ReadColourImage(dir + "/" + name);
    obs.width = image.cols;
    obs.height = image.rows;
    const calib::Detection d = calib::DetectCorners(image, board, options, name);
    EXPECT_TRUE(d.found) << name << ": " << d.reason;
    obs.views.push_back(d.corners);
  }
  return obs;
}

// The reference (left_intrinsics.yml) is OpenCV's calibration sample: cornerSubPix with an
// 11 px half window, CALIB_FIX_ASPECT_RATIO. The same settings reproduce it.
TEST(RealData, LeftIntrinsicsReproduceOpenCVsReference) {
  HDR3D_REQUIRE_DEV_DATA(kOpenCvSet);
  const calib::SensorObservations left = DetectAll("left", 11);
  calib::SolveOptions options;
  options.intrinsics.fix_aspect = true;
  const calib::SensorFit fit =
      calib::CalibrateSingle({}, left, calib::Method::kPairwise, options, "left");
  const Intrinsics& k = fit.model.intrinsics();
  std::cout << "left, OpenCV settings: f " << k.fx << " c (" << k.cx << ", " << k.cy << ") rms "
            << fit.rms_px << " px\n";
  EXPECT_NEAR(k.fx, 535.92, 1.5);
  EXPECT_DOUBLE_EQ(k.fy, k.fx);
  EXPECT_NEAR(k.cx, 342.28, 1.5);
  EXPECT_NEAR(k.cy, 235.57, 1.5);
  EXPECT_LE(fit.rms_px, 0.42);
  EXPECT_NEAR(fit.model.distortion().k1, -0.266373, 0.01);
  // left02 is the reference's outlier (1.18 px).
  ASSERT_EQ(fit.views.size(), 13u);
  EXPECT_GT(fit.views[1].rms_px, 1.0);
  std::vector<calib::SensorFit> fits = {fit};
  calib::FlagOutlierViews(&fits, 3, 0.5);
  for (const calib::ViewError& v : fits[0].views) EXPECT_EQ(v.outlier, v.view == 1) << v.view;
  // The joint refinement without a robust loss is the same least-squares problem.
  options.loss = calib::RobustLoss::kNone;
  const calib::SensorFit joint =
      calib::CalibrateSingle({}, left, calib::Method::kJoint, options, "left");
  EXPECT_NEAR(joint.model.intrinsics().fx, k.fx, 0.01);
  EXPECT_NEAR(joint.model.intrinsics().cy, k.cy, 0.01);
  EXPECT_NEAR(joint.rms_px, fit.rms_px, 1e-4);
  // With the aspect fixed, fx's deviation follows fy's (OpenCV reports 0 for it), and both
  // solvers give it the same size (1.35 and 0.92 px: OpenCV's covariance and Ceres' differ in
  // how the board poses enter; within a factor of 2).
  ASSERT_TRUE(fit.has_sigma);
  ASSERT_TRUE(joint.has_sigma);
  std::cout << "sigma fx: pairwise " << fit.sigma.fx << " joint " << joint.sigma.fx << " px\n";
  EXPECT_GT(fit.sigma.fx, 0.1);
  EXPECT_DOUBLE_EQ(fit.sigma.fx, fit.sigma.fy * k.fx / k.fy);
  EXPECT_GT(joint.sigma.fx, 0.5 * fit.sigma.fx);
  EXPECT_LT(joint.sigma.fx, 2 * fit.sigma.fx);
}

// With the refinement window sized to the squares (the default), left02's corners are no longer
// pulled by their neighbours: the RMS halves and left02 stops being an outlier. The focal length
// then lands 2-3 px below the reference, which left02's bad corners had pulled up (without
// left02 the reference settings give 534.1 px).
TEST(RealData, LeftIntrinsicsWithDefaultSettings) {
  HDR3D_REQUIRE_DEV_DATA(kOpenCvSet);
  const calib::SensorObservations left = DetectAll("left", 0);
  calib::SolveOptions options;
  options.intrinsics.fix_aspect = true;
  std::string solver;
  const calib::SensorFit fit =
      calib::CalibrateSingle({}, left, calib::Method::kJoint, options, "left", &solver);
  const Intrinsics& k = fit.model.intrinsics();
  std::cout << "left, defaults (joint, huber 1 px): f " << k.fx << " +- " << fit.sigma.fx << " c ("
            << k.cx << " +- " << fit.sigma.cx << ", " << k.cy << " +- " << fit.sigma.cy << ") rms "
            << fit.rms_px << " px\n";
  EXPECT_LE(fit.rms_px, 0.25);
  EXPECT_NEAR(k.fx, 535.92, 3.5);
  EXPECT_NEAR(k.cx, 342.28, 1.5);
  EXPECT_NEAR(k.cy, 235.57, 2.5);
  ASSERT_TRUE(fit.has_sigma);
  EXPECT_GT(fit.sigma.fx, 0.1);
  EXPECT_LT(fit.sigma.fx, 2.0);
  for (const calib::ViewError& v : fit.views) EXPECT_FALSE(v.outlier) << v.view;
}

TEST(RealData, StereoBaseline) {
  HDR3D_REQUIRE_DEV_DATA(kOpenCvSet);
  for (const int window : {0, 11}) {
    const calib::SensorObservations left = DetectAll("left", window),
                                    right = DetectAll("right", window);
    for (const calib::Method method : {calib::Method::kJoint, calib::Method::kPairwise}) {
      const calib::StereoCalibration st = calib::CalibrateStereo({}, left, right, method, {});
      const Pose& p = st.second_from_first.pose;
      const double angle = Eigen::AngleAxisd(p.rotation).angle() * 180 / M_PI;
      std::cout << "stereo " << calib::ToString(method) << " window " << window << ": baseline "
                << p.translation.norm() * 1000 << " mm, T = (" << p.translation.transpose()
                << ") m, rotation " << angle << " deg, rms " << st.rms_px << " px, as a rig "
                << st.rig_rms_px << " px\n";
      EXPECT_NEAR(p.translation.norm(), 0.0836, 0.001);
      EXPECT_LT(p.translation.x(), -0.08);  // the right camera is to the right
      EXPECT_LT(angle, 0.5);
      EXPECT_LE(st.rig_rms_px, 0.5);
    }
  }
}

// ---- A rig rendered by hdr3d-synth ----------------------------------------------------------

// Renders the capture `hdr3d-synth --mode checkerboard --rig examples/rig-two-kinects.yaml
// --board 11x8 --square-m 0.035 --views 24 --seed 2` would write (colour, and IR under an IR lamp
// with the projector off; supersampling 4), in-process and once: rendering is the expensive part
// (~1 s per view of 4 sensors). Then:
// - the detections against the true corners (sub-pixel, unbiased, board order in every sensor,
//   kinect1 upside down included);
// - joint and chained pairwise calibration of the views as rendered, against the truth: the
//   issue's tolerances (the corner noise of the renders is ~0.06 px per coordinate; one sigma
//   is then 0.18 px of focal length, 0.24 px of principal point, 0.029 degrees: the tolerances
//   are 1.7-2 sigma away, see docs/calibrate.md);
// - the same with 0.2 px of extra noise per coordinate: the tolerances are then out of reach for
//   24 views (the uncertainties say so: one sigma is 0.6 px of focal length, 0.8 px of principal
//   point, 0.11 degrees), so the test checks that the errors are within 4 sigma and that joint
//   beats pairwise;
// - the same capture through hdr3d-calibrate, from files in the capture layout.
TEST(RenderedRig, JointIsAtLeastAsAccurateAsChainedPairwise) {
  const Rig truth = TwoKinects();
  const synth::RigRays rays(truth);
  const uint64_t seed = 2;
  const synth::Board synth_board{11, 8, 0.035};
  const calib::Checkerboard board{synth_board.cols, synth_board.rows, synth_board.square_m};
  const int views = 24;
  const std::vector<Pose> poses = synth::SampleBoardPoses(truth, synth_board, views, seed);
  synth::Scene wall;  // hdr3d-synth's default background
  wall.name = "grey wall";
  wall.materials.emplace_back();
  wall.objects.emplace_back();
  wall.objects.back().centre = {0, 0, 3};

  test::ScratchDir dir;
  const std::string capture = dir / "capture";
  // rig.yaml with deliberately wrong numbers: the tool may only use the names and sizes.
  Rig nominal = truth;
  for (RigCamera& c : nominal.cameras) {
    Intrinsics k = c.colour.intrinsics();
    k.fx += 30;
    k.cx -= 10;
    c.colour = CameraModel(k, {});
    c.ref_from_depth.translation *= 2;
  }
  nominal.cameras[0].ref_from_depth = Pose::Identity();
  std::filesystem::create_directories(capture);
  WriteRigYaml(capture + "/rig.yaml", nominal);

  calib::RigObservations obs;
  obs.board = board;
  for (const RigCamera& c : truth.cameras) {
    calib::RigCameraObservations cam;
    cam.name = c.name;
    cam.colour = {c.colour.width(), c.colour.height(), {}};
    cam.depth = {c.depth.width(), c.depth.height(), {}};
    obs.cameras.push_back(cam);
    std::filesystem::create_directories(capture + "/" + c.name);
  }
  double sum_sq[2] = {0, 0};
  Eigen::Vector2d sum[2] = {Eigen::Vector2d::Zero(), Eigen::Vector2d::Zero()};
  int n[2] = {0, 0};
  const auto render_start = std::chrono::steady_clock::now();
  for (int v = 0; v < views; ++v) {
    const synth::Scene scene = synth::BoardScene(wall, synth_board, poses[v], 0.35);
    const std::vector<Eigen::Vector3d> corners = synth::BoardCorners(synth_board, poses[v]);
    for (size_t c = 0; c < truth.cameras.size(); ++c) {
      const RigCamera& cam = truth.cameras[c];
      const synth::CameraTruth t = synth::RenderTruth(scene, truth, rays, static_cast<int>(c), 4);
      synth::Exposure e;
      e.projector_on = false;
      const synth::Frame frame =
          synth::SimulateCapture(scene.sensor, t, e, synth::MixSeed(seed, c, v));
      char stem[16];
      std::snprintf(stem, sizeof(stem), "%06d", v);
      FrameInfo info;
      info.camera = cam.name;
      info.index = v;
      info.colour_file = std::string(stem) + ".colour.png";
      info.ir_file = std::string(stem) + ".ir.png";
      const std::string cam_dir = capture + "/" + cam.name + "/";
      WriteImage(cam_dir + info.colour_file, frame.colour);
      WriteImage(cam_dir + info.ir_file, frame.ir);
      WriteFrameYaml(cam_dir + stem + ".yaml", info);
      for (int kind = 0; kind < 2; ++kind) {  // 0 colour, 1 IR
        const calib::Detection d =
            calib::DetectCorners(kind == 0 ? frame.colour : cv::Mat(frame.ir), board, {});
        ASSERT_TRUE(d.found) << "view " << v << " " << cam.name << (kind ? " IR" : " colour")
                             << ": " << d.reason;
        const CameraModel& model = kind == 0 ? cam.colour : cam.depth;
        const Pose sensor_from_ref =
            (kind == 0 ? cam.ref_from_colour() : cam.ref_from_depth).Inverse();
        for (size_t i = 0; i < corners.size(); ++i) {
          Eigen::Vector2d px;
          ASSERT_TRUE(model.Project(sensor_from_ref * corners[i], &px));
          const Eigen::Vector2d err = d.corners[i] - px;
          ASSERT_LT(err.norm(), 0.6) << "view " << v << " " << cam.name << " corner " << i;
          sum[kind] += err;
          sum_sq[kind] += err.squaredNorm();
          ++n[kind];
        }
        (kind == 0 ? obs.cameras[c].colour : obs.cameras[c].depth).views.push_back(d.corners);
      }
    }
  }
  const double render_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - render_start).count();
  std::cout << "rendered and detected " << views << " views x 4 sensors in " << render_s << " s\n";
  for (int kind = 0; kind < 2; ++kind) {
    const Eigen::Vector2d mean = sum[kind] / n[kind];
    const double rms = std::sqrt(sum_sq[kind] / n[kind]);
    std::cout << (kind ? "IR" : "colour") << " detection error vs truth: rms " << rms
              << " px (2-D), mean (" << mean.transpose() << ") px over " << n[kind] << " corners\n";
    EXPECT_LT(rms, 0.15);
    EXPECT_LT(mean.cwiseAbs().maxCoeff(), 0.01);
  }

  // As rendered.
  const calib::RigCalibration joint = calib::CalibrateRig(obs, calib::Method::kJoint, {});
  const calib::RigCalibration pairwise = calib::CalibrateRig(obs, calib::Method::kPairwise, {});
  PrintScore("rendered joint", ScoreRig(joint.rig, truth));
  PrintScore("rendered pairwise", ScoreRig(pairwise.rig, truth));
  const RigErrors j = Errors(joint.rig, truth), p = Errors(pairwise.rig, truth);
  std::cout << "rendered: joint rms " << joint.rms_px << " px, sigma0 " << joint.sigma0_px
            << " px (focal " << j.focal_px << ", centre " << j.centre_px << " px, rotation "
            << j.rotation_deg << " deg, translation " << j.translation_m * 1000
            << " mm); pairwise rms " << pairwise.rms_px << " px, as a rig " << pairwise.rig_rms_px
            << " px (focal " << p.focal_px << ", centre " << p.centre_px << " px, rotation "
            << p.rotation_deg << " deg, translation " << p.translation_m * 1000 << " mm)\n";
  EXPECT_LE(j.focal_px, 0.3);
  EXPECT_LE(j.centre_px, 0.5);
  EXPECT_LE(j.rotation_deg, 0.05);
  EXPECT_LE(j.translation_m, 0.0005);
  EXPECT_LE(j.rotation_deg, p.rotation_deg);
  EXPECT_LE(j.translation_m, p.translation_m);
  EXPECT_LE(joint.rig_rms_px, pairwise.rig_rms_px);
  ExpectWithinSigma(joint, truth, 4);

  // With 0.2 px of extra corner noise per coordinate.
  calib::RigObservations noisy = obs;
  std::mt19937 rng(99);
  std::normal_distribution<double> noise(0.0, 0.2);
  for (calib::RigCameraObservations& cam : noisy.cameras) {
    for (calib::SensorObservations* s : {&cam.colour, &cam.depth}) {
      for (calib::Corners& corners : s->views) {
        for (Eigen::Vector2d& q : corners) q += Eigen::Vector2d(noise(rng), noise(rng));
      }
    }
  }
  const calib::RigCalibration joint2 = calib::CalibrateRig(noisy, calib::Method::kJoint, {});
  const calib::RigCalibration pairwise2 = calib::CalibrateRig(noisy, calib::Method::kPairwise, {});
  PrintScore("rendered+0.2px joint", ScoreRig(joint2.rig, truth));
  PrintScore("rendered+0.2px pairwise", ScoreRig(pairwise2.rig, truth));
  const RigErrors j2 = Errors(joint2.rig, truth), p2 = Errors(pairwise2.rig, truth);
  std::cout << "rendered+0.2px: joint rms " << joint2.rms_px << " px (focal " << j2.focal_px
            << ", centre " << j2.centre_px << " px, rotation " << j2.rotation_deg
            << " deg, translation " << j2.translation_m * 1000 << " mm); pairwise as a rig "
            << pairwise2.rig_rms_px << " px (focal " << p2.focal_px << ", centre " << p2.centre_px
            << " px, rotation " << p2.rotation_deg << " deg, translation "
            << p2.translation_m * 1000 << " mm)\n";
  EXPECT_LE(j2.rotation_deg, p2.rotation_deg);
  EXPECT_LE(j2.translation_m, p2.translation_m);
  EXPECT_LE(joint2.rig_rms_px, pairwise2.rig_rms_px);
  ExpectWithinSigma(joint2, truth, 4);

  // The capture through the tool: its own detections of the same files, so the same rig.
  const test::ToolResult r = test::RunTool(
      dir, "hdr3d-calibrate --capture " + capture + " --board 11x8 --square-m 0.035 -o " +
               (dir / "rig.yaml") + " --report " + (dir / "report.json") + " --residuals-png " +
               (dir / "residuals.png") + " --compare-pairwise");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err, "");
  const Rig estimated = ReadRigYaml(dir / "rig.yaml");
  const RigErrors same = Errors(estimated, joint.rig);
  EXPECT_LT(same.focal_px, 1e-6);
  EXPECT_LT(same.rotation_deg, 1e-6);
  const nlohmann::json report = nlohmann::json::parse(test::ReadText(dir / "report.json"));
  const nlohmann::json& res = report["results"];
  EXPECT_EQ(res["mode"], "capture");
  EXPECT_NEAR(res["rms_px"].get<double>(), joint.rms_px, 1e-9);
  ASSERT_EQ(res["sensors"].size(), 4u);
  for (const nlohmann::json& s : res["sensors"]) {
    for (const char* key : {"fx", "fy", "cx", "cy", "k1", "k2", "p1", "p2", "k3"}) {
      EXPECT_TRUE(s.contains(key)) << key;
      EXPECT_TRUE(s["sigma"].contains(key)) << key;
    }
    EXPECT_TRUE(s.contains("rms_px"));
    EXPECT_EQ(s["views"].size(), static_cast<size_t>(views));
  }
  ASSERT_EQ(res["extrinsics"].size(), 3u);
  EXPECT_EQ(res["extrinsics"][2]["name"], "kinect1/ref_from_depth");
  EXPECT_EQ(res["extrinsics"][2]["translation_m"].size(), 3u);
  EXPECT_EQ(res["extrinsics"][2]["rotation_axis_angle_deg"].size(), 3u);
  EXPECT_TRUE(res["extrinsics"][2]["sigma"].contains("rotation_deg"));
  EXPECT_EQ(res["outlier_views"].size(), 0u);
  EXPECT_EQ(res["skipped_images"].size(), 0u);
  EXPECT_EQ(res["pairwise"]["extrinsics"].size(), 3u);
  EXPECT_NE(res["gauge"].get<std::string>().find("kinect0"), std::string::npos);
  EXPECT_TRUE(report["timings_s"].contains("detection"));
  EXPECT_TRUE(report["timings_s"].contains("calibration"));
  EXPECT_GT(std::filesystem::file_size(dir / "residuals.png"), 1000u);
}

}  // namespace
}  // namespace hdr3d

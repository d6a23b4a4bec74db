#pragma once
// Helpers for the calibration tests: exact board projections through a rig, quick drawings of a
// board through a pinhole camera (for tool tests that need real image files fast).

#include <Eigen/Geometry>
#include <algorithm>
#include <cstdlib>
#include <opencv2/imgproc.hpp>
#include <random>
#include <string>
#include <vector>

#include "hdr3d/calib/rig_calibration.h"
#include "hdr3d/camera/rig.h"
#include "test_util.h"

namespace hdr3d::test {

// The board corners of every view projected exactly through every sensor of `rig` (ref_from_board
// per view), plus Gaussian noise of `noise_px` per coordinate (seeded).
inline calib::RigObservations ProjectRigViews(const Rig& rig, const calib::Checkerboard& board,
                                              const std::vector<Pose>& ref_from_board,
                                              double noise_px, uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, noise_px);
  const std::vector<Eigen::Vector3d> object = board.ObjectPoints();
  calib::RigObservations obs;
  obs.board = board;
  for (const RigCamera& cam : rig.cameras) {
    calib::RigCameraObservations c;
    c.name = cam.name;
    for (int kind = 0; kind < 2; ++kind) {
      const CameraModel& model = kind == 0 ? cam.colour : cam.depth;
      const Pose sensor_from_ref =
          (kind == 0 ? cam.ref_from_colour() : cam.ref_from_depth).Inverse();
      calib::SensorObservations& s = kind == 0 ? c.colour : c.depth;
      s.width = model.width();
      s.height = model.height();
      for (const Pose& pose : ref_from_board) {
        calib::Corners corners;
        for (const Eigen::Vector3d& p : object) {
          Eigen::Vector2d px;
          model.Project(sensor_from_ref * (pose * p), &px);
          corners.push_back(px + Eigen::Vector2d(noise(rng), noise(rng)));
        }
        s.views.push_back(corners);
      }
    }
    obs.cameras.push_back(c);
  }
  return obs;
}

// An 8-bit grey image of `board` (black square (0, 0), one white square of margin, on a grey
// background) seen by a distortion-free pinhole camera `k` at camera_from_board, drawn 4x
// supersampled through the plane's homography and box-filtered down.
inline cv::Mat1b DrawBoard(const calib::Checkerboard& board, const Eigen::Matrix3d& k,
                           const Pose& camera_from_board, cv::Size size) {
  const int px_per_square = 32, ss = 4;
  const int squares_x = board.cols + 3, squares_y = board.rows + 3;  // pattern + margin
  cv::Mat1b texture(squares_y * px_per_square, squares_x * px_per_square, uchar(230));
  for (int j = -1; j < board.rows; ++j) {
    for (int i = -1; i < board.cols; ++i) {
      if ((i + j + 2) % 2 != 0) continue;
      cv::rectangle(
          texture,
          cv::Rect((i + 2) * px_per_square, (j + 2) * px_per_square, px_per_square, px_per_square),
          cv::Scalar(15), cv::FILLED);
    }
  }
  // texture pixel (u, v) -> board (x, y) in metres: corner (0, 0) is at texture (2, 2) squares;
  // texture pixel centres are at u + 0.5.
  const double m = board.square_m / px_per_square;
  Eigen::Matrix3d board_from_texture;
  board_from_texture << m, 0, (0.5 - 2 * px_per_square) * m, 0, m, (0.5 - 2 * px_per_square) * m, 0,
      0, 1;
  Eigen::Matrix3d plane;
  plane.col(0) = camera_from_board.rotation.col(0);
  plane.col(1) = camera_from_board.rotation.col(1);
  plane.col(2) = camera_from_board.translation;
  // Image pixel x -> supersampled pixel U = ss x + (ss - 1) / 2 (pixel centres).
  Eigen::Matrix3d ss_from_image;
  ss_from_image << ss, 0, (ss - 1) / 2.0, 0, ss, (ss - 1) / 2.0, 0, 0, 1;
  const Eigen::Matrix3d h = ss_from_image * k * plane * board_from_texture;
  cv::Matx33d hcv;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) hcv(r, c) = h(r, c);
  }
  cv::Mat1b big;
  cv::warpPerspective(texture, big, hcv, cv::Size(size.width * ss, size.height * ss),
                      cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(128));
  cv::Mat1b out;
  cv::resize(big, out, size, 0, 0, cv::INTER_AREA);
  return out;
}

// Varied board poses in front of a camera: distance 0.5..0.9 m, tilted up to ~30 degrees.
inline std::vector<Pose> VariedBoardPoses(const calib::Checkerboard& board, int count) {
  std::vector<Pose> poses;
  const double w = (board.cols - 1) * board.square_m, h = (board.rows - 1) * board.square_m;
  for (int i = 0; i < count; ++i) {
    const double a = 0.45 * std::sin(1.3 * i + 0.4), b = 0.4 * std::cos(0.9 * i + 1.1);
    const double z = 0.55 + 0.3 * (i % 3) / 2.0;
    Pose p;
    p.rotation = (Eigen::AngleAxisd(a, Eigen::Vector3d::UnitY()) *
                  Eigen::AngleAxisd(b, Eigen::Vector3d::UnitX()) *
                  Eigen::AngleAxisd(0.2 * std::sin(2.1 * i), Eigen::Vector3d::UnitZ()))
                     .toRotationMatrix();
    const Eigen::Vector3d centre(0.05 * std::sin(3.1 * i), 0.04 * std::cos(2.3 * i), z);
    p.translation = centre - p.rotation * Eigen::Vector3d(w / 2, h / 2, 0);
    poses.push_back(p);
  }
  return poses;
}

}  // namespace hdr3d::test

#include "hdr3d/synth/boards.h"

#include <Eigen/Geometry>
#include <cmath>
#include <random>

#include "hdr3d/core/error.h"
#include "hdr3d/synth/simulate.h"

namespace hdr3d::synth {
namespace {

double Uniform(std::mt19937_64& rng, double lo, double hi) {
  return lo + (hi - lo) * (static_cast<double>(rng() >> 11) * (1.0 / 9007199254740992.0));
}

bool Inside(const CameraModel& model, const Pose& sensor_from_ref, const Eigen::Vector3d& p_ref,
            double margin_px) {
  Eigen::Vector2d px;
  if (!model.Project(sensor_from_ref * p_ref, &px)) return false;
  return px.x() >= margin_px && px.y() >= margin_px && px.x() <= model.width() - 1 - margin_px &&
         px.y() <= model.height() - 1 - margin_px;
}

}  // namespace

std::vector<Eigen::Vector3d> BoardCorners(const Board& board, const Pose& ref_from_board) {
  std::vector<Eigen::Vector3d> corners;
  for (int r = 0; r < board.rows; ++r) {
    for (int c = 0; c < board.cols; ++c) {
      corners.push_back(ref_from_board *
                        Eigen::Vector3d(c * board.square_m, r * board.square_m, 0));
    }
  }
  return corners;
}

std::vector<Pose> SampleBoardPoses(const Rig& rig, const Board& board, int count, uint64_t seed) {
  std::vector<Pose> poses;
  const double s = board.square_m;
  const double w = (board.cols - 1) * s, h = (board.rows - 1) * s;
  const std::vector<Eigen::Vector3d> outline = {{-2 * s, -2 * s, 0},    {w + 2 * s, -2 * s, 0},
                                                {-2 * s, h + 2 * s, 0}, {w + 2 * s, h + 2 * s, 0},
                                                {w / 2, -2 * s, 0},     {w / 2, h + 2 * s, 0}};
  std::mt19937_64 rng(MixSeed(seed, 0xB0A4D));
  for (int attempt = 0; attempt < 200000 && static_cast<int>(poses.size()) < count; ++attempt) {
    const double distance = Uniform(rng, 0.6, 1.4);
    const Eigen::Vector3d centre(Uniform(rng, -0.3, 0.3) * distance,
                                 Uniform(rng, -0.2, 0.2) * distance, distance);
    const double deg = 3.14159265358979323846 / 180.0;
    const Eigen::Matrix3d rotation =
        (Eigen::AngleAxisd(Uniform(rng, -35, 35) * deg, Eigen::Vector3d::UnitX()) *
         Eigen::AngleAxisd(Uniform(rng, -35, 35) * deg, Eigen::Vector3d::UnitY()) *
         Eigen::AngleAxisd(Uniform(rng, -20, 20) * deg, Eigen::Vector3d::UnitZ()))
            .toRotationMatrix();
    Pose ref_from_board;
    ref_from_board.rotation = rotation;
    ref_from_board.translation = centre - rotation * Eigen::Vector3d(w / 2, h / 2, 0);
    bool ok = true;
    for (const RigCamera& cam : rig.cameras) {
      const Pose colour_from_ref = cam.ref_from_colour().Inverse();
      const Pose depth_from_ref = cam.ref_from_depth.Inverse();
      for (const Eigen::Vector3d& corner : outline) {
        const Eigen::Vector3d p = ref_from_board * corner;
        ok = ok && Inside(cam.colour, colour_from_ref, p, 12) &&
             Inside(cam.depth, depth_from_ref, p, 12);
      }
      // The board's front (local -z) must face both sensors.
      const Eigen::Vector3d normal = -rotation.col(2);
      ok = ok && normal.dot(cam.ref_from_colour().translation - centre) > 0 &&
           normal.dot(cam.ref_from_depth.translation - centre) > 0;
    }
    if (ok) poses.push_back(ref_from_board);
  }
  if (static_cast<int>(poses.size()) < count) {
    throw InputError("--board", "found only " + std::to_string(poses.size()) + " of " +
                                    std::to_string(count) +
                                    " board poses visible to every sensor; use a smaller board");
  }
  return poses;
}

Scene BoardScene(const Scene& background, const Board& board, const Pose& ref_from_board,
                 double ir_lamp) {
  Scene scene = background;
  Material m;
  m.name = "calibration-board";
  m.albedo = {0.85, 0.85, 0.85};
  m.ir_albedo = 0.85;
  m.albedo2 = {0.04, 0.04, 0.04};
  m.ir_albedo2 = 0.04;
  scene.materials.push_back(m);
  Object o;
  o.shape = Object::Shape::kBoard;
  o.material = static_cast<int>(scene.materials.size()) - 1;
  o.centre = ref_from_board.translation;
  o.rotation = ref_from_board.rotation;
  o.board = board;
  scene.objects.push_back(o);
  scene.ambient_ir = ir_lamp;
  return scene;
}

}  // namespace hdr3d::synth

#pragma once
// Checkerboard calibration views for hdr3d-synth.

#include <vector>

#include "hdr3d/camera/rig.h"
#include "hdr3d/synth/scene.h"

namespace hdr3d::synth {

// `count` board poses (ref_from_board) in front of the rig, 0.6..1.4 m from camera 0, tilted up
// to 35 degrees, each with the whole board (margin included) at least 12 px inside every colour
// and depth image of the rig. Deterministic for a seed. Throws InputError when no such pose is
// found (a board too large for the rig's shared field of view).
std::vector<Pose> SampleBoardPoses(const Rig& rig, const Board& board, int count, uint64_t seed);

// `background` with a board added at `ref_from_board` (white squares albedo 0.85, black 0.04;
// the same in IR), lit for calibration: ambient IR raised to `ir_lamp` (an IR lamp, projector
// covered).
Scene BoardScene(const Scene& background, const Board& board, const Pose& ref_from_board,
                 double ir_lamp);

// The inner corners of `board` in the rig frame, row by row (OpenCV's order for a
// cols x rows pattern).
std::vector<Eigen::Vector3d> BoardCorners(const Board& board, const Pose& ref_from_board);

}  // namespace hdr3d::synth

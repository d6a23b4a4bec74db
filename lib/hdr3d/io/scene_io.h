#pragma once
// Scene YAML (format hdr3d-scene, docs/formats.md): the analytic scenes hdr3d-synth renders.

#include <string>
#include <vector>

#include "hdr3d/camera/pose.h"
#include "hdr3d/synth/scene.h"

namespace hdr3d {

synth::Scene ReadSceneYaml(const std::string& path);
synth::Scene ParseSceneYaml(const std::string& text, const std::string& source);
void WriteSceneYaml(const std::string& path, const synth::Scene& scene);
std::string FormatSceneYaml(const synth::Scene& scene);

// Checkerboard views of a calibration capture (format hdr3d-boards): the board and, per view,
// its true pose in the rig frame (ref_from_board: board frame as in synth::Board).
struct BoardViews {
  synth::Board board;
  std::vector<Pose> ref_from_board;
};
BoardViews ReadBoardsYaml(const std::string& path);
void WriteBoardsYaml(const std::string& path, const BoardViews& views);

}  // namespace hdr3d

#pragma once
// Ground truth for the renderer tests: the synthetic bulb room seen by the two-Kinect rig of
// examples/, at half resolution (320 x 240: the same lenses and poses, a quarter of the rays) so
// that the tests take seconds.

#include <opencv2/core.hpp>
#include <string>

#include "hdr3d/io/scene_io.h"
#include "hdr3d/io/yaml_io.h"
#include "hdr3d/synth/scene.h"
#include "hdr3d/synth/simulate.h"

namespace hdr3d::test {

// The same sensor at half the resolution: f / 2, and the principal point moved so that pixel
// centres keep their rays ((c + 0.5) / 2 - 0.5).
inline CameraModel HalfResolution(const CameraModel& m) {
  Intrinsics k = m.intrinsics();
  k.fx /= 2;
  k.fy /= 2;
  k.skew /= 2;
  k.cx = (k.cx + 0.5) / 2 - 0.5;
  k.cy = (k.cy + 0.5) / 2 - 0.5;
  k.width /= 2;
  k.height /= 2;
  return CameraModel(k, m.distortion());
}

inline Rig HalfResolution(Rig rig) {
  for (RigCamera& c : rig.cameras) {
    c.colour = HalfResolution(c.colour);
    c.depth = HalfResolution(c.depth);
  }
  return rig;
}

// The bulb room, the half-resolution rig, its rays, both cameras' truth and true points.
struct BulbRoom {
  synth::Scene scene;
  Rig rig;
  std::vector<synth::CameraTruth> truth;
  std::vector<PointCloud7> points;  // TruePoints of camera 0 and camera 1
  PointCloud7 merged;               // both, camera 0's first

  BulbRoom() {
    const std::string ex = std::string(HDR3D_SOURCE_DIR) + "/examples";
    scene = ReadSceneYaml(ex + "/scenes/bulb-room.yaml");
    rig = HalfResolution(ReadRigYaml(ex + "/rig-two-kinects.yaml"));
    const synth::RigRays rays(rig);
    for (int c = 0; c < 2; ++c) {
      truth.push_back(synth::RenderTruth(scene, rig, rays, c, 1));
      points.push_back(synth::TruePoints(scene, rig, rays, c));
      merged.points.insert(merged.points.end(), points.back().points.begin(),
                           points.back().points.end());
    }
  }
};

inline const BulbRoom& SharedBulbRoom() {
  static const BulbRoom room;
  return room;
}

}  // namespace hdr3d::test

#include "hdr3d/synth/rig_capture.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "hdr3d/core/enum_names.h"
#include "hdr3d/core/error.h"

namespace hdr3d::synth {

RigCaptureOptions::Mode ParseRigCaptureMode(const std::string& name, const std::string& source) {
  using Mode = RigCaptureOptions::Mode;
  static const std::pair<Mode, const char*> kNames[] = {{Mode::kSequence, "sequence"},
                                                        {Mode::kNdPair, "nd-pair"},
                                                        {Mode::kWyckoff, "wyckoff"},
                                                        {Mode::kCheckerboard, "checkerboard"}};
  return EnumFromName(kNames, name, "mode", source);
}

Scene GreyWallScene() {
  Scene scene;
  scene.name = "grey wall";
  Material grey;
  grey.name = "grey-wall";
  scene.materials.push_back(grey);
  Object wall;
  wall.centre = {0, 0, 3};
  scene.objects.push_back(wall);
  return scene;
}

void SimulateRigCapture(const Scene& scene, const Rig& rig, const RigCaptureOptions& options,
                        RigCaptureSink* sink,
                        const std::function<void(size_t done, size_t total)>& progress) {
  using Mode = RigCaptureOptions::Mode;
  const std::vector<double>& exposures = options.exposures;
  if (exposures.empty()) throw InputError("exposures", "give at least one exposure");
  if (options.camera < 0 || options.camera >= static_cast<int>(rig.cameras.size())) {
    throw InputError("camera", "the rig has " + std::to_string(rig.cameras.size()) + " camera(s)");
  }
  if (options.mode == Mode::kNdPair && options.nd_transmission.size() != rig.cameras.size()) {
    throw InputError("nd_transmission", "needs one value per rig camera");
  }
  const auto report = [&](size_t done, size_t total) {
    if (progress) progress(done, total);
  };
  const RigRays rays(rig);
  if (options.mode == Mode::kCheckerboard) {
    const std::vector<Pose> poses =
        SampleBoardPoses(rig, options.board, options.views, options.seed);
    report(0, poses.size());
    for (size_t v = 0; v < poses.size(); ++v) {
      const Scene view = BoardScene(scene, options.board, poses[v], options.ir_lamp);
      for (size_t c = 0; c < rig.cameras.size(); ++c) {
        const CameraTruth truth =
            RenderTruth(view, rig, rays, static_cast<int>(c), std::max(4, options.supersampling));
        CapturedFrame info;
        info.camera = static_cast<int>(c);
        info.index = static_cast<int>(v);
        info.exposure.colour_k = exposures[0];
        info.exposure.ir_k = exposures[0];
        info.exposure.projector_on = false;
        info.has_depth = false;
        info.has_ir = true;
        sink->Frame(
            info, SimulateCapture(view.sensor, truth, info.exposure, MixSeed(options.seed, c, v)));
      }
      report(v + 1, poses.size());
    }
    if (options.truth) sink->BoardPoses(options.board, poses);
    return;
  }
  std::vector<int> cams;
  if (options.mode == Mode::kNdPair) {
    for (size_t c = 0; c < rig.cameras.size(); ++c) cams.push_back(static_cast<int>(c));
  } else {
    cams.push_back(options.camera);
  }
  int n = options.frames;
  if (options.mode == Mode::kWyckoff) n = static_cast<int>(exposures.size());
  if (n == 0) n = options.mode == Mode::kNdPair ? 1 : 2 * static_cast<int>(exposures.size());
  PointCloud7 points;
  report(0, n * cams.size());
  size_t done = 0;
  // Frame i of camera c from its truth: exposure i mod n (behind camera c's ND filter).
  auto capture_frame = [&](int c, int i, const CameraTruth& truth) {
    const double k = exposures[i % exposures.size()];
    CapturedFrame info;
    info.camera = c;
    info.index = i;
    info.nd_transmission = options.mode == Mode::kNdPair ? options.nd_transmission[c] : 1.0;
    info.exposure.colour_k = k * info.nd_transmission;
    info.exposure.ir_k = k * info.nd_transmission;
    info.has_ir = options.ir;
    sink->Frame(info,
                SimulateCapture(scene.sensor, truth, info.exposure, MixSeed(options.seed, c, i)));
    report(++done, n * cams.size());
  };
  if (!options.trajectory.empty()) {
    if (options.mode != Mode::kSequence && options.mode != Mode::kNdPair) {
      throw InputError("trajectory", "only a sequence or an ND pair moves");
    }
    if (options.trajectory.size() < static_cast<size_t>(n)) {
      throw InputError("trajectory", std::to_string(options.trajectory.size()) + " pose(s) for " +
                                         std::to_string(n) + " frames");
    }
    for (int c : cams) {
      std::vector<Pose> world_from_depth;
      for (int i = 0; i < n; ++i) {
        Rig moved = rig;
        for (RigCamera& m : moved.cameras)
          m.ref_from_depth = options.trajectory[i] * m.ref_from_depth;
        const CameraTruth truth = RenderTruth(scene, moved, rays, c, options.supersampling);
        world_from_depth.push_back(moved.cameras[c].ref_from_depth);
        if (options.truth) sink->FrameTruth(c, i, truth);
        capture_frame(c, i, truth);
      }
      if (options.truth) sink->Trajectory(c, world_from_depth);
    }
    return;
  }
  for (int c : cams) {
    const CameraTruth truth = RenderTruth(scene, rig, rays, c, options.supersampling);
    if (options.truth) {
      sink->CameraTruth(c, truth);
      const PointCloud7 p = TruePoints(scene, rig, rays, c);
      points.points.insert(points.points.end(), p.points.begin(), p.points.end());
    }
    for (int i = 0; i < n; ++i) capture_frame(c, i, truth);
  }
  if (options.truth) sink->TruePoints(points);
}

std::vector<Pose> HandHeldTrajectory(int frames, double fps, double speed_mps, double turn_dps,
                                     uint64_t seed) {
  if (frames < 1 || !(fps > 0) || !(speed_mps >= 0) || !(turn_dps >= 0) ||
      !std::isfinite(speed_mps) || !std::isfinite(turn_dps)) {
    throw InputError("trajectory", "needs frames >= 1, fps > 0, speed and turn rate >= 0");
  }
  constexpr double kPi = 3.14159265358979323846;
  const double w_sway = 2 * kPi * 0.2, w_bob = 2 * kPi * 1.8, w_yaw = 2 * kPi * 0.3,
               w_pitch = 2 * kPi * 0.45;
  // Phases from the seed; each motion's peak rate is reached along the path.
  auto phase = [&](uint64_t k) {
    return 2 * kPi * static_cast<double>(MixSeed(seed, 0x7a, k) >> 11) / 9007199254740992.0;
  };
  const double p_sway = phase(1), p_bob = phase(2), p_yaw = phase(3), p_pitch = phase(4);
  const double turn = turn_dps * kPi / 180;
  auto at = [&](double t) {
    Pose p;
    p.translation =
        Eigen::Vector3d(speed_mps / w_sway * (std::sin(w_sway * t + p_sway) - std::sin(p_sway)),
                        0.01 * (std::sin(w_bob * t + p_bob) - std::sin(p_bob)), 0);
    const double yaw = turn / w_yaw * (std::sin(w_yaw * t + p_yaw) - std::sin(p_yaw));
    const double pitch = turn / 3 / w_pitch * (std::sin(w_pitch * t + p_pitch) - std::sin(p_pitch));
    p.rotation = (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitY()) *
                  Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitX()))
                     .toRotationMatrix();
    return p;
  };
  std::vector<Pose> poses;
  for (int i = 0; i < frames; ++i) poses.push_back(at(i / fps));
  return poses;
}

}  // namespace hdr3d::synth

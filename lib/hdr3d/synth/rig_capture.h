#pragma once
// A whole synthetic capture of a rig, as hdr3d-synth makes it: which cameras record which frames
// at which exposures in each mode, each frame simulated (simulate.h) and handed to a sink in
// capture order, with the truth of every camera. No file is written here: a sink does that (the
// capture layout's writer is io/synth_capture_writer.h).

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "hdr3d/camera/rig.h"
#include "hdr3d/cloud/point_cloud7.h"
#include "hdr3d/synth/boards.h"
#include "hdr3d/synth/scene.h"
#include "hdr3d/synth/simulate.h"

namespace hdr3d::synth {

struct RigCaptureOptions {
  enum class Mode {
    kSequence,     // one camera (`camera`) cycling through `exposures`
    kNdPair,       // every camera at once, camera j behind ND transmission nd_transmission[j]
    kWyckoff,      // one camera, one frame per exposure
    kCheckerboard  // `views` board poses seen by every sensor: colour and IR under an IR lamp,
                   // projector off (no depth), at exposures[0]
  };
  Mode mode = Mode::kSequence;
  std::vector<double> exposures = {1, 0.125};         // k, relative; they scale colour and IR alike
  std::vector<double> nd_transmission = {1, 0.0625};  // kNdPair: one per rig camera, in (0, 1]
  // Frames per camera: kSequence 0 = 2 x the exposures, kNdPair 0 = 1; kWyckoff always one per
  // exposure. Frames of a static scene differ in their noise only.
  int frames = 0;
  int camera = 0;  // kSequence, kWyckoff
  int views = 20;  // kCheckerboard
  Board board;
  double ir_lamp = 0.35;  // kCheckerboard: IR lamp irradiance, fraction of IR full scale
  int supersampling = 2;  // n x n samples per pixel (kCheckerboard: at least 4)
  uint64_t seed = 1;      // noise and board poses: the same seed gives identical frames
  bool truth = true;      // hand each camera's truth and the true points to the sink
  bool ir = false;        // static modes: frames carry their IR image too
  // kSequence and kNdPair: the rig moves, frame i taken with every camera at
  // trajectory[i] * ref_from_depth (trajectory[i]: world from rig, the scene in the world frame;
  // HandHeldTrajectory, or a pose list). Empty: the rig stands still. One pose per frame.
  std::vector<Pose> trajectory;
};

// A hand-held or head-worn path for `frames` frames at `fps`: the rig sways sideways (x) and
// bobs (y, 1 cm at a walking pace of 1.8 Hz) with peak speed `speed_mps`, and turns about y
// (yaw) with peak angular rate `turn_dps` and about x (pitch) at a third of it; smooth
// (sinusoids of 0.2-0.45 Hz), frame 0 the identity, phases drawn from `seed`. Excursions stay
// within 2 speed / (0.4 pi) metres and 2 turn / (0.6 pi) degrees of the start, so a scene built
// for the static rig stays mostly in view.
std::vector<Pose> HandHeldTrajectory(int frames, double fps, double speed_mps, double turn_dps,
                                     uint64_t seed);

// "sequence", "nd-pair", "wyckoff", "checkerboard"; InputError naming `source` otherwise.
RigCaptureOptions::Mode ParseRigCaptureMode(const std::string& name, const std::string& source);

// The scene of a checkerboard capture given none: a grey wall 3 m in front of the rig.
Scene GreyWallScene();

// One frame as the sink receives it.
struct CapturedFrame {
  int camera = 0;  // rig camera index
  int index = 0;   // frame number in its camera
  Exposure exposure;
  double nd_transmission = 1;
  bool has_depth = true, has_ir = false;  // which of frame's images belong to the capture
};

// Receives a capture in order. Static modes: per camera, its truth (when options.truth), then
// its frames; at the end the true points of every camera (when options.truth). A moving rig
// (options.trajectory): per camera, per frame, the frame's truth then the frame; at the end
// each camera's trajectory (when options.truth). kCheckerboard: per view, the frame of every
// camera; at the end the board poses (when options.truth).
class RigCaptureSink {
 public:
  virtual ~RigCaptureSink() = default;
  virtual void Frame(const CapturedFrame& info, const synth::Frame& frame) = 0;
  virtual void CameraTruth(int /*camera*/, const synth::CameraTruth& /*truth*/) {}
  // A moving rig: frame `index`'s truth, its depth sensor at world_from_depth.
  virtual void FrameTruth(int /*camera*/, int /*index*/, const synth::CameraTruth& /*truth*/) {}
  // A moving rig: world from depth sensor of every frame of `camera`, in frame order.
  virtual void Trajectory(int /*camera*/, const std::vector<Pose>& /*world_from_depth*/) {}
  virtual void TruePoints(const PointCloud7& /*points*/) {}
  virtual void BoardPoses(const Board& /*board*/, const std::vector<Pose>& /*ref_from_board*/) {}
};

// Simulates the capture of `scene` by `rig` (the true geometry) into `sink`. `progress` (may be
// empty) is called with (0, total) first, then after every view (kCheckerboard) or frame.
// Throws InputError for a camera index or ND list that does not fit the rig.
void SimulateRigCapture(const Scene& scene, const Rig& rig, const RigCaptureOptions& options,
                        RigCaptureSink* sink,
                        const std::function<void(size_t done, size_t total)>& progress = {});

}  // namespace hdr3d::synth

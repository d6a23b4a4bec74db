#pragma once
// Writes a synthetic capture (synth/rig_capture.h) to disk in the layout hdr3d-capture writes
// (docs/capture-layout.md, through capture_layout.h), with the truth in OUT/gt/.

#include <string>
#include <vector>

#include "hdr3d/camera/rig.h"
#include "hdr3d/synth/rig_capture.h"

namespace hdr3d {

class SynthCaptureWriter : public synth::RigCaptureSink {
 public:
  // What was written of one frame.
  struct Written {
    int camera = 0, index = 0;
    double colour_k = 1, ir_k = 1;
    double depth_valid_fraction = -1;  // of its depth pixels; -1: the frame has no depth
  };

  // Into the existing folder `out`; the truth into out/gt (created) unless `with_truth` is off.
  // `rig`, `scene` and `fps` (for timestamps) must outlive the writer.
  SynthCaptureWriter(std::string out, const Rig& rig, const synth::Scene& scene, double fps,
                     bool with_truth);

  // OUT/rig.yaml and depth-model.yaml, and in gt/ the rig, the true response, the depth model
  // and the scene.
  void WriteSetup() const;

  void Frame(const synth::CapturedFrame& info, const synth::Frame& frame) override;
  // gt/CAMERA.depth.exr, .radiance.exr (certainty 1) and .measurable.png.
  void CameraTruth(int camera, const synth::CameraTruth& truth) override;
  // A moving rig: gt/CAMERA/NNNNNN.depth.exr, .radiance.exr, .measurable.png per frame, and
  // gt/CAMERA.trajectory.txt (TUM trajectory: frame time, world from depth sensor).
  void FrameTruth(int camera, int index, const synth::CameraTruth& truth) override;
  void Trajectory(int camera, const std::vector<Pose>& world_from_depth) override;
  void TruePoints(const PointCloud7& points) override;  // gt/points.ply, display colours
  void BoardPoses(const synth::Board& board, const std::vector<Pose>& ref_from_board) override;

  const std::vector<Written>& written() const { return written_; }

 private:
  void WriteTruth(const std::string& stem, const synth::CameraTruth& truth);

  std::string out_, gt_;
  const Rig& rig_;
  const synth::Scene& scene_;
  double fps_;
  bool with_truth_;
  std::vector<Written> written_;
};

}  // namespace hdr3d

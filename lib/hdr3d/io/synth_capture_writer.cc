#include "hdr3d/io/synth_capture_writer.h"

#include <cstdio>
#include <filesystem>
#include <opencv2/core.hpp>

#include "hdr3d/depth/depth_map.h"
#include "hdr3d/io/atomic_file.h"
#include "hdr3d/io/camera_formats.h"
#include "hdr3d/io/capture_layout.h"
#include "hdr3d/io/exr_io.h"
#include "hdr3d/io/image_io.h"
#include "hdr3d/io/ply_io.h"
#include "hdr3d/io/scene_io.h"
#include "hdr3d/io/yaml_io.h"

namespace hdr3d {

namespace fs = std::filesystem;

SynthCaptureWriter::SynthCaptureWriter(std::string out, const Rig& rig, const synth::Scene& scene,
                                       double fps, bool with_truth)
    : out_(std::move(out)),
      gt_(out_ + "/gt"),
      rig_(rig),
      scene_(scene),
      fps_(fps),
      with_truth_(with_truth) {
  if (with_truth_) fs::create_directories(gt_);
}

void SynthCaptureWriter::WriteSetup() const {
  WriteRigYaml(out_ + "/rig.yaml", rig_);
  WriteDepthModelYaml(out_ + "/depth-model.yaml", scene_.sensor.depth_model);
  if (!with_truth_) return;
  WriteRigYaml(gt_ + "/rig.yaml", rig_);
  WriteResponseYaml(gt_ + "/response.yaml", synth::TrueResponse(scene_.sensor));
  WriteDepthModelYaml(gt_ + "/depth-model.yaml", scene_.sensor.depth_model);
  WriteSceneYaml(gt_ + "/scene.yaml", scene_);
}

void SynthCaptureWriter::Frame(const synth::CapturedFrame& c, const synth::Frame& frame) {
  const RigCamera& cam = rig_.cameras.at(c.camera);
  const fs::path dir = fs::path(out_) / cam.name;
  fs::create_directories(dir);
  FrameInfo info;
  info.camera = cam.name;
  info.index = c.index;
  info.timestamp_s = c.index / fps_;
  info.colour_exposure_k = c.exposure.colour_k;
  info.nd_transmission = c.nd_transmission;
  info.colour_bits = scene_.sensor.colour_bits;
  info.ir_exposure_k = c.exposure.ir_k;
  FrameImages images;
  images.colour = &frame.colour;
  if (c.has_depth) images.depth = &frame.depth_raw;
  if (c.has_ir) images.ir = &frame.ir;
  WriteFrame(dir.string(), info, images);
  Written w{c.camera, c.index, c.exposure.colour_k, c.exposure.ir_k, -1};
  if (c.has_depth) {
    const int invalid = static_cast<int>(scene_.sensor.depth_model.invalid_code);
    w.depth_valid_fraction =
        double(cv::countNonZero(frame.depth_raw != invalid)) / frame.depth_raw.total();
  }
  written_.push_back(w);
}

void SynthCaptureWriter::FrameTruth(int camera, int index, const synth::CameraTruth& truth) {
  const fs::path dir = fs::path(gt_) / rig_.cameras.at(camera).name;
  fs::create_directories(dir);
  WriteTruth((dir / FrameStem(index)).string(), truth);
}

void SynthCaptureWriter::Trajectory(int camera, const std::vector<Pose>& world_from_depth) {
  std::vector<LabelledPose> poses;
  for (size_t i = 0; i < world_from_depth.size(); ++i) {
    char t[32];
    std::snprintf(t, sizeof t, "%.6f", static_cast<double>(i) / fps_);
    poses.push_back({t, world_from_depth[i]});
  }
  WriteFileAtomically(gt_ + "/" + rig_.cameras.at(camera).name + ".trajectory.txt",
                      "# hdr3d-synth: world from depth sensor, timestamp tx ty tz qx qy qz qw\n" +
                          FormatPoseList(poses, PoseListFormat::kTum));
}

void SynthCaptureWriter::CameraTruth(int camera, const synth::CameraTruth& truth) {
  WriteTruth(gt_ + "/" + rig_.cameras.at(camera).name, truth);
}

void SynthCaptureWriter::WriteTruth(const std::string& stem, const synth::CameraTruth& truth) {
  DepthMap depth;
  depth.depth_m = truth.depth_m.clone();
  cv::Mat valid = truth.depth_m > 0;
  valid.convertTo(depth.certainty, CV_32F, 1.0 / 255);
  depth.model = "ground truth (Z of the first surface at each depth pixel centre)";
  WriteDepthExr(stem + ".depth.exr", depth);
  RadianceImage radiance;
  radiance.light = truth.radiance.clone();
  radiance.certainty = cv::Mat1f(truth.radiance.size(), 1.0f);
  WriteRadianceExr(stem + ".radiance.exr", radiance);
  WriteImage(stem + ".measurable.png", truth.measurable);
}

void SynthCaptureWriter::TruePoints(const PointCloud7& points) {
  PointCloud7 coloured = points;
  AssignDisplayColours(&coloured, DisplayColours::kNormalised);
  WritePly(gt_ + "/points.ply", coloured);
}

void SynthCaptureWriter::BoardPoses(const synth::Board& board,
                                    const std::vector<Pose>& ref_from_board) {
  WriteBoardsYaml(gt_ + "/boards.yaml", BoardViews{board, ref_from_board});
}

}  // namespace hdr3d

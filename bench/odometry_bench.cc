// RGB-D odometry per VGA frame pair (issue 24), one core, peers in the same process:
//  - BM_OdometryVga: hdr3d's exposure-invariant odometry (lib/hdr3d/motion/rgbd_odometry.h) of a
//    pair 1.7 cm and 1 degree apart (a walking pace at 30 FPS), frames at k = 1 and 1/4: the
//    source frame's preparation (pyramids) plus the alignment, as the tracker pays per frame.
//  - BM_Open3dOdometryVga (when Open3D's C++ library is found): Open3D 0.16's
//    ComputeRGBDOdometry (hybrid term, its default 3 levels of 20/10/5 steps) on the same two
//    frames (one registered pinhole camera): the RGBD images are made once, outside the timing
//    (Open3D builds its pyramids inside the call, as ours are built in the loop). OpenMP is
//    limited to one thread.
// Counters: the alignment's error against the true motion (mm, degrees).

#include <benchmark/benchmark.h>

#include <Eigen/Geometry>
#include <cmath>

#include "hdr3d/cloud/backproject.h"
#include "hdr3d/depth/depth_map.h"
#include "hdr3d/io/scene_io.h"
#include "hdr3d/io/yaml_io.h"
#include "hdr3d/motion/rgbd_odometry.h"
#include "hdr3d/photometric/merge_radiance.h"
#include "hdr3d/synth/simulate.h"

#ifdef HDR3D_BENCH_OPEN3D
#include <omp.h>
#include <open3d/geometry/Image.h>
#include <open3d/geometry/RGBDImage.h>
#include <open3d/pipelines/odometry/Odometry.h>
#endif

namespace {

using namespace hdr3d;

const std::string kExamples = HDR3D_SOURCE_DIR "/examples";

// Two frames of the bulb room from a registered VGA pinhole camera (the colour sensor of the
// example rig's kinect0, no distortion, depth seen by the same sensor), the second moved by
// 1.7 cm and 1 degree; k = 1 then 1/4.
struct Pair {
  Rig rig;
  synth::Scene scene = ReadSceneYaml(kExamples + "/scenes/bulb-room.yaml");
  Response response = synth::TrueResponse(scene.sensor);
  synth::Frame frame[2];
  DepthMap depth[2];
  RadianceImage radiance[2];
  Pose truth;  // frame 0 from frame 1

  Pair() {
    const Rig example = ReadRigYaml(kExamples + "/rig-two-kinects.yaml");
    Intrinsics in = example.cameras[0].colour.intrinsics();
    RigCamera cam;
    cam.name = "kinect0";
    cam.colour = cam.depth = CameraModel(in, {});
    rig.cameras = {cam};
    Pose move;
    move.rotation = Eigen::AngleAxisd(M_PI / 180, Eigen::Vector3d::UnitY()).toRotationMatrix();
    move.translation = Eigen::Vector3d(0.017, 0.002, 0.003);
    truth = move;
    for (int i = 0; i < 2; ++i) {
      Rig moved = rig;
      if (i == 1) moved.cameras[0].ref_from_depth = move;
      const synth::RigRays rays(moved);
      const synth::CameraTruth t = synth::RenderTruth(scene, moved, rays, 0, 2);
      const double k = i == 0 ? 1 : 0.25;
      frame[i] = synth::SimulateCapture(scene.sensor, t, {k, k, true}, synth::MixSeed(3, i));
      depth[i] = DecodeDepth(frame[i].depth_raw, scene.sensor.depth_model);
      radiance[i] = MergeRadiance({frame[i].colour}, {k}, response);
    }
  }
};

const Pair& SharedPair() {
  static const Pair* p = new Pair();
  return *p;
}

void ReportError(benchmark::State& state, const Pose& estimate, const Pose& truth) {
  const Pose e = truth.Inverse() * estimate;
  state.counters["error_mm"] = 1e3 * e.translation.norm();
  state.counters["error_deg"] = Eigen::AngleAxisd(e.rotation).angle() * 180 / M_PI;
}

void BM_OdometryVga(benchmark::State& state) {
  const Pair& p = SharedPair();
  OdometryOptions options;
  options.depth_sigma_at_1m_m = p.scene.sensor.depth_model.SigmaAt1mM(0.5);
  const OdometryFrame target(p.rig.cameras[0], p.depth[0], &p.radiance[0], options);
  OdometryResult r;
  for (auto _ : state) {
    const OdometryFrame source(p.rig.cameras[0], p.depth[1], &p.radiance[1], options);
    r = EstimateOdometry(target, source, Pose{}, options);
    benchmark::DoNotOptimize(r);
  }
  ReportError(state, r.target_from_source, p.truth);
}
BENCHMARK(BM_OdometryVga)->Unit(benchmark::kMillisecond)->UseRealTime();

#ifdef HDR3D_BENCH_OPEN3D
open3d::geometry::RGBDImage Open3dFrame(const synth::Frame& f, const DepthMap& depth) {
  open3d::geometry::Image colour, z;
  colour.Prepare(f.colour.cols, f.colour.rows, 3, 1);
  for (int y = 0; y < f.colour.rows; ++y) {
    for (int x = 0; x < f.colour.cols; ++x) {
      const cv::Vec3b bgr = f.colour.at<cv::Vec3b>(y, x);
      uint8_t* px = colour.PointerAt<uint8_t>(x, y, 0);
      px[0] = bgr[2], px[1] = bgr[1], px[2] = bgr[0];
    }
  }
  z.Prepare(depth.width(), depth.height(), 1, 2);
  for (int y = 0; y < depth.height(); ++y) {
    for (int x = 0; x < depth.width(); ++x) {
      *z.PointerAt<uint16_t>(x, y) =
          static_cast<uint16_t>(std::lround(1000.0 * depth.depth_m(y, x)));
    }
  }
  return *open3d::geometry::RGBDImage::CreateFromColorAndDepth(colour, z, 1000.0, 10.0, true);
}

void BM_Open3dOdometryVga(benchmark::State& state) {
  const Pair& p = SharedPair();
  omp_set_num_threads(1);
  const Intrinsics& in = p.rig.cameras[0].depth.intrinsics();
  const open3d::camera::PinholeCameraIntrinsic intrinsic(in.width, in.height, in.fx, in.fy, in.cx,
                                                         in.cy);
  const open3d::geometry::RGBDImage target = Open3dFrame(p.frame[0], p.depth[0]);
  open3d::pipelines::odometry::OdometryOption option;
  option.depth_max_ = 10.0;  // the room is 5 m deep (Open3D's default: 4 m)
  const open3d::geometry::RGBDImage source = Open3dFrame(p.frame[1], p.depth[1]);
  Eigen::Matrix4d estimate = Eigen::Matrix4d::Identity();
  for (auto _ : state) {
    const auto r = open3d::pipelines::odometry::ComputeRGBDOdometry(
        source, target, intrinsic, Eigen::Matrix4d::Identity(),
        open3d::pipelines::odometry::RGBDOdometryJacobianFromHybridTerm(), option);
    estimate = std::get<1>(r);
    benchmark::DoNotOptimize(estimate);
  }
  // ComputeRGBDOdometry(source, target) returns target_from_source.
  ReportError(state, Pose::FromMatrix(estimate), p.truth);
}
BENCHMARK(BM_Open3dOdometryVga)->Unit(benchmark::kMillisecond)->UseRealTime();
#endif

}  // namespace

// The whole chain per frame pair, in-process, one core, stage by stage (issue: the paper's live
// rate is 30 FPS, <= 33 ms per frame pair). Two set-ups of the bulb room at VGA:
//  - ND pair: two cameras at once (k = 1 and k = 1/4 behind the ND filter): per camera decode the
//    raw depth, radiance of its frame, back-project and colour from both cameras (one fused call,
//    BackProjectColoured); merge the two clouds (projective association); render the point of eye.
//  - Alternating: one camera, frames at k = 1 and 1/4: decode both, merge depth (eq. 8), merge
//    radiance (two-exposure table), back-project + colour (fused), render.
//  - Alternating, moving (issue 24): the same camera walking (the second frame 1.7 cm and 1 degree
//    from the first, the pace of 0.5 m/s and 30 deg/s at 30 FPS): as Alternating, plus each
//    frame's own radiance and odometry pyramids, two odometry estimates per pair (a live tracker
//    aligns every frame to its predecessor: within the pair and to the next pair), the second
//    frame's depth warped into the first (merge-depth --poses) and its colour warped with
//    occlusion (merge-image --poses: WarpExposuresToFirst, MergeRadianceMasked), the sensors'
//    rays made once (as for back-projection). Goal: <= 2x Alternating in the same run.
// Counters give the mean milliseconds of each stage per frame pair.

#include <benchmark/benchmark.h>

#include <chrono>
#include <map>

#include "hdr3d/cloud/backproject.h"
#include "hdr3d/cloud/merge_cloud.h"
#include "hdr3d/depth/depth_map.h"
#include "hdr3d/depth/merge_depth.h"
#include "hdr3d/io/image_io.h"
#include "hdr3d/io/scene_io.h"
#include "hdr3d/io/yaml_io.h"
#include "hdr3d/motion/rgbd_odometry.h"
#include "hdr3d/motion/warp.h"
#include "hdr3d/photometric/merge_radiance.h"
#include "hdr3d/render/render.h"
#include "hdr3d/synth/simulate.h"

namespace {

using namespace hdr3d;
using Clock = std::chrono::steady_clock;

const std::string kExamples = HDR3D_SOURCE_DIR "/examples";

struct Frames {
  Rig rig = ReadRigYaml(kExamples + "/rig-two-kinects.yaml");
  VirtualCamera eye = ReadVirtualCameraYaml(kExamples + "/virtual-camera-eye.yaml");
  synth::Scene scene = ReadSceneYaml(kExamples + "/scenes/bulb-room.yaml");
  Response response = synth::TrueResponse(scene.sensor);
  synth::Frame nd[2];           // camera c at k = 1, 1/4
  synth::Frame alternating[2];  // camera 0 at k = 1, 1/4
  synth::Frame walking[2];      // camera 0 at k = 1, then moved by `step` at k = 1/4
  Pose step;                    // the second walking frame's depth sensor in the first's frame
  std::vector<PixelRays> rays;

  Frames() {
    const synth::RigRays synth_rays(rig);
    for (int c = 0; c < 2; ++c) {
      const synth::CameraTruth truth = synth::RenderTruth(scene, rig, synth_rays, c, 1);
      const double k = c == 0 ? 1 : 0.25;
      nd[c] = synth::SimulateCapture(scene.sensor, truth, {k, k, true}, synth::MixSeed(1, c));
      if (c == 0) {
        alternating[0] = nd[0];
        alternating[1] = synth::SimulateCapture(scene.sensor, truth, {0.25, 0.25, true}, 9);
      }
      rays.emplace_back(rig.cameras[c].depth);  // once per sensor, not per frame
    }
    walking[0] = alternating[0];
    step.rotation = Eigen::AngleAxisd(M_PI / 180, Eigen::Vector3d::UnitY()).toRotationMatrix();
    step.translation = Eigen::Vector3d(0.017, 0.002, 0.003);
    Rig moved = rig;
    moved.cameras[0].ref_from_depth = step;
    const synth::CameraTruth truth = synth::RenderTruth(scene, moved, synth::RigRays(moved), 0, 1);
    walking[1] = synth::SimulateCapture(scene.sensor, truth, {0.25, 0.25, true}, 11);
  }
};

const Frames& Shared() {
  static const Frames* f = new Frames();
  return *f;
}

struct StageTimer {
  std::map<std::string, double> total_ms;
  Clock::time_point last = Clock::now();
  void Start() { last = Clock::now(); }
  void Lap(const std::string& stage) {
    const Clock::time_point now = Clock::now();
    total_ms[stage] += std::chrono::duration<double, std::milli>(now - last).count();
    last = now;
  }
  void Report(benchmark::State& state) const {
    for (const auto& [stage, ms] : total_ms) {
      state.counters[stage + "_ms"] = ms / double(state.iterations());
    }
  }
};

void BM_ChainNdPairVga(benchmark::State& state) {
  const Frames& f = Shared();
  const DepthModel& model = f.scene.sensor.depth_model;
  const double k[2] = {1, 0.25};
  PointCloud7 cloud[2], merged;
  const Pose colour_from_ref[2] = {f.rig.cameras[0].ref_from_colour().Inverse(),
                                   f.rig.cameras[1].ref_from_colour().Inverse()};
  CloudRenderer renderer(RenderOptions{});
  RenderResult view;
  MergeCloudOptions merge_options;
  merge_options.association = MergeCloudOptions::Association::kProjective;
  merge_options.depth_model = model;
  StageTimer timer;
  for (auto _ : state) {
    timer.Start();
    DepthMap depth[2];
    RadianceImage radiance[2];
    for (int c = 0; c < 2; ++c) depth[c] = DecodeDepth(f.nd[c].depth_raw, model);
    timer.Lap("decode");
    for (int c = 0; c < 2; ++c) radiance[c] = MergeRadiance({f.nd[c].colour}, {k[c]}, f.response);
    timer.Lap("radiance");
    const std::vector<ColourSource> sources = {
        {&radiance[0], k[0], &f.rig.cameras[0].colour, colour_from_ref[0]},
        {&radiance[1], k[1], &f.rig.cameras[1].colour, colour_from_ref[1]}};
    for (int c = 0; c < 2; ++c) {
      BackProjectColoured(depth[c], f.rays[c], f.rig.cameras[c].ref_from_depth, c, {}, sources, {},
                          &cloud[c]);
    }
    timer.Lap("backproject_colour");
    MergeClouds({&cloud[0], &cloud[1]}, merge_options, &merged, nullptr, &f.rig);
    timer.Lap("merge_cloud");
    renderer.Render(merged, f.eye, &f.rig, &view);
    timer.Lap("render");
    benchmark::DoNotOptimize(view);
  }
  timer.Report(state);
  state.counters["points"] = double(merged.size());
}
BENCHMARK(BM_ChainNdPairVga)->Unit(benchmark::kMillisecond)->UseRealTime();

// The end of both one-camera chains: camera 0's HDR depth back-projected and coloured by its HDR
// radiance (one fused call), then rendered from the point of eye.
void BackProjectAndRender(const Frames& f, const DepthMap& depth, const RadianceImage& radiance,
                          StageTimer* timer, PointCloud7* cloud, CloudRenderer* renderer,
                          RenderResult* view) {
  const RigCamera& cam = f.rig.cameras[0];
  BackProjectColoured(depth, f.rays[0], cam.ref_from_depth, 0, {},
                      {{&radiance, 1, &cam.colour, cam.ref_from_colour().Inverse()}}, {}, cloud);
  timer->Lap("backproject_colour");
  renderer->Render(*cloud, f.eye, &f.rig, view);
  timer->Lap("render");
  benchmark::DoNotOptimize(*view);
}

void BM_ChainAlternatingVga(benchmark::State& state) {
  const Frames& f = Shared();
  const DepthModel& model = f.scene.sensor.depth_model;
  PointCloud7 cloud;
  CloudRenderer renderer(RenderOptions{});
  RenderResult view;
  StageTimer timer;
  for (auto _ : state) {
    timer.Start();
    std::vector<DepthMap> depth(2);
    for (int i = 0; i < 2; ++i) depth[i] = DecodeDepth(f.alternating[i].depth_raw, model);
    timer.Lap("decode");
    const DepthMap merged = MergeDepth(depth, model, {});
    timer.Lap("merge_depth");
    const RadianceImage radiance =
        MergeRadiance({f.alternating[0].colour, f.alternating[1].colour}, {1, 0.25}, f.response);
    timer.Lap("radiance");
    BackProjectAndRender(f, merged, radiance, &timer, &cloud, &renderer, &view);
  }
  timer.Report(state);
  state.counters["points"] = double(cloud.size());
}
BENCHMARK(BM_ChainAlternatingVga)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_ChainAlternatingMovingVga(benchmark::State& state) {
  const Frames& f = Shared();
  const DepthModel& model = f.scene.sensor.depth_model;
  const RigCamera& cam = f.rig.cameras[0];
  const double k[2] = {1, 0.25};
  PointCloud7 cloud;
  CloudRenderer renderer(RenderOptions{});
  RenderResult view;
  OdometryOptions odometry;
  odometry.depth_sigma_at_1m_m = model.SigmaAt1mM(0.5);
  MergeRadianceOptions masked;  // merge-image --poses: noise weighting, the reference test
  masked.reference_consistency_sigmas = 3;
  StageTimer timer;
  OdometryResult pose;
  size_t warped = 0;
  const CameraRays camera_rays(cam);  // once per camera, as PixelRays for back-projection
  for (auto _ : state) {
    timer.Start();
    std::vector<DepthMap> depth(2);
    for (int i = 0; i < 2; ++i) depth[i] = DecodeDepth(f.walking[i].depth_raw, model);
    timer.Lap("decode");
    RadianceImage own[2];
    for (int i = 0; i < 2; ++i) own[i] = MergeRadiance({f.walking[i].colour}, {k[i]}, f.response);
    const OdometryFrame first(cam, depth[0], &own[0], odometry),
        second(cam, depth[1], &own[1], odometry);
    timer.Lap("odometry_frames");
    pose = EstimateOdometry(first, second, Pose{}, odometry);
    // The tracker's other estimate per pair (the next pair's first frame to this second one),
    // the same work: here the pair the other way round.
    benchmark::DoNotOptimize(EstimateOdometry(second, first, Pose{}, odometry));
    timer.Lap("odometry");
    const std::vector<ExposureFrame> moving = {
        {f.walking[0].colour, depth[0], Pose{}},
        {f.walking[1].colour, depth[1], pose.target_from_source}};  // (shares depth[1]'s pixels)
    depth[1] = WarpDepth(depth[1], cam.depth, f.rays[0], pose.target_from_source, model);
    const DepthMap merged = MergeDepth(depth, model, {});
    timer.Lap("warp_merge_depth");
    const CompensatedExposures c =
        WarpExposuresToFirst(moving, cam, camera_rays, model, f.response.levels());
    warped = c.stats[1].warped;
    const RadianceImage radiance =
        MergeRadianceMasked(c.images, c.present, {1, 0.25}, f.response, masked);
    timer.Lap("warp_merge_radiance");
    BackProjectAndRender(f, merged, radiance, &timer, &cloud, &renderer, &view);
  }
  timer.Report(state);
  state.counters["points"] = double(cloud.size());
  state.counters["warped_px"] = double(warped);
  const Pose e = f.step.Inverse() * pose.target_from_source;
  state.counters["odometry_error_mm"] = 1e3 * e.translation.norm();
}
BENCHMARK(BM_ChainAlternatingMovingVga)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

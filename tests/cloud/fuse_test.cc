// The order-free N-way cloud merge (fuse_clouds.h) against the naive baselines: each camera's own
// cloud, and the plain union (concatenation) of the clouds. On hdr3d-synth's two-camera ND pair
// (bulb room and glare scene) with ground truth, and on the Redwood frames with their poses.

#include <gtest/gtest.h>

#include <Eigen/SVD>
#include <algorithm>
#include <fstream>
#include <map>
#include <memory>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <tuple>

#include "hdr3d/cloud/backproject.h"
#include "hdr3d/cloud/fuse_clouds.h"
#include "hdr3d/cloud/morton_kdtree.h"
#include "hdr3d/cloud/multiview_registration.h"
#include "hdr3d/depth/depth_map.h"
#include "hdr3d/eval/score.h"
#include "hdr3d/io/image_io.h"
#include "hdr3d/io/ply_io.h"
#include "hdr3d/io/scene_io.h"
#include "hdr3d/io/yaml_io.h"
#include "hdr3d/photometric/merge_radiance.h"
#include "hdr3d/render/render.h"
#include "hdr3d/synth/simulate.h"
#include "test_util.h"

namespace hdr3d {
namespace {

const std::string kExamples = std::string(HDR3D_SOURCE_DIR) + "/examples";

// The paper's two-camera ND set-up: camera 1 behind an ND filter of 1/4, each camera's cloud
// coloured by its own colour camera, and the true depth each depth sensor should see.
struct NdScene {
  Rig truth_rig = ReadRigYaml(kExamples + "/rig-two-kinects.yaml");
  Rig rig;  // the rig the clouds are made and fused with: the truth, or as calibrated
  synth::Scene scene;
  PointCloud7 cloud[2];
  PointCloud7 true_points;  // both cameras' true surface points where structured light measures
  cv::Mat1f true_depth[2];  // each depth sensor's true Z (0 = no surface)
  cv::Mat1b measurable[2];

  // name: a scene, with "@calibrated" for the rig as hdr3d-calibrate leaves it (scripts/
  // run-example's step 3b scores its calibration of this rig at 0.043 degrees and 0.21 mm:
  // camera 1 is moved by that much).
  explicit NdScene(std::string name) {
    rig = truth_rig;
    const size_t at = name.find('@');
    if (at != std::string::npos) {
      Pose error;
      error.rotation =
          Eigen::AngleAxisd(0.043 * M_PI / 180, Eigen::Vector3d(0.2, 1, -0.3).normalized())
              .toRotationMatrix();
      error.translation = Eigen::Vector3d(0.00021, -0.0001, 0.00005);
      rig.cameras[1].ref_from_depth = error * rig.cameras[1].ref_from_depth;
      name = name.substr(0, at);
    }
    scene = ReadSceneYaml(kExamples + "/scenes/" + name + ".yaml");
    const synth::RigRays rays(truth_rig);
    const Response response = synth::TrueResponse(scene.sensor);
    const double k[2] = {1, 0.25};
    for (int c = 0; c < 2; ++c) {
      const synth::CameraTruth truth = synth::RenderTruth(scene, truth_rig, rays, c, 1);
      const synth::Frame frame =
          synth::SimulateCapture(scene.sensor, truth, {k[c], k[c], true}, synth::MixSeed(7, c));
      const DepthMap depth = DecodeDepth(frame.depth_raw, scene.sensor.depth_model);
      const RadianceImage radiance = MergeRadiance({frame.colour}, {k[c]}, response);
      const RigCamera& cam = rig.cameras[c];
      cloud[c] = BackProject(depth, PixelRays(cam.depth), cam.ref_from_depth, c);
      RegisterColour(radiance, k[c], cam.colour, cam.ref_from_colour().Inverse(), {}, &cloud[c]);
      true_depth[c] = truth.depth_m.clone();
      measurable[c] = truth.measurable.clone();
      const PointCloud7 t = synth::TruePoints(scene, truth_rig, rays, c);
      size_t i = 0;
      for (int v = 0; v < truth.depth_m.rows; ++v) {
        for (int u = 0; u < truth.depth_m.cols; ++u) {
          if (truth.depth_m(v, u) > 0) {
            if (truth.measurable(v, u)) true_points.points.push_back(t.points[i]);
            ++i;
          }
        }
      }
    }
  }
};

const NdScene& Scene(const std::string& name) {
  static std::map<std::string, std::unique_ptr<const NdScene>> scenes;  // built once per scene
  auto it = scenes.find(name);
  if (it == scenes.end()) it = scenes.emplace(name, std::make_unique<const NdScene>(name)).first;
  return *it->second;
}

PointCloud7 Concat(const std::vector<const PointCloud7*>& clouds) {
  PointCloud7 c;
  for (const PointCloud7* p : clouds)
    c.points.insert(c.points.end(), p->points.begin(), p->points.end());
  return c;
}

// A cloud rendered into depth camera `c` of the rig, against that sensor's true depth over the
// pixels structured light could measure: coverage; median |error| over all covered pixels and
// over the pixels `own` (the camera's own cloud's render; empty = none) covers; and silhouette
// leaks, pixels where the render shows a surface behind the true one by more than 10 cm and
// more than 4 standard deviations of the depth noise there (far Kinect depth is that noisy on
// its own).
// A leak is "unexplained" when the true surface in front (the occluder) was measured there: an
// input point lies within half a pixel's footprint of it, so its splat covers the pixel and only
// the merge or the renderer can have lost it. Leaks behind surfaces no camera measured (the
// bulb room's dark cloth box, IR albedo 0.05 at 3.9 m, and its bulb; the glare scene's edges,
// where the measured occluder stops a pixel short) cannot be told from a clear view by any
// method: the data hold nothing in front of the background point.
struct ViewScore {
  double coverage = 0, median_error_m = 0, median_error_own_m = 0;
  long long leaks = 0, unexplained_leaks = 0;
  cv::Mat1b covered;
};
double Median(std::vector<double> v) {
  if (v.empty()) return std::nan("");
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}
ViewScore RenderInto(const PointCloud7& cloud, const NdScene& s, int c, const ViewScore* own,
                     const MortonKdTree* inputs = nullptr) {
  const VirtualCamera camera = VirtualCameraFromRig(s.rig, c, RigSensor::kDepth, Pose());
  const PixelRays rays = inputs ? PixelRays(s.truth_rig.cameras[c].depth) : PixelRays();
  const RenderResult r = RenderCloud(cloud, camera, &s.rig, RenderOptions());
  const DepthModel& model = s.scene.sensor.depth_model;
  const double sigma_codes = s.scene.sensor.disparity_noise + 0.29;  // noise and rounding
  long long n = 0, covered = 0;
  std::vector<double> errors, errors_own;
  ViewScore v;
  v.covered = cv::Mat1b(r.depth.depth_m.size(), 0);
  for (int y = 0; y < r.depth.depth_m.rows; ++y) {
    for (int x = 0; x < r.depth.depth_m.cols; ++x) {
      const float t = s.true_depth[c](y, x);
      if (!(t > 0) || !s.measurable[c](y, x)) continue;
      ++n;
      const float z = r.depth.depth_m(y, x);
      if (!(z > 0)) continue;
      ++covered;
      v.covered(y, x) = 255;
      errors.push_back(std::abs(z - t));
      if (own != nullptr && own->covered(y, x)) errors_own.push_back(std::abs(z - t));
      const double sigma = sigma_codes * std::abs(model.alpha) * t * t;
      if (z > t + std::max(0.1, 4 * sigma)) {
        ++v.leaks;
        if (inputs != nullptr) {
          const size_t i = size_t(y) * rays.width() + x;
          const Eigen::Vector3d occluder = s.truth_rig.cameras[c].ref_from_depth *
                                           Eigen::Vector3d(t * rays.x()[i], t * rays.y()[i], t);
          // Half a pixel's footprint on the occluder: a point nearer than that draws this
          // pixel (every splat covers at least the pixel its centre falls in).
          const float footprint = float(0.5 * t / s.truth_rig.cameras[c].depth.intrinsics().fx);
          uint32_t index;
          float d2;
          v.unexplained_leaks +=
              inputs->Nearest(float(occluder.x()), float(occluder.y()), float(occluder.z()),
                              footprint * footprint, 1, &index, &d2) > 0;
        }
      }
    }
  }
  v.coverage = double(covered) / double(n);
  v.median_error_m = Median(errors);
  v.median_error_own_m = Median(errors_own);
  return v;
}

FuseCloudsOptions OptionsFor(const NdScene& s) {
  FuseCloudsOptions o;
  o.depth_model = s.scene.sensor.depth_model;
  return o;
}

class FuseNdPair : public ::testing::TestWithParam<std::string> {};

TEST_P(FuseNdPair, IsNeverWorseThanTheUnionOrEachCameraAlone) {
  const NdScene& s = Scene(GetParam());
  const std::vector<const PointCloud7*> inputs = {&s.cloud[0], &s.cloud[1]};
  FuseCloudsStats stats;
  const FuseCloudsOptions options = OptionsFor(s);
  const PointCloud7 fused = FuseClouds(inputs, options, &s.rig, {}, &stats);
  const PointCloud7 both = Concat(inputs);
  const CloudScore su = ScoreCloud(both, s.true_points, 0.01);
  const CloudScore sf = ScoreCloud(fused, s.true_points, 0.01);
  std::printf(
      "%s: points %zu + %zu -> %zu (matched %zu, redundant %zu, flying %zu, median move %.2f mm, "
      "largest %.2f sigma); completeness union %.4f fused %.4f; precision union %.4f fused "
      "%.4f; median error union %.2f mm fused %.2f mm; duplicates (4 mm) union %.3f fused %.3f\n",
      GetParam().c_str(), s.cloud[0].size(), s.cloud[1].size(), fused.size(), stats.matched,
      stats.dropped_redundant, stats.flying, 1e3 * stats.median_move_m, stats.max_move_sigmas,
      su.completeness, sf.completeness, su.precision, sf.precision, 1e3 * su.accuracy_median_m,
      1e3 * sf.accuracy_median_m, CrossCameraDuplicateFraction(both, 0.004),
      CrossCameraDuplicateFraction(fused, 0.004));
  EXPECT_GE(sf.completeness, su.completeness - 0.005);
  EXPECT_GE(sf.precision, su.precision);
  EXPECT_LE(sf.accuracy_median_m, su.accuracy_median_m);
  EXPECT_LE(stats.max_move_sigmas, OptionsFor(s).max_move_sigmas + 1e-9);
  // --dedupe: one point per surface sample where a kept partner covers the dropped point's
  // pixel in its own camera; fewer points, every camera's coverage kept.
  FuseCloudsOptions dedupe = options;
  dedupe.drop_redundant = true;
  FuseCloudsStats dedupe_stats;
  const PointCloud7 compact = FuseClouds(inputs, dedupe, &s.rig, {}, &dedupe_stats);
  std::printf("  --dedupe: %zu points (%zu dropped), completeness %.4f\n", compact.size(),
              dedupe_stats.dropped_redundant, ScoreCloud(compact, s.true_points).completeness);
  EXPECT_LT(compact.size(), fused.size());
  EXPECT_GE(ScoreCloud(compact, s.true_points).completeness, su.completeness - 0.005);
  MortonKdTree input_tree;
  input_tree.Build(both);
  for (int c = 0; c < 2; ++c) {
    const ViewScore own = RenderInto(s.cloud[c], s, c, nullptr);
    const ViewScore uni = RenderInto(both, s, c, &own, &input_tree);
    const ViewScore fus = RenderInto(fused, s, c, &own, &input_tree);
    std::printf(
        "  rendered into depth camera %d: coverage own %.4f union %.4f fused %.4f; median "
        "error own %.2f mm, on its pixels union %.2f fused %.2f mm, everywhere union %.2f fused "
        "%.2f mm; leaks own %lld union %lld fused %lld, of which behind a measured surface "
        "union %lld fused %lld\n",
        c, own.coverage, uni.coverage, fus.coverage, 1e3 * own.median_error_m,
        1e3 * uni.median_error_own_m, 1e3 * fus.median_error_own_m, 1e3 * uni.median_error_m,
        1e3 * fus.median_error_m, own.leaks, uni.leaks, fus.leaks, uni.unexplained_leaks,
        fus.unexplained_leaks);
    EXPECT_GE(fus.coverage, own.coverage) << "camera " << c;
    EXPECT_GE(fus.coverage, uni.coverage - 0.005) << "camera " << c;
    EXPECT_LE(fus.median_error_own_m, own.median_error_m) << "camera " << c;
    EXPECT_LE(fus.leaks, uni.leaks) << "camera " << c;  // fusing adds no leak
    EXPECT_EQ(own.leaks, 0) << "camera " << c;
    EXPECT_EQ(fus.unexplained_leaks, 0) << "camera " << c;
    const ViewScore com = RenderInto(compact, s, c, &own);
    EXPECT_GE(com.coverage, own.coverage) << "camera " << c << ", --dedupe";
    EXPECT_GE(com.coverage, uni.coverage - 0.005) << "camera " << c << ", --dedupe";
  }
}

INSTANTIATE_TEST_SUITE_P(Scenes, FuseNdPair,
                         ::testing::Values("bulb-room", "glare", "bulb-room@calibrated",
                                           "glare@calibrated"),
                         [](const auto& info) {
                           std::string n = info.param;
                           for (char& ch : n) {
                             if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
                           }
                           return n;
                         });

// Sorted by position, for comparing point sets.
std::vector<Point7> Sorted(const PointCloud7& c) {
  std::vector<Point7> p = c.points;
  std::sort(p.begin(), p.end(), [](const Point7& a, const Point7& b) {
    return std::tie(a.x, a.y, a.z, a.camera_id) < std::tie(b.x, b.y, b.z, b.camera_id);
  });
  return p;
}

TEST(FuseClouds, GivesTheSamePointsForEveryOrderOfTheInputs) {
  const NdScene& s = Scene("bulb-room");
  // Three clouds: camera 0, camera 1, and camera 1's points of the left half as a third cloud
  // (so that a point can have partners in two other clouds).
  // (Every 3rd point of each, to keep the suite fast.)
  PointCloud7 c0, c1, c2;
  for (size_t i = 0; i < s.cloud[0].size(); i += 3) c0.points.push_back(s.cloud[0].points[i]);
  for (size_t i = 0; i < s.cloud[1].size(); i += 3) {
    const Point7& p = s.cloud[1].points[i];
    (p.x < 0 ? c2 : c1).points.push_back(p);
  }
  const std::vector<const PointCloud7*> base = {&c0, &c1, &c2};
  std::vector<int> perm = {0, 1, 2};
  std::vector<Point7> first;
  do {
    std::vector<const PointCloud7*> in;
    for (int i : perm) in.push_back(base[i]);
    const std::vector<Point7> got = Sorted(FuseClouds(in, OptionsFor(s), &s.rig));
    if (first.empty()) {
      first = got;
      continue;
    }
    ASSERT_EQ(got.size(), first.size()) << perm[0] << perm[1] << perm[2];
    double worst = 0;
    for (size_t i = 0; i < got.size(); ++i) {
      worst = std::max({worst, double(std::abs(got[i].x - first[i].x)),
                        double(std::abs(got[i].y - first[i].y)),
                        double(std::abs(got[i].z - first[i].z))});
    }
    EXPECT_LE(worst, 1e-6) << perm[0] << perm[1] << perm[2];
  } while (std::next_permutation(perm.begin(), perm.end()));
}

// The partner search and the fusion run on OpenCV's threads: the same bytes for 1 and 4 threads
// (points, order and every field), with the more expensive options (mixed pixels, --dedupe).
TEST(FuseClouds, GivesTheSameBytesForAnyThreadCount) {
  const NdScene& s = Scene("bulb-room");
  const std::vector<const PointCloud7*> in = {&s.cloud[0], &s.cloud[1]};
  FuseCloudsOptions o = OptionsFor(s);
  o.drop_redundant = true;
  const int threads = cv::getNumThreads();
  std::vector<PointCloud7> out;
  for (int t : {1, 4}) {
    cv::setNumThreads(t);
    out.push_back(FuseClouds(in, o, &s.rig));
  }
  cv::setNumThreads(threads);
  ASSERT_EQ(out[0].size(), out[1].size());
  ASSERT_GT(out[0].size(), 100000u);
  auto fields = [](const Point7& p) {
    return std::make_tuple(p.x, p.y, p.z, p.light_r, p.light_g, p.light_b, p.exposure_k,
                           p.certainty, p.light_certainty, p.camera_id, p.red, p.green, p.blue);
  };
  size_t differ = 0;
  for (size_t i = 0; i < out[0].size(); ++i) {
    differ += fields(out[0].points[i]) != fields(out[1].points[i]);
  }
  EXPECT_EQ(differ, 0u);
}

// ---- Redwood: five frames of a simulated Kinect with their poses ---------------------------

const std::string kRedwood = "rgbd_open3d_testdata";

// Open3D's trajectory log: per frame a line "id id id+1" and the 4 x 4 world_from_camera.
std::vector<Pose> ReadTrajectoryLog(const std::string& path) {
  std::ifstream in(path);
  std::vector<Pose> poses;
  int a, b, c;
  while (in >> a >> b >> c) {
    Eigen::Matrix4d m;
    for (int r = 0; r < 4; ++r) {
      for (int k = 0; k < 4; ++k) in >> m(r, k);
    }
    Pose p;
    // The log prints 6 digits: the nearest rotation (SVD), so that the pose validates.
    const Eigen::JacobiSVD<Eigen::Matrix3d> svd(m.block<3, 3>(0, 0),
                                                Eigen::ComputeFullU | Eigen::ComputeFullV);
    p.rotation = svd.matrixU() * svd.matrixV().transpose();
    p.translation = m.block<3, 1>(0, 3);
    poses.push_back(p);
  }
  return poses;
}

// Every second pixel of every second row (no averaging: mixed pixels stay as the sensor gave).
cv::Mat1w Half(const cv::Mat1w& full) {
  cv::Mat1w half(full.rows / 2, full.cols / 2);
  for (int y = 0; y < half.rows; ++y) {
    for (int x = 0; x < half.cols; ++x) half(y, x) = full(2 * y, 2 * x);
  }
  return half;
}

// The five frames as a rig whose "cameras" are the frames (ref_from_depth = the pose; world
// frame = frame 0's), their depth maps, and each frame's cloud in the world frame.
struct Redwood {
  Rig rig;
  std::vector<DepthMap> depth;
  std::vector<PointCloud7> cloud;
  DepthModel model = DepthModel::MetricMillimetres();

  Redwood() = default;  // empty: filled by hand (the TUM pair)
  explicit Redwood(bool load) {
    if (!load) return;
    const std::string d = test::DevDataDir() + "/" + kRedwood + "/redwood_synthetic/";
    std::vector<Pose> poses = ReadTrajectoryLog(d + "odometry.log");
    const Pose first_inverse = poses[0].Inverse();
    // At half resolution (every second pixel of every second row: 320 x 240, 77k points a
    // frame), so that the suite stays fast; the intrinsics follow (pixel centres kept).
    Intrinsics k;
    k.fx = k.fy = 525 / 2.0;
    k.cx = (319.5 + 0.5) / 2 - 0.5;
    k.cy = (239.5 + 0.5) / 2 - 0.5;
    k.width = 320;
    k.height = 240;
    const CameraModel camera(k, Distortion());
    for (int i = 0; i < 5; ++i) {
      RigCamera cam;
      cam.name = "frame" + std::to_string(i);
      cam.colour = cam.depth = camera;
      cam.ref_from_depth = first_inverse * poses[i];
      rig.cameras.push_back(cam);
      char name[64];
      std::snprintf(name, sizeof(name), "depth/%05d.png", i);
      const cv::Mat raw = cv::imread(d + name, cv::IMREAD_UNCHANGED);
      depth.push_back(DecodeDepth(Half(cv::Mat1w(raw)), model));
      cloud.push_back(BackProject(depth.back(), PixelRays(camera), cam.ref_from_depth,
                                  static_cast<uint16_t>(i)));
    }
  }
};

// Rendered into frame c: coverage of the frame's own valid pixels and the median |error|
// against its own depth there.
std::pair<double, double> AgainstFrame(const PointCloud7& cloud, const Redwood& r, int c) {
  const VirtualCamera camera = VirtualCameraFromRig(r.rig, c, RigSensor::kDepth, Pose());
  const RenderResult out = RenderCloud(cloud, camera, &r.rig, RenderOptions());
  long long n = 0, covered = 0;
  std::vector<double> errors;
  for (int y = 0; y < out.depth.depth_m.rows; ++y) {
    for (int x = 0; x < out.depth.depth_m.cols; ++x) {
      const float own = r.depth[c].depth_m(y, x);
      if (!(own > 0)) continue;
      ++n;
      const float z = out.depth.depth_m(y, x);
      if (!(z > 0)) continue;
      ++covered;
      errors.push_back(std::abs(z - own));
    }
  }
  return {double(covered) / double(n), Median(errors)};
}

TEST(FuseClouds, RedwoodFramesWithTheirPosesBeatTheConcatenationInEveryView) {
  HDR3D_REQUIRE_DEV_DATA(kRedwood);
  const Redwood r(true);
  std::vector<const PointCloud7*> in;
  for (const PointCloud7& c : r.cloud) in.push_back(&c);
  FuseCloudsOptions o;
  o.depth_model = r.model;
  o.sample_spacing_rad = 2.0 / 525;
  FuseCloudsStats stats;
  const PointCloud7 fused = FuseClouds(in, o, &r.rig, {}, &stats);
  const PointCloud7 concatenated = Concat(in);
  std::printf("redwood: %zu points -> %zu (matched %zu, flying %zu, median move %.2f mm)\n",
              concatenated.size(), fused.size(), stats.matched, stats.flying,
              1e3 * stats.median_move_m);
  for (int c = 0; c < 5; ++c) {
    const auto [cov_c, err_c] = AgainstFrame(concatenated, r, c);
    const auto [cov_f, err_f] = AgainstFrame(fused, r, c);
    std::printf(
        "  view of frame %d: coverage concatenation %.4f fused %.4f, median |error| "
        "against its own depth %.2f mm / %.2f mm\n",
        c, cov_c, cov_f, 1e3 * err_c, 1e3 * err_f);
    EXPECT_GE(cov_f, cov_c) << "frame " << c;
    EXPECT_LE(err_f, err_c) << "frame " << c;
  }
  // Any order of the frames gives the same points.
  const std::vector<Point7> reference = Sorted(fused);
  for (const std::vector<int>& order :
       std::vector<std::vector<int>>{{4, 3, 2, 1, 0}, {3, 0, 4, 1, 2}}) {
    std::vector<const PointCloud7*> permuted;
    for (int i : order) permuted.push_back(&r.cloud[i]);
    const std::vector<Point7> got = Sorted(FuseClouds(permuted, o, &r.rig));
    ASSERT_EQ(got.size(), reference.size());
    double worst = 0;
    for (size_t i = 0; i < got.size(); ++i) {
      worst = std::max({worst, double(std::abs(got[i].x - reference[i].x)),
                        double(std::abs(got[i].y - reference[i].y)),
                        double(std::abs(got[i].z - reference[i].z))});
    }
    EXPECT_LE(worst, 1e-6) << "order " << order[0] << order[1] << order[2] << order[3] << order[4];
  }
}

// ---- Multi-view registration -----------------------------------------------------------------

// The residual of a correction against the perturbation it should undo: angle (degrees) and
// translation (metres) of correction * perturbation.
std::pair<double, double> Residual(const Pose& correction, const Pose& perturbation) {
  const Pose r = correction * perturbation;
  return {Eigen::AngleAxisd(r.rotation).angle() * 180 / M_PI, r.translation.norm()};
}

// Frames 1-4 moved by 1 degree about a different axis each and by 2 cm in a different direction
// each (frame 0 is the gauge).
std::vector<Pose> Perturbations() {
  std::vector<Pose> p(5);
  const Eigen::Vector3d axes[4] = {
      {0.3, 1, -0.2}, {1, -0.4, 0.3}, {-0.2, 0.5, 1}, {0.7, 0.7, -0.5}};
  const Eigen::Vector3d shifts[4] = {
      {1, 0.2, -0.3}, {-0.4, 1, 0.2}, {0.3, -0.5, 1}, {-1, -0.6, 0.4}};
  for (int i = 1; i < 5; ++i) {
    p[i].rotation = Eigen::AngleAxisd(M_PI / 180, axes[i - 1].normalized()).toRotationMatrix();
    p[i].translation = 0.02 * shifts[i - 1].normalized();
  }
  return p;
}

TEST(RegisterMultiview, BringsPerturbedRedwoodPosesBackAndMatchesOpen3dsMultiway) {
  HDR3D_REQUIRE_DEV_DATA(kRedwood);
  const Redwood r(true);
  const std::vector<Pose> perturbation = Perturbations();
  std::vector<PointCloud7> moved = r.cloud;
  for (int i = 0; i < 5; ++i) TransformCloud(perturbation[i], &moved[i]);
  std::vector<const PointCloud7*> in;
  for (const PointCloud7& c : moved) in.push_back(&c);
  MultiviewOptions o;
  o.icp.depth_model = &r.model;
  const MultiviewResult result = RegisterMultiview(in, o);
  for (const std::string& w : result.warnings) std::printf("registration: %s\n", w.c_str());
  size_t used = 0;
  for (const PairEdge& e : result.pairs) used += e.used;
  std::printf("redwood registration: %zu of %zu pairs in the graph, %d rounds, graph %s\n", used,
              result.pairs.size(), result.rounds,
              result.graph_converged ? "converged" : "not converged");
  EXPECT_TRUE(result.graph_converged);
  EXPECT_EQ(used, result.pairs.size());
  // Open3D's multiway registration on the same moved clouds (1 cm voxels, the same coarse and
  // fine distances as ours), when python3-open3d is there.
  test::ScratchDir dir;
  std::string cmd = "/usr/bin/python3 " + std::string(HDR3D_SOURCE_DIR) +
                    "/tests/peers/multiway_open3d.py 0.01 0.08 0.015";
  for (int i = 0; i < 5; ++i) {
    PointCloud7 c = moved[i];
    AssignDisplayColours(&c, DisplayColours::kNormalised);
    WritePly(dir / ("cloud" + std::to_string(i) + ".ply"), c);
    cmd += " " + (dir / ("cloud" + std::to_string(i) + ".ply"));
  }
  const int status = std::system((cmd + " > " + (dir / "peer.txt") + " 2>&1").c_str());
  const int code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  const std::string said = test::ReadText(dir / "peer.txt");
  std::vector<Pose> peer;
  if (code == 0) {
    std::istringstream lines(said);
    for (int i = 0; i < 5; ++i) {
      Eigen::Matrix4d m;
      for (int a = 0; a < 4; ++a)
        for (int b = 0; b < 4; ++b) lines >> m(a, b);
      peer.push_back(Pose::FromMatrix(m));
    }
  } else {
    std::printf("Open3D peer not run (%d): %s\n", code, said.c_str());
    ASSERT_EQ(code, 77) << said;  // only "not installed" may skip the comparison
  }
  double worst_deg = 0, worst_m = 0, peer_deg = 0, peer_m = 0;
  for (int i = 1; i < 5; ++i) {
    const auto [deg, m] = Residual(result.corrections[i], perturbation[i]);
    worst_deg = std::max(worst_deg, deg);
    worst_m = std::max(worst_m, m);
    std::printf("  frame %d: residual %.4f deg %.2f mm", i, deg, 1e3 * m);
    if (!peer.empty()) {
      const auto [pd, pm] = Residual(peer[i], perturbation[i]);
      peer_deg = std::max(peer_deg, pd);
      peer_m = std::max(peer_m, pm);
      std::printf(" (Open3D %.4f deg %.2f mm)", pd, 1e3 * pm);
    }
    std::printf("\n");
  }
  EXPECT_LE(worst_deg, 0.2);
  EXPECT_LE(worst_m, 0.005);
  if (!peer.empty()) {
    // No worse than the reference implementation, to a small margin.
    EXPECT_LE(worst_deg, peer_deg + 0.05);
    EXPECT_LE(worst_m, peer_m + 0.001);
  }
  // Registered, then fused: every frame's view keeps its coverage.
  std::vector<PointCloud7> registered = moved;
  for (int i = 0; i < 5; ++i) TransformCloud(result.corrections[i], &registered[i]);
  std::vector<const PointCloud7*> fused_in;
  for (const PointCloud7& c : registered) fused_in.push_back(&c);
  FuseCloudsOptions f;
  f.depth_model = r.model;
  f.sample_spacing_rad = 2.0 / 525;
  const PointCloud7 fused = FuseClouds(fused_in, f, &r.rig);
  for (int c = 0; c < 5; ++c) {
    EXPECT_GE(AgainstFrame(fused, r, c).first, AgainstFrame(Concat(fused_in), r, c).first);
  }
}

// The real TUM fr2 pair (slambook): two nearby Kinect views, no pose given: registration from
// the identity converges, and the fused cloud rendered into each view keeps its coverage.
TEST(RegisterMultiview, RealTumPairConvergesAndKeepsEachViewsCoverage) {
  const std::string set = "rgbd_tum_fr2_pair_slambook";
  HDR3D_REQUIRE_DEV_DATA(set);
  const std::string d = test::DevDataDir() + "/" + set + "/";
  Intrinsics k;  // at half resolution, as the Redwood frames
  k.fx = 520.9 / 2;
  k.fy = 521.0 / 2;
  k.cx = (325.1 + 0.5) / 2 - 0.5;
  k.cy = (249.7 + 0.5) / 2 - 0.5;
  k.width = 320;
  k.height = 240;
  Distortion dist;
  dist.k1 = 0.2312;
  dist.k2 = -0.7849;
  dist.p1 = -0.0033;
  dist.p2 = -0.0001;
  dist.k3 = 0.9172;
  const CameraModel camera(k, dist);
  const DepthModel model = DepthModel::MetricTum();
  Redwood views;  // the same holder: a two-camera "rig" of the two views
  views.model = model;
  for (int i = 0; i < 2; ++i) {
    RigCamera cam;
    cam.name = "view" + std::to_string(i + 1);
    cam.colour = cam.depth = camera;
    views.rig.cameras.push_back(cam);
    const cv::Mat raw = cv::imread(d + std::to_string(i + 1) + "_depth.png", cv::IMREAD_UNCHANGED);
    views.depth.push_back(DecodeDepth(Half(cv::Mat1w(raw)), model));
    views.cloud.push_back(
        BackProject(views.depth.back(), PixelRays(camera), Pose(), static_cast<uint16_t>(i)));
  }
  MultiviewOptions o;
  o.icp.depth_model = &model;
  o.max_distance_m = {0.15, 0.05, 0.02};
  const MultiviewResult result = RegisterMultiview({&views.cloud[0], &views.cloud[1]}, o);
  for (const std::string& w : result.warnings) std::printf("tum: %s\n", w.c_str());
  ASSERT_EQ(result.pairs.size(), 1u);
  const PairEdge& e = result.pairs[0];
  const Eigen::AngleAxisd aa(result.corrections[1].rotation);
  std::printf(
      "tum fr2 pair: view 2 moved by %.3f deg, %.1f mm; last ICP %d iterations, "
      "converged %d, fitness %.3f, rmse %.2f mm\n",
      aa.angle() * 180 / M_PI, 1e3 * result.corrections[1].translation.norm(), e.icp.iterations,
      e.icp.converged, e.icp.fitness, 1e3 * e.icp.rmse_m);
  EXPECT_TRUE(e.used);
  EXPECT_TRUE(e.icp.converged);
  EXPECT_TRUE(result.graph_converged);
  EXPECT_GT(e.icp.fitness, 0.7);
  // The registered view 2 is the camera moved: its pose in view 1's frame.
  views.rig.cameras[1].ref_from_depth = result.corrections[1];
  PointCloud7 second = views.cloud[1];
  TransformCloud(result.corrections[1], &second);
  FuseCloudsOptions f;
  f.depth_model = model;
  f.sample_spacing_rad = 2.0 / 521;
  const PointCloud7 fused = FuseClouds({&views.cloud[0], &second}, f, &views.rig);
  for (int c = 0; c < 2; ++c) {
    const auto [own, own_err] = AgainstFrame(c == 0 ? views.cloud[0] : second, views, c);
    const auto [cov, err] = AgainstFrame(fused, views, c);
    std::printf("  view %d: coverage own %.4f fused %.4f; median |error| own %.2f fused %.2f mm\n",
                c + 1, own, cov, 1e3 * own_err, 1e3 * err);
    EXPECT_GE(cov, own) << "view " << c + 1;
  }
}

}  // namespace
}  // namespace hdr3d

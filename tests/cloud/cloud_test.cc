// Back-projection (eq. 4), colour registration (eq. 5, 9) and the 3-D merge (eq. 10-11) against
// the synthetic scene's ground truth and, for back-projection, real TUM frames.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "hdr3d/camera/fast_projector.h"
#include "hdr3d/cloud/backproject.h"
#include "hdr3d/cloud/icp.h"
#include "hdr3d/cloud/merge_cloud.h"
#include "hdr3d/cloud/merge_pipeline.h"
#include "hdr3d/cloud/multiview_registration.h"
#include "hdr3d/cloud/reference.h"
#include "hdr3d/core/error.h"
#include "hdr3d/depth/depth_map.h"
#include "hdr3d/eval/score.h"
#include "hdr3d/io/image_io.h"
#include "hdr3d/io/ply_io.h"
#include "hdr3d/io/scene_io.h"
#include "hdr3d/io/yaml_io.h"
#include "hdr3d/photometric/merge_radiance.h"
#include "hdr3d/synth/simulate.h"
#include "test_util.h"

namespace hdr3d {
namespace {

const std::string kExamples = std::string(HDR3D_SOURCE_DIR) + "/examples";

// The paper's two-camera ND set-up on the bulb room: camera 1 behind an ND filter of 1/4.
struct NdPair {
  Rig rig = ReadRigYaml(kExamples + "/rig-two-kinects.yaml");
  synth::Scene scene = ReadSceneYaml(kExamples + "/scenes/bulb-room.yaml");
  synth::RigRays rays{rig};
  double k[2] = {1, 0.25};
  synth::CameraTruth truth[2];
  DepthMap depth[2];
  RadianceImage radiance[2];
  PointCloud7 cloud[2];     // each camera's points, coloured by its own colour camera
  PointCloud7 true_points;  // both cameras' true surface points where structured light can measure
  ColourStats colour_stats[2];

  NdPair() {
    const Response response = synth::TrueResponse(scene.sensor);
    for (int c = 0; c < 2; ++c) {
      truth[c] = synth::RenderTruth(scene, rig, rays, c, 2);
      const synth::Frame frame =
          synth::SimulateCapture(scene.sensor, truth[c], {k[c], k[c], true}, synth::MixSeed(7, c));
      depth[c] = DecodeDepth(frame.depth_raw, scene.sensor.depth_model);
      radiance[c] = MergeRadiance({frame.colour}, {k[c]}, response);
      const RigCamera& cam = rig.cameras[c];
      cloud[c] = BackProject(depth[c], PixelRays(cam.depth), cam.ref_from_depth, c);
      colour_stats[c] = RegisterColour(radiance[c], k[c], cam.colour,
                                       cam.ref_from_colour().Inverse(), {}, &cloud[c]);
      // TruePoints: one per depth pixel with a surface, row-major, like the measurable mask.
      const PointCloud7 t = synth::TruePoints(scene, rig, rays, c);
      size_t i = 0;
      for (int v = 0; v < truth[c].depth_m.rows; ++v)
        for (int u = 0; u < truth[c].depth_m.cols; ++u)
          if (truth[c].depth_m(v, u) > 0) {
            if (truth[c].measurable(v, u)) true_points.points.push_back(t.points[i]);
            ++i;
          }
    }
  }
};

const NdPair& Pair() {
  static const NdPair* p = new NdPair();
  return *p;
}

PointCloud7 Concat(const PointCloud7& a, const PointCloud7& b) {
  PointCloud7 c = a;
  c.points.insert(c.points.end(), b.points.begin(), b.points.end());
  return c;
}

TEST(BackProject, TrueDepthGivesTheTrueSurfacePointsThroughTheFullModel) {
  // gt depth is Z of the surface at each depth pixel centre, TruePoints the exact hits: eq. 4
  // with distortion (both sensors of the shipped rig have it) and the rig pose must agree.
  const NdPair& p = Pair();
  for (int c = 0; c < 2; ++c) {
    DepthMap gt;
    gt.depth_m = p.truth[c].depth_m;
    gt.certainty = cv::Mat1f(gt.depth_m.size(), 0.f);
    gt.certainty.setTo(1.f, gt.depth_m > 0);
    const RigCamera& cam = p.rig.cameras[c];
    std::vector<uint32_t> pixel;
    const PointCloud7 cloud =
        BackProject(gt, PixelRays(cam.depth), cam.ref_from_depth, c, {}, &pixel);
    const PointCloud7 truth = synth::TruePoints(p.scene, p.rig, p.rays, c);
    ASSERT_EQ(cloud.size(), truth.size()) << "camera " << c;
    ASSERT_EQ(pixel.size(), cloud.size());
    double worst = 0;
    for (size_t i = 0; i < cloud.size(); ++i) {
      const Point7 &a = cloud.points[i], &b = truth.points[i];
      worst = std::max(worst, double(std::hypot(a.x - b.x, std::hypot(a.y - b.y, a.z - b.z))));
      EXPECT_EQ(a.camera_id, c);
    }
    EXPECT_LT(worst, 2e-5) << "camera " << c;  // float rounding at up to ~8 m
  }
}

// The fast path (float rays, one pass per map) against lib/'s plain eq. 4 (cloud/reference.h),
// on the noisy decoded maps of both cameras of the shipped rig (distortion, a rig pose) with a
// z range that cuts some pixels: the same points in the same order, to float rounding.
TEST(BackProject, EqualsThePlainReference) {
  const NdPair& p = Pair();
  BackProjectOptions o;
  o.z_min_m = 1.0, o.z_max_m = 4.5;
  for (int c = 0; c < 2; ++c) {
    const RigCamera& cam = p.rig.cameras[c];
    const PointCloud7 fast =
        BackProject(p.depth[c], PixelRays(cam.depth), cam.ref_from_depth, c, o);
    const PointCloud7 plain =
        reference::BackProject(p.depth[c], cam.depth, cam.ref_from_depth, c, o);
    ASSERT_EQ(fast.size(), plain.size()) << "camera " << c;
    ASSERT_GT(fast.size(), 20000u);
    double worst = 0;
    for (size_t i = 0; i < fast.size(); ++i) {
      const Point7 &a = fast.points[i], &b = plain.points[i];
      worst = std::max(worst, double(std::hypot(a.x - b.x, std::hypot(a.y - b.y, a.z - b.z))));
      ASSERT_EQ(a.certainty, b.certainty);
      ASSERT_EQ(a.camera_id, b.camera_id);
    }
    std::printf("camera %d: %zu points, largest difference %.2g m\n", c, fast.size(), worst);
    EXPECT_LT(worst, 5e-6) << "camera " << c;
  }
}

TEST(BackProject, MatchesADirectEvaluationOfEquation4WithoutDistortion) {
  const CameraModel model({580.5, 579.5, 0.25, 320.2, 240.7, 64, 48}, {});
  DepthMap d;
  d.depth_m = cv::Mat1f(48, 64, 0.f);
  d.certainty = cv::Mat1f(48, 64, 0.f);
  for (int v = 0; v < 48; ++v)
    for (int u = 0; u < 64; ++u)
      if ((u + v) % 5) d.depth_m(v, u) = 0.5f + 0.01f * u + 0.02f * v, d.certainty(v, u) = 1;
  const PointCloud7 cloud = BackProject(d, PixelRays(model), Pose::Identity(), 0, {0.6, 1.5});
  size_t i = 0;
  for (int v = 0; v < 48; ++v) {
    for (int u = 0; u < 64; ++u) {
      const float zf = d.depth_m(v, u);
      if (!(zf > 0.6f && zf < 1.5f)) continue;  // the library compares in float
      const double z = zf;
      ASSERT_LT(i, cloud.size());
      const double y = (v - 240.7) * z / 579.5;
      const double x = (u - 320.2 - 0.25 * (v - 240.7) / 579.5) * z / 580.5;
      EXPECT_NEAR(cloud.points[i].x, x, 1e-6);
      EXPECT_NEAR(cloud.points[i].y, y, 1e-6);
      EXPECT_EQ(cloud.points[i].z, float(z));
      ++i;
    }
  }
  EXPECT_EQ(i, cloud.size());
}

TEST(BackProject, RejectsAMapOfTheWrongSize) {
  DepthMap d;
  d.depth_m = cv::Mat1f(10, 10, 1.f);
  d.certainty = cv::Mat1f(10, 10, 1.f);
  const PixelRays rays(CameraModel({500, 500, 0, 5, 5, 11, 10}, {}));
  EXPECT_THROW(BackProject(d, rays, Pose::Identity(), 0), InputError);
}

// Real: TUM fr2 depth (x5000) back-projected with the published intrinsics equals eq. 4
// evaluated directly with OpenCV's own undistortion, and (no distortion) Open3D's
// create_from_depth_image when Open3D is installed.
TEST(BackProject, RealTumFrameMatchesOpenCvUndistortionAndOpen3d) {
  HDR3D_REQUIRE_DEV_DATA("rgbd_tum_fr2_pair_slambook");
  const std::string png = test::DevDataDir() + "/rgbd_tum_fr2_pair_slambook/1_depth.png";
  DepthModel tum = DepthModel::MetricTum();
  tum.r_min_m = 0.01;
  tum.r_max_m = 100;
  const DepthMap d = DecodeDepth(ReadRawDepthImage(png, DepthImageFormat::kPng16), tum);
  const Intrinsics k{520.9, 521.0, 0, 325.1, 249.7, d.width(), d.height()};
  const Distortion dist{0.2312, -0.7849, -0.0033, -0.0001, 0.9172};
  const CameraModel model(k, dist);
  const PointCloud7 cloud = BackProject(d, PixelRays(model), Pose::Identity(), 0);
  ASSERT_GT(cloud.size(), 100000u);
  // OpenCV's undistortPoints (iterative, 100 iterations) on every valid pixel.
  std::vector<cv::Point2f> pixels;
  std::vector<float> zs;
  for (int v = 0; v < d.height(); ++v)
    for (int u = 0; u < d.width(); ++u)
      if (d.depth_m(v, u) > 0) pixels.emplace_back(u, v), zs.push_back(d.depth_m(v, u));
  ASSERT_EQ(pixels.size(), cloud.size());
  std::vector<cv::Point2f> ideal;
  const cv::Matx33d km(k.fx, 0, k.cx, 0, k.fy, k.cy, 0, 0, 1);
  cv::undistortPoints(
      pixels, ideal, km, cv::Vec<double, 5>(dist.k1, dist.k2, dist.p1, dist.p2, dist.k3),
      cv::noArray(), cv::noArray(),
      cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 100, 1e-12));
  double worst = 0;
  for (size_t i = 0; i < cloud.size(); ++i) {
    worst = std::max({worst, double(std::abs(cloud.points[i].x - ideal[i].x * zs[i])),
                      double(std::abs(cloud.points[i].y - ideal[i].y * zs[i]))});
  }
  EXPECT_LT(worst, 5e-5);  // metres; OpenCV works in float here
  // Open3D, no distortion: write our cloud, let the peer compare it with its own.
  test::ScratchDir dir;
  const PointCloud7 plain = BackProject(d, PixelRays(CameraModel(k, {})), Pose::Identity(), 0);
  WritePly(dir / "ours.ply", plain);
  const std::string cmd = "/usr/bin/python3 " + std::string(HDR3D_SOURCE_DIR) +
                          "/tests/peers/backproject_open3d.py " + png + " " + (dir / "ours.ply") +
                          " 520.9 521.0 325.1 249.7 5000";
  const int status = std::system((cmd + " > " + (dir / "peer.txt") + " 2>&1").c_str());
  const int code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  const std::string said = test::ReadText(dir / "peer.txt");
  if (code == 77) GTEST_SKIP() << "Open3D not installed: " << said;
  EXPECT_EQ(code, 0) << said;
  std::printf("open3d peer: %s", said.c_str());
}

TEST(RegisterColour, LightMatchesTheTruthWhereUnclippedAndNeverWhereHidden) {
  const NdPair& p = Pair();
  // Camera 0 at k = 1: clipped near the bulb; what is coloured with certainty matches the truth.
  const CloudScore s = ScoreCloud(p.cloud[0], p.true_points, 0.02);
  std::printf(
      "camera 0 colour: %lld light points, scale %.4f, |ln| median %.4f p90 %.4f, "
      "within 5%% %.3f; stats coloured %zu off-image %zu occluded %zu\n",
      s.light_points, s.light_scale, s.light_log_median_abs, s.light_log_p90_abs,
      s.light_within_5pc, p.colour_stats[0].coloured, p.colour_stats[0].off_image,
      p.colour_stats[0].occluded);
  EXPECT_NEAR(s.light_scale, 1.0, 0.03);
  EXPECT_LT(s.light_log_median_abs, 0.03);
  EXPECT_GT(s.light_within_5pc, 0.75);
  EXPECT_GT(p.colour_stats[0].coloured, 0.95 * p.cloud[0].size());
  EXPECT_GT(p.colour_stats[0].occluded, 0u);  // the colour sensor sits 2.5 cm beside the IR one
}

TEST(RegisterColour, OcclusionAgreesWithTheTrueViewOfTheColourCamera) {
  // A rig whose camera 1 "depth sensor" is camera 1's colour sensor (6 cm from camera 0) renders
  // the true depth as that colour camera sees it: a point is visible iff it lies on that surface.
  const NdPair& p = Pair();
  Rig rig = p.rig;
  rig.cameras[1].depth = p.rig.cameras[1].colour;
  rig.cameras[1].ref_from_depth = p.rig.cameras[1].ref_from_colour();
  const CameraModel& eye = rig.cameras[1].depth;
  const synth::RigRays rays(rig);
  const cv::Mat1f seen = synth::RenderTruth(p.scene, rig, rays, 1, 1).depth_m;
  const Pose colour_from_ref = rig.cameras[1].ref_from_depth.Inverse();
  RadianceImage r;
  r.light = cv::Mat3f(eye.height(), eye.width(), cv::Vec3f(1, 1, 1));
  r.certainty = cv::Mat1f(r.light.size(), 1.f);
  const PointCloud7 base =
      BackProject(p.depth[0], PixelRays(rig.cameras[0].depth), Pose::Identity(), 0);
  // Where the cloud itself has a surface: its points' nearest depth per colour pixel.
  cv::Mat1f own(seen.size(), 1e9f);
  for (const Point7& q : base.points) {
    Eigen::Vector2d px;
    const Eigen::Vector3d pc = colour_from_ref * Eigen::Vector3d(q.x, q.y, q.z);
    if (!eye.Project(pc, &px)) continue;
    const int u = int(std::lround(px.x())), v = int(std::lround(px.y()));
    if (u >= 0 && v >= 0 && u < own.cols && v < own.rows)
      own(v, u) = std::min(own(v, u), float(pc.z()));
  }
  long long leaks[2] = {0, 0};
  for (int with_occluders = 0; with_occluders < 2; ++with_occluders) {
    ColourOptions o;
    if (with_occluders) o.extra_occluders = &p.cloud[1];  // camera 1's own depth points
    PointCloud7 cloud = base;
    RegisterColour(r, 1, eye, colour_from_ref, o, &cloud);
    long long agree = 0, judged = 0, hidden = 0, leak = 0, leak_own_occluder = 0;
    for (const Point7& q : cloud.points) {
      Eigen::Vector2d px;
      const Eigen::Vector3d pc = colour_from_ref * Eigen::Vector3d(q.x, q.y, q.z);
      if (!eye.Project(pc, &px)) continue;
      const int u = int(std::lround(px.x())), v = int(std::lround(px.y()));
      if (u < 2 || v < 2 || u >= seen.cols - 2 || v >= seen.rows - 2) continue;
      // Skip depth edges in the true view, where a pixel's visibility is ambiguous.
      double lo = 1e9, hi = 0;
      for (int dv = -1; dv <= 1; ++dv)
        for (int du = -1; du <= 1; ++du)
          lo = std::min(lo, double(seen(v + dv, u + du))),
          hi = std::max(hi, double(seen(v + dv, u + du)));
      if (hi - lo > 0.05 * lo) continue;
      const bool visible = std::abs(pc.z() - seen(v, u)) < 0.05 + 0.02 * pc.z();
      const bool coloured = q.light_certainty > 0;
      ++judged;
      hidden += !visible;
      agree += visible == coloured;
      if (coloured && !visible) {
        ++leak;
        float nearest = 1e9f;
        for (int dv = -2; dv <= 2; ++dv)
          for (int du = -2; du <= 2; ++du) nearest = std::min(nearest, own(v + dv, u + du));
        leak_own_occluder += nearest < seen(v, u) + 0.05;  // the cloud had the occluder
      }
    }
    leaks[with_occluders] = leak;
    std::printf(
        "occlusion%s: %lld judged, %lld truly hidden, agreement %.4f; coloured but "
        "hidden %lld (%lld of them behind a surface the cloud has)\n",
        with_occluders ? " (+camera 1's points as occluders)" : "", judged, hidden,
        double(agree) / judged, leak, leak_own_occluder);
    EXPECT_GT(judged, 100000);
    EXPECT_GT(hidden, 1000);
    EXPECT_GT(double(agree) / judged, 0.995);
    // Surfaces the cloud has hide what is behind them; the rest leak only through surfaces
    // that no depth sensor measured.
    EXPECT_LT(double(leak_own_occluder) / judged, 0.001);
  }
  EXPECT_LT(leaks[1], 0.6 * leaks[0]);  // the other camera's points hide much of the rest
}

TEST(RegisterColour, TwoCamerasComposeHdrLight) {
  // Eq. 9: camera 0's points also take camera 1's (ND, k = 1/4) colour: where camera 0 clips,
  // the light now comes from camera 1 and matches the truth.
  const NdPair& p = Pair();
  PointCloud7 cloud = p.cloud[0];
  size_t uncertain_before = 0, uncertain_after = 0;
  for (const Point7& q : cloud.points) uncertain_before += q.light_certainty == 0;
  RegisterColour(p.radiance[1], p.k[1], p.rig.cameras[1].colour,
                 p.rig.cameras[1].ref_from_colour().Inverse(), {}, &cloud);
  for (const Point7& q : cloud.points) uncertain_after += q.light_certainty == 0;
  const CloudScore s = ScoreCloud(cloud, p.true_points, 0.02);
  std::printf("two-camera colour: uncertain %zu -> %zu; |ln| median %.4f, within 5%% %.3f\n",
              uncertain_before, uncertain_after, s.light_log_median_abs, s.light_within_5pc);
  EXPECT_LT(uncertain_after, uncertain_before);
  EXPECT_LT(s.light_log_median_abs, 0.03);
}

// Every field of two points, bit for bit (not memcmp of the records: their padding is unspecified).
bool SameBits(const Point7& a, const Point7& b) {
  const float fa[9] = {a.x,       a.y,          a.z,         a.light_r,        a.light_g,
                       a.light_b, a.exposure_k, a.certainty, a.light_certainty};
  const float fb[9] = {b.x,       b.y,          b.z,         b.light_r,        b.light_g,
                       b.light_b, b.exposure_k, b.certainty, b.light_certainty};
  return std::memcmp(fa, fb, sizeof fa) == 0 && a.camera_id == b.camera_id && a.red == b.red &&
         a.green == b.green && a.blue == b.blue;
}

// How many points of two clouds of the same size differ in any bit (SameBits).
size_t DifferingPoints(const PointCloud7& a, const PointCloud7& b) {
  size_t differ = 0;
  for (size_t i = 0; i < a.size(); ++i) differ += !SameBits(a.points[i], b.points[i]);
  return differ;
}

// The statistics of the colour sources, equal field by field.
void ExpectSameStats(const std::vector<ColourStats>& got, const std::vector<ColourStats>& expected,
                     const std::string& context) {
  ASSERT_EQ(got.size(), expected.size()) << context;
  for (size_t s = 0; s < got.size(); ++s) {
    EXPECT_EQ(got[s].coloured, expected[s].coloured) << context << ", source " << s;
    EXPECT_EQ(got[s].off_image, expected[s].off_image) << context << ", source " << s;
    EXPECT_EQ(got[s].occluded, expected[s].occluded) << context << ", source " << s;
  }
}

// Several sources in one call: the same bits as one call per source in order (with extra
// occluders and a grey source among them), and the same statistics.
TEST(RegisterColour, SeveralSourcesAtOnceEqualOneCallPerSource) {
  const NdPair& p = Pair();
  RadianceImage grey;
  cv::cvtColor(p.radiance[1].light, grey.light, cv::COLOR_BGR2GRAY);
  grey.certainty = p.radiance[1].certainty;
  ColourOptions o;
  o.extra_occluders = &p.cloud[1];
  const Pose from_ref[2] = {p.rig.cameras[0].ref_from_colour().Inverse(),
                            p.rig.cameras[1].ref_from_colour().Inverse()};
  const std::vector<ColourSource> sources = {
      {&p.radiance[0], p.k[0], &p.rig.cameras[0].colour, from_ref[0]},
      {&p.radiance[1], p.k[1], &p.rig.cameras[1].colour, from_ref[1]},
      {&grey, p.k[1], &p.rig.cameras[1].colour, from_ref[1]}};
  PointCloud7 one_by_one = p.cloud[0], at_once = p.cloud[0];
  for (Point7& q : one_by_one.points) q.light_certainty = 0, q.light_r = q.light_g = q.light_b = 0;
  at_once = one_by_one;
  std::vector<ColourStats> expected;
  for (const ColourSource& s : sources) {
    expected.push_back(
        RegisterColour(*s.radiance, s.exposure_k, *s.colour, s.colour_from_ref, o, &one_by_one));
  }
  const std::vector<ColourStats> stats = RegisterColour(sources, o, &at_once);
  ASSERT_EQ(stats.size(), sources.size());
  ExpectSameStats(stats, expected, "at once");
  EXPECT_GT(stats[1].coloured, 10000u);
  EXPECT_GT(stats[1].occluded + stats[1].off_image, 1000u);
  ASSERT_EQ(at_once.size(), one_by_one.size());
  EXPECT_EQ(DifferingPoints(at_once, one_by_one), 0u);
  EXPECT_THROW(RegisterColour({{&grey, 1, nullptr, Pose::Identity()}}, o, &at_once), InputError);
}

// The fused pass: the same points, pixels and statistics as BackProject then RegisterColour, for
// the reference camera and the other one (a rig pose to apply), with a depth range, extra
// occluders and a grey source.
TEST(BackProjectColoured, EqualsBackProjectThenRegisterColour) {
  const NdPair& p = Pair();
  RadianceImage grey;
  cv::cvtColor(p.radiance[0].light, grey.light, cv::COLOR_BGR2GRAY);
  grey.certainty = p.radiance[0].certainty;
  const Pose from_ref[2] = {p.rig.cameras[0].ref_from_colour().Inverse(),
                            p.rig.cameras[1].ref_from_colour().Inverse()};
  const std::vector<ColourSource> sources = {
      {&p.radiance[0], p.k[0], &p.rig.cameras[0].colour, from_ref[0]},
      {&p.radiance[1], p.k[1], &p.rig.cameras[1].colour, from_ref[1]},
      {&grey, p.k[0], &p.rig.cameras[0].colour, from_ref[0]}};
  BackProjectOptions range;
  range.z_min_m = 0.8, range.z_max_m = 4.5;
  for (int c = 0; c < 2; ++c) {
    const RigCamera& cam = p.rig.cameras[c];
    const PixelRays rays(cam.depth);
    ColourOptions o;
    o.extra_occluders = &p.cloud[1 - c];
    std::vector<uint32_t> pixels, fused_pixels;
    PointCloud7 expected;
    BackProject(p.depth[c], rays, cam.ref_from_depth, c, range, &expected, &pixels);
    const std::vector<ColourStats> expected_stats = RegisterColour(sources, o, &expected);
    PointCloud7 fused = p.cloud[1 - c];  // reused memory: overwritten, not appended to
    const std::vector<ColourStats> stats = BackProjectColoured(
        p.depth[c], rays, cam.ref_from_depth, c, range, sources, o, &fused, &fused_pixels);
    ASSERT_EQ(fused.size(), expected.size()) << c;
    EXPECT_GT(fused.size(), 20000u) << c;
    EXPECT_EQ(DifferingPoints(fused, expected), 0u) << c;
    EXPECT_EQ(fused_pixels, pixels) << c;
    ASSERT_EQ(stats.size(), sources.size());
    ExpectSameStats(stats, expected_stats, "camera " + std::to_string(c));
    std::printf("camera %d: %zu points; coloured / off-image / occluded per source:", c,
                fused.size());
    for (const ColourStats& s : stats)
      std::printf(" %zu/%zu/%zu", s.coloured, s.off_image, s.occluded);
    std::printf("\n");
    EXPECT_GT(stats[1].coloured, 10000u) << c;
    EXPECT_GT(stats[1 - c].occluded + stats[1 - c].off_image, 100u) << c;  // both paths taken
  }
  // Occluders that are the output itself: in the two-call form, the new cloud.
  {
    const RigCamera& cam = p.rig.cameras[0];
    const PixelRays rays(cam.depth);
    PointCloud7 expected, fused = p.cloud[1];
    ColourOptions o;
    o.extra_occluders = &expected;
    BackProject(p.depth[0], rays, cam.ref_from_depth, 0, {}, &expected);
    RegisterColour(sources, o, &expected);
    o.extra_occluders = &fused;
    BackProjectColoured(p.depth[0], rays, cam.ref_from_depth, 0, {}, sources, o, &fused);
    ASSERT_EQ(fused.size(), expected.size());
    EXPECT_EQ(DifferingPoints(fused, expected), 0u);
  }
  // A bad source: InputError, and neither output touched.
  PointCloud7 out = p.cloud[1];
  std::vector<uint32_t> pixels = {5, 6};
  EXPECT_THROW(
      BackProjectColoured(p.depth[0], PixelRays(p.rig.cameras[0].depth), Pose::Identity(), 0, {},
                          {{&grey, 1, nullptr, Pose::Identity()}}, {}, &out, &pixels),
      InputError);
  EXPECT_EQ(out.size(), p.cloud[1].size());
  EXPECT_TRUE(SameBits(out.points[0], p.cloud[1].points[0]));
  EXPECT_EQ(pixels, (std::vector<uint32_t>{5, 6}));
}

// The library's colour registration (both forms) against the plain reference, bit for bit, on
// a small distorted colour camera: points that land on the last row and column and the last
// pixel, off the image, behind the camera and behind one another (also across the first column
// and the first row, where the depth buffer's squares are clipped); taps of zero certainty
// (certain, partly and wholly uncertain samples); a 3-channel light image that is a view into a
// larger one (rows not contiguous) and a grey one; a second source fusing into the first's light.
TEST(RegisterColour, EqualsAPlainReference) {
  const int w = 40, h = 30;
  const CameraModel colour({36, 37, 0.5, 19.3, 14.6, w, h}, {0.08, -0.03, 0.002, -0.001, 0.01});
  const Pose colour_from_ref{
      Eigen::AngleAxisd(0.05, Eigen::Vector3d(0.3, 1, 0.2).normalized()).toRotationMatrix(),
      Eigen::Vector3d(0.02, -0.01, 0.03)};
  cv::RNG rng(11);
  cv::Mat3f parent(h + 6, w + 9);
  rng.fill(parent, cv::RNG::UNIFORM, 0.0, 2.0);
  RadianceImage rgb, grey;
  rgb.light = parent(cv::Rect(5, 3, w, h));
  ASSERT_FALSE(rgb.light.isContinuous());
  rgb.certainty.create(h, w);
  rng.fill(rgb.certainty, cv::RNG::UNIFORM, 0.0, 1.0);
  rgb.certainty.setTo(0, rgb.certainty < 0.3);    // ~30% of pixels with no certainty
  rgb.certainty(cv::Rect(10, 8, 6, 5)).setTo(0);  // a patch where no tap is certain
  cv::cvtColor(rgb.light, grey.light, cv::COLOR_BGR2GRAY);
  grey.certainty = rgb.certainty.clone();
  rng.fill(grey.certainty, cv::RNG::UNIFORM, 0.0, 1.0);
  grey.certainty.setTo(0, grey.certainty < 0.5);
  grey.certainty(cv::Rect(10, 8, 6, 5)).setTo(0);

  // Points: a surface 2 m away seen through the whole image and a little beyond it, 1 in 40
  // scattered in depth instead (hiding the surface or hidden by it), 2% behind the camera;
  // plus points placed to land exactly on the last column, the last row and the last pixel.
  PointCloud7 cloud;
  const Pose ref_from_colour = colour_from_ref.Inverse();
  for (int i = 0; i < 6000; ++i) {
    Point7 p;
    const double z = i % 50 == 0 ? -0.5 : i % 40 == 1 ? rng.uniform(0.6, 3.0) : 2.0;
    const Eigen::Vector3d c(rng.uniform(-0.6, 0.6) * z, rng.uniform(-0.44, 0.44) * z, z);
    const Eigen::Vector3d r = ref_from_colour * c;
    p.x = float(r.x()), p.y = float(r.y()), p.z = float(r.z());
    p.certainty = 1;
    cloud.points.push_back(p);
  }
  for (const Eigen::Vector2d& px : {Eigen::Vector2d(w - 1, 7.3), Eigen::Vector2d(12.6, h - 1),
                                    Eigen::Vector2d(w - 1, h - 1), Eigen::Vector2d(0, 0)}) {
    Eigen::Vector3d ray;
    ASSERT_TRUE(colour.Unproject(px, &ray));
    for (double z : {0.7, 1.3, 2.9}) {
      const Eigen::Vector3d r = ref_from_colour * (z * ray);
      Point7 p;
      p.x = float(r.x()), p.y = float(r.y()), p.z = float(r.z());
      p.certainty = 1;
      cloud.points.push_back(p);
    }
  }
  // Pairs at the first column and the first row: a near point whose square covers the pixel
  // that a far one reads (its square's lower / right half), so that the far one is hidden.
  for (const auto& pair : {std::make_pair(Eigen::Vector2d(0.2, 9.6), Eigen::Vector2d(0.3, 10.4)),
                           std::make_pair(Eigen::Vector2d(9.6, 0.2), Eigen::Vector2d(10.4, 0.3))}) {
    for (const auto& [px, z] :
         {std::make_pair(pair.first, 0.7), std::make_pair(pair.second, 2.0)}) {
      Eigen::Vector3d ray;
      ASSERT_TRUE(colour.Unproject(px, &ray));
      const Eigen::Vector3d r = ref_from_colour * (z * ray);
      Point7 p;
      p.x = float(r.x()), p.y = float(r.y()), p.z = float(r.z());
      p.certainty = 1;
      cloud.points.push_back(p);
    }
  }
  ColourOptions o;
  o.occlusion_rel = 0.01, o.occlusion_m = 0.005;
  for (int splat : {1, 2}) {
    o.splat_px = splat;
    PointCloud7 plain = cloud, one_call = cloud;
    const ColourStats s0 = reference::RegisterColour(rgb, 0.5, colour, colour_from_ref, o, &plain);
    const ColourStats s1 =
        reference::RegisterColour(grey, 0.25, colour, colour_from_ref, o, &plain);
    const std::vector<ColourStats> s = RegisterColour(
        {{&rgb, 0.5, &colour, colour_from_ref}, {&grey, 0.25, &colour, colour_from_ref}}, o,
        &one_call);
    std::printf("splat %d: coloured / off-image / occluded %zu/%zu/%zu, then %zu/%zu/%zu\n", splat,
                s0.coloured, s0.off_image, s0.occluded, s1.coloured, s1.off_image, s1.occluded);
    EXPECT_GT(s0.occluded, 500u);
    EXPECT_GT(s0.off_image, 500u);
    size_t certain = 0, bound = 0;
    for (const Point7& p : plain.points) {
      certain += p.light_certainty > 0;
      bound += p.light_certainty == 0 && p.light_r > 0;
    }
    EXPECT_GT(certain, 500u);
    EXPECT_GT(bound, 10u);  // the uncertain patch: the brighter-bound branch
    ExpectSameStats(s, {s0, s1}, "splat " + std::to_string(splat));
    EXPECT_EQ(DifferingPoints(one_call, plain), 0u) << "splat " << splat;
  }
}

// Which points of the two inputs took part in a fusion: base points whose certainty grew, and
// the points of the second cloud that are not in the merged cloud's tail.
struct Overlap {
  PointCloud7 base_before, base_after, partners;
};
Overlap FindOverlap(const PointCloud7& a, const PointCloud7& b, const PointCloud7& merged) {
  Overlap o;
  for (size_t i = 0; i < a.size(); ++i) {
    if (merged.points[i].certainty != a.points[i].certainty) {
      o.base_before.points.push_back(a.points[i]);
      o.base_after.points.push_back(merged.points[i]);
    }
  }
  size_t tail = a.size();
  for (const Point7& q : b.points) {
    if (tail < merged.size() && std::memcmp(&merged.points[tail], &q, sizeof q) == 0) {
      ++tail;
    } else {
      o.partners.points.push_back(q);
    }
  }
  return o;
}

TEST(MergeClouds, NdPairMergeIsCompleteAccurateAndHasNoDuplicatedSurfaces) {
  const NdPair& p = Pair();
  const double threshold = 0.01;
  const CloudScore s0 = ScoreCloud(p.cloud[0], p.true_points, threshold);
  const CloudScore s1 = ScoreCloud(p.cloud[1], p.true_points, threshold);
  const PointCloud7 both = Concat(p.cloud[0], p.cloud[1]);
  const CloudScore su = ScoreCloud(both, p.true_points, threshold);
  for (int variant = 0; variant < 3; ++variant) {
    MergeCloudOptions o;
    const auto association = variant == 0 ? MergeCloudOptions::Association::kKdTree
                                          : MergeCloudOptions::Association::kProjective;
    o.association = association;
    o.projective_window_px = variant == 2 ? 0 : 1;
    o.depth_model = p.scene.sensor.depth_model;
    MergeCloudStats stats;
    const PointCloud7 merged = MergeClouds({p.cloud[0], p.cloud[1]}, o, &stats, &p.rig);
    const CloudScore sm = ScoreCloud(merged, p.true_points, threshold);
    const double dup_union = CrossCameraDuplicateFraction(both, 0.004);
    const double dup_merged = CrossCameraDuplicateFraction(merged, 0.004);
    // Like for like: the surfaces both cameras measured.
    const Overlap overlap = FindOverlap(p.cloud[0], p.cloud[1], merged);
    ASSERT_EQ(overlap.partners.size(), stats.matched);
    const double e0 = ScoreCloud(overlap.base_before, p.true_points).accuracy_median_m;
    const double e1 = ScoreCloud(overlap.partners, p.true_points).accuracy_median_m;
    const double ef = ScoreCloud(overlap.base_after, p.true_points).accuracy_median_m;
    const char* name = variant == 0 ? "kd" : variant == 1 ? "proj 3x3" : "proj 1x1";
    std::printf(
        "%s: completeness (1 cm) cam0 %.4f cam1 %.4f union %.4f merged %.4f; median error "
        "cam0 %.2f mm cam1 %.2f mm merged %.2f mm; where both measured (%zu fused points): cam0 "
        "%.2f mm cam1 %.2f mm fused %.2f mm; points %zu + %zu -> %zu (matched %zu, mean score "
        "%.2f mm); duplicates (4 mm) union %.3f merged %.4f; light |ln| median %.4f p90 %.4f "
        "within 5%% %.3f\n",
        name, s0.completeness, s1.completeness, su.completeness, sm.completeness,
        1e3 * s0.accuracy_median_m, 1e3 * s1.accuracy_median_m, 1e3 * sm.accuracy_median_m,
        overlap.base_after.size(), 1e3 * e0, 1e3 * e1, 1e3 * ef, p.cloud[0].size(),
        p.cloud[1].size(), merged.size(), stats.matched, 1e3 * stats.mean_score_m, dup_union,
        dup_merged, sm.light_log_median_abs, sm.light_log_p90_abs, sm.light_within_5pc);
    EXPECT_GT(sm.completeness, s0.completeness) << name;
    EXPECT_GT(sm.completeness, s1.completeness) << name;
    EXPECT_GE(sm.completeness, 0.98 * su.completeness) << name;
    EXPECT_LE(ef, std::min(e0, e1)) << name;
    EXPECT_LE(sm.accuracy_median_m, s0.accuracy_median_m) << name;
    EXPECT_LT(sm.light_log_median_abs, std::log(1.05)) << name;
    // The 1-pixel window (the fast mode) misses partners that fall in a neighbouring pixel, so
    // it leaves more of the second layer.
    EXPECT_LT(dup_merged, (variant == 2 ? 0.5 : 0.1) * dup_union) << name;
    EXPECT_EQ(stats.points_in, p.cloud[0].size() + p.cloud[1].size());
    EXPECT_EQ(stats.points_out, merged.size());
    EXPECT_EQ(stats.matched + stats.kept_unmatched, p.cloud[1].size());
  }
}

TEST(MergeClouds, FusedLightComesFromTheUnclippedCamera) {
  // Camera 0 (k = 1) clips where camera 1 (k = 1/4) does not: a clipped point of camera 0 fused
  // with a certain point of camera 1 carries camera 1's light, which matches the truth.
  const NdPair& p = Pair();
  MergeCloudOptions o;
  o.depth_model = p.scene.sensor.depth_model;
  const PointCloud7 merged = MergeClouds({p.cloud[0], p.cloud[1]}, o);
  PointCloud7 rescued;
  size_t clipped_fused = 0;
  for (size_t i = 0; i < p.cloud[0].size(); ++i) {
    const Point7 &before = p.cloud[0].points[i], &after = merged.points[i];
    if (before.light_certainty > 0 || after.certainty == before.certainty) continue;
    ++clipped_fused;
    if (after.light_certainty > 0) rescued.points.push_back(after);
  }
  const CloudScore s = ScoreCloud(rescued, p.true_points, 0.02);
  std::printf("clipped in camera 0 and fused: %zu, now certain: %zu, |ln| median %.4f\n",
              clipped_fused, rescued.size(), s.light_log_median_abs);
  ASSERT_GE(clipped_fused, 50u);
  EXPECT_GT(rescued.size(), clipped_fused / 2);
  // These points sit beside the bulb, where the light falls steeply with position: 10%.
  EXPECT_LT(s.light_log_median_abs, std::log(1.10));
}

TEST(MergeClouds, KeepsDisjointCloudsAndIsDeterministic) {
  PointCloud7 a, b;
  for (int i = 0; i < 100; ++i) {
    Point7 p;
    p.x = 0.01f * i, p.z = 1, p.certainty = 300;
    a.points.push_back(p);
    p.z = 2;  // a metre behind: never the same surface
    b.points.push_back(p);
  }
  MergeCloudStats stats;
  const PointCloud7 m = MergeClouds({a, b}, {}, &stats);
  EXPECT_EQ(m.size(), 200u);
  EXPECT_EQ(stats.matched, 0u);
  const PointCloud7 m2 = MergeClouds({a, b}, {});
  EXPECT_EQ(FormatPly(m), FormatPly(m2));
}

TEST(MergeClouds, FusesByCertaintyAndPrefersTheBetterLightMatch) {
  // b sits between two base points at equal distance; the light term picks the one of its colour.
  PointCloud7 a, b;
  Point7 p;
  p.z = 1, p.certainty = 300, p.light_certainty = 1;
  p.x = -0.002f, p.light_r = p.light_g = p.light_b = 0.1f;
  a.points.push_back(p);
  p.x = 0.002f, p.light_r = p.light_g = p.light_b = 0.5f;
  a.points.push_back(p);
  p.x = 0, p.z = 1.001f, p.certainty = 100, p.light_r = p.light_g = p.light_b = 0.5f;
  p.camera_id = 1;
  b.points.push_back(p);
  const PointCloud7 m = MergeClouds({a, b}, {});
  ASSERT_EQ(m.size(), 2u);
  EXPECT_FLOAT_EQ(m.points[0].x, -0.002f);  // untouched
  EXPECT_NEAR(m.points[1].x, (300 * 0.002 + 100 * 0) / 400.0, 1e-7);
  EXPECT_NEAR(m.points[1].z, (300 * 1 + 100 * 1.001) / 400.0, 1e-6);
  EXPECT_FLOAT_EQ(m.points[1].certainty, 400);
  EXPECT_FLOAT_EQ(m.points[1].light_certainty, 2);
  EXPECT_EQ(m.points[1].camera_id, 0);
}

// Counts the points of `merged` that differ from `reference` beyond float rounding.
size_t DifferingFromReference(const PointCloud7& merged, const PointCloud7& reference) {
  size_t differ = 0;
  for (size_t i = 0; i < merged.size(); ++i) {
    const Point7 &m = merged.points[i], &e = reference.points[i];
    const double dp = std::max({std::abs(m.x - e.x), std::abs(m.y - e.y), std::abs(m.z - e.z)});
    const double dl = std::max({std::abs(m.light_r - e.light_r), std::abs(m.light_g - e.light_g),
                                std::abs(m.light_b - e.light_b)});
    differ += dp > 1e-6 || dl > 1e-6 * std::max(1.f, std::abs(e.light_g)) ||
              m.certainty != e.certainty || m.camera_id != e.camera_id;
  }
  return differ;
}

// The projective association (block-vectorised, with sentinel pixels) against the plain
// reference (cloud/reference.h): per base camera a grid of the nearest base point per depth
// pixel, and as a point's candidates the (2r + 1)^2 window around its nearest pixel in every
// grid. The base has points of both cameras (two grids); the next cloud has points behind the
// cameras, off the images and on the image borders.
TEST(MergeClouds, ProjectiveAssociationMatchesAPlainReference) {
  const NdPair& p = Pair();
  PointCloud7 base = p.cloud[0], next;
  const size_t half = p.cloud[1].size() / 2;
  base.points.insert(base.points.end(), p.cloud[1].points.begin(),
                     p.cloud[1].points.begin() + half);
  next.points.assign(p.cloud[1].points.begin() + half, p.cloud[1].points.end());
  // Camera 0's points again, moved 1 mm (partners in grid 0), every third one.
  for (size_t i = 0; i < p.cloud[0].size(); i += 3) {
    Point7 q = p.cloud[0].points[i];
    q.z += 0.001f;
    next.points.push_back(q);
  }
  // Behind both cameras, far off their images, and on camera 0's image borders.
  const CameraModel& d0 = p.rig.cameras[0].depth;
  for (int k = 0; k < 200; ++k) {
    Point7 q;
    q.certainty = 100;
    q.z = -1.f - 0.01f * k;
    next.points.push_back(q);
    q.z = 2, q.x = 1e3f * (k - 100);
    next.points.push_back(q);
    Eigen::Vector3d ray;
    const double u = k % 2 ? -0.6 + 0.01 * k : d0.width() - 0.4 - 0.01 * k;
    const double v = (k * 37) % d0.height();
    ASSERT_TRUE(d0.Unproject({u, v}, &ray));
    const Eigen::Vector3d x = p.rig.cameras[0].ref_from_depth * (2.0 * ray);
    q.x = float(x.x()), q.y = float(x.y()), q.z = float(x.z());
    next.points.push_back(q);
  }
  // Base points that project far off camera 0's image (u ~ 6e11: no pixel, and no undefined
  // conversion to int) or behind it.
  for (int k = 0; k < 3; ++k) {
    Point7 q;
    q.certainty = 100;
    q.x = k == 0 ? 1.f : -1.f, q.y = k == 2 ? 1.f : 0.f, q.z = k == 2 ? -1.f : 1e-9f;
    base.points.push_back(q);
  }
  for (int r : {0, 1, 2, 3}) {
    MergeCloudOptions o;
    o.association = MergeCloudOptions::Association::kProjective;
    o.projective_window_px = r;
    o.depth_model = p.scene.sensor.depth_model;
    MergeCloudStats stats;
    const PointCloud7 merged = MergeClouds({base, next}, o, &stats, &p.rig);
    const PointCloud7 reference =
        reference::MergeTwo(base, next, o, reference::ProjectiveCandidates(base, o, p.rig));
    ASSERT_EQ(merged.size(), reference.size()) << "window " << r;
    const size_t differ = DifferingFromReference(merged, reference);
    std::printf("window %d: %zu + %zu points -> %zu (matched %zu); %zu differ from the reference\n",
                r, base.size(), next.size(), merged.size(), stats.matched, differ);
    EXPECT_GT(stats.matched, next.size() / 3);
    // The score is computed in float here and in double there: only near-ties may differ.
    EXPECT_LE(differ, merged.size() / 10000) << "window " << r;
  }
}

// Equal scores go to the lower index, whatever order the k-d tree returns candidates in: b
// beside identical base points (all of them candidates) joins the first, with or without light.
TEST(MergeClouds, TiesGoToTheLowerIndex) {
  for (int light : {0, 1, 2}) {  // no certain light, the same light, a different light
    PointCloud7 a, b;
    Point7 p;
    p.z = 1, p.certainty = 300, p.light_certainty = light > 0 ? 1.f : 0.f;
    p.light_r = p.light_g = p.light_b = 0.2f;
    for (int i = 0; i < 6; ++i) a.points.push_back(p);
    p.x = 0.0005f, p.light_r = light == 2 ? 0.25f : 0.2f;
    b.points.push_back(p);
    for (auto association :
         {MergeCloudOptions::Association::kKdTree, MergeCloudOptions::Association::kProjective}) {
      MergeCloudOptions o;
      o.association = association;
      o.max_candidates = 8;
      Rig rig;
      rig.cameras.push_back(ReadRigYaml(kExamples + "/rig-two-kinects.yaml").cameras[0]);
      rig.cameras[0].ref_from_depth = Pose::Identity();
      MergeCloudStats stats;
      const PointCloud7 m = MergeClouds({a, b}, o, &stats, &rig);
      ASSERT_EQ(stats.matched, 1u);
      const bool kd = association == MergeCloudOptions::Association::kKdTree;
      EXPECT_EQ(m.points[0].certainty, 600) << "light " << light << " kd " << kd;  // the first
      for (size_t i = 1; i < a.size(); ++i) EXPECT_EQ(m.points[i].certainty, 300) << i;
    }
  }
}

// Coloured ICP. Both cameras at k = 1 (so both have depth and light over the room), with the
// true depth (the algorithm's own accuracy: the clouds differ only in where they sample the
// surfaces) and with the simulated Kinect depth (disparity steps of 6 cm at 4.5 m).
struct FullPair {
  PointCloud7 exact[2], noisy[2];
  DepthModel model;
  FullPair() {
    const Rig rig = ReadRigYaml(kExamples + "/rig-two-kinects.yaml");
    const synth::Scene scene = ReadSceneYaml(kExamples + "/scenes/bulb-room.yaml");
    model = scene.sensor.depth_model;
    const synth::RigRays rays(rig);
    const Response response = synth::TrueResponse(scene.sensor);
    for (int c = 0; c < 2; ++c) {
      const synth::CameraTruth truth = synth::RenderTruth(scene, rig, rays, c, 1);
      const synth::Frame frame = synth::SimulateCapture(scene.sensor, truth, {}, 11 + c);
      const RigCamera& cam = rig.cameras[c];
      const PixelRays pixel_rays(cam.depth);
      DepthMap true_depth;
      true_depth.depth_m = truth.depth_m;
      true_depth.certainty = cv::Mat1f(truth.depth_m.size(), 0.0f);
      true_depth.certainty.setTo(1000.0f, truth.depth_m > 0);
      const RadianceImage radiance = MergeRadiance({frame.colour}, {1.0}, response);
      const DepthMap measured = DecodeDepth(frame.depth_raw, scene.sensor.depth_model);
      for (int kind = 0; kind < 2; ++kind) {
        PointCloud7& cloud = kind == 0 ? exact[c] : noisy[c];
        cloud = BackProject(kind == 0 ? true_depth : measured, pixel_rays, cam.ref_from_depth, c);
        RegisterColour(radiance, 1, cam.colour, cam.ref_from_colour().Inverse(), {}, &cloud);
      }
    }
  }
};

const FullPair& SharedFullPair() {
  static const FullPair* p = new FullPair();
  return *p;
}

// The k-d association (a Morton-ordered k-d tree searched in packets, cloud/morton_kdtree.h)
// against the plain reference with, as a point's candidates, its max_candidates nearest base
// points within the documented search radius by brute force (ties to the lower index). The search
// radius min(max_radius_m, 3 gate_sigmas e_b + reach) is computed in float, as the merge does.
TEST(MergeClouds, KdTreeAssociationMatchesAPlainReference) {
  const FullPair& p = SharedFullPair();
  PointCloud7 base, next;
  // A band of camera 0's rows (dense: several candidates within reach) and every 8th point of
  // camera 1 (both cameras at k = 1, Kinect depth).
  const size_t mid = p.noisy[0].size() / 2;
  base.points.assign(p.noisy[0].points.begin() + mid, p.noisy[0].points.begin() + mid + 12000);
  for (size_t i = 0; i < p.noisy[1].size(); i += 8) next.points.push_back(p.noisy[1].points[i]);
  for (size_t i = 0; i < base.size(); i += 5) {  // partners 1 mm away, and exact duplicates
    Point7 q = base.points[i];
    q.z += i % 2 ? 0.001f : 0.f;
    next.points.push_back(q);
  }
  Point7 far;
  far.z = 50, far.certainty = 100;
  next.points.push_back(far);
  PointCloud7 with_k1;
  for (int k : {1, 4, 16}) {
    MergeCloudOptions o;
    o.max_candidates = k;
    o.depth_model = p.model;
    MergeCloudStats stats;
    const PointCloud7 merged = MergeClouds({base, next}, o, &stats);
    const PointCloud7 reference =
        reference::MergeTwo(base, next, o, reference::NearestCandidates(base, o));
    ASSERT_EQ(merged.size(), reference.size()) << "k " << k;
    const size_t differ = DifferingFromReference(merged, reference);
    std::printf("k %d: %zu + %zu points -> %zu (matched %zu); %zu differ from the reference\n", k,
                base.size(), next.size(), merged.size(), stats.matched, differ);
    EXPECT_GT(stats.matched, base.size() / 3);
    EXPECT_LE(differ, merged.size() / 10000) << "k " << k;  // near-ties of float and double
    if (k == 1) {
      with_k1 = merged;
    } else {  // more candidates find better partners: the limit k is exercised
      const size_t other = DifferingFromReference(merged, with_k1);
      std::printf("  %zu points differ from the merge with k 1\n", other);
      EXPECT_GT(other, merged.size() / 100) << "k " << k;
    }
  }
}

TEST(ColouredIcp, UndoesAKnownDriftOfTheSecondCamera) {
  const FullPair& pair = SharedFullPair();
  Pose drift;  // 0.8 degrees and 2.7 cm
  drift.rotation = Eigen::AngleAxisd(0.8 * M_PI / 180, Eigen::Vector3d(0.3, 1, -0.2).normalized())
                       .toRotationMatrix();
  drift.translation = Eigen::Vector3d(0.02, -0.01, 0.015);
  for (int noisy = 0; noisy < 2; ++noisy) {
    PointCloud7 moved = noisy ? pair.noisy[1] : pair.exact[1];
    TransformCloud(drift, &moved);
    const PointCloud7& target = noisy ? pair.noisy[0] : pair.exact[0];
    for (int coloured = 0; coloured < 2; ++coloured) {
      IcpOptions o;
      if (!coloured) o.lambda_geometric = 1;
      o.depth_model = &pair.model;  // residuals weighted by the points' uncertainties
      const IcpResult r = RefineColouredIcp(target, moved, o);
      const Pose residual = r.target_from_source * drift;  // identity when the drift is undone
      const double angle_deg = Eigen::AngleAxisd(residual.rotation).angle() * 180 / M_PI;
      const double shift_m = residual.translation.norm();
      std::printf(
          "%s depth, %s ICP: %d iterations%s, fitness %.3f, rmse %.2f -> %.2f mm; residual "
          "drift %.4f deg, %.2f mm\n",
          noisy ? "Kinect" : "true", coloured ? "coloured" : "point-to-plane", r.iterations,
          r.converged ? " (converged)" : "", r.fitness, 1e3 * r.initial_rmse_m, 1e3 * r.rmse_m,
          angle_deg, 1e3 * shift_m);
      EXPECT_LT(r.rmse_m, r.initial_rmse_m);
      EXPECT_GT(r.fitness, 0.5);
      if (!noisy) {
        EXPECT_LT(angle_deg, 0.01);
        EXPECT_LT(shift_m, 0.0005);
      } else if (coloured) {
        // On Kinect depth of a 5 m room (disparity steps of 6 cm at the far wall) the light
        // term matters: 0.13 degrees and 6 mm here, against 0.65 degrees and 12 mm without it
        // (and 0.58 degrees, 21 mm unweighted).
        EXPECT_LT(angle_deg, 0.25);
        EXPECT_LT(shift_m, 0.01);
      } else {
        EXPECT_LT(angle_deg, 0.8);  // no worse than the drift
        EXPECT_LT(shift_m, 0.027);
      }
    }
  }
}

// Against the reference, Open3D's registration_colored_icp (tests/peers/coloured_icp_open3d.py,
// skipped without python3-open3d), on the same drifted clouds, with the true depth and with
// simulated Kinect depth: with the true depth both restore the pose, and ours is at least as
// close; with Kinect depth (whose two clouds disagree by millimetres even at the true pose)
// neither restores it exactly, and ours is no further off than the reference.
TEST(ColouredIcp, AgreesWithOpen3dsColouredIcp) {
  const FullPair& pair = SharedFullPair();
  Pose drift;
  drift.rotation = Eigen::AngleAxisd(0.8 * M_PI / 180, Eigen::Vector3d(0.3, 1, -0.2).normalized())
                       .toRotationMatrix();
  drift.translation = Eigen::Vector3d(0.02, -0.01, 0.015);
  for (int noisy = 0; noisy < 2; ++noisy) {
    PointCloud7 target = noisy ? pair.noisy[0] : pair.exact[0];
    PointCloud7 moved = noisy ? pair.noisy[1] : pair.exact[1];
    TransformCloud(drift, &moved);
    AssignDisplayColours(&target,
                         DisplayColours::kNormalised);  // Open3D reads the 8-bit display colours
    AssignDisplayColours(&moved, DisplayColours::kNormalised);
    test::ScratchDir dir;
    WritePly(dir / "target.ply", target);
    WritePly(dir / "source.ply", moved);
    const std::string cmd = "/usr/bin/python3 " + std::string(HDR3D_SOURCE_DIR) +
                            "/tests/peers/coloured_icp_open3d.py " + (dir / "target.ply") + " " +
                            (dir / "source.ply") + " 0.05";
    const int status = std::system((cmd + " > " + (dir / "peer.txt") + " 2>&1").c_str());
    const int code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    const std::string said = test::ReadText(dir / "peer.txt");
    if (code == 77) GTEST_SKIP() << "Open3D not installed: " << said;
    ASSERT_EQ(code, 0) << said;
    std::istringstream in(said);
    Eigen::Matrix4d m;
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) ASSERT_TRUE(in >> m(r, c)) << said;
    auto error = [&](const Pose& estimate, double* angle_deg, double* shift_m) {
      const Pose residual = estimate * drift;
      *angle_deg = Eigen::AngleAxisd(residual.rotation).angle() * 180 / M_PI;
      *shift_m = residual.translation.norm();
    };
    IcpOptions o;
    o.depth_model = &pair.model;
    const IcpResult ours = RefineColouredIcp(target, moved, o);
    double a_ours, t_ours, a_o3d, t_o3d;
    error(ours.target_from_source, &a_ours, &t_ours);
    error(Pose::FromMatrix(m), &a_o3d, &t_o3d);
    std::printf(
        "coloured ICP, %s depth, residual drift: hdr3d %.4f deg %.3f mm, Open3D %.4f deg %.3f "
        "mm\n",
        noisy ? "Kinect" : "true", a_ours, 1e3 * t_ours, a_o3d, 1e3 * t_o3d);
    if (!noisy) {
      EXPECT_LT(a_o3d, 0.1);  // the reference works on this data
      EXPECT_LT(t_o3d, 0.005);
      EXPECT_LE(a_ours, a_o3d + 0.005);
      EXPECT_LE(t_ours, t_o3d + 0.0005);
    } else {
      // Measured: hdr3d 0.13 deg 5.7 mm, Open3D 0.53 deg 22 mm (it has no uncertainty
      // weighting, and its 5 mm voxels merge the disparity layers).
      EXPECT_LE(a_ours, a_o3d);
      EXPECT_LE(t_ours, t_o3d);
    }
  }
}

TEST(ColouredIcp, RejectsBadOptions) {
  const PointCloud7 tiny;
  IcpOptions o;
  EXPECT_THROW(RefineColouredIcp(tiny, tiny, o), InputError);
  o.max_distance_m = 0;
  EXPECT_THROW(RefineColouredIcp(tiny, tiny, o), InputError);
  o = IcpOptions{};
  o.lambda_geometric = 0;
  EXPECT_THROW(RefineColouredIcp(tiny, tiny, o), InputError);
}

TEST(MergeClouds, RejectsBadOptionsAndProjectiveWithoutRig) {
  MergeCloudOptions o;
  o.gate_sigmas = 0;
  EXPECT_THROW(MergeClouds({PointCloud7{}}, o), InputError);
  MergeCloudOptions proj;
  proj.association = MergeCloudOptions::Association::kProjective;
  EXPECT_THROW(MergeClouds({PointCloud7{}}, proj), InputError);
}

// The merge pipeline (merge_pipeline.h) only sequences the stages: on the ND pair it gives, bit
// for bit, the cloud and statistics of calling them by hand.
TEST(MergePipeline, PaperMethodEqualsMergeCloudsByHand) {
  const NdPair& p = Pair();
  MergePipelineOptions options;
  options.method = MergePipelineOptions::Method::kPaper;
  options.merge.association = MergeCloudOptions::Association::kProjective;
  const MergePipelineResult r = RunMergePipeline({p.cloud[0], p.cloud[1]}, &p.rig, {}, options);
  MergeCloudStats stats;
  const PointCloud7 by_hand = MergeClouds({p.cloud[0], p.cloud[1]}, options.merge, &stats, &p.rig);
  ASSERT_EQ(r.merged.size(), by_hand.size());
  EXPECT_EQ(DifferingPoints(r.merged, by_hand), 0u);
  EXPECT_EQ(r.merge_stats.points_in, stats.points_in);
  EXPECT_EQ(r.merge_stats.matched, stats.matched);
  EXPECT_EQ(r.merge_stats.kept_unmatched, stats.kept_unmatched);
  EXPECT_TRUE(r.certainty_recomputed.empty());  // hdr3d clouds carry their own certainties
  EXPECT_FALSE(r.registration);
}

TEST(MergePipeline, FlatCertaintiesRegistrationAndFusionEqualTheStagesByHand) {
  const NdPair& p = Pair();
  // Cloud 1 as another tool would leave it: every certainty 1, and drifted by 1 cm.
  std::vector<PointCloud7> clouds = {p.cloud[0], p.cloud[1]};
  for (Point7& q : clouds[1].points) q.certainty = 1;
  Pose drift;
  drift.translation = Eigen::Vector3d(0.01, 0, 0);
  TransformCloud(drift, &clouds[1]);
  const std::vector<Eigen::Vector3d> origins = {Eigen::Vector3d(0, 0, 0),
                                                Eigen::Vector3d(0.05, 0, 0)};
  MergePipelineOptions options;
  options.register_first = true;
  options.multiview.max_distance_m = {0.05, 0.02};
  options.merge.gate_sigmas = 2.5;  // shared with the fusion

  const MergePipelineResult r = RunMergePipeline(clouds, nullptr, origins, options);
  ASSERT_TRUE(r.registration);
  EXPECT_EQ(r.certainty_recomputed, std::vector<size_t>{1});
  EXPECT_EQ(r.certainty_was_flat, std::vector<size_t>{1});

  // By hand: certainties at each point's range from its sensor, registration, fusion.
  for (Point7& q : clouds[1].points) {
    q.certainty = options.merge.depth_model.Certainty(
        static_cast<float>((Eigen::Vector3d(q.x, q.y, q.z) - origins[1]).norm()));
  }
  MultiviewOptions multiview = options.multiview;
  multiview.icp.depth_model = &options.merge.depth_model;
  multiview.icp.disparity_sigma_codes = options.merge.disparity_sigma_codes;
  const MultiviewResult registration = RegisterMultiview({&clouds[0], &clouds[1]}, multiview);
  std::vector<Eigen::Vector3d> moved = origins;
  for (size_t i = 0; i < 2; ++i) {
    TransformCloud(registration.corrections[i], &clouds[i]);
    moved[i] = registration.corrections[i] * origins[i];
  }
  FuseCloudsOptions f = options.fuse;
  f.gate_sigmas = 2.5;
  FuseCloudsStats stats;
  const PointCloud7 by_hand = FuseClouds({&clouds[0], &clouds[1]}, f, nullptr, moved, &stats);

  ASSERT_EQ(r.merged.size(), by_hand.size());
  EXPECT_EQ(DifferingPoints(r.merged, by_hand), 0u);
  EXPECT_EQ(r.fuse_stats.matched, stats.matched);
  ASSERT_EQ(r.origins.size(), 2u);
  for (size_t i = 0; i < 2; ++i) EXPECT_EQ(r.origins[i], moved[i]);
  // The registration did move cloud 1 (so the moving of clouds and origins was compared).
  EXPECT_GT(registration.corrections[1].translation.norm(), 0.001);
}

}  // namespace
}  // namespace hdr3d

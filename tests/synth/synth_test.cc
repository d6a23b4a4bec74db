// hdr3d-synth against its own ground truth: exact geometry, unbiased checkerboard corners, the
// response it claims, depth noise as modelled, HDR failure modes, determinism, file formats.

#include <gtest/gtest.h>

#include <filesystem>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "hdr3d/core/error.h"
#include "hdr3d/io/frame_io.h"
#include "hdr3d/io/scene_io.h"
#include "hdr3d/io/yaml_io.h"
#include "hdr3d/synth/boards.h"
#include "hdr3d/synth/rig_capture.h"
#include "hdr3d/synth/simulate.h"
#include "test_util.h"

namespace hdr3d {
namespace {

const std::string kExamples = std::string(HDR3D_SOURCE_DIR) + "/examples";

struct Fixture {
  Rig rig = ReadRigYaml(kExamples + "/rig-two-kinects.yaml");
  synth::RigRays rays{rig};
};

const Fixture& Shared() {
  static const Fixture* f = new Fixture();
  return *f;
}

synth::Scene BulbRoom() { return ReadSceneYaml(kExamples + "/scenes/bulb-room.yaml"); }

TEST(SceneYaml, ShippedScenesLoadAndRoundTrip) {
  int n = 0;
  for (const auto& entry : std::filesystem::directory_iterator(kExamples + "/scenes")) {
    const synth::Scene scene = ReadSceneYaml(entry.path().string());
    // Rotations are stored as degrees, so they round trip to ~1e-15, everything else exactly.
    const synth::Scene back = ParseSceneYaml(FormatSceneYaml(scene), "round-trip");
    ASSERT_EQ(back.objects.size(), scene.objects.size());
    ASSERT_EQ(back.materials.size(), scene.materials.size());
    for (size_t i = 0; i < scene.objects.size(); ++i) {
      const synth::Object &a = scene.objects[i], &b = back.objects[i];
      EXPECT_LT((a.rotation - b.rotation).cwiseAbs().maxCoeff(), 1e-12) << entry.path();
      EXPECT_EQ(a.centre, b.centre);
      EXPECT_EQ(a.half_size, b.half_size);
      EXPECT_EQ(a.radius, b.radius);
      EXPECT_EQ(a.material, b.material);
      EXPECT_EQ(a.shape, b.shape);
    }
    for (size_t i = 0; i < scene.materials.size(); ++i) {
      EXPECT_EQ(scene.materials[i].albedo, back.materials[i].albedo);
      EXPECT_EQ(scene.materials[i].emission, back.materials[i].emission);
      EXPECT_EQ(scene.materials[i].ir_albedo2, back.materials[i].ir_albedo2);
    }
    EXPECT_EQ(back.sensor.depth_model.Describe(), scene.sensor.depth_model.Describe());
    EXPECT_EQ(back.sensor.projector_power, scene.sensor.projector_power);
    ++n;
  }
  EXPECT_GE(n, 3);
}

TEST(SceneYaml, BadScenesGiveNamedErrors) {
  const std::string good = FormatSceneYaml(BulbRoom());
  struct Case {
    std::string from, to, fragment;
  };
  for (const Case& c :
       std::vector<Case>{{"shape: sphere", "shape: torus", "objects[5].shape"},
                         {"material: floor", "material: lava", "no material"},
                         {"texture: checker", "texture: plaid", "texture"},
                         {"radius_m: 2.9999999999999999e-01", "radius_m: -1.", "radius"},
                         {"colour_bits: 8", "colour_bits: 9", "colour_bits"},
                         {"format: hdr3d-scene", "format: hdr3d-rig", "hdr3d-scene"}}) {
    std::string bad = good;
    const size_t at = bad.find(c.from);
    ASSERT_NE(at, std::string::npos) << c.from;
    bad.replace(at, c.from.size(), c.to);
    try {
      ParseSceneYaml(bad, "bad-scene.yaml");
      ADD_FAILURE() << "accepted " << c.to;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("bad-scene.yaml"), std::string::npos);
      EXPECT_NE(std::string(e.what()).find(c.fragment), std::string::npos) << e.what();
    }
  }
}

TEST(FrameYaml, RoundTripsAndRefusesBadFrames) {
  test::ScratchDir dir;
  FrameInfo f;
  f.camera = "kinect1";
  f.index = 17;
  f.timestamp_s = 0.5667;
  f.colour_file = "000017.colour.png";
  f.colour_exposure_k = 0.0625;
  f.nd_transmission = 0.0625;
  f.exposure_time_s = 0.01;
  f.depth_file = "000017.depth.png";
  f.ir_exposure_k = 0.0625;
  WriteFrameYaml(dir / "f.yaml", f);
  const FrameInfo back = ReadFrameYaml(dir / "f.yaml");
  EXPECT_EQ(back.camera, f.camera);
  EXPECT_EQ(back.index, f.index);
  EXPECT_EQ(back.timestamp_s, f.timestamp_s);
  EXPECT_EQ(back.colour_exposure_k, f.colour_exposure_k);
  EXPECT_EQ(back.nd_transmission, f.nd_transmission);
  EXPECT_EQ(back.depth_file, f.depth_file);
  EXPECT_EQ(back.ir_file, "");
  FrameInfo bad = f;
  bad.colour_exposure_k = 0;
  EXPECT_THROW(FormatFrameYaml(bad), InputError);
  bad = f;
  bad.depth_file = "../../etc/passwd";
  EXPECT_THROW(FormatFrameYaml(bad), InputError);
  bad = f;
  bad.colour_exposure_k = NAN;
  EXPECT_THROW(FormatFrameYaml(bad), InputError);
}

// Ground-truth depth of camera 1, back-projected with the exact camera model and moved into the
// rig frame, lies on the scene's surface and, where camera 0 sees it, on camera 0's surface.
TEST(Synth, GroundTruthGeometryIsExact) {
  const Fixture& fx = Shared();
  const synth::Scene scene = BulbRoom();
  const synth::CameraTruth truth1 = synth::RenderTruth(scene, fx.rig, fx.rays, 1, 1);
  const RigCamera& cam1 = fx.rig.cameras[1];
  const RigCamera& cam0 = fx.rig.cameras[0];
  double worst_surface = 0, worst_cross = 0;
  int checked = 0, seen_by_0 = 0;
  for (int v = 0; v < cam1.depth.height(); v += 3) {
    for (int u = 0; u < cam1.depth.width(); u += 3) {
      const float z = truth1.depth_m(v, u);
      if (z <= 0) continue;
      Eigen::Vector3d ray;
      ASSERT_TRUE(cam1.depth.Unproject({double(u), double(v)}, &ray));
      const Eigen::Vector3d p_ref = cam1.ref_from_depth * (double(z) * ray);
      worst_surface = std::max(worst_surface, scene.DistanceToSurface(p_ref));
      ++checked;
      // Camera 0's view of the same point: trace its ray towards the point.
      const Eigen::Vector3d o0 = cam0.ref_from_depth.translation;
      const Eigen::Vector3d d = p_ref - o0;
      Eigen::Vector2d px;
      if (!cam0.depth.Project(cam0.ref_from_depth.Inverse() * p_ref, &px) ||
          !cam0.depth.InImage(px)) {
        continue;
      }
      synth::Hit hit;
      ASSERT_TRUE(scene.Intersect(o0, d.normalized(), 1e-6, 1e6, &hit));
      if (hit.t < d.norm() - 0.01) continue;  // occluded from camera 0
      ++seen_by_0;
      worst_cross = std::max(worst_cross, (hit.point - p_ref).norm());
    }
  }
  EXPECT_GT(checked, 20000);
  EXPECT_GT(seen_by_0, checked / 2);
  EXPECT_LT(worst_surface, 1e-4) << "float32 depth at <= 5 m";
  EXPECT_LT(worst_cross, 1e-4);
}

TEST(Synth, TruePointsLieOnTheSurface) {
  const Fixture& fx = Shared();
  const synth::Scene scene = BulbRoom();
  const PointCloud7 points = synth::TruePoints(scene, fx.rig, fx.rays, 0);
  ASSERT_GT(points.size(), 250000u);
  double worst = 0;
  for (size_t i = 0; i < points.size(); i += 7) {
    const Point7& p = points.points[i];
    worst = std::max(worst, scene.DistanceToSurface({p.x, p.y, p.z}));
  }
  EXPECT_LT(worst, 1e-5);
}

// Corners found by OpenCV in the rendered images agree with the projected true corners: no
// half-pixel slip, no bias, noise-level scatter.
TEST(Synth, CheckerboardCornersAreUnbiased) {
  const Fixture& fx = Shared();
  synth::Scene background;
  background.name = "wall";
  synth::Material grey;
  grey.name = "grey";
  background.materials.push_back(grey);
  background.objects.emplace_back();
  background.objects.back().centre = {0, 0, 3};
  synth::Board board;
  board.cols = 9;
  board.rows = 6;
  board.square_m = 0.04;
  const std::vector<Pose> poses = synth::SampleBoardPoses(fx.rig, board, 4, 7);
  for (const bool ir : {false, true}) {
    Eigen::Vector2d sum = Eigen::Vector2d::Zero();
    double sum_sq = 0;
    int n = 0;
    for (size_t v = 0; v < poses.size(); ++v) {
      const synth::Scene scene = synth::BoardScene(background, board, poses[v], 0.35);
      const std::vector<Eigen::Vector3d> corners = synth::BoardCorners(board, poses[v]);
      for (int c = 0; c < 2; ++c) {
        const RigCamera& cam = fx.rig.cameras[c];
        const synth::CameraTruth truth = synth::RenderTruth(scene, fx.rig, fx.rays, c, 4);
        synth::Exposure e;
        e.projector_on = false;
        const synth::Frame frame = synth::SimulateCapture(scene.sensor, truth, e, 11 + v * 2 + c);
        cv::Mat grey_image;
        if (ir) {
          frame.ir.convertTo(grey_image, CV_8U, 255.0 / 1023.0);
        } else {
          cv::cvtColor(frame.colour, grey_image, cv::COLOR_BGR2GRAY);
        }
        std::vector<cv::Point2f> found;
        ASSERT_TRUE(cv::findChessboardCorners(grey_image, {board.cols, board.rows}, found))
            << "view " << v << " camera " << c << (ir ? " IR" : " colour");
        cv::cornerSubPix(grey_image, found, {5, 5}, {-1, -1},
                         {cv::TermCriteria::EPS | cv::TermCriteria::COUNT, 100, 1e-4});
        const CameraModel& model = ir ? cam.depth : cam.colour;
        const Pose sensor_from_ref = (ir ? cam.ref_from_depth : cam.ref_from_colour()).Inverse();
        std::vector<Eigen::Vector2d> projected;
        for (const Eigen::Vector3d& p : corners) {
          Eigen::Vector2d px;
          ASSERT_TRUE(model.Project(sensor_from_ref * p, &px));
          projected.push_back(px);
        }
        // The detector may start from either end of the board.
        const Eigen::Vector2d f0(found.front().x, found.front().y);
        if ((f0 - projected.front()).norm() > (f0 - projected.back()).norm()) {
          std::reverse(found.begin(), found.end());
        }
        for (size_t i = 0; i < found.size(); ++i) {
          const Eigen::Vector2d d = Eigen::Vector2d(found[i].x, found[i].y) - projected[i];
          sum += d;
          sum_sq += d.squaredNorm();
          ++n;
        }
      }
    }
    const Eigen::Vector2d mean = sum / n;
    const double rms = std::sqrt(sum_sq / n);
    std::cout << (ir ? "IR" : "colour") << " corners: n=" << n << " rms=" << rms << " px, mean=("
              << mean.x() << ", " << mean.y() << ") px\n";
    EXPECT_LE(rms, 0.1);
    EXPECT_LE(std::abs(mean.x()), 0.02);
    EXPECT_LE(std::abs(mean.y()), 0.02);
  }
}

TEST(Synth, ColourFollowsTheTrueResponseExactlyWithoutNoise) {
  const Fixture& fx = Shared();
  synth::Scene scene = BulbRoom();
  scene.sensor.full_well_e = 1e15;  // no shot noise
  scene.sensor.read_noise_e = 0;
  const synth::CameraTruth truth = synth::RenderTruth(scene, fx.rig, fx.rays, 0, 1);
  const Response response = synth::TrueResponse(scene.sensor);
  for (double k : {1.0, 0.1}) {
    synth::Exposure e;
    e.colour_k = k;
    const synth::Frame frame = synth::SimulateCapture(scene.sensor, truth, e, 3);
    int clipped = 0, checked = 0;
    for (int v = 0; v < truth.radiance.rows; v += 5) {
      for (int u = 0; u < truth.radiance.cols; u += 5) {
        for (int ch = 0; ch < 3; ++ch) {  // B G R
          const double x = k * truth.radiance(v, u)[ch];
          const int rgb = 2 - ch;
          const int expected = static_cast<int>(std::lround(
              std::pow(std::min(1.0, x), 1.0 / scene.sensor.colour_curve.gamma[rgb]) * 255));
          const int code = frame.colour.at<cv::Vec3b>(v, u)[ch];
          ASSERT_EQ(code, expected) << u << "," << v;
          if (code == 255) ++clipped;
          // The true inverse response maps the code back to the light, to within quantisation.
          if (code > 0 && code < 255) {
            const double g = scene.sensor.colour_curve.gamma[rgb];
            EXPECT_LE(std::pow((code - 0.5) / 255, g), x * (1 + 1e-6));
            EXPECT_GE(std::pow((code + 0.5) / 255, g), x * (1 - 1e-6));
            EXPECT_NEAR(response.inverse[rgb][code], std::pow(code / 255.0, g), 1e-6);
          }
          ++checked;
        }
      }
    }
    if (k == 1.0) {
      EXPECT_GT(clipped, 0) << "the bulb must clip at the long exposure";
    }
    EXPECT_GT(checked, 10000);
  }
}

TEST(Synth, DepthCodesFollowEquation6WithModelledNoise) {
  const Fixture& fx = Shared();
  const synth::Scene scene = BulbRoom();
  const synth::CameraTruth truth = synth::RenderTruth(scene, fx.rig, fx.rays, 0, 1);
  const synth::Frame frame = synth::SimulateCapture(scene.sensor, truth, {}, 5);
  const DepthModel& model = scene.sensor.depth_model;
  // Error code - g(Z): zero mean, and per pixel the mean square of round(f + n) - f with
  // n ~ N(0, noise^2) and f the fractional part of g(Z) (flat walls share one f, so the 1/12
  // of uniform rounding does not apply).
  const double sigma = scene.sensor.disparity_noise;
  auto phi = [](double x) { return 0.5 * std::erfc(-x / std::sqrt(2.0)); };
  double sum = 0, sum_sq = 0, expected_sq = 0;
  int n = 0;
  for (int v = 0; v < truth.depth_m.rows; ++v) {
    for (int u = 0; u < truth.depth_m.cols; ++u) {
      const uint16_t code = frame.depth_raw(v, u);
      if (code == model.invalid_code) continue;
      ASSERT_GT(truth.depth_m(v, u), 0);
      const double g = model.DisparityForDistance(truth.depth_m(v, u));
      const double e = code - g;
      sum += e;
      sum_sq += e * e;
      const double f = g - std::floor(g);
      for (int k = -3; k <= 4; ++k) {
        const double p = phi((k + 0.5 - f) / sigma) - phi((k - 0.5 - f) / sigma);
        expected_sq += p * (k - f) * (k - f);
      }
      ++n;
    }
  }
  EXPECT_GT(n, 100000);
  EXPECT_NEAR(sum / n, 0, 0.02);
  EXPECT_NEAR(std::sqrt(sum_sq / n), std::sqrt(expected_sq / n), 0.02 * std::sqrt(expected_sq / n));
}

TEST(Synth, MetricDepthNoiseGrowsWithTheSquareOfDistance) {
  const Fixture& fx = Shared();
  const synth::Scene scene = ReadSceneYaml(kExamples + "/scenes/far-dark.yaml");
  ASSERT_EQ(scene.sensor.depth_model.encoding, DepthModel::Encoding::kMetric);
  const synth::CameraTruth truth = synth::RenderTruth(scene, fx.rig, fx.rays, 0, 1);
  synth::Exposure e;
  e.colour_k = e.ir_k = 8;
  const synth::Frame frame = synth::SimulateCapture(scene.sensor, truth, e, 9);
  // Error / Z^2 has the same spread at every distance: compare near (< 2.5 m) and far (> 4 m).
  double sq[2] = {0, 0};
  int n[2] = {0, 0};
  for (int v = 0; v < truth.depth_m.rows; ++v) {
    for (int u = 0; u < truth.depth_m.cols; ++u) {
      const uint16_t code = frame.depth_raw(v, u);
      const double z = truth.depth_m(v, u);
      if (code == 0 || (z > 2.5 && z < 4)) continue;
      const double e_norm = (code / 1000.0 - z) / (z * z);
      sq[z >= 4] += e_norm * e_norm;
      ++n[z >= 4];
    }
  }
  ASSERT_GT(n[0], 5000);
  ASSERT_GT(n[1], 5000);
  const double near = std::sqrt(sq[0] / n[0]), far = std::sqrt(sq[1] / n[1]);
  // sigma(1 m) = 1.5 mm; millimetre rounding adds a little near the camera.
  EXPECT_NEAR(far, scene.sensor.metric_noise_at_1m_m, 0.1 * scene.sensor.metric_noise_at_1m_m);
  EXPECT_NEAR(near / far, 1.0, 0.35);
}

// The bulb scene exercises HDR: each exposure loses a measurable share of the depth, they lose
// different pixels, and their union covers clearly more than the best single exposure.
TEST(Synth, BulbSceneLosesDifferentDepthAtEachExposure) {
  const Fixture& fx = Shared();
  const synth::Scene scene = BulbRoom();
  const synth::CameraTruth truth = synth::RenderTruth(scene, fx.rig, fx.rays, 0, 1);
  synth::Exposure longer, shorter;
  shorter.colour_k = shorter.ir_k = 0.25;
  const synth::Frame a = synth::SimulateCapture(scene.sensor, truth, longer, 1);
  const synth::Frame b = synth::SimulateCapture(scene.sensor, truth, shorter, 2);
  const cv::Mat va = a.depth_raw != 2047, vb = b.depth_raw != 2047;
  const cv::Mat measurable = truth.measurable > 0;
  const double m = cv::countNonZero(measurable);
  const double lost_a = 1 - cv::countNonZero(va & measurable) / m;
  const double lost_b = 1 - cv::countNonZero(vb & measurable) / m;
  const double only_a = cv::countNonZero(va & ~vb) / m, only_b = cv::countNonZero(vb & ~va) / m;
  const double uni = cv::countNonZero(va | vb) / m;
  std::cout << "bulb-room, k=1 and k=0.25: lost " << lost_a << " and " << lost_b
            << " of measurable pixels; only in k=1: " << only_a << ", only in k=0.25: " << only_b
            << "; union covers " << uni << " vs best single " << std::max(1 - lost_a, 1 - lost_b)
            << "\n";
  EXPECT_GT(lost_a, 0.05);
  EXPECT_GT(lost_b, 0.05);
  EXPECT_GT(only_a, 0.01);
  EXPECT_GT(only_b, 0.01);
  EXPECT_GT(uni, std::max(1 - lost_a, 1 - lost_b) + 0.02);
  // Where the bulb is, no exposure gives depth.
  Eigen::Vector2d bulb_px;
  ASSERT_TRUE(fx.rig.cameras[0].depth.Project({0.25, -0.45, 2.1}, &bulb_px));
  EXPECT_EQ(a.depth_raw(int(bulb_px.y()), int(bulb_px.x())), 2047);
  EXPECT_EQ(b.depth_raw(int(bulb_px.y()), int(bulb_px.x())), 2047);
}

TEST(Synth, SameSeedSameFrameWhateverTheThreadCount) {
  const Fixture& fx = Shared();
  const synth::Scene scene = BulbRoom();
  const int threads = cv::getNumThreads();
  cv::setNumThreads(1);
  const synth::CameraTruth t1 = synth::RenderTruth(scene, fx.rig, fx.rays, 1, 2);
  const synth::Frame f1 = synth::SimulateCapture(scene.sensor, t1, {}, 42);
  cv::setNumThreads(std::max(2, threads));
  const synth::CameraTruth t2 = synth::RenderTruth(scene, fx.rig, fx.rays, 1, 2);
  const synth::Frame f2 = synth::SimulateCapture(scene.sensor, t2, {}, 42);
  const synth::Frame f3 = synth::SimulateCapture(scene.sensor, t2, {}, 43);
  cv::setNumThreads(threads);
  EXPECT_EQ(cv::norm(t1.radiance, t2.radiance, cv::NORM_INF), 0);
  EXPECT_EQ(cv::norm(f1.colour, f2.colour, cv::NORM_INF), 0);
  EXPECT_EQ(cv::norm(f1.depth_raw, f2.depth_raw, cv::NORM_INF), 0);
  EXPECT_GT(cv::norm(f1.colour, f3.colour, cv::NORM_L1), 0);  // another seed, other noise
}

// A sink that keeps what a rig capture hands out.
struct RecordingSink : synth::RigCaptureSink {
  std::vector<synth::CapturedFrame> info;
  std::vector<cv::Mat> colour;
  std::vector<int> truths;
  size_t true_points = 0;
  std::vector<Pose> poses;
  void Frame(const synth::CapturedFrame& i, const synth::Frame& f) override {
    info.push_back(i);
    colour.push_back(f.colour.clone());
  }
  void CameraTruth(int camera, const synth::CameraTruth&) override { truths.push_back(camera); }
  void TruePoints(const PointCloud7& p) override { true_points = p.size(); }
  void BoardPoses(const synth::Board&, const std::vector<Pose>& p) override { poses = p; }
};

TEST(RigCapture, NdPairFramesAreEveryCameraBehindItsFilterAsSimulatedByHand) {
  const Rig rig = ReadRigYaml(kExamples + "/rig-two-kinects.yaml");
  const synth::Scene scene = BulbRoom();
  synth::RigCaptureOptions o;
  o.mode = synth::ParseRigCaptureMode("nd-pair", "--mode");
  o.exposures = {1, 0.5};
  o.nd_transmission = {1, 0.25};
  o.frames = 2;
  o.supersampling = 1;
  o.seed = 5;
  RecordingSink sink;
  std::vector<std::pair<size_t, size_t>> progress;
  synth::SimulateRigCapture(scene, rig, o, &sink, [&](size_t done, size_t total) {
    progress.push_back({done, total});
  });
  ASSERT_EQ(sink.info.size(), 4u);  // camera by camera, frame by frame
  EXPECT_EQ(sink.truths, (std::vector<int>{0, 1}));
  EXPECT_GT(sink.true_points, 0u);
  ASSERT_EQ(progress.size(), 5u);
  EXPECT_EQ(progress.front(), (std::pair<size_t, size_t>{0, 4}));
  EXPECT_EQ(progress.back(), (std::pair<size_t, size_t>{4, 4}));
  const synth::RigRays rays(rig);
  for (size_t j = 0; j < 4; ++j) {
    const synth::CapturedFrame& f = sink.info[j];
    EXPECT_EQ(f.camera, int(j / 2));
    EXPECT_EQ(f.index, int(j % 2));
    const double k = o.exposures[j % 2] * o.nd_transmission[j / 2];
    EXPECT_EQ(f.exposure.colour_k, k);
    EXPECT_EQ(f.nd_transmission, o.nd_transmission[j / 2]);
    EXPECT_TRUE(f.has_depth);
    EXPECT_FALSE(f.has_ir);
    if (f.index == 1) {  // one frame per camera compared with the simulation by hand
      const synth::CameraTruth truth = synth::RenderTruth(scene, rig, rays, f.camera, 1);
      const synth::Frame by_hand =
          synth::SimulateCapture(scene.sensor, truth, f.exposure, synth::MixSeed(5, f.camera, 1));
      EXPECT_EQ(cv::norm(by_hand.colour, sink.colour[j], cv::NORM_INF), 0);
    }
  }
}

TEST(RigCapture, FrameCountsOfTheModesAndCheckerboardViewsWithoutDepth) {
  const Rig rig = ReadRigYaml(kExamples + "/rig-two-kinects.yaml");
  synth::RigCaptureOptions o;
  o.exposures = {1, 0.5, 0.25};
  o.supersampling = 1;
  o.camera = 1;
  o.truth = false;
  RecordingSink sequence;
  synth::SimulateRigCapture(BulbRoom(), rig, o, &sequence);
  ASSERT_EQ(sequence.info.size(), 6u);  // 2 x the exposures, cycled, on --camera only
  EXPECT_EQ(sequence.info[4].exposure.colour_k, 0.5);
  for (const synth::CapturedFrame& f : sequence.info) EXPECT_EQ(f.camera, 1);
  EXPECT_TRUE(sequence.truths.empty());  // no truth asked for

  o.mode = synth::RigCaptureOptions::Mode::kWyckoff;
  o.frames = 7;  // ignored: one per exposure
  RecordingSink wyckoff;
  synth::SimulateRigCapture(BulbRoom(), rig, o, &wyckoff);
  EXPECT_EQ(wyckoff.info.size(), 3u);

  o.mode = synth::RigCaptureOptions::Mode::kCheckerboard;
  o.views = 2;
  o.truth = true;
  RecordingSink boards;
  synth::SimulateRigCapture(synth::GreyWallScene(), rig, o, &boards);
  ASSERT_EQ(boards.info.size(), 4u);  // view by view, every camera
  EXPECT_EQ(boards.info[1].camera, 1);
  EXPECT_EQ(boards.info[1].index, 0);
  for (const synth::CapturedFrame& f : boards.info) {
    EXPECT_FALSE(f.has_depth);
    EXPECT_TRUE(f.has_ir);
    EXPECT_FALSE(f.exposure.projector_on);
    EXPECT_EQ(f.exposure.colour_k, 1);
  }
  const std::vector<Pose> poses = synth::SampleBoardPoses(rig, o.board, 2, o.seed);
  ASSERT_EQ(boards.poses.size(), 2u);
  EXPECT_EQ(boards.poses[1].translation, poses[1].translation);

  EXPECT_THROW(synth::ParseRigCaptureMode("burst", "--mode"), InputError);
  o.camera = 2;
  EXPECT_THROW(synth::SimulateRigCapture(BulbRoom(), rig, o, &boards), InputError);
}

// A moving rig (issue 24): the hand-held path has the peak speed and angular rate asked for, and
// each frame's truth is the scene seen from the frame's pose: frame i's true depth, moved by the
// true poses into frame 0's camera, lands on frame 0's true depth.
TEST(RigCapture, AHandHeldPathHasItsRatesAndEachFramesTruthIsSeenFromItsPose) {
  const std::vector<Pose> path = synth::HandHeldTrajectory(300, 30, 0.5, 30, 7);
  ASSERT_EQ(path.size(), 300u);
  EXPECT_LT((path[0].Matrix() - Eigen::Matrix4d::Identity()).cwiseAbs().maxCoeff(), 1e-12);
  double peak_speed = 0, peak_rate = 0;
  for (size_t i = 1; i < path.size(); ++i) {
    const Pose d = path[i - 1].Inverse() * path[i];
    peak_speed = std::max(peak_speed, (path[i].translation - path[i - 1].translation).norm() * 30);
    peak_rate = std::max(peak_rate, Eigen::AngleAxisd(d.rotation).angle() * 30 * 180 / M_PI);
  }
  EXPECT_GT(peak_speed, 0.45);  // sideways 0.5 m/s, plus the 1 cm walking bob
  EXPECT_LT(peak_speed, 0.55);
  EXPECT_GT(peak_rate, 27);
  EXPECT_LT(peak_rate, 33);
  EXPECT_THROW(synth::HandHeldTrajectory(0, 30, 0.5, 30, 1), InputError);

  const Rig rig = ReadRigYaml(kExamples + "/rig-two-kinects.yaml");
  const synth::Scene scene = BulbRoom();
  struct TruthSink : synth::RigCaptureSink {
    std::vector<cv::Mat1f> depth;
    std::vector<Pose> world_from_depth;
    int frames = 0, static_truths = 0;
    void Frame(const synth::CapturedFrame&, const synth::Frame&) override { ++frames; }
    void CameraTruth(int, const synth::CameraTruth&) override { ++static_truths; }
    void FrameTruth(int, int, const synth::CameraTruth& t) override { depth.push_back(t.depth_m); }
    void Trajectory(int, const std::vector<Pose>& p) override { world_from_depth = p; }
  } sink;
  synth::RigCaptureOptions o;
  o.exposures = {1, 0.25};
  o.frames = 4;
  o.supersampling = 1;
  o.trajectory = synth::HandHeldTrajectory(4, 5, 0.5, 30, 3);  // 5 fps: 0.2 s apart
  synth::SimulateRigCapture(scene, rig, o, &sink);
  EXPECT_EQ(sink.frames, 4);
  EXPECT_EQ(sink.static_truths, 0);
  ASSERT_EQ(sink.depth.size(), 4u);
  ASSERT_EQ(sink.world_from_depth.size(), 4u);
  const CameraModel& model = rig.cameras[0].depth;
  // The median |z0 - z| of frame i's true points moved into frame 0 by `zero_from_i`.
  auto median_error = [&](int i, const Pose& zero_from_i) {
    std::vector<double> errors;
    for (int v = 0; v < model.height(); v += 4) {
      for (int u = 0; u < model.width(); u += 4) {
        const float z = sink.depth[i](v, u);
        if (z <= 0) continue;
        Eigen::Vector3d ray;
        Eigen::Vector2d px;
        if (!model.Unproject({double(u), double(v)}, &ray)) continue;
        const Eigen::Vector3d p0 = zero_from_i * (double(z) * ray);
        if (!model.Project(p0, &px) || !model.InImage(px)) continue;
        const float z0 = sink.depth[0](int(std::lround(px.y())), int(std::lround(px.x())));
        if (z0 > 0) errors.push_back(std::abs(z0 - p0.z()));
      }
    }
    EXPECT_GT(errors.size(), 5000u) << i;
    std::nth_element(errors.begin(), errors.begin() + errors.size() / 2, errors.end());
    return errors.empty() ? 1.0 : errors[errors.size() / 2];
  };
  for (int i = 1; i < 4; ++i) {
    const Pose zero_from_i = sink.world_from_depth[0].Inverse() * sink.world_from_depth[i];
    EXPECT_GT(zero_from_i.translation.norm(), 0.005) << "the rig moves";
    const double right = median_error(i, zero_from_i);
    const double wrong = median_error(i, zero_from_i.Inverse());  // the pose applied backwards
    EXPECT_LT(right, 0.005) << "frame " << i;  // nearest-pixel lookup on slanted surfaces
    EXPECT_GT(wrong, 4 * right) << "frame " << i;
    ::testing::Test::RecordProperty(
        "frame" + std::to_string(i),
        std::to_string(right) + " m vs backwards " + std::to_string(wrong) + " m");
  }
  // A path shorter than the capture is refused.
  o.trajectory.resize(2);
  EXPECT_THROW(synth::SimulateRigCapture(scene, rig, o, &sink), InputError);
}

}  // namespace
}  // namespace hdr3d

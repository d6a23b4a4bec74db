// Hole filling and the temporal filter against synthetic ground truth: a box in front of a tilted
// wall, seen by camera 0 of the example rig (its projector's shadow beside the box is a natural
// hole at a depth edge).

#include "hdr3d/depth/depth_filter.h"

#include <gtest/gtest.h>

#include <opencv2/core.hpp>
#include <random>

#include "hdr3d/core/error.h"
#include "hdr3d/depth/depth_map.h"
#include "hdr3d/io/image_io.h"
#include "hdr3d/io/scene_io.h"
#include "hdr3d/io/yaml_io.h"
#include "hdr3d/synth/simulate.h"

namespace hdr3d {
namespace {

const char* kSceneYaml = R"(%YAML:1.0
---
format: hdr3d-scene
version: 1
name: box-before-wall
ambient: [ 0.3, 0.3, 0.3 ]
ambient_ir: 0.01
materials:
  - { name: wall, albedo: [ 0.6, 0.6, 0.6 ], ir_albedo: 0.6 }
  - { name: box, albedo: [ 0.8, 0.8, 0.8 ], ir_albedo: 0.25 }
objects:
  - { shape: plane, material: wall, centre: [ 0.0, 0.0, 2.6 ], normal: [ 0.35, 0.15, -1.0 ] }
)";
const char* kBoxYaml =
    "  - { shape: box, material: box, centre: [ -0.1, 0.05, 1.5 ], size_m: [ 0.5, 0.6, 0.3 ],\n"
    "      rotation_deg: [ 0.0, 25.0, 0.0 ] }\n";

struct SynthScene {
  synth::Scene scene;
  Rig rig;
  synth::CameraTruth truth;
};

const SynthScene& WallAlone() {
  static const SynthScene* s = [] {
    auto* setup = new SynthScene;
    setup->scene = ParseSceneYaml(kSceneYaml, "wall");
    setup->rig = ReadRigYaml(std::string(HDR3D_SOURCE_DIR) + "/examples/rig-two-kinects.yaml");
    setup->truth = synth::RenderTruth(setup->scene, setup->rig, synth::RigRays(setup->rig), 0, 1);
    return setup;
  }();
  return *s;
}

const SynthScene& BoxBeforeWall() {
  static const SynthScene* s = [] {
    auto* setup = new SynthScene;
    setup->scene = ParseSceneYaml(std::string(kSceneYaml) + kBoxYaml, "box");
    setup->rig = ReadRigYaml(std::string(HDR3D_SOURCE_DIR) + "/examples/rig-two-kinects.yaml");
    setup->truth = synth::RenderTruth(setup->scene, setup->rig, synth::RigRays(setup->rig), 0, 1);
    return setup;
  }();
  return *s;
}

DepthMap Capture(const SynthScene& s, uint64_t seed) {
  return DecodeDepth(synth::SimulateCapture(s.scene.sensor, s.truth, {}, seed).depth_raw,
                     s.scene.sensor.depth_model);
}

// The model's standard deviation of one estimate at depth z (MergeDepth's defaults).
double Sigma(const DepthModel& model, double z) { return 0.5 * std::abs(model.alpha) * z * z; }

double Rms(const std::vector<double>& errors) {
  double sq = 0;
  for (double e : errors) sq += e * e;
  return std::sqrt(sq / std::max<size_t>(1, errors.size()));
}

TEST(FillHoles, FillsPlanarHolesAccuratelyAndNeverAcrossTheBoxEdge) {
  const SynthScene& s = BoxBeforeWall();
  const DepthModel& model = s.scene.sensor.depth_model;
  const DepthMap measured = Capture(s, 1);
  const cv::Mat1f& truth = s.truth.depth_m;
  const int rows = truth.rows, cols = truth.cols;
  // Depth edges of the truth: pixels with a 4-neighbour more than 5 cm nearer or farther.
  cv::Mat1b edge(truth.size(), uint8_t(0));
  for (int y = 1; y < rows - 1; ++y) {
    for (int x = 1; x < cols - 1; ++x) {
      for (const cv::Point d :
           {cv::Point(1, 0), cv::Point(-1, 0), cv::Point(0, 1), cv::Point(0, -1)}) {
        if (std::abs(truth(y, x) - truth(y + d.y, x + d.x)) > 0.05f) edge(y, x) = 255;
      }
    }
  }
  ASSERT_GT(cv::countNonZero(edge), 500);
  // Punch holes into the measurement: 3% single pixels, 300 disks of radius 1..3 px, and a
  // 6 px wide band straddling every depth edge (holes that a naive fill would bridge).
  DepthMap holed;
  holed.depth_m = measured.depth_m.clone();
  holed.certainty = measured.certainty.clone();
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> ux(0, cols - 1), uy(0, rows - 1), ur(1, 3);
  cv::Mat1b punched(truth.size(), uint8_t(0));
  for (int i = 0; i < rows * cols * 3 / 100; ++i) punched(uy(rng), ux(rng)) = 255;
  for (int i = 0; i < 300; ++i) {
    const int cx = ux(rng), cy = uy(rng), r = ur(rng);
    for (int y = std::max(0, cy - r); y <= std::min(rows - 1, cy + r); ++y) {
      for (int x = std::max(0, cx - r); x <= std::min(cols - 1, cx + r); ++x) {
        if ((x - cx) * (x - cx) + (y - cy) * (y - cy) <= r * r) punched(y, x) = 255;
      }
    }
  }
  cv::Mat1b band(truth.size(), uint8_t(0));
  for (int y = 0; y < rows; ++y) {
    for (int x = 0; x < cols; ++x) {
      if (!edge(y, x)) continue;
      for (int dx = -3; dx <= 3; ++dx) {
        if (x + dx >= 0 && x + dx < cols) band(y, x + dx) = 255;
      }
    }
  }
  punched |= band;
  punched &= measured.depth_m > 0;
  holed.depth_m.setTo(0, punched);
  holed.certainty.setTo(0, punched);

  FillHolesOptions options;  // radius 4
  const DepthMap filled = FillHoles(holed, model, options);
  EXPECT_NO_THROW(filled.Validate("filled"));

  // Planar holes: punched pixels whose whole window lies on one surface of the truth.
  const int r = options.radius_px;
  long long planar = 0, planar_filled = 0, edge_holes = 0, edge_filled = 0, shadow = 0,
            shadow_filled = 0, far_off = 0;
  std::vector<double> fill_errors, measured_errors;
  double worst_sigmas = 0;
  for (int y = 0; y < rows; ++y) {
    for (int x = 0; x < cols; ++x) {
      const bool was_hole = holed.depth_m(y, x) == 0;
      const bool is_filled = was_hole && filled.depth_m(y, x) > 0;
      if (!was_hole) {
        // Measurements are kept bit for bit, with count 1.
        ASSERT_EQ(filled.depth_m(y, x), holed.depth_m(y, x));
        ASSERT_EQ(filled.certainty(y, x), holed.certainty(y, x));
        ASSERT_EQ(filled.count(y, x), 1);
        continue;
      }
      ASSERT_EQ(filled.count(y, x), 0);
      if (is_filled) {
        // No fill anywhere lies between two surfaces or on the wrong one.
        const double sigmas =
            std::abs(filled.depth_m(y, x) - truth(y, x)) / Sigma(model, truth(y, x));
        worst_sigmas = std::max(worst_sigmas, sigmas);
        far_off += sigmas > 5;
        ASSERT_GT(filled.certainty(y, x), 0);
      }
      bool window_on_one_surface = true, window_has_edge = false;
      for (int dy = -r; dy <= r && window_on_one_surface; ++dy) {
        for (int dx = -r; dx <= r; ++dx) {
          const int yy = std::clamp(y + dy, 0, rows - 1), xx = std::clamp(x + dx, 0, cols - 1);
          if (edge(yy, xx)) window_has_edge = true;
          if (edge(yy, xx) || truth(yy, xx) == 0) window_on_one_surface = false;
        }
      }
      if (punched(y, x) && window_on_one_surface && !band(y, x)) {
        ++planar;
        planar_filled += is_filled;
        if (is_filled) {
          fill_errors.push_back(filled.depth_m(y, x) - truth(y, x));
          measured_errors.push_back(measured.depth_m(y, x) - truth(y, x));
        }
      }
      if (window_has_edge) {
        ++edge_holes;
        edge_filled += is_filled;
      }
      if (!punched(y, x) && truth(y, x) > 0) {  // the sensor's own holes: the box's shadow
        ++shadow;
        shadow_filled += is_filled;
      }
    }
  }
  const double holes_before = cv::countNonZero(holed.depth_m == 0);
  const double holes_after = cv::countNonZero(filled.depth_m == 0);
  std::cout << "fill-holes radius 4: holes " << holes_before << " -> " << holes_after
            << "; planar punched holes filled " << planar_filled << " of " << planar
            << ", RMS error " << Rms(fill_errors) << " m vs " << Rms(measured_errors)
            << " m measured there; holes within " << r << " px of a depth edge filled "
            << edge_filled << " of " << edge_holes << "; shadow pixels filled " << shadow_filled
            << " of " << shadow << "; worst fill error " << worst_sigmas << " sigma\n";
  ASSERT_GT(planar, 8000);
  ASSERT_GT(edge_holes, 3000);
  ASSERT_GT(shadow, 1000);
  EXPECT_GE(double(planar_filled) / planar, 0.9);
  EXPECT_LT(holes_after, holes_before * 0.7);
  // As accurate as a measurement would have been there, or better.
  EXPECT_LT(Rms(fill_errors), 1.1 * Rms(measured_errors));
  // Never across an edge: every fill within 5 sigma of the true surface at its pixel.
  EXPECT_EQ(far_off, 0);
}

TEST(FillHoles, KnownValuesAndBadOptions) {
  const DepthModel model = DepthModel::KinectDisparity();
  // A fronto-parallel plane at 2 m with one hole: filled with 2 m, count 0, half the certainty.
  DepthMap m;
  m.depth_m = cv::Mat1f(9, 9, 2.0f);
  m.certainty = cv::Mat1f(9, 9, 3.0f);
  m.certainty(1, 1) = 2.0f;
  m.depth_m(4, 4) = m.certainty(4, 4) = 0;
  FillHolesOptions o;
  o.radius_px = 2;
  const DepthMap f = FillHoles(m, model, o);
  EXPECT_FLOAT_EQ(f.depth_m(4, 4), 2.0f);
  EXPECT_EQ(f.count(4, 4), 0);
  EXPECT_FLOAT_EQ(f.certainty(4, 4), 0.5f * 3.0f);  // (1, 1) is outside the 5 x 5 window
  // The right half 1 m nearer: a hole on the edge stays a hole; one inside the left half fills.
  DepthMap e;
  e.depth_m = m.depth_m.clone();
  e.certainty = m.certainty.clone();
  e.depth_m.colRange(5, 9).setTo(1.0f);
  e.depth_m(4, 1) = e.certainty(4, 1) = 0;
  o.radius_px = 1;
  const DepthMap g = FillHoles(e, model, o);
  EXPECT_EQ(g.depth_m(4, 4), 0);
  EXPECT_FLOAT_EQ(g.depth_m(4, 1), 2.0f);
  // A hole with neighbours on one side only (the image border) is not extrapolated.
  DepthMap b;
  b.depth_m = m.depth_m.clone();
  b.certainty = m.certainty.clone();
  b.depth_m.col(0).setTo(0);
  b.certainty.col(0).setTo(0);
  const DepthMap h = FillHoles(b, model, o);
  EXPECT_EQ(h.depth_m(4, 0), 0);
  for (int bad : {0, 33}) {
    FillHolesOptions x;
    x.radius_px = bad;
    EXPECT_THROW(FillHoles(m, model, x), InputError);
  }
  FillHolesOptions x;
  x.min_valid_fraction = 0;
  EXPECT_THROW(FillHoles(m, model, x), InputError);
}

TEST(TemporalFilter, KnownValuesResetAndHold) {
  const DepthModel model = DepthModel::KinectDisparity();
  auto frame = [](std::vector<float> z) {
    DepthMap m;
    m.depth_m = cv::Mat1f(1, static_cast<int>(z.size()));
    m.certainty = cv::Mat1f(1, static_cast<int>(z.size()));
    for (size_t i = 0; i < z.size(); ++i) {
      m.depth_m(0, int(i)) = z[i];
      m.certainty(0, int(i)) = z[i] > 0 ? 1.0f : 0.0f;
    }
    return m;
  };
  TemporalFilterOptions o;
  o.window_frames = 3;
  TemporalDepthFilter plain(model, o);
  o.hold_missing = true;
  TemporalDepthFilter hold(model, o);
  // Pixel 0: static 2 m with noise; pixel 1: a step from 2 m to 1 m at the third frame;
  // pixel 2: a hole in the newest frame.
  const std::vector<DepthMap> frames = {frame({2.00f, 2.0f, 2.0f}), frame({2.01f, 2.0f, 2.0f}),
                                        frame({1.99f, 1.0f, 2.0f}), frame({2.00f, 1.0f, 0.0f})};
  DepthMap p, h;
  for (const DepthMap& f : frames) {
    p = plain.Add(f);
    h = hold.Add(f);
  }
  EXPECT_EQ(plain.frames(), 3);
  EXPECT_NEAR(p.depth_m(0, 0), (2.01 + 1.99 + 2.00) / 3, 1e-6);  // the last 3 frames only
  EXPECT_EQ(p.count(0, 0), 3);
  EXPECT_FLOAT_EQ(p.certainty(0, 0), 3.0f);
  EXPECT_FLOAT_EQ(p.depth_m(0, 1), 1.0f);  // after the step: only the new surface
  EXPECT_EQ(p.count(0, 1), 2);
  EXPECT_EQ(p.depth_m(0, 2), 0);  // not held by default
  EXPECT_EQ(p.count(0, 2), 0);
  EXPECT_FLOAT_EQ(h.depth_m(0, 2), 2.0f);  // held: the two older frames
  EXPECT_EQ(h.count(0, 2), 2);
  EXPECT_THROW(plain.Add(frame({1, 1})), InputError);
  TemporalFilterOptions bad;
  bad.window_frames = 1;
  EXPECT_THROW(TemporalDepthFilter(model, bad), InputError);
}

TEST(TemporalFilter, LowersTheErrorOfAStaticSequenceAndDoesNotSmearAStep) {
  const SynthScene& wall = WallAlone();
  const SynthScene& box = BoxBeforeWall();
  const DepthModel& model = box.scene.sensor.depth_model;
  TemporalFilterOptions o;
  o.window_frames = 8;
  // Static: 8 frames of the box scene that differ in noise only.
  TemporalDepthFilter filter(model, o);
  DepthMap last, filtered;
  for (uint64_t seed = 1; seed <= 8; ++seed) {
    last = Capture(box, 100 + seed);
    filtered = filter.Add(last);
  }
  std::vector<double> single, averaged;
  for (int y = 0; y < last.depth_m.rows; ++y) {
    for (int x = 0; x < last.depth_m.cols; ++x) {
      if (!(last.depth_m(y, x) > 0)) {
        EXPECT_EQ(filtered.depth_m(y, x), 0);
        continue;
      }
      single.push_back(last.depth_m(y, x) - box.truth.depth_m(y, x));
      averaged.push_back(filtered.depth_m(y, x) - box.truth.depth_m(y, x));
    }
  }
  const double mean_count = cv::mean(filtered.count, filtered.depth_m > 0)[0];
  std::cout << "temporal filter, 8 static frames: RMS error " << Rms(averaged)
            << " m vs the newest frame's " << Rms(single) << " m on " << single.size()
            << " pixels, mean frames joined " << mean_count;
  EXPECT_LT(Rms(averaged), 0.7 * Rms(single));
  EXPECT_GT(mean_count, 7.0);

  // A step: the wall alone for 4 frames, then the box appears in front of it.
  TemporalDepthFilter step(model, o);
  const cv::Mat1b changed = (box.truth.depth_m > 0) & (wall.truth.depth_m > 0) &
                            (cv::abs(box.truth.depth_m - wall.truth.depth_m) > 0.1f);
  ASSERT_GT(cv::countNonZero(changed), 10000);
  std::vector<double> after_step_single, after_step_filtered;
  long long between = 0, wrong_count = 0;
  for (int t = 0; t < 8; ++t) {
    const DepthMap in = Capture(t < 4 ? wall : box, 200 + t);
    const DepthMap out = step.Add(in);
    if (t < 4) continue;
    for (int y = 0; y < in.depth_m.rows; ++y) {
      for (int x = 0; x < in.depth_m.cols; ++x) {
        if (!changed(y, x) || !(out.depth_m(y, x) > 0)) continue;
        const double zb = box.truth.depth_m(y, x);
        // Never the old surface, never in between: within 5 sigma of the new one.
        between += std::abs(out.depth_m(y, x) - zb) > 5 * Sigma(model, zb);
        wrong_count += out.count(y, x) > t - 3;  // only frames since the step may join
        if (t == 7) {
          after_step_single.push_back(in.depth_m(y, x) - zb);
          after_step_filtered.push_back(out.depth_m(y, x) - zb);
        }
      }
    }
  }
  std::cout << "; step (wall, then a box in front): on changed pixels 4 frames after the step "
            << "RMS " << Rms(after_step_filtered) << " m vs single " << Rms(after_step_single)
            << " m\n";
  EXPECT_EQ(between, 0);
  EXPECT_EQ(wrong_count, 0);
  EXPECT_LT(Rms(after_step_filtered), 0.8 * Rms(after_step_single));
}

}  // namespace
}  // namespace hdr3d

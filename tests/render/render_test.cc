// The point renderer against ground truth: the synthetic bulb room's true points rendered from
// the rig cameras' own poses reproduce RenderTruth's depth and radiance; planes seen from near
// and far have no cracks and no bloat; a near object hides a far one; holes stay empty unless
// filled, and filling never crosses a depth edge; the output is deterministic.

#include "hdr3d/render/render.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <iostream>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <random>

#include "hdr3d/core/error.h"
#include "hdr3d/photometric/clipping.h"
#include "hdr3d/photometric/tonemap.h"
#include "hdr3d/render/orbit.h"
#include "hdr3d/render/reference.h"
#include "render_test_util.h"

namespace hdr3d {
namespace {

using test::SharedBulbRoom;

double Percentile(std::vector<double> v, double q) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  const size_t k = std::min(v.size() - 1, static_cast<size_t>(q * v.size()));
  std::nth_element(v.begin(), v.begin() + k, v.end());
  return v[k];
}

double Luminance(const cv::Vec3f& bgr) {
  return 0.0722 * bgr[0] + 0.7152 * bgr[1] + 0.2126 * bgr[2];
}

// Z of the first surface along every pixel centre of `camera`, 0 where the ray misses.
cv::Mat1f TrueDepth(const synth::Scene& scene, const VirtualCamera& camera) {
  const CameraModel& m = camera.model;
  cv::Mat1f depth(m.height(), m.width(), 0.0f);
  for (int v = 0; v < m.height(); ++v) {
    for (int u = 0; u < m.width(); ++u) {
      Eigen::Vector3d ray;
      if (!m.Unproject({double(u), double(v)}, &ray)) continue;
      synth::Hit hit;
      const Eigen::Vector3d dir = (camera.ref_from_camera.rotation * ray).normalized();
      if (scene.Intersect(camera.ref_from_camera.translation, dir, 1e-6, 1e6, &hit)) {
        depth(v, u) = static_cast<float>(hit.t / ray.norm());
      }
    }
  }
  return depth;
}

// A scene of plain rectangles facing the camera (normal -z), one material each.
synth::Scene Rectangles(const std::vector<Eigen::Vector4d>& centre_z_and_half_sizes,
                        const std::vector<Eigen::Vector3d>& albedos) {
  synth::Scene scene;
  scene.ambient = {1, 1, 1};
  for (size_t i = 0; i < centre_z_and_half_sizes.size(); ++i) {
    synth::Material m;
    m.name = "m" + std::to_string(i);
    m.albedo = albedos[i];
    scene.materials.push_back(m);
    synth::Object o;
    o.shape = synth::Object::Shape::kRectangle;
    o.material = static_cast<int>(i);
    const Eigen::Vector4d& c = centre_z_and_half_sizes[i];
    o.centre = {c[0], 0.0, c[1]};
    o.half_size = {c[2], c[3], 1};
    scene.objects.push_back(o);
  }
  return scene;
}

// camera 0 of the half-resolution rig alone.
Rig OneCameraRig() {
  Rig rig;
  rig.cameras.push_back(SharedBulbRoom().rig.cameras[0]);
  return rig;
}

TEST(Render, ProjectsWithTheFullCameraModel) {
  // Far-apart points, smallest splats: each covers exactly the pixel its projection falls in,
  // through a strongly distorted, skewed lens.
  VirtualCamera camera;
  camera.model =
      CameraModel({410.0, 430.0, 3.0, 161.3, 118.9, 320, 240}, {-0.28, 0.11, 0.004, -0.003, -0.02});
  camera.ref_from_camera.rotation = RotationFromDegrees({4, -7, 12});
  camera.ref_from_camera.translation = {0.1, -0.05, 0.2};
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> unit(-1, 1);
  PointCloud7 cloud;
  std::vector<Eigen::Vector2d> expected;
  cv::Mat1b used(240, 320, uchar(0));
  const Pose camera_from_ref = camera.ref_from_camera.Inverse();
  while (cloud.size() < 300) {
    const Eigen::Vector3d in_camera(unit(rng) * 1.2, unit(rng) * 0.9, 2.0 + unit(rng));
    Point7 p;
    const Eigen::Vector3d ref = camera.ref_from_camera * in_camera;
    p.x = float(ref.x());
    p.y = float(ref.y());
    p.z = float(ref.z());
    Eigen::Vector2d px;
    ASSERT_TRUE(camera.model.Project(camera_from_ref * Eigen::Vector3d(p.x, p.y, p.z), &px));
    const long u = std::lround(px.x()), v = std::lround(px.y());
    // Inside, not within 1e-3 px of a pixel boundary, not next to another point.
    if (u < 1 || v < 1 || u >= 319 || v >= 239 || std::abs(std::abs(px.x() - u) - 0.5) < 1e-3 ||
        std::abs(std::abs(px.y() - v) - 0.5) < 1e-3 ||
        cv::countNonZero(used(cv::Rect(u - 1, v - 1, 3, 3))) > 0) {
      continue;
    }
    used(v, u) = 255;
    p.certainty = 1;
    p.light_certainty = 1;
    p.light_r = p.light_g = p.light_b = 0.5f;
    cloud.points.push_back(p);
    expected.push_back(px);
  }
  RenderOptions options;
  options.default_spacing_rad = 1e-6;  // footprint far below a pixel: min splat, one pixel
  const RenderResult r = RenderCloud(cloud, camera, nullptr, options);
  EXPECT_EQ(r.stats.drawn, cloud.size());
  EXPECT_EQ(r.stats.covered_pixels, cloud.size());
  for (size_t i = 0; i < cloud.size(); ++i) {
    const int u = int(std::lround(expected[i].x())), v = int(std::lround(expected[i].y()));
    ASSERT_EQ(r.coverage(v, u), 1) << "point " << i << " at " << expected[i].transpose();
    const double z =
        (camera_from_ref * Eigen::Vector3d(cloud.points[i].x, cloud.points[i].y, cloud.points[i].z))
            .z();
    EXPECT_NEAR(r.depth.depth_m(v, u), z, 2e-6 * z);
  }
}

TEST(Render, ReproducesEachDepthSensorsGroundTruth) {
  const test::BulbRoom& room = SharedBulbRoom();
  for (int c = 0; c < 2; ++c) {
    for (bool with_rig : {true, false}) {
      const VirtualCamera view =
          VirtualCameraFromRig(room.rig, c, RigSensor::kDepth, Pose::Identity());
      const RenderResult r =
          RenderCloud(room.merged, view, with_rig ? &room.rig : nullptr, RenderOptions{});
      const cv::Mat1f& truth = room.truth[c].depth_m;
      std::vector<double> errors;
      long long with_truth = 0;
      for (int v = 0; v < truth.rows; ++v) {
        for (int u = 0; u < truth.cols; ++u) {
          if (truth(v, u) <= 0) continue;
          ++with_truth;
          if (r.depth.depth_m(v, u) > 0)
            errors.push_back(std::abs(r.depth.depth_m(v, u) - truth(v, u)));
        }
      }
      const double coverage = double(errors.size()) / with_truth;
      const double median = Percentile(errors, 0.5), p95 = Percentile(errors, 0.95);
      std::cout << "camera " << c << " depth sensor pose, footprint from "
                << (with_rig ? "rig" : "default spacing") << ": coverage " << coverage << " of "
                << with_truth << " pixels with truth, |error| median " << median * 1e3
                << " mm, 95th percentile " << p95 * 1e3 << " mm\n";
      EXPECT_GE(coverage, 0.95);
      EXPECT_LE(median, 0.005);
      EXPECT_LE(p95, 0.05);
      r.depth.Validate("render");
      r.radiance.Validate("render");
    }
  }
}

// The true points moved along their sensor's ray by the Kinect's depth noise (sigma = 0.35
// disparity codes: 0.35 |alpha| Z^2, 4.3 mm at 2 m, 27 mm at 5 m): rendered from camera 0's depth
// sensor, the soft z-buffer averages about two points per pixel (both cameras') and beats the
// points' own error.
TEST(Render, AveragesNoisyPointsBelowTheirOwnError) {
  const test::BulbRoom& room = SharedBulbRoom();
  std::mt19937 rng(5);
  std::normal_distribution<double> gauss(0, 1);
  PointCloud7 noisy = room.merged;
  std::vector<double> point_errors;
  for (Point7& p : noisy.points) {
    const RigCamera& cam = room.rig.cameras[p.camera_id];
    const Eigen::Vector3d in_depth = cam.ref_from_depth.Inverse() * Eigen::Vector3d(p.x, p.y, p.z);
    const double sigma = 0.35 * 0.0030711016 * in_depth.z() * in_depth.z();
    const double dz = sigma * gauss(rng);
    const Eigen::Vector3d moved = cam.ref_from_depth * (in_depth * (1 + dz / in_depth.z()));
    p.x = float(moved.x());
    p.y = float(moved.y());
    p.z = float(moved.z());
    p.certainty = float(1 / (sigma * sigma));  // inverse variance, as a depth model would give
    if (p.camera_id == 0) point_errors.push_back(std::abs(dz));
  }
  const VirtualCamera view = VirtualCameraFromRig(room.rig, 0, RigSensor::kDepth, Pose::Identity());
  const RenderResult r = RenderCloud(noisy, view, &room.rig, RenderOptions{});
  const cv::Mat1f& truth = room.truth[0].depth_m;
  std::vector<double> errors;
  for (int v = 0; v < truth.rows; ++v) {
    for (int u = 0; u < truth.cols; ++u) {
      if (truth(v, u) > 0 && r.depth.depth_m(v, u) > 0) {
        errors.push_back(std::abs(r.depth.depth_m(v, u) - truth(v, u)));
      }
    }
  }
  const double coverage = double(errors.size()) / cv::countNonZero(truth > 0);
  std::cout << "noisy points: |error| of camera 0's points median "
            << Percentile(point_errors, 0.5) * 1e3
            << " mm; rendered from its depth sensor: coverage " << coverage << ", |error| median "
            << Percentile(errors, 0.5) * 1e3 << " mm\n";
  EXPECT_GE(coverage, 0.95);
  EXPECT_LT(Percentile(errors, 0.5), 0.75 * Percentile(point_errors, 0.5));
}

TEST(Render, ReproducesTheColourSensorsTonemappedRadiance) {
  const test::BulbRoom& room = SharedBulbRoom();
  const VirtualCamera view =
      VirtualCameraFromRig(room.rig, 0, RigSensor::kColour, Pose::Identity());
  const RenderResult r = RenderCloud(room.merged, view, &room.rig, RenderOptions{});
  // Pixels with ground truth: the colour pixel's surface is seen by a depth sensor of the rig.
  const cv::Mat1f colour_depth = TrueDepth(room.scene, view);
  cv::Mat1b seen(colour_depth.size(), uchar(0));
  for (int v = 0; v < seen.rows; ++v) {
    for (int u = 0; u < seen.cols; ++u) {
      if (colour_depth(v, u) <= 0) continue;
      Eigen::Vector3d ray;
      view.model.Unproject({double(u), double(v)}, &ray);
      const Eigen::Vector3d point = view.ref_from_camera * (colour_depth(v, u) * ray);
      for (int c = 0; c < 2; ++c) {
        const RigCamera& cam = room.rig.cameras[c];
        const Eigen::Vector3d in_depth = cam.ref_from_depth.Inverse() * point;
        Eigen::Vector2d px;
        if (!cam.depth.Project(in_depth, &px) || !cam.depth.InImage(px)) continue;
        const float z = room.truth[c].depth_m(int(std::lround(px.y())), int(std::lround(px.x())));
        if (std::abs(z - in_depth.z()) < 0.02 * in_depth.z()) seen(v, u) = 255;
      }
    }
  }
  // Tonemap both over the same pixels, so that the log-average (the exposure) is the same.
  const cv::Mat compared = seen & (r.radiance.certainty > 0);
  RadianceImage truth;
  truth.light = cv::Mat(seen.size(), CV_32FC3, cv::Scalar::all(0));
  room.truth[0].radiance.copyTo(truth.light, compared);
  truth.certainty = cv::Mat1f(seen.size(), 1.0f);
  RadianceImage rendered;  // (not a copy of r.radiance: assigning zeros would clear its pixels)
  rendered.certainty = r.radiance.certainty;
  rendered.light = cv::Mat(seen.size(), CV_32FC3, cv::Scalar::all(0));
  r.radiance.light.copyTo(rendered.light, compared);
  const cv::Mat3b t_truth = Tonemap(truth), t_render = Tonemap(rendered);
  std::vector<double> log_errors, code_errors;
  long long large = 0;
  for (int v = 0; v < seen.rows; ++v) {
    for (int u = 0; u < seen.cols; ++u) {
      if (!compared.at<uchar>(v, u)) continue;
      const double lt = Luminance(truth.light.at<cv::Vec3f>(v, u));
      const double lr = Luminance(rendered.light.at<cv::Vec3f>(v, u));
      log_errors.push_back(std::abs(std::log(lr / lt)));
      int worst = 0;
      for (int ch = 0; ch < 3; ++ch)
        worst = std::max(worst, std::abs(t_truth(v, u)[ch] - t_render(v, u)[ch]));
      code_errors.push_back(worst);
      large += worst > 16;
    }
  }
  const double coverage =
      double(cv::countNonZero(seen & (r.depth.depth_m > 0))) / cv::countNonZero(seen);
  std::vector<double> depth_errors;
  for (int v = 0; v < seen.rows; ++v) {
    for (int u = 0; u < seen.cols; ++u) {
      if (seen(v, u) && r.depth.depth_m(v, u) > 0) {
        depth_errors.push_back(std::abs(r.depth.depth_m(v, u) - colour_depth(v, u)));
      }
    }
  }
  std::cout << "camera 0 colour pose: |depth error| median " << Percentile(depth_errors, 0.5) * 1e3
            << " mm, 95th percentile " << Percentile(depth_errors, 0.95) * 1e3 << " mm\n";
  EXPECT_LE(Percentile(depth_errors, 0.5), 0.005);
  const double light_coverage = double(cv::countNonZero(compared)) / cv::countNonZero(seen);
  std::cout << "camera 0 colour pose: depth coverage " << coverage << ", light coverage "
            << light_coverage << " of " << cv::countNonZero(seen)
            << " pixels seen by a depth sensor; |log luminance error| median "
            << Percentile(log_errors, 0.5) << ", 90th percentile " << Percentile(log_errors, 0.9)
            << "; tonemapped 8-bit error (worst channel) median " << Percentile(code_errors, 0.5)
            << ", 90th percentile " << Percentile(code_errors, 0.9) << ", > 16 codes on "
            << double(large) / code_errors.size() << " of the pixels\n";
  EXPECT_GE(coverage, 0.95);
  EXPECT_GE(light_coverage, 0.95);
  EXPECT_LE(Percentile(log_errors, 0.5), 0.005);
  EXPECT_LE(Percentile(log_errors, 0.9), 0.02);
  EXPECT_LE(Percentile(code_errors, 0.5), 1);
  EXPECT_LE(Percentile(code_errors, 0.9), 2);
  EXPECT_LE(double(large) / code_errors.size(), 0.03);
}

// The bulb is ~1000x brighter than the far wall (5 m away, the darkest surface lit by the bulb):
// every single exposure either washes the bulb out to white or sinks the far wall into the dark
// codes, while the tonemapped render of the (HDR) cloud shows both.
TEST(Render, HdrViewOfTheBulbRoomShowsTheBulbAndTheFarWall) {
  const test::BulbRoom& room = SharedBulbRoom();
  const VirtualCamera view =
      VirtualCameraFromRig(room.rig, 0, RigSensor::kColour, Pose::Identity());
  const RenderResult r = RenderCloud(room.merged, view, &room.rig, RenderOptions{});
  const cv::Mat has_light = r.radiance.certainty > 0;
  const cv::Mat tonemapped = Tonemap(r.radiance);
  // The bulb and the far wall in the true image.
  const cv::Mat1f depth = TrueDepth(room.scene, view);
  cv::Mat1b bulb(depth.size(), uchar(0));
  for (int v = 0; v < bulb.rows; ++v) {
    for (int u = 0; u < bulb.cols; ++u) {
      bulb(v, u) = Luminance(room.truth[0].radiance(v, u)) > 5 ? 255 : 0;
    }
  }
  const cv::Mat bulb_seen = bulb & has_light, far_wall = (depth >= 4.9f) & has_light;
  // Fraction of `mask` washed out to white / darker than code 32 (below 1/8 of the range, where
  // 8-bit quantisation steps exceed 3% of the value).
  auto white = [](const cv::Mat& image, const cv::Mat& mask) {
    return ClippedFraction(image, mask, true);
  };
  auto dark = [](const cv::Mat& image, const cv::Mat& mask) {
    cv::Mat grey;
    cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
    return double(cv::countNonZero((grey < 32) & mask)) / std::max(1, cv::countNonZero(mask));
  };
  const double any = ClippedFraction(tonemapped, has_light);
  const double washed = ClippedFraction(tonemapped, has_light, true);
  std::cout << "bulb room, camera 0 colour view, " << cv::countNonZero(bulb_seen)
            << " bulb pixels, " << cv::countNonZero(far_wall)
            << " far-wall pixels. Rendered HDR, tonemapped: clipped (a channel at 0 or 255) " << any
            << ", washed out (white or black) " << washed << ", bulb white "
            << white(tonemapped, bulb_seen) << ", far wall dark " << dark(tonemapped, far_wall)
            << "\n";
  double best_any = 1, best_washed = 1;
  for (double k : {4.0, 1.0, 0.25, 1.0 / 16, 1.0 / 64, 1.0 / 256, 1.0 / 1024}) {
    synth::Exposure e;
    e.colour_k = e.ir_k = k;
    const cv::Mat colour = synth::SimulateCapture(room.scene.sensor, room.truth[0], e, 11).colour;
    const double a = ClippedFraction(colour, has_light),
                 w = ClippedFraction(colour, has_light, true);
    best_any = std::min(best_any, a);
    best_washed = std::min(best_washed, w);
    std::cout << "  single exposure k = " << k << ": clipped " << a << ", washed out " << w
              << ", bulb white " << white(colour, bulb_seen) << ", far wall dark "
              << dark(colour, far_wall) << "\n";
    EXPECT_TRUE(white(colour, bulb_seen) > 0.5 || dark(colour, far_wall) > 0.5) << "k = " << k;
  }
  std::cout << "  best single exposure: clipped " << best_any << ", washed out " << best_washed
            << "\n";
  EXPECT_GT(cv::countNonZero(bulb_seen), 50);
  EXPECT_GT(cv::countNonZero(far_wall), 5000);
  EXPECT_EQ(white(tonemapped, bulb_seen), 0);
  EXPECT_LT(dark(tonemapped, far_wall), 0.01);
  EXPECT_LT(washed, 0.1 * best_washed);
  // A channel of the bulb's warm colour still reaches 255 (the tonemapper keeps the hue by
  // scaling the channels, and red exceeds the luminance): the bulb alone, slightly grown by the
  // splats.
  EXPECT_LT(any, 1.5 * cv::countNonZero(bulb_seen) / double(cv::countNonZero(has_light)));
}

// A 1 m x 0.7 m plane at 2 m captured by camera 0's depth sensor, rendered from much nearer and
// much farther: full coverage inside its true silhouette, and nothing more than a pixel outside.
TEST(Render, PlanesHaveNoCracksNearAndNoBloatFar) {
  const synth::Scene scene = Rectangles({{0.1, 2.0, 0.5, 0.35}}, {{0.5, 0.5, 0.5}});
  const Rig rig = OneCameraRig();
  const synth::RigRays rays(rig);
  const PointCloud7 cloud = synth::TruePoints(scene, rig, rays, 0);
  struct Case {
    const char* name;
    Pose sensor_from_virtual;
    double zoom;
  };
  Pose nearer, farther, zoomed;
  nearer.translation = {0.05, -0.03, 0.5};  // 1.5 m away: the points 1.33 px apart
  nearer.rotation = RotationFromDegrees({5, -8, 20});
  farther.translation = {0.0, 0.0, -4.0};  // 6 m away: 0.33 px apart
  zoomed.rotation = RotationFromDegrees({0, 0, 45});
  for (const Case& c : {Case{"near, rotated", nearer, 1.0}, Case{"far", farther, 1.0},
                        Case{"zoomed 1.33x, rotated 45 degrees", zoomed, 1.33}}) {
    VirtualCamera view = VirtualCameraFromRig(rig, 0, RigSensor::kDepth, c.sensor_from_virtual);
    Intrinsics k = view.model.intrinsics();
    k.fx *= c.zoom;
    k.fy *= c.zoom;
    view.model = CameraModel(k, view.model.distortion());
    const RenderResult r = RenderCloud(cloud, view, &rig, RenderOptions{});
    const cv::Mat1b truth = TrueDepth(scene, view) > 0;
    cv::Mat1b inner, outer;
    cv::erode(truth, inner, cv::Mat());
    cv::dilate(truth, outer, cv::Mat());
    const cv::Mat rendered = r.depth.depth_m > 0;
    const int holes = cv::countNonZero(inner & ~rendered);
    const int bloat = cv::countNonZero(rendered & ~outer);
    std::cout << c.name << ": " << cv::countNonZero(truth) << " pixels in the silhouette, " << holes
              << " holes inside, " << bloat << " rendered more than 1 px outside\n";
    EXPECT_GT(cv::countNonZero(inner), 1000) << c.name;
    EXPECT_EQ(holes, 0) << c.name;
    EXPECT_EQ(bloat, 0) << c.name;
  }
  // Magnified more, a silhouette grows by up to 3/4 of the point spacing s along x and y (the
  // splat's half-width 0.75 s minus the distance of the outermost point from the edge), sqrt(2)
  // times that at the corner of a turned outline; it never cracks.
  for (double zoom : {2.0, 3.0}) {
    VirtualCamera view = VirtualCameraFromRig(rig, 0, RigSensor::kDepth, zoomed);
    Intrinsics k = view.model.intrinsics();
    k.fx *= zoom;
    k.fy *= zoom;
    view.model = CameraModel(k, view.model.distortion());
    const RenderResult r = RenderCloud(cloud, view, &rig, RenderOptions{});
    const cv::Mat1b truth = TrueDepth(scene, view) > 0;
    cv::Mat1b inner;
    cv::erode(truth, inner, cv::Mat());
    cv::Mat1f outside_distance;  // pixel centre to the nearest pixel centre in the silhouette
    cv::distanceTransform(~truth, outside_distance, cv::DIST_L2, cv::DIST_MASK_PRECISE);
    double growth = 0;
    cv::minMaxLoc(outside_distance, nullptr, &growth, nullptr, nullptr, r.depth.depth_m > 0);
    const int holes = cv::countNonZero(inner & ~(r.depth.depth_m > 0));
    std::cout << "zoomed " << zoom << "x (points " << zoom
              << " px apart), rotated 45 degrees: " << holes << " holes, silhouette grown by up to "
              << growth << " px\n";
    EXPECT_EQ(holes, 0) << zoom;
    EXPECT_LE(growth, 0.75 * zoom * std::sqrt(2.0) + 0.75) << zoom;
  }
}

// A near rectangle in front of a far one, each captured completely (the far points behind the
// near object exist in the cloud): the near one must hide them, with its own depth and light.
TEST(Render, NearSurfacesHideFarOnes) {
  const synth::Scene near = Rectangles({{0.0, 1.5, 0.2, 0.15}}, {{0.9, 0.1, 0.1}});
  const synth::Scene far = Rectangles({{0.0, 3.0, 2.0, 1.5}}, {{0.1, 0.1, 0.9}});
  const synth::Scene both =
      Rectangles({{0.0, 1.5, 0.2, 0.15}, {0.0, 3.0, 2.0, 1.5}}, {{0.9, 0.1, 0.1}, {0.1, 0.1, 0.9}});
  const Rig rig = OneCameraRig();
  const synth::RigRays rays(rig);
  PointCloud7 cloud = synth::TruePoints(far, rig, rays, 0);
  const PointCloud7 front = synth::TruePoints(near, rig, rays, 0);
  cloud.points.insert(cloud.points.end(), front.points.begin(), front.points.end());
  Pose shifted;
  shifted.translation = {0.08, 0.02, 0.1};
  for (const Pose& pose : {Pose::Identity(), shifted}) {
    const VirtualCamera view = VirtualCameraFromRig(rig, 0, RigSensor::kDepth, pose);
    const RenderResult r = RenderCloud(cloud, view, &rig, RenderOptions{});
    const cv::Mat1f truth = TrueDepth(both, view);
    long long checked = 0, wrong_depth = 0, wrong_light = 0;
    for (int v = 0; v < truth.rows; ++v) {
      for (int u = 0; u < truth.cols; ++u) {
        const float z = r.depth.depth_m(v, u);
        if (truth(v, u) <= 0 || z <= 0) continue;
        // Away from the near object's outline (its true depth in the whole 3 x 3 neighbourhood).
        bool interior = true;
        for (int dv = -1; dv <= 1; ++dv) {
          for (int du = -1; du <= 1; ++du) {
            const int vv = std::clamp(v + dv, 0, truth.rows - 1),
                      uu = std::clamp(u + du, 0, truth.cols - 1);
            interior &= std::abs(truth(vv, uu) - truth(v, u)) < 0.1f;
          }
        }
        if (!interior) continue;
        ++checked;
        wrong_depth += std::abs(z - truth(v, u)) > 0.01f;
        const cv::Vec3f q = r.radiance.light.at<cv::Vec3f>(v, u);
        const bool red = q[2] > q[0];
        wrong_light += red != (truth(v, u) < 2);
      }
    }
    std::cout << "near object over a far plane: " << checked << " interior pixels, " << wrong_depth
              << " with the wrong depth, " << wrong_light << " with the wrong light\n";
    EXPECT_GT(checked, 10000);
    EXPECT_EQ(wrong_depth, 0);
    EXPECT_EQ(wrong_light, 0);
  }
}

// The same two rectangles captured together: from a shifted pose the far plane has a hole
// behind the near one (nothing was sampled there). It stays empty; filling leaves it empty too,
// because the hole lies at a depth edge, while holes inside one surface are filled.
TEST(Render, HolesStayEmptyOrAreFilledWithoutCrossingDepthEdges) {
  const synth::Scene both =
      Rectangles({{0.0, 1.5, 0.2, 0.15}, {0.0, 3.0, 2.0, 1.5}}, {{0.9, 0.1, 0.1}, {0.1, 0.1, 0.9}});
  const Rig rig = OneCameraRig();
  const synth::RigRays rays(rig);
  PointCloud7 cloud = synth::TruePoints(both, rig, rays, 0);
  // Drop 20% of the points at random: small holes inside the surfaces.
  std::mt19937 rng(3);
  PointCloud7 sparse;
  for (const Point7& p : cloud.points) {
    if (rng() % 5 != 0) sparse.points.push_back(p);
  }
  Pose shifted;
  shifted.translation = {0.12, 0.0, 0.0};
  const VirtualCamera view = VirtualCameraFromRig(rig, 0, RigSensor::kDepth, shifted);
  const cv::Mat1f truth = TrueDepth(both, view);
  const cv::Mat near_truth = (truth > 0) & (truth < 2.0f);
  cv::Mat near_dilated;
  cv::dilate(near_truth, near_dilated, cv::Mat());
  RenderOptions fill;
  fill.fill_holes_px = 2;
  const RenderResult plain = RenderCloud(sparse, view, &rig, RenderOptions{});
  const RenderResult filled = RenderCloud(sparse, view, &rig, fill);
  const cv::Mat near_rendered = (filled.depth.depth_m > 0) & (filled.depth.depth_m < 2.0f);
  const int near_outside = cv::countNonZero(near_rendered & ~near_dilated);
  // The disocclusion: far-plane pixels next to the near object that no point reaches.
  const int holes = cv::countNonZero((truth > 0) & (plain.depth.depth_m == 0));
  const int holes_after = cv::countNonZero((truth > 0) & (filled.depth.depth_m == 0));
  std::cout << "hole filling: " << holes << " empty pixels without, " << holes_after
            << " with --fill-holes 2 (" << filled.stats.filled_pixels << " filled); "
            << near_outside << " near-depth pixels outside the near object\n";
  EXPECT_GT(holes, 200);
  EXPECT_EQ(filled.stats.covered_pixels, plain.stats.covered_pixels);
  EXPECT_EQ(filled.stats.filled_pixels, size_t(holes - holes_after));
  EXPECT_EQ(near_outside, 0);
  // The disocclusion (wider than the filter) is left, small holes inside surfaces are filled.
  EXPECT_GT(holes_after, 100);
  EXPECT_LT(holes_after, holes / 2);
  // Filled depth lies on the surface, with a lower certainty than its rendered neighbours.
  long long bad = 0, filled_count = 0;
  for (int v = 0; v < truth.rows; ++v) {
    for (int u = 0; u < truth.cols; ++u) {
      if (plain.depth.depth_m(v, u) > 0 || filled.depth.depth_m(v, u) <= 0) continue;
      ++filled_count;
      bad += std::abs(filled.depth.depth_m(v, u) - truth(v, u)) > 0.01f;
      EXPECT_EQ(filled.depth.count(v, u), 0);
    }
  }
  EXPECT_EQ(bad, 0);
  EXPECT_GT(filled_count, 0);
  filled.depth.Validate("filled");
  filled.radiance.Validate("filled");
}

TEST(Render, IsDeterministicAndCountsWhatItDrops) {
  const test::BulbRoom& room = SharedBulbRoom();
  PointCloud7 cloud = room.merged;
  cloud.points[0].certainty = 0;                                // not drawn
  cloud.points[1].z = -cloud.points[1].z - 1;                   // behind the camera
  cloud.points[2].x = 100;                                      // outside the image
  cloud.points[3].y = std::numeric_limits<float>::quiet_NaN();  // (ReadPly would refuse it)
  const VirtualCamera view =
      VirtualCameraFromRig(room.rig, 0, RigSensor::kColour, Pose::Identity());
  CloudRenderer renderer{RenderOptions{}};
  RenderResult a, b;
  renderer.Render(cloud, view, &room.rig, &a);
  cv::setNumThreads(1);
  const RenderResult c = RenderCloud(cloud, view, &room.rig, RenderOptions{});
  cv::setNumThreads(-1);
  PointCloud7 other_cloud;  // another frame in between: every other point, moved 5 cm
  for (size_t i = 0; i < cloud.size(); i += 2) {
    other_cloud.points.push_back(cloud.points[i]);
    other_cloud.points.back().x += 0.05f;
  }
  RenderResult between;
  renderer.Render(other_cloud, view, &room.rig, &between);
  renderer.Render(cloud, view, &room.rig, &b);  // reused buffers
  auto same = [](const cv::Mat& x, const cv::Mat& y) {
    return x.size() == y.size() && x.type() == y.type() &&
           std::memcmp(x.data, y.data, x.total() * x.elemSize()) == 0;
  };
  for (const RenderResult* other : {static_cast<const RenderResult*>(&b), &c}) {
    EXPECT_TRUE(same(a.depth.depth_m, other->depth.depth_m));
    EXPECT_TRUE(same(a.depth.certainty, other->depth.certainty));
    EXPECT_TRUE(same(a.radiance.light, other->radiance.light));
    EXPECT_TRUE(same(a.radiance.certainty, other->radiance.certainty));
    EXPECT_TRUE(same(a.coverage, other->coverage));
  }
  EXPECT_EQ(a.stats.input_points, cloud.size());
  EXPECT_EQ(a.stats.no_certainty, 1u);
  EXPECT_GE(a.stats.behind, 2u);
  EXPECT_GE(a.stats.outside, 1u);
  EXPECT_EQ(a.stats.drawn + a.stats.no_certainty + a.stats.behind + a.stats.outside, cloud.size());
  EXPECT_EQ(a.stats.covered_pixels, size_t(cv::countNonZero(a.coverage)));
}

TEST(Render, EqualsAPlainReference) {
  const test::BulbRoom& room = SharedBulbRoom();
  // Distinct channels and varied certainties (some points without light), so that a channel
  // or a weight mixed up shows.
  PointCloud7 cloud = room.merged;
  for (size_t i = 0; i < cloud.size(); ++i) {
    Point7& p = cloud.points[i];
    p.light_r = p.light_r + 0.3f;
    p.light_g *= 0.6f;
    p.light_b = p.light_b * 0.3f + 0.01f * static_cast<float>(i % 7);
    p.certainty *= 0.5f + 0.25f * static_cast<float>(i % 5);
    p.light_certainty = i % 11 == 0 ? 0.0f : 0.5f + 0.5f * static_cast<float>(i % 3);
  }
  struct Case {
    const char* name;
    int camera;
    RigSensor sensor;
    Pose sensor_from_virtual;
  };
  Pose nearer;  // 1.2 m into the room and turned: large splats, across bands of rows
  nearer.translation = {0.2, 0.1, 1.2};
  nearer.rotation = RotationFromDegrees({6, -10, 15});
  for (const Case& c : {Case{"camera 0's colour sensor", 0, RigSensor::kColour, Pose::Identity()},
                        Case{"camera 1's depth sensor", 1, RigSensor::kDepth, Pose::Identity()},
                        Case{"nearer, turned", 0, RigSensor::kColour, nearer}}) {
    const VirtualCamera view =
        VirtualCameraFromRig(room.rig, c.camera, c.sensor, c.sensor_from_virtual);
    const RenderResult r = RenderCloud(cloud, view, &room.rig, RenderOptions{});
    size_t large = 0;
    const RenderResult ref = reference::RenderCloud(cloud, view, room.rig, RenderOptions{}, &large);
    // The renderer projects in float (about 1e-4 px from double): a splat edge or a weight's
    // rounding within that of a pixel centre or a half unit may come out differently, so a few
    // pixels may differ slightly; any systematic fault (a band's rows, a splat shape, a lost
    // contribution) shows in many.
    int covered = 0, differing = 0;
    for (int y = 0; y < ref.coverage.rows; ++y) {
      for (int x = 0; x < ref.coverage.cols; ++x) {
        const float z = r.depth.depth_m(y, x), z_ref = ref.depth.depth_m(y, x);
        covered += ref.coverage(y, x) > 0;
        const cv::Vec3f q = r.radiance.light.at<cv::Vec3f>(y, x),
                        q_ref = ref.radiance.light.at<cv::Vec3f>(y, x);
        bool same = r.coverage(y, x) == ref.coverage(y, x) && std::abs(z - z_ref) <= 1e-5f * z_ref;
        for (int ch = 0; ch < 3; ++ch) same &= std::abs(q[ch] - q_ref[ch]) <= 1e-4f * q_ref[ch];
        differing += !same;
      }
    }
    std::cout << c.name << ": " << large << " splats larger than 2 x 2 pixels, " << covered
              << " pixels covered, " << differing << " differ from the plain reference\n";
    EXPECT_GT(covered, ref.coverage.total() / 2) << c.name;
    EXPECT_LE(differing, covered / 1000) << c.name;
  }
}

TEST(Render, PointsWithoutLightGiveDepthButNoLight) {
  const test::BulbRoom& room = SharedBulbRoom();
  PointCloud7 cloud = room.points[0];
  for (Point7& p : cloud.points) p.light_certainty = 0;
  const VirtualCamera view = VirtualCameraFromRig(room.rig, 0, RigSensor::kDepth, Pose::Identity());
  const RenderResult r = RenderCloud(cloud, view, &room.rig, RenderOptions{});
  EXPECT_GT(r.stats.covered_pixels, 50000u);
  EXPECT_EQ(cv::countNonZero(r.radiance.certainty), 0);
  EXPECT_EQ(cv::countNonZero(r.radiance.light.reshape(1)), 0);
}

TEST(Render, RefusesBadInput) {
  const test::BulbRoom& room = SharedBulbRoom();
  const VirtualCamera view = VirtualCameraFromRig(room.rig, 0, RigSensor::kDepth, Pose::Identity());
  RenderOptions bad;
  bad.min_splat_radius_px = 0.3;
  EXPECT_THROW(RenderCloud(room.merged, view, nullptr, bad), InputError);
  bad = RenderOptions{};
  bad.depth_tolerance = -0.1;
  EXPECT_THROW(RenderCloud(room.merged, view, nullptr, bad), InputError);
  bad = RenderOptions{};
  bad.max_splat_radius_px = 0.4;
  EXPECT_THROW(RenderCloud(room.merged, view, nullptr, bad), InputError);
  Rig one = OneCameraRig();  // camera 1's points name a camera this rig does not have
  try {
    RenderCloud(room.merged, view, &one, RenderOptions{});
    ADD_FAILURE() << "no error for a camera id outside the rig";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("camera id 1"), std::string::npos) << e.what();
  }
  VirtualCamera broken = view;
  broken.ref_from_camera.rotation(0, 0) = 2;
  EXPECT_THROW(RenderCloud(room.merged, broken, nullptr, RenderOptions{}), InputError);
  EXPECT_THROW(VirtualCameraFromRig(room.rig, 2, RigSensor::kDepth, Pose::Identity()), InputError);
  EXPECT_THROW(ParseRigSensor("infrared", "--sensor"), InputError);
  EXPECT_EQ(ParseRigSensor("depth", "--sensor"), RigSensor::kDepth);
}

TEST(Render, VirtualCameraFromRigPlacesTheViewInTheSensorsFrame) {
  const test::BulbRoom& room = SharedBulbRoom();
  Pose offset;
  offset.translation = {0.1, 0.0, 0.0};
  offset.rotation = RotationFromDegrees({0, 90, 0});
  const VirtualCamera v = VirtualCameraFromRig(room.rig, 1, RigSensor::kColour, offset);
  const Pose ref_from_colour = room.rig.cameras[1].ref_from_colour();
  EXPECT_EQ(v.model.width(), room.rig.cameras[1].colour.width());
  EXPECT_LT((v.ref_from_camera.translation - ref_from_colour * Eigen::Vector3d(0.1, 0, 0)).norm(),
            1e-12);
  // Rotated 90 degrees about the sensor's y axis: the virtual z axis is the sensor's x axis.
  EXPECT_LT((v.ref_from_camera.rotation.col(2) - ref_from_colour.rotation.col(0)).norm(), 1e-12);
}

// hdr3d-render --orbit's turntable: the pivot on the start's optical axis at the median depth of
// what it sees, the views on a circle round it about the start's vertical, the pivot held at the
// principal point of every view.
TEST(Orbit, ViewsCircleThePivotAndKeepItAtThePrincipalPoint) {
  const test::BulbRoom& room = test::SharedBulbRoom();
  const VirtualCamera start = VirtualCameraFromRig(room.rig, 0, RigSensor::kColour, Pose{});
  const Eigen::Vector3d pivot = OrbitPivot(room.merged, start);
  const Pose camera_from_ref = start.ref_from_camera.Inverse();
  const Eigen::Vector3d local = camera_from_ref * pivot;
  EXPECT_NEAR(local.x(), 0, 1e-9);
  EXPECT_NEAR(local.y(), 0, 1e-9);
  std::vector<double> z;  // the median depth, computed plainly
  for (const Point7& p : room.merged.points) {
    const Eigen::Vector3d x = camera_from_ref * Eigen::Vector3d(p.x, p.y, p.z);
    if (p.certainty > 0 && x.z() > 0) z.push_back(x.z());
  }
  std::sort(z.begin(), z.end());
  ASSERT_FALSE(z.empty());
  EXPECT_NEAR(local.z(), z[z.size() / 2], 1e-9);
  EXPECT_GT(local.z(), 1.0);  // the room is metres deep

  const std::vector<VirtualCamera> views = OrbitViews(start, pivot, 8);
  ASSERT_EQ(views.size(), 8u);
  const Eigen::Vector3d c0 = start.ref_from_camera.translation;
  EXPECT_LT((views[0].ref_from_camera.translation - c0).norm(), 1e-12);
  const Intrinsics& k = start.model.intrinsics();
  for (size_t i = 0; i < views.size(); ++i) {
    const Pose& pose = views[i].ref_from_camera;
    Eigen::Vector2d px;
    ASSERT_TRUE(views[i].model.Project(pose.Inverse() * pivot, &px)) << i;
    EXPECT_NEAR(px.x(), k.cx, 1e-6) << i;
    EXPECT_NEAR(px.y(), k.cy, 1e-6) << i;
    EXPECT_NEAR((pose.translation - pivot).norm(), (c0 - pivot).norm(), 1e-9) << i;
    EXPECT_LT((pose.rotation.col(1) - start.ref_from_camera.rotation.col(1)).norm(), 1e-12) << i;
    EXPECT_LT((pose.rotation.transpose() * pose.rotation - Eigen::Matrix3d::Identity()).norm(),
              1e-12);
  }
  // A quarter turn moves the camera to its right; half a turn to the far side of the pivot.
  EXPECT_GT((views[2].ref_from_camera.translation - c0).dot(start.ref_from_camera.rotation.col(0)),
            0.5 * (c0 - pivot).norm());
  EXPECT_LT((views[4].ref_from_camera.translation - (2 * pivot - c0)).norm(), 1e-9);
  EXPECT_THROW(OrbitViews(start, pivot, 0), InputError);
}

}  // namespace
}  // namespace hdr3d

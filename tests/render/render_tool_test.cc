// hdr3d-render as a user runs it: outputs from one render that agree with the library, the
// report, and exit code 2 with nothing written for bad input.

#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "hdr3d/depth/depth_map.h"
#include "hdr3d/io/exr_io.h"
#include "hdr3d/io/image_io.h"
#include "hdr3d/io/ply_io.h"
#include "hdr3d/io/yaml_io.h"
#include "hdr3d/render/render.h"
#include "render_test_util.h"
#include "test_util.h"

namespace hdr3d {
namespace {

using test::RunTool;

struct Inputs {
  std::string cloud, rig, camera;
};

Inputs WriteInputs(const test::ScratchDir& dir) {
  const test::BulbRoom& room = test::SharedBulbRoom();
  Inputs in{dir / "cloud.ply", dir / "rig.yaml", dir / "eye.yaml"};
  WritePly(in.cloud, room.merged);
  WriteRigYaml(in.rig, room.rig);
  VirtualCamera eye;
  eye.name = "eye";
  eye.model = test::HalfResolution(room.rig.cameras[0].colour);
  eye.ref_from_camera.translation = {0.03, -0.05, 0.1};
  eye.ref_from_camera.rotation = RotationFromDegrees({-3, 6, 0});
  WriteVirtualCameraYaml(in.camera, eye);
  return in;
}

TEST(RenderTool, WritesAllOutputsOfOneRender) {
  test::ScratchDir dir;
  const Inputs in = WriteInputs(dir);
  const test::ToolResult r = RunTool(
      dir, "hdr3d-render --cloud " + in.cloud + " --rig " + in.rig +
               " --camera kinect1 --sensor depth --offset-m 0.02,0,0.05 --rotate-deg 0,2,0"
               " --png " +
               dir / "view.png --out-radiance " + dir / "view.exr --out-depth " +
               dir / "depth.exr --coverage " + dir / "coverage.png --report " + dir / "r.json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.out, "");
  EXPECT_EQ(r.err, "");
  // The same render in-process.
  const test::BulbRoom& room = test::SharedBulbRoom();
  Pose offset;
  offset.translation = {0.02, 0, 0.05};
  offset.rotation = RotationFromDegrees({0, 2, 0});
  const VirtualCamera view = VirtualCameraFromRig(room.rig, 1, RigSensor::kDepth, offset);
  const RenderResult expected = RenderCloud(ReadPly(in.cloud), view, &room.rig, RenderOptions{});
  const DepthMap depth = ReadDepthExr(dir / "depth.exr");
  ASSERT_EQ(depth.depth_m.size(), expected.depth.depth_m.size());
  EXPECT_EQ(cv::norm(depth.depth_m, expected.depth.depth_m, cv::NORM_INF), 0);
  EXPECT_EQ(cv::norm(depth.count, expected.depth.count, cv::NORM_INF), 0);
  const RadianceImage radiance = ReadRadianceExr(dir / "view.exr");
  EXPECT_EQ(cv::norm(radiance.light, expected.radiance.light, cv::NORM_INF), 0);
  const cv::Mat png = ReadColourImage(dir / "view.png");
  EXPECT_EQ(png.type(), CV_8UC3);
  EXPECT_EQ(png.size(), depth.depth_m.size());
  const cv::Mat coverage = cv::imread(dir / "coverage.png", cv::IMREAD_UNCHANGED);
  ASSERT_EQ(coverage.type(), CV_16UC1);
  EXPECT_EQ(cv::norm(coverage, expected.coverage, cv::NORM_INF), 0);
  const nlohmann::json report = nlohmann::json::parse(test::ReadText(dir / "r.json"));
  const auto& results = report.at("results");
  EXPECT_EQ(results.at("points").get<size_t>(), room.merged.size());
  EXPECT_EQ(results.at("points_drawn").get<size_t>(), expected.stats.drawn);
  EXPECT_NEAR(results.at("coverage_fraction").get<double>(),
              double(expected.stats.covered_pixels) / expected.coverage.total(), 1e-12);
  EXPECT_GE(results.at("clipped_fraction").get<double>(), 0.0);
  EXPECT_LT(results.at("clipped_fraction").get<double>(), 0.05);
  EXPECT_TRUE(report.at("timings_s").contains("render"));
  EXPECT_EQ(report.at("parameters").at("footprint"), "rig");
}

TEST(RenderTool, RendersAVirtualCameraFileAndIsDeterministic) {
  test::ScratchDir dir;
  const Inputs in = WriteInputs(dir);
  for (const char* name : {"a.png", "b.png"}) {
    const test::ToolResult r = RunTool(dir, "hdr3d-render --cloud " + in.cloud + " --view " +
                                                in.camera + " --fill-holes 1 --png " + dir / name);
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  EXPECT_EQ(test::ReadText(dir / "a.png"), test::ReadText(dir / "b.png"));
  EXPECT_GT(test::ReadText(dir / "a.png").size(), 1000u);
}

// --orbit N: every output once per view, numbered; the first view is the plain render, each is
// a picture (not blank) and no two are alike; the report lists the views.
TEST(RenderTool, OrbitWritesATurntableOfNumberedViews) {
  test::ScratchDir dir;
  const Inputs in = WriteInputs(dir);
  const std::string view =
      "hdr3d-render --cloud " + in.cloud + " --rig " + in.rig + " --view " + in.camera;
  ASSERT_EQ(RunTool(dir, view + " --png " + dir / "plain.png").exit_code, 0);
  const test::ToolResult r = RunTool(dir, view + " --orbit 4 --png " + dir / "o.png --coverage " +
                                              dir / "c.png" + " --report " + dir / "r.json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err, "");
  EXPECT_FALSE(std::filesystem::exists(dir / "o.png"));
  EXPECT_EQ(test::ReadText(dir / "o-000.png"), test::ReadText(dir / "plain.png"));
  std::vector<cv::Mat> frames;
  for (int i = 0; i < 4; ++i) {
    const std::string n = "-00" + std::to_string(i) + ".png";
    const cv::Mat png = cv::imread(dir / ("o" + n)),
                  coverage = cv::imread(dir / ("c" + n), cv::IMREAD_UNCHANGED);
    ASSERT_FALSE(png.empty()) << n;
    ASSERT_EQ(coverage.type(), CV_16UC1) << n;
    EXPECT_GT(cv::countNonZero(coverage), static_cast<int>(coverage.total() / 5)) << n;
    cv::Scalar mean, sd;
    cv::meanStdDev(png, mean, sd);
    EXPECT_GT(sd[1], 10.0) << n << ": no contrast";
    for (const cv::Mat& f : frames) EXPECT_GT(cv::norm(f, png, cv::NORM_L1), 0.0) << n;
    frames.push_back(png);
  }
  EXPECT_FALSE(std::filesystem::exists(dir / "o-004.png"));
  const nlohmann::json report = nlohmann::json::parse(test::ReadText(dir / "r.json"));
  ASSERT_EQ(report["results"]["orbit"]["views"].size(), 4u);
  EXPECT_EQ(report["parameters"]["orbit"], 4);
  EXPECT_EQ(report["outputs"].size(), 8u);
}

TEST(RenderTool, BadInputExitsTwoAndWritesNothing) {
  test::ScratchDir dir;
  const Inputs in = WriteInputs(dir);
  test::WriteText(dir / "bad.yaml", "%YAML:1.0\n---\nformat: hdr3d-virtual-camera\nversion: 1\n");
  test::WriteText(dir / "bad.ply", "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\n");
  const std::string outs = " --png " + dir / "o.png --out-depth " + dir / "o.exr";
  const std::vector<std::string> cases = {
      "--cloud " + dir / "missing.ply --view " + in.camera + outs,
      "--cloud " + in.cloud + " --view " + dir / "bad.yaml" + outs,
      "--cloud " + dir / "bad.ply --view " + in.camera + outs,
      "--cloud " + in.cloud + " --view " + dir / "missing.yaml" + outs,
      "--cloud " + in.cloud + " --rig " + in.rig + " --camera nosuch" + outs,
      "--cloud " + in.cloud + " --camera kinect0" + outs,  // no --rig
      "--cloud " + in.cloud + " --view " + in.camera + " --camera kinect0 --rig " + in.rig +
          outs,                                        // both views
      "--cloud " + in.cloud + " --view " + in.camera,  // no output
      "--cloud " + in.cloud + " --view " + in.camera + " --offset-m 1,2" + outs,
      "--cloud " + in.cloud + " --rig " + in.rig + " --camera kinect0 --offset-m 1,2" + outs,
      "--cloud " + in.cloud + " --view " + in.camera + " --min-splat-px 0.2" + outs,
      "--cloud " + in.cloud + " --view " + in.camera + " --coverage " + dir / "c.exr",
      "--cloud " + in.cloud + " --view " + in.camera + " --png " + in.cloud,  // overwrite input
  };
  for (const std::string& args : cases) {
    const test::ToolResult r = RunTool(dir, "hdr3d-render " + args);
    EXPECT_EQ(r.exit_code, 2) << args << "\n" << r.err;
    EXPECT_EQ(test::Lines(r.err), 1) << args << "\n" << r.err;
    EXPECT_FALSE(std::filesystem::exists(dir / "o.png")) << args;
    EXPECT_FALSE(std::filesystem::exists(dir / "o.exr")) << args;
    EXPECT_EQ(dir.Count(), 5u) << args;  // the inputs only: no temporaries left behind
  }
  // A rig that lacks camera 1, which half the points name.
  Rig one = ReadRigYaml(in.rig);
  one.cameras.resize(1);
  WriteRigYaml(dir / "one.yaml", one);
  const test::ToolResult r = RunTool(dir, "hdr3d-render --cloud " + in.cloud + " --rig " +
                                              dir / "one.yaml" + " --view " + in.camera + outs);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find(in.cloud), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("camera id 1"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "o.png"));
}

}  // namespace
}  // namespace hdr3d

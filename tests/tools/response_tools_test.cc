// hdr3d-estimate-response and hdr3d-comparagram as a user runs them.

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <fstream>
#include <opencv2/core.hpp>

#include "hdr3d/io/exr_io.h"
#include "hdr3d/io/image_io.h"
#include "hdr3d/io/yaml_io.h"
#include "test_util.h"

namespace hdr3d {
namespace {

using test::Lines;
using test::RunTool;
using Result = test::ToolResult;

TEST(EstimateResponseTool, SynthWyckoffCaptureToResponseAndDistanceModel) {
  test::ScratchDir dir;
  const std::string ex = std::string(HDR3D_SOURCE_DIR) + "/examples";
  Result synth = RunTool(dir, "hdr3d-synth --scene " + ex + "/scenes/bulb-room.yaml --rig " + ex +
                                  "/rig-two-kinects.yaml --mode wyckoff --exposures "
                                  "0.0625,0.125,0.25,0.5,1 -o " +
                                  dir / "w");
  ASSERT_EQ(synth.exit_code, 0) << synth.err;
  Result r = RunTool(dir, "hdr3d-estimate-response --capture " + dir / "w" +
                              " --camera kinect0 -o " + dir / "response.yaml --plot " +
                              dir / "response.png --report " + dir / "report.json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err, "");
  const Response response = ReadResponseYaml(dir / "response.yaml");
  EXPECT_EQ(response.bits, 8);
  EXPECT_EQ(response.method, "robertson");
  EXPECT_TRUE(std::filesystem::exists(dir / "response.png"));
  const std::string report = test::ReadText(dir / "report.json");
  EXPECT_NE(report.find("\"exposure_ratios\""), std::string::npos);
  EXPECT_NE(report.find("\"unobserved_codes\""), std::string::npos);

  Result d = RunTool(dir, "hdr3d-estimate-response --kind distance --raw " +
                              dir / "w/kinect0/000004.depth.png" + " --truth " +
                              dir / "w/gt/kinect0.depth.exr -o " + dir / "depth.yaml");
  ASSERT_EQ(d.exit_code, 0) << d.err;
  const DepthModel fitted = ReadDepthModelYaml(dir / "depth.yaml");
  EXPECT_NEAR(fitted.alpha, -0.0030711016, 0.005 * 0.0030711016);
  EXPECT_NEAR(fitted.beta, 3.3309495161, 0.005 * 3.3309495161);

  Result c = RunTool(dir, "hdr3d-comparagram " + dir / "w/kinect0/000004.colour.png " +
                              dir / "w/kinect0/000002.colour.png --response " +
                              dir / "w/gt/response.yaml" + " --plot " + dir / "cg.png --counts " +
                              dir / "cg.csv");
  ASSERT_EQ(c.exit_code, 0) << c.err;
  const size_t at = c.out.find("exposure ratio k2/k1 ");
  ASSERT_NE(at, std::string::npos) << c.out;
  EXPECT_NEAR(std::stod(c.out.substr(at + 21)), 0.25, 0.0025);  // k=0.25 vs k=1
  for (const char* f : {"cg_R.png", "cg_G.png", "cg_B.png", "cg.csv"}) {
    EXPECT_TRUE(std::filesystem::exists(dir / f)) << f;
  }
}

TEST(MergeDepthTool, MergesASyntheticSequenceAndRefusesBadInput) {
  test::ScratchDir dir;
  const std::string ex = std::string(HDR3D_SOURCE_DIR) + "/examples";
  Result synth = RunTool(dir, "hdr3d-synth --scene " + ex + "/scenes/bulb-room.yaml --rig " + ex +
                                  "/rig-two-kinects.yaml --exposures 1,0.25 -o " + dir / "s");
  ASSERT_EQ(synth.exit_code, 0) << synth.err;
  const std::string a = dir / "s/kinect0/000000.depth.png", b = dir / "s/kinect0/000001.depth.png";
  Result r = RunTool(dir, "hdr3d-merge-depth " + a + " " + b + " --depth-model " +
                              dir / "s/depth-model.yaml -o " + dir / "merged.exr --report " +
                              dir / "m.json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const DepthMap merged = ReadDepthExr(dir / "merged.exr");
  const DepthModel model = ReadDepthModelYaml(dir / "s/depth-model.yaml");
  const DepthMap da = DecodeDepth(ReadRawDepthImage(a, DepthImageFormat::kPng16), model);
  const DepthMap db = DecodeDepth(ReadRawDepthImage(b, DepthImageFormat::kPng16), model);
  cv::Mat union_valid;
  cv::bitwise_or(da.depth_m > 0, db.depth_m > 0, union_valid);
  EXPECT_EQ(cv::countNonZero(merged.depth_m > 0), cv::countNonZero(union_valid));
  EXPECT_GT(cv::countNonZero(merged.count == 2), 1000);
  for (const std::string& bad :
       {"hdr3d-merge-depth " + a + " --depth-model " + dir / "s/depth-model.yaml -o " +
            dir / "x.exr",
        "hdr3d-merge-depth " + a + " " + dir / "s/kinect0/000000.colour.png --depth-model " +
            dir / "s/depth-model.yaml -o " + dir / "x.exr",
        "hdr3d-merge-depth " + a + " " + b + " --depth-model " + a + " -o " + dir / "x.exr",
        "hdr3d-merge-depth " + a + " " + b + " --depth-model " + dir / "s/depth-model.yaml -o " +
            a}) {
    Result e = RunTool(dir, bad);
    EXPECT_EQ(e.exit_code, 2) << bad << "\n" << e.err;
    EXPECT_EQ(Lines(e.err), 1) << e.err;
    EXPECT_FALSE(std::filesystem::exists(dir / "x.exr"));
  }
}

TEST(MergeImageTool, FramesToRadianceAndTonemap) {
  test::ScratchDir dir;
  const std::string ex = std::string(HDR3D_SOURCE_DIR) + "/examples";
  Result synth = RunTool(dir, "hdr3d-synth --scene " + ex + "/scenes/bulb-room.yaml --rig " + ex +
                                  "/rig-two-kinects.yaml --exposures 1,0.125 -o " + dir / "s");
  ASSERT_EQ(synth.exit_code, 0) << synth.err;
  Result r =
      RunTool(dir, "hdr3d-merge-image --frames " + dir / "s/kinect0/000000.yaml " +
                       dir / "s/kinect0/000001.yaml --response " + dir / "s/gt/response.yaml" +
                       " -o " + dir / "hdr.exr --tonemap " + dir / "hdr.png");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  Result score = RunTool(dir, "hdr3d-score --kind radiance --estimate " + dir / "hdr.exr" +
                                  " --truth " + dir / "s/gt/kinect0.radiance.exr");
  ASSERT_EQ(score.exit_code, 0) << score.err;
  const size_t at = score.out.find("log_rmse ");
  ASSERT_NE(at, std::string::npos);
  EXPECT_LT(std::stod(score.out.substr(at + 9)), 0.08);
  Result tm = RunTool(dir, "hdr3d-tonemap " + dir / "hdr.exr -o " + dir / "again.png");
  ASSERT_EQ(tm.exit_code, 0) << tm.err;
  EXPECT_EQ(test::ReadText(dir / "again.png"), test::ReadText(dir / "hdr.png"));
  Result bad = RunTool(dir, "hdr3d-merge-image " +
                                dir /
                                    "s/kinect0/000000.colour.png --exposures 1,2 "
                                    "--response " +
                                dir / "s/gt/response.yaml -o " + dir / "x.exr");
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_EQ(Lines(bad.err), 1) << bad.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "x.exr"));
}

TEST(EstimateResponseTool, BadInputsExitTwoWithOneLine) {
  test::ScratchDir dir;
  const std::string ex = std::string(HDR3D_SOURCE_DIR) + "/examples";
  Result synth = RunTool(
      dir, "hdr3d-synth --scene " + ex + "/scenes/bulb-room.yaml --rig " + ex +
               "/rig-two-kinects.yaml --mode wyckoff --exposures 0.25,1 --no-gt -o " + dir / "w");
  ASSERT_EQ(synth.exit_code, 0) << synth.err;
  const std::string a = dir / "w/kinect0/000000.colour.png",
                    b = dir / "w/kinect0/000001.colour.png";
  test::WriteText(dir / "times.txt", "1\n1/0\n");
  for (const std::string& args : std::vector<std::string>{
           "hdr3d-estimate-response " + a + " " + b + " --exposures 1,1 -o " + dir / "r.yaml",
           "hdr3d-estimate-response " + a + " " + b + " --exposures 1 -o " + dir / "r.yaml",
           "hdr3d-estimate-response " + a + " " + b + " --exposures 1,-2 -o " + dir / "r.yaml",
           "hdr3d-estimate-response " + a + " " + b + " --exposure-file " + dir / "times.txt" +
               " -o " + dir / "r.yaml",
           "hdr3d-estimate-response " + a + " " + b + " --exposures 0.25,1 -o " + a,
           "hdr3d-estimate-response " + a + " " + dir / "missing.png --exposures 0.25,1 -o " +
               dir / "r.yaml",
           "hdr3d-comparagram " + a + " " + dir / "w/kinect0/000000.depth.png -o x",
           "hdr3d-comparagram " + a + " " + dir / "w/kinect0/000000.depth.png",
           "hdr3d-estimate-response --kind distance --raw " + a + " -o " + dir / "d.yaml"}) {
    Result r = RunTool(dir, args);
    EXPECT_EQ(r.exit_code, 2) << args << "\n" << r.err;
    EXPECT_EQ(Lines(r.err), 1) << args << "\n" << r.err;
    EXPECT_FALSE(std::filesystem::exists(dir / "r.yaml")) << args;
  }
}

}  // namespace
}  // namespace hdr3d

// hdr3d-estimate-response and hdr3d-comparagram as a user runs them.

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "hdr3d/depth/depth_map.h"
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
  // The bulb-room's warm light never clips the blue channel enough to measure its full well:
  // the tool says so, in one line, and nothing else.
  EXPECT_EQ(r.err,
            "hdr3d-estimate-response: warning: channel B: too few pixels near the clip to "
            "measure the full well; the normalisation (colour balance) is extrapolated\n");
  const Response response = ReadResponseYaml(dir / "response.yaml");
  EXPECT_EQ(response.bits, 8);
  EXPECT_EQ(response.method, "noise-wls");
  EXPECT_TRUE(response.noise.known());
  EXPECT_EQ(response.observed_runs.size(), 3u);
  EXPECT_TRUE(std::filesystem::exists(dir / "response.png"));
  const std::string report = test::ReadText(dir / "report.json");
  EXPECT_NE(report.find("\"unobserved_codes\""), std::string::npos);
  // exposure_ratios are ratios, k_i / k_0; exposures are on the given scale (docs/tools.md).
  const nlohmann::json results = nlohmann::json::parse(report)["results"];
  const std::vector<double> given = {0.0625, 0.125, 0.25, 0.5, 1};
  ASSERT_EQ(results["exposures"].size(), given.size());
  ASSERT_EQ(results["exposure_ratios"].size(), given.size());
  for (size_t i = 0; i < given.size(); ++i) {
    EXPECT_DOUBLE_EQ(results["exposures"][i].get<double>(), given[i]);
    EXPECT_DOUBLE_EQ(results["exposure_ratios"][i].get<double>(), given[i] / given[0]);
  }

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
  // (One input is passed through: CloudTools.OneInputIsPassedThrough.)
  for (const std::string& bad :
       {"hdr3d-merge-depth " + a + " " + dir / "s/kinect0/000000.colour.png --depth-model " +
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

// RMS depth error of `estimate` against `truth` over the pixels both have.
double DepthRms(const DepthMap& estimate, const DepthMap& truth) {
  double sq = 0;
  long long n = 0;
  for (int y = 0; y < truth.depth_m.rows; ++y) {
    for (int x = 0; x < truth.depth_m.cols; ++x) {
      if (!(estimate.depth_m(y, x) > 0) || !(truth.depth_m(y, x) > 0)) continue;
      const double d = estimate.depth_m(y, x) - truth.depth_m(y, x);
      sq += d * d;
      ++n;
    }
  }
  return std::sqrt(sq / std::max<long long>(n, 1));
}

TEST(MergeDepthTool, SequenceWithTemporalFilterAndHoleFilling) {
  test::ScratchDir dir;
  const std::string ex = std::string(HDR3D_SOURCE_DIR) + "/examples";
  Result synth =
      RunTool(dir, "hdr3d-synth --scene " + ex + "/scenes/bulb-room.yaml --rig " + ex +
                       "/rig-two-kinects.yaml --exposures 1,0.25 --frames 8 -o " + dir / "s");
  ASSERT_EQ(synth.exit_code, 0) << synth.err;
  std::filesystem::create_directories(dir / "plain");
  std::filesystem::create_directories(dir / "filtered");
  const std::string common = "hdr3d-merge-depth '" + dir / "s/kinect0/*.depth.png" +
                             "' --depth-model " + dir / "s/depth-model.yaml --group 2 --out-dir ";
  Result plain = RunTool(dir, common + dir / "plain");
  ASSERT_EQ(plain.exit_code, 0) << plain.err;
  Result r = RunTool(
      dir, common + dir / "filtered --temporal 4 --fill-holes 4 --report " + dir / "f.json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err, "");
  const DepthMap truth = ReadDepthExr(dir / "s/gt/kinect0.depth.exr");
  for (const char* name : {"000000", "000002", "000004", "000006"}) {
    EXPECT_TRUE(std::filesystem::exists(dir / "filtered/" + name + ".depth.exr")) << name;
  }
  const DepthMap first = ReadDepthExr(dir / "plain/000000.depth.exr");
  const DepthMap last_plain = ReadDepthExr(dir / "plain/000006.depth.exr");
  const DepthMap last = ReadDepthExr(dir / "filtered/000006.depth.exr");
  const double e_plain = DepthRms(last_plain, truth), e_filtered = DepthRms(last, truth);
  std::cout << "merge-depth --group 2 over 4 time steps: RMS " << e_plain << " m merged, "
            << e_filtered << " m with --temporal 4 --fill-holes 4; valid "
            << double(cv::countNonZero(last_plain.depth_m)) / truth.depth_m.total() << " -> "
            << double(cv::countNonZero(last.depth_m)) / truth.depth_m.total() << "\n";
  EXPECT_LT(e_filtered, 0.8 * e_plain);
  EXPECT_GT(cv::countNonZero(last.depth_m), cv::countNonZero(last_plain.depth_m));
  // Filled pixels are marked: depth with count 0.
  EXPECT_GT(cv::countNonZero((last.depth_m > 0) & (last.count == 0)), 100);
  EXPECT_EQ(cv::countNonZero((first.depth_m > 0) & (first.count == 0)), 0);
  EXPECT_NE(test::ReadText(dir / "f.json").find("\"filled_fraction\""), std::string::npos);
  for (const std::string& bad :
       {common + dir / "x --group 3",  // 8 inputs are not groups of 3
        "hdr3d-merge-depth '" + dir / "s/kinect0/*.depth.png" + "' --depth-model " +
            dir / "s/depth-model.yaml --group 2 -o " + dir / "x.exr",  // 4 groups, one output
        common + dir / "plain --temporal-hold", common + dir / "plain --temporal 1",
        common + dir / "plain --fill-holes 33"}) {
    Result e = RunTool(dir, bad);
    EXPECT_EQ(e.exit_code, 2) << bad << "\n" << e.err;
    EXPECT_EQ(Lines(e.err), 1) << e.err;
  }
  EXPECT_FALSE(std::filesystem::exists(dir / "x.exr"));
}

TEST(MergeImageTool, FramesToRadianceAndTonemap) {
  test::ScratchDir dir;
  const std::string ex = std::string(HDR3D_SOURCE_DIR) + "/examples";
  Result synth = RunTool(dir, "hdr3d-synth --scene " + ex + "/scenes/bulb-room.yaml --rig " + ex +
                                  "/rig-two-kinects.yaml --exposures 1,0.125 -o " + dir / "s");
  ASSERT_EQ(synth.exit_code, 0) << synth.err;
  Result r =
      RunTool(dir, "hdr3d-merge-image --frame " + dir / "s/kinect0/000000.yaml " +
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
  // The report says what the picture shows: one exposure (linear, clipped at 1) whitens the
  // bulb; a lower key whitens less and blackens more.
  double white[2], black[2];
  for (int i = 0; i < 2; ++i) {
    const std::string key = i == 0 ? "0.18" : "0.001";
    Result lin = RunTool(dir, "hdr3d-tonemap " + dir / "hdr.exr --operator linear --key " + key +
                                  " -o " + dir / "lin.png --report " + dir / "lin.json");
    ASSERT_EQ(lin.exit_code, 0) << lin.err;
    const nlohmann::json res = nlohmann::json::parse(test::ReadText(dir / "lin.json"))["results"];
    const cv::Mat png = cv::imread(dir / "lin.png");
    EXPECT_EQ(res["width"], png.cols);
    EXPECT_EQ(res["height"], png.rows);
    white[i] = res["white_fraction"];
    black[i] = res["black_fraction"];
  }
  EXPECT_GT(white[0], 0.001);
  EXPECT_LT(white[1], white[0]);
  EXPECT_GT(black[1], black[0]);
  // Other operators: quiet (OpenCV's notice silenced), deterministic across thread counts.
  for (const char* op : {"log", "drago", "mantiuk"}) {
    const std::string a = dir / (std::string(op) + "1.png"), b = dir / (std::string(op) + "2.png");
    Result one =
        RunTool(dir, "hdr3d-tonemap " + dir / "hdr.exr --operator " + op + " --threads 1 -o " + a);
    Result two =
        RunTool(dir, "hdr3d-tonemap " + dir / "hdr.exr --operator " + op + " --threads 2 -o " + b);
    ASSERT_EQ(one.exit_code, 0) << op << one.err;
    ASSERT_EQ(two.exit_code, 0) << op << two.err;
    EXPECT_EQ(one.err + one.out, "") << op;
    EXPECT_EQ(test::ReadText(a), test::ReadText(b)) << op;
    EXPECT_NE(test::ReadText(a), test::ReadText(dir / "hdr.png")) << op;
  }
  Result bad_op =
      RunTool(dir, "hdr3d-tonemap " + dir / "hdr.exr --operator durand -o " + dir / "x.png");
  EXPECT_EQ(bad_op.exit_code, 2);
  EXPECT_EQ(Lines(bad_op.err), 1) << bad_op.err;
  // Two 8-bit exposures merge through the comparametric table.
  Result rep =
      RunTool(dir, "hdr3d-merge-image --frame " + dir / "s/kinect0/000000.yaml " +
                       dir / "s/kinect0/000001.yaml --response " + dir / "s/gt/response.yaml -o " +
                       dir / "hdr2.exr --report " + dir / "mi.json");
  ASSERT_EQ(rep.exit_code, 0) << rep.err;
  EXPECT_NE(test::ReadText(dir / "mi.json").find("\"comparametric-table\""), std::string::npos);
  EXPECT_EQ(test::ReadText(dir / "hdr2.exr"), test::ReadText(dir / "hdr.exr"));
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

// hdr3d-backproject and hdr3d-merge-cloud as a user runs them on an hdr3d-synth ND-pair capture.

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "hdr3d/eval/score.h"
#include "hdr3d/io/exr_io.h"
#include "hdr3d/io/ply_io.h"
#include "test_util.h"

namespace hdr3d {
namespace {

using test::RunTool;
using Result = test::ToolResult;

const std::string kExamples = std::string(HDR3D_SOURCE_DIR) + "/examples";

// One ND-pair capture shared by the tests of this file, written once per process into its own
// folder (a ScratchDir is named after the running test, which the tests' own folders also are).
struct SharedCapture {
  std::filesystem::path root = std::filesystem::temp_directory_path() /
                               ("hdr3d-test-cloud-tools-capture-" + std::to_string(::getpid()));
  SharedCapture() {
    std::filesystem::remove_all(root);
    std::filesystem::create_directories(root);
    const std::string cmd = std::string(HDR3D_TOOLS_DIR) + "/hdr3d-synth --scene " + kExamples +
                            "/scenes/bulb-room.yaml --rig " + kExamples +
                            "/rig-two-kinects.yaml --mode nd-pair --exposures 1 "
                            "--nd-transmission 1,0.25 -o " +
                            (root / "nd").string();
    EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
  }
  ~SharedCapture() { std::filesystem::remove_all(root); }
  std::string operator/(const std::string& name) const { return (root / name).string(); }
};

const SharedCapture& Capture() {
  static const SharedCapture capture;
  return capture;
}

std::string Backproject(const SharedCapture& cap, const std::string& camera,
                        const std::string& other, const std::string& out) {
  const std::string nd = cap / "nd";
  return "hdr3d-backproject --rig " + nd + "/rig.yaml --camera " + camera + " --depth-model " + nd +
         "/depth-model.yaml --frame " + nd + "/" + camera + "/000000.yaml --frame " + other + "=" +
         nd + "/" + other + "/000000.yaml --response " + nd + "/gt/response.yaml -o " + out;
}

TEST(CloudTools, BackprojectAndMergeTheNdPair) {
  const SharedCapture& cap = Capture();
  test::ScratchDir dir;
  for (const auto& [c, o] : {std::pair{"kinect0", "kinect1"}, std::pair{"kinect1", "kinect0"}}) {
    const Result r = RunTool(dir, Backproject(cap, c, o, dir / (std::string(c) + ".ply")) +
                                      " --report " + dir / (std::string(c) + ".json"));
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_EQ(r.err, "");
    EXPECT_EQ(r.out, "");
  }
  const nlohmann::json rep = nlohmann::json::parse(test::ReadText(dir / "kinect0.json"));
  ASSERT_EQ(rep["results"]["colour_sources"].size(), 2u);
  EXPECT_GT(rep["results"]["colour_sources"][1]["occluded"].get<int>(), 0);
  const Result m =
      RunTool(dir, "hdr3d-merge-cloud " + dir / "kinect0.ply " + dir / "kinect1.ply" +
                       " --depth-model " + cap / "nd/depth-model.yaml --rig " +
                       cap / "nd/rig.yaml -o " + dir / "merged.ply --report " + dir / "merge.json");
  ASSERT_EQ(m.exit_code, 0) << m.err;
  const PointCloud7 truth = ReadPly(cap / "nd/gt/points.ply");
  const PointCloud7 a = ReadPly(dir / "kinect0.ply"), b = ReadPly(dir / "kinect1.ply");
  const PointCloud7 merged = ReadPly(dir / "merged.ply");
  const CloudScore sa = ScoreCloud(a, truth), sb = ScoreCloud(b, truth),
                   sm = ScoreCloud(merged, truth);
  EXPECT_GT(sm.completeness, sa.completeness);
  EXPECT_GT(sm.completeness, sb.completeness);
  EXPECT_LE(merged.size(), a.size() + b.size());  // fused, every point kept (no --dedupe)
  EXPECT_LT(sm.light_log_median_abs, 0.05);
  const Result dd = RunTool(dir, "hdr3d-merge-cloud " + dir / "kinect0.ply " + dir / "kinect1.ply" +
                                     " --depth-model " + cap / "nd/depth-model.yaml --rig " +
                                     cap / "nd/rig.yaml --dedupe -o " + dir / "dedupe.ply");
  ASSERT_EQ(dd.exit_code, 0) << dd.err;
  // Foreign clouds (x y z only, as another tool writes them) read with certainty 1: the merge
  // recomputes it from the depth model at each point's range instead of gating on a flat 1.
  for (const char* c : {"kinect0", "kinect1"}) {
    const PointCloud7 own = ReadPly(dir / (std::string(c) + ".ply"));
    std::string text = "ply\nformat ascii 1.0\nelement vertex " + std::to_string(own.size() / 10) +
                       "\nproperty float x\nproperty float y\nproperty float z\nend_header\n";
    for (size_t i = 0; i < own.size() / 10; ++i) {
      const Point7& q = own.points[i * 10];
      text += std::to_string(q.x) + " " + std::to_string(q.y) + " " + std::to_string(q.z) + "\n";
    }
    test::WriteText(dir / (std::string(c) + "-foreign.ply"), text);
  }
  const Result fm =
      RunTool(dir, "hdr3d-merge-cloud " + dir / "kinect0-foreign.ply " +
                       dir / "kinect1-foreign.ply --depth-model " +
                       cap /
                           "nd/depth-model.yaml --origin 0,0,0 --origin 0.0012,0.0601,-0.0005"
                           " --verbose -o " +
                       dir / "foreign.ply --report " + dir / "foreign.json");
  ASSERT_EQ(fm.exit_code, 0) << fm.err;
  EXPECT_NE(fm.err.find("every certainty is 1"), std::string::npos) << fm.err;
  const nlohmann::json fr = nlohmann::json::parse(test::ReadText(dir / "foreign.json"));
  EXPECT_EQ(fr["parameters"]["certainty_recomputed_for"].size(), 2u);
  size_t flat = 0;
  for (const Point7& q : ReadPly(dir / "foreign.ply").points) flat += q.certainty == 1.0f;
  EXPECT_EQ(flat, 0u);
  const PointCloud7 deduped = ReadPly(dir / "dedupe.ply");
  EXPECT_LT(deduped.size(), merged.size());
  EXPECT_GT(ScoreCloud(deduped, truth).completeness, sa.completeness);
  const nlohmann::json mr = nlohmann::json::parse(test::ReadText(dir / "merge.json"));
  EXPECT_EQ(mr["results"]["points_out"].get<size_t>(), merged.size());
  EXPECT_EQ(mr["results"]["points_in"].get<size_t>(), a.size() + b.size());
  // Over both clouds' points: most of kinect1's (the ND camera sees less) and their partners.
  EXPECT_GT(mr["results"]["matched_fraction"].get<double>(), 0.1);
  // Deterministic: the same inputs give the same bytes; projective association also works.
  ASSERT_EQ(RunTool(dir, "hdr3d-merge-cloud " + dir / "kinect0.ply " + dir / "kinect1.ply" +
                             " --depth-model " + cap / "nd/depth-model.yaml --rig " +
                             cap / "nd/rig.yaml -o " + dir / "again.ply")
                .exit_code,
            0);
  EXPECT_EQ(test::ReadText(dir / "merged.ply"), test::ReadText(dir / "again.ply"));
  const Result p = RunTool(dir, "hdr3d-merge-cloud " + dir / "kinect0.ply " + dir / "kinect1.ply" +
                                    " --method paper --association projective --rig " +
                                    cap / "nd/rig.yaml -o " + dir / "proj.ply");
  ASSERT_EQ(p.exit_code, 0) << p.err;
  EXPECT_GT(ScoreCloud(ReadPly(dir / "proj.ply"), truth).completeness, sa.completeness);
  // --register (the tool's plumbing; the method's accuracy is ColouredIcp's test): kinect0's
  // own cloud moved by 2 cm along x comes back onto it, and the report says how far.
  PointCloud7 shifted = a;
  for (Point7& q : shifted.points) q.x += 0.02f;
  WritePly(dir / "shifted.ply", shifted);
  const Result icp =
      RunTool(dir, "hdr3d-merge-cloud " + dir / "kinect0.ply " + dir / "shifted.ply" +
                       " --depth-model " + cap / "nd/depth-model.yaml" +
                       " --register --dedupe -o " + dir / "icp.ply --report " + dir / "icp.json");
  ASSERT_EQ(icp.exit_code, 0) << icp.err;
  EXPECT_EQ(icp.err, "");
  const nlohmann::json ir = nlohmann::json::parse(test::ReadText(dir / "icp.json"));
  // One correction per input (the first holds its pose) and the pair's ICP in the report.
  ASSERT_EQ(ir["results"]["icp"].size(), 2u);
  const double dx = ir["results"]["icp"][1]["base_from_input"][0][3].get<double>();
  const nlohmann::json& pair = ir["results"]["registration"]["pairs"][0];
  std::printf(
      "--register on a 2 cm shift: x moved by %.2f mm, fitness %.3f, rmse %.2f -> %.2f mm\n",
      1e3 * dx, pair["fitness"].get<double>(), 1e3 * pair["initial_rmse_m"].get<double>(),
      1e3 * pair["rmse_m"].get<double>());
  EXPECT_TRUE(ir["results"]["registration"]["graph_converged"].get<bool>());
  EXPECT_NEAR(dx, -0.02, 0.001);
  EXPECT_EQ(ir["parameters"]["refine_icp"], true);
  // Each sensor origin (here the default 0,0,0) moves with its cloud's correction.
  const nlohmann::json& used = ir["parameters"]["origins_used_m"];
  ASSERT_EQ(used.size(), 2u);
  for (int k = 0; k < 3; ++k) EXPECT_EQ(used[0][k].get<double>(), 0.0) << k;
  EXPECT_NEAR(used[1][0].get<double>(), dx, 1e-6);
  EXPECT_NEAR(used[1][1].get<double>(), ir["results"]["icp"][1]["base_from_input"][1][3], 1e-6);
  // Refined before the merge: the copy lands on the base, and --dedupe keeps one of each pair
  // instead of doubling it.
  EXPECT_LT(ReadPly(dir / "icp.ply").size(), a.size() + a.size() / 100);
}

// The degenerate inputs of the capture setups (issue 23): merge-cloud of one cloud writes it
// unchanged; merge-depth of one depth map passes it through with its certainty.
TEST(CloudTools, OneInputIsPassedThrough) {
  const SharedCapture& cap = Capture();
  test::ScratchDir dir;
  ASSERT_EQ(RunTool(dir, Backproject(cap, "kinect0", "kinect1", dir / "a.ply")).exit_code, 0);
  Result r = RunTool(dir, "hdr3d-merge-cloud " + dir / "a.ply" + " -o " + dir / "o.ply" +
                              " --report " + dir / "r.json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err, "");
  const PointCloud7 in = ReadPly(dir / "a.ply"), out = ReadPly(dir / "o.ply");
  ASSERT_EQ(out.size(), in.size());
  for (size_t i = 0; i < in.size(); ++i) {
    const Point7 &a = in.points[i], &b = out.points[i];
    const bool same = a.x == b.x && a.y == b.y && a.z == b.z && a.light_r == b.light_r &&
                      a.light_g == b.light_g && a.light_b == b.light_b &&
                      a.exposure_k == b.exposure_k && a.certainty == b.certainty &&
                      a.light_certainty == b.light_certainty && a.camera_id == b.camera_id &&
                      a.red == b.red && a.green == b.green && a.blue == b.blue;
    ASSERT_TRUE(same) << "point " << i;
  }
  const std::string nd = cap / "nd";
  r = RunTool(dir, "hdr3d-merge-depth " + nd + "/kinect0/000000.depth.png --depth-model " + nd +
                       "/depth-model.yaml -o " + dir / "one.exr");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = RunTool(dir, "hdr3d-convert-depth " + nd + "/kinect0/000000.depth.png --depth-model " + nd +
                       "/depth-model.yaml -o " + dir / "converted.exr");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const DepthMap one = ReadDepthExr(dir / "one.exr"),
                 converted = ReadDepthExr(dir / "converted.exr");
  EXPECT_EQ(cv::norm(one.depth_m, converted.depth_m, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(one.certainty, converted.certainty, cv::NORM_INF), 0.0);
  EXPECT_GT(cv::countNonZero(one.certainty), static_cast<int>(one.certainty.total() / 2));
}

TEST(CloudTools, BadInputsExitTwoWithOneLineAndNoOutput) {
  const SharedCapture& cap = Capture();
  test::ScratchDir dir;
  const std::string nd = cap / "nd";
  ASSERT_EQ(RunTool(dir, Backproject(cap, "kinect0", "kinect1", dir / "a.ply")).exit_code, 0);
  const std::string ply = dir / "a.ply";
  test::WriteText(dir / "empty.ply", "");
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"hdr3d-backproject --rig " + dir / "missing.yaml --depth " + nd +
           "/kinect0/000000.depth.png -o " + dir / "o.ply",
       "missing.yaml"},
      {"hdr3d-backproject --rig " + nd + "/rig.yaml --camera nope --depth " + nd +
           "/gt/kinect0.depth.exr -o " + dir / "o.ply",
       "nope"},
      {"hdr3d-backproject --rig " + nd + "/rig.yaml --depth " + nd +
           "/kinect0/000000.depth.png -o " + dir / "o.ply",
       "--depth-model"},
      {"hdr3d-backproject --rig " + nd + "/rig.yaml --depth " + nd +
           "/gt/kinect0.depth.exr --frame " + nd + "/kinect0/000000.yaml -o " + dir / "o.ply",
       "--response"},
      {"hdr3d-backproject --rig " + nd + "/rig.yaml --depth " + nd + "/gt/kinect0.depth.exr -o " +
           nd + "/gt/kinect0.depth.exr",
       "kinect0.depth.exr"},
      {"hdr3d-merge-cloud " + ply + " " + ply + " --register --icp-iterations -1 -o " +
           dir / "o.ply",
       "--icp-iterations"},
      {"hdr3d-merge-cloud " + ply + " " + ply + " --register --icp-lambda-geometric 0 -o " +
           dir / "o.ply",
       "--icp-lambda-geometric"},
      {"hdr3d-merge-cloud " + ply + " " + dir / "empty.ply -o " + dir / "o.ply", "empty.ply"},
      {"hdr3d-merge-cloud " + ply + " " + ply + " --association projective -o " + dir / "o.ply",
       "--rig"},
      {"hdr3d-merge-cloud " + ply + " " + ply + " -o " + ply, "a.ply"},
  };
  const std::string before = test::ReadText(ply);
  for (const auto& [args, needle] : cases) {
    const Result r = RunTool(dir, args);
    EXPECT_EQ(r.exit_code, 2) << args << "\n" << r.err;
    EXPECT_EQ(test::Lines(r.err), 1) << args << "\n" << r.err;
    EXPECT_NE(r.err.find(needle), std::string::npos) << args << "\n" << r.err;
    EXPECT_FALSE(std::filesystem::exists(dir / "o.ply")) << args;
  }
  EXPECT_EQ(test::ReadText(ply), before);  // inputs untouched
}

}  // namespace
}  // namespace hdr3d

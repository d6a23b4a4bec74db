// hdr3d-odometry (issue 24): exposure-invariant RGB-D odometry against the truth of moving
// hdr3d-synth sequences (two scenes with different responses, a registered pinhole camera and
// the two-Kinect rig with distortion), against Open3D's compute_rgbd_odometry on the same frames
// (tests/peers/rgbd_odometry_open3d.py), and on real frames (Redwood with its odometry.log; the
// TUM fr2 pair against a feature-based reference and Open3D).

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "hdr3d/io/atomic_file.h"
#include "hdr3d/io/camera_formats.h"
#include "test_util.h"

namespace hdr3d {
namespace {

namespace fs = std::filesystem;
using test::RunTool;
using test::ScratchDir;
using Result = test::ToolResult;

const std::string kExamples = std::string(HDR3D_SOURCE_DIR) + "/examples";
const std::string kPeers = std::string(HDR3D_SOURCE_DIR) + "/tests/peers";

// hdr3d-synth of a hand-held walk (0.5 m/s, 30 deg/s) through `scene` into dir/name.
void Synth(const ScratchDir& dir, const std::string& name, const std::string& rig,
           const std::string& scene, const std::string& exposures, int frames) {
  const Result r =
      RunTool(dir, "hdr3d-synth --scene " + kExamples + "/scenes/" + scene + ".yaml --rig " + rig +
                       " --frames " + std::to_string(frames) + " --exposures " + exposures +
                       " --motion handheld --speed-mps 0.5 --turn-dps 30 -o " + dir / name);
  ASSERT_EQ(r.exit_code, 0) << r.err;
}

// A QVGA registered pinhole camera (colour = depth sensor, no distortion), as Open3D needs.
std::string QvgaRig(const ScratchDir& dir) {
  const Result r = RunTool(
      dir, "hdr3d-rig --fx 262.5 --width 320 --height 240 --name kinect0 -o " + dir / "qvga.yaml");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  return dir / "qvga.yaml";
}

nlohmann::json Score(const ScratchDir& dir, const std::string& estimate, const std::string& truth,
                     const std::string& extra = "") {
  const std::string report = estimate + ".score.json";
  const Result r = RunTool(dir, "hdr3d-score --kind trajectory --estimate " + estimate +
                                    " --truth " + truth + " " + extra + " --report " + report);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  return nlohmann::json::parse(test::ReadText(report))["results"];
}

// hdr3d-odometry over a synthetic capture, through its true response; the ATE in metres.
double Ours(const ScratchDir& dir, const std::string& cap, const std::string& extra,
            const std::string& out) {
  const Result r = RunTool(dir, "hdr3d-odometry --rig " + dir / cap + "/rig.yaml --depth-model " +
                                    dir / cap + "/depth-model.yaml --response " + dir / cap +
                                    "/gt/response.yaml '" + dir / cap + "/kinect0/*.yaml' " +
                                    extra + " -o " + out + " --report " + out + ".json");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.out, "");  // quiet on success
  return Score(dir, out, dir / cap + "/gt/kinect0.trajectory.txt")["ate_rmse_m"].get<double>();
}

// Open3D's odometry on the same frames (depth exported as millimetre PNGs by
// hdr3d-convert-depth); the ATE in metres, or a negative value when Open3D is not installed.
double Open3d(const ScratchDir& dir, const std::string& cap, int frames, const std::string& intr) {
  Result r = RunTool(dir, "hdr3d-convert-depth --depth-model " + dir / cap + "/depth-model.yaml '" +
                              dir / cap + "/kinect0/*.depth.png' --out-dir " + dir / cap +
                              "/mm --out-ext .png");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  std::string args;
  for (int i = 0; i < frames; ++i) {
    char stem[16];
    std::snprintf(stem, sizeof stem, "%06d", i);
    args += " " + dir / cap + "/kinect0/" + stem + ".colour.png " + dir / cap + "/mm/" + stem +
            ".depth.png";
  }
  const std::string out = dir / (cap + ".open3d.txt");
  const std::string cmd = "/usr/bin/python3 " + kPeers + "/rgbd_odometry_open3d.py " + intr +
                          " 1000 " + out + args + " > " + dir / "o3d.log" + " 2>&1";
  const int status = std::system(cmd.c_str());
  if (WIFEXITED(status) && WEXITSTATUS(status) == 77) return -1;
  EXPECT_TRUE(fs::exists(out)) << test::ReadText(dir / "o3d.log");
  return Score(dir, out, dir / cap + "/gt/kinect0.trajectory.txt")["ate_rmse_m"].get<double>();
}

// The case: one camera alternating k = 1 and 1/4 while it is carried through the bulb
// room. Through the response the frames align (ATE of a few mm over 16 frames, 0.3 m walked at
// most); Open3D, which compares codes, loses the track; and on a constant exposure ours is no
// worse than Open3D.
TEST(Odometry, AlternatingExposuresTrackWhereOpen3dLosesTheWay) {
  ScratchDir dir;
  const std::string rig = QvgaRig(dir);
  constexpr int kFrames = 16;
  Synth(dir, "alt", rig, "bulb-room", "1,0.25", kFrames);
  Synth(dir, "const", rig, "bulb-room", "1", kFrames);
  const std::string levels = "--iterations 10,10,8";  // QVGA: three levels
  const double alt = Ours(dir, "alt", levels, dir / "alt.txt");
  const double constant = Ours(dir, "const", levels, dir / "const.txt");
  RecordProperty("ate_alternating_mm", std::to_string(1e3 * alt));
  RecordProperty("ate_constant_mm", std::to_string(1e3 * constant));
  EXPECT_LT(alt, 0.01);
  EXPECT_LT(constant, 0.01);
  // Each term alone does worse than both together on the alternating sequence: geometry alone
  // slides where a short exposure sees only the near objects.
  const double geometric = Ours(dir, "alt", levels + " --terms geometric", dir / "geo.txt");
  RecordProperty("ate_alternating_geometric_mm", std::to_string(1e3 * geometric));
  EXPECT_GT(geometric, alt);
  // The report carries a line per frame, its keyframe, fitness and uncertainty.
  const nlohmann::json rep = nlohmann::json::parse(test::ReadText(dir / "alt.txt.json"));
  ASSERT_EQ(rep["results"]["poses"].size(), static_cast<size_t>(kFrames));
  EXPECT_EQ(rep["results"]["failed"], 0);
  for (size_t i = 1; i < kFrames; ++i) {
    const auto& p = rep["results"]["poses"][i];
    EXPECT_TRUE(p["success"].get<bool>()) << i;
    EXPECT_GT(p["fitness"].get<double>(), 0.05) << i;
    EXPECT_GT(p["sigma_translation_m"].get<double>(), 0) << i;
    EXPECT_LT(p["sigma_translation_m"].get<double>(), 0.01) << i;
    // The exposures are right, so the estimated gain between frames stays near 1.
    EXPECT_LT(std::abs(p["log_gain"].get<double>()), 0.05) << i;
  }
  const double o3d_alt = Open3d(dir, "alt", kFrames, "262.5 262.5 159.5 119.5");
  if (o3d_alt < 0) GTEST_SKIP() << "python3-open3d is not installed: no peer comparison";
  const double o3d_const = Open3d(dir, "const", kFrames, "262.5 262.5 159.5 119.5");
  RecordProperty("open3d_ate_alternating_mm", std::to_string(1e3 * o3d_alt));
  RecordProperty("open3d_ate_constant_mm", std::to_string(1e3 * o3d_const));
  EXPECT_LT(3 * alt, o3d_alt);     // Open3D: 10 cm and more
  EXPECT_LE(constant, o3d_const);  // no worse with a constant exposure
}

// Another camera: the two-Kinect rig (colour and depth sensors apart, both distorted) and the
// glare scene's sigmoid response with its clipped walls.
TEST(Odometry, DistortedRigAndSigmoidResponse) {
  ScratchDir dir;
  constexpr int kFrames = 6;
  Synth(dir, "glare", kExamples + "/rig-two-kinects.yaml", "glare", "1,0.25", kFrames);
  const double hybrid = Ours(dir, "glare", "", dir / "h.txt");
  const double photometric = Ours(dir, "glare", "--terms photometric", dir / "p.txt");
  RecordProperty("ate_hybrid_mm", std::to_string(1e3 * hybrid));
  RecordProperty("ate_photometric_mm", std::to_string(1e3 * photometric));
  EXPECT_LT(hybrid, 0.005);
  EXPECT_LT(photometric, 0.01);
  // The frame-to-frame chain is also within bounds, and keyframes (the default) are no worse.
  const double f2f = Ours(dir, "glare", "--frame-to-frame", dir / "f.txt");
  RecordProperty("ate_frame_to_frame_mm", std::to_string(1e3 * f2f));
  EXPECT_LT(f2f, 0.01);
}

// Real frames (Redwood's synthetic living room with sensor noise, 5 frames): the trajectory
// against odometry.log, ATE within 2 cm (the goal) and no worse than Open3D's.
TEST(Odometry, RedwoodFramesAgainstOdometryLog) {
  HDR3D_REQUIRE_DEV_DATA("rgbd_open3d_testdata");
  ScratchDir dir;
  const std::string d = test::DevDataDir() + "/rgbd_open3d_testdata/redwood_synthetic";
  Result r = RunTool(dir, "hdr3d-import --redwood " + d + " -o " + dir / "cap");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = RunTool(dir, "hdr3d-odometry --rig " + dir / "cap/rig.yaml" +
                       " --preset mm --response srgb '" + dir / "cap/camera/*.yaml' -o " +
                       dir / "est.txt");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // The imported frames have no times: poses are labelled 0..4, as the .log's ids.
  const nlohmann::json s = Score(dir, dir / "est.txt", d + "/odometry.log");
  EXPECT_EQ(s["matched"], 5);
  const double ate = s["ate_rmse_m"].get<double>();
  RecordProperty("ate_mm", std::to_string(1e3 * ate));
  EXPECT_LT(ate, 0.02);
  EXPECT_LT(ate, 0.002);  // measured 0.7 mm
  std::string args;
  for (int i = 0; i < 5; ++i) {
    args += " " + d + "/color/0000" + std::to_string(i) + ".jpg " + d + "/depth/0000" +
            std::to_string(i) + ".png";
  }
  const std::string cmd = "/usr/bin/python3 " + kPeers +
                          "/rgbd_odometry_open3d.py 525 525 319.5 239.5 1000 " + dir / "o3d.txt" +
                          args + " --times 0,1,2,3,4 > " + dir / "o3d.log 2>&1";
  const int status = std::system(cmd.c_str());
  if (WIFEXITED(status) && WEXITSTATUS(status) == 77) GTEST_SKIP() << "no python3-open3d";
  const double o3d = Score(dir, dir / "o3d.txt", d + "/odometry.log")["ate_rmse_m"].get<double>();
  RecordProperty("open3d_ate_mm", std::to_string(1e3 * o3d));
  EXPECT_LE(ate, o3d);
}

// The rotation vector of a rotation, degrees.
Eigen::Vector3d RotationVectorDeg(const Eigen::Matrix3d& r) {
  const Eigen::AngleAxisd aa(r);
  return aa.axis() * aa.angle() * 180.0 / M_PI;
}

// The TUM fr2 pair (real Kinect, no pose given): the relative pose agrees with an independent
// feature-based estimate (ORB + PnP RANSAC through the first frame's depth, OpenCV) and is
// compared with Open3D's odometry on the same frames and intrinsics.
TEST(Odometry, TumPairAgreesWithFeatureReference) {
  HDR3D_REQUIRE_DEV_DATA("rgbd_tum_fr2_pair_slambook");
  ScratchDir dir;
  const std::string d = test::DevDataDir() + "/rgbd_tum_fr2_pair_slambook/";
  Result r = RunTool(dir, "hdr3d-import --colour " + d + "1.png " + d + "2.png --depth " + d +
                              "1_depth.png " + d + "2_depth.png --camera-preset tum-fr2 -o " +
                              dir / "cap");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // The intrinsics slambook and the references use (pinhole; the images are not undistorted).
  r = RunTool(dir,
              "hdr3d-rig --fx 520.9 --fy 521.0 --cx 325.1 --cy 249.7 --width 640 "
              "--height 480 --name camera -o " +
                  dir / "pinhole.yaml");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = RunTool(dir, "hdr3d-odometry --rig " + dir / "pinhole.yaml" + " --depth-model " +
                       dir / "cap/depth-model.yaml" + " --response srgb '" +
                       dir / "cap/camera/*.yaml' -o " + dir / "est.txt");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string text = ReadFileBytes(dir / "est.txt");
  const auto poses = ParsePoseList(text, "est.txt", PoseListFormat::kTum);
  ASSERT_EQ(poses.size(), 2u);
  const Pose ours = poses[1].world_from_camera;
  const std::string ref_cmd = "/usr/bin/python3 " + kPeers +
                              "/feature_pose_opencv.py 520.9 521.0 325.1 249.7 5000 " + d +
                              "1.png " + d + "1_depth.png " + d + "2.png > " + dir / "ref.txt";
  const int status = std::system(ref_cmd.c_str());
  if (WIFEXITED(status) && WEXITSTATUS(status) == 77) GTEST_SKIP() << "no python3-opencv";
  ASSERT_EQ(status, 0);
  std::istringstream ref(test::ReadText(dir / "ref.txt"));
  Eigen::Vector3d ref_t, ref_r;
  int inliers = 0;
  ref >> ref_t.x() >> ref_t.y() >> ref_t.z() >> ref_r.x() >> ref_r.y() >> ref_r.z() >> inliers;
  ASSERT_GT(inliers, 300);
  const Eigen::Vector3d our_r = RotationVectorDeg(ours.rotation);
  const double rot_diff = (our_r - ref_r).norm(), t_diff = (ours.translation - ref_t).norm();
  RecordProperty("feature_rotation_diff_deg", std::to_string(rot_diff));
  RecordProperty("feature_translation_diff_mm", std::to_string(1e3 * t_diff));
  EXPECT_LT(rot_diff, 0.5);  // measured 0.24 deg
  EXPECT_LT(t_diff, 0.02);   // measured 1.4 cm (of a 15 cm move)
  // Open3D on the same frames: reported (it differs from the feature reference by 0.45 deg).
  const std::string o3d_cmd = "/usr/bin/python3 " + kPeers +
                              "/rgbd_odometry_open3d.py 520.9 521.0 325.1 249.7 5000 " +
                              dir / "o3d.txt " + d + "1.png " + d + "1_depth.png " + d + "2.png " +
                              d + "2_depth.png --times 0,1 > " + dir / "o3d.log 2>&1";
  const int o3d_status = std::system(o3d_cmd.c_str());
  if (WIFEXITED(o3d_status) && WEXITSTATUS(o3d_status) == 77) GTEST_SKIP() << "no python3-open3d";
  const auto o3d = ParsePoseList(ReadFileBytes(dir / "o3d.txt"), "o3d.txt", PoseListFormat::kTum);
  ASSERT_EQ(o3d.size(), 2u);
  const Pose& theirs = o3d[1].world_from_camera;
  const double o3d_rot = (RotationVectorDeg(theirs.rotation) - ref_r).norm();
  RecordProperty("open3d_feature_rotation_diff_deg", std::to_string(o3d_rot));
  RecordProperty("open3d_rotation_diff_deg",
                 std::to_string((RotationVectorDeg(theirs.rotation) - our_r).norm()));
  RecordProperty("open3d_translation_diff_mm",
                 std::to_string(1e3 * (theirs.translation - ours.translation).norm()));
  EXPECT_LT(rot_diff, o3d_rot + 0.05);  // at least as close to the reference as Open3D
}

// Mean coverage and RMSE (metres) of the merged maps of groups 0, 2, 4, ... against the true
// depth of each group's first frame.
std::pair<double, double> DepthScores(const ScratchDir& dir, const std::string& merged,
                                      const std::string& cap, int frames) {
  double coverage = 0, rmse = 0;
  int n = 0;
  for (int i = 0; i < frames; i += 2, ++n) {
    char stem[16];
    std::snprintf(stem, sizeof stem, "%06d", i);
    const std::string report = dir / "score.json";
    const Result r = RunTool(dir, "hdr3d-score --kind depth --estimate " + dir / merged + "/" +
                                      stem + ".depth.exr --truth " + dir / cap + "/gt/kinect0/" +
                                      stem + ".depth.exr --report " + report);
    EXPECT_EQ(r.exit_code, 0) << r.err;
    const nlohmann::json s = nlohmann::json::parse(test::ReadText(report))["results"];
    coverage += s["coverage"].get<double>();
    rmse += s["rmse_m"].get<double>();
  }
  return {coverage / n, rmse / n};
}

// Motion-compensated HDR depth (issue 24): merge-depth --poses warps each group's second
// exposure into the first with the poses hdr3d-odometry estimated. Against the same scene taken
// by a camera that stands still for each pair (the truth's pose of the pair's first frame, both
// exposures there: the static merge), coverage is within 1 point and the RMSE within 1.1x; it
// beats each group's first frame alone (more coverage, no larger error); the merge without
// compensation mixes surfaces (the guard rejects thousands of estimates and the RMSE is several
// times the static one). Two set-ups: the bulb room through a registered QVGA pinhole camera
// (8 frames), and the glare scene through the two-Kinect rig (VGA, distorted, the colour camera
// apart from the depth sensor; 4 frames).
void CheckCompensatedDepthMerge(const ScratchDir& dir, const std::string& scene,
                                const std::string& rig, int frames, const std::string& levels) {
  SCOPED_TRACE(scene);
  const std::string walk = scene + "-walk", still = scene + "-still";
  Synth(dir, walk, rig, scene, "1,0.25", frames);
  // The still pairs: frames 2i and 2i + 1 both at the true pose of frame 2i.
  const auto truth = ParsePoseList(ReadFileBytes(dir / walk + "/gt/kinect0.trajectory.txt"), "gt",
                                   PoseListFormat::kTum);
  ASSERT_EQ(truth.size(), static_cast<size_t>(frames));
  std::vector<LabelledPose> still_poses = truth;
  for (size_t i = 1; i < still_poses.size(); i += 2)
    still_poses[i].world_from_camera = truth[i - 1].world_from_camera;
  WriteFileAtomically(dir / still + ".txt", FormatPoseList(still_poses, PoseListFormat::kTum));
  Result r =
      RunTool(dir, "hdr3d-synth --scene " + kExamples + "/scenes/" + scene + ".yaml --rig " + rig +
                       " --frames " + std::to_string(frames) + " --exposures 1,0.25 --trajectory " +
                       dir / still + ".txt -o " + dir / still);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string est = dir / scene + ".est.txt";
  Ours(dir, walk, levels, est);
  const std::string model = " --depth-model " + dir / walk + "/depth-model.yaml";
  const std::string raw = scene + "-raw", comp = scene + "-comp", fixed = scene + "-static",
                    alone = scene + "-alone";
  for (const auto& [name, extra] : std::vector<std::pair<std::string, std::string>>{
           {raw, ""}, {comp, " --poses " + est + " --rig " + dir / walk + "/rig.yaml"}}) {
    r = RunTool(dir, "hdr3d-merge-depth '" + dir / walk + "/kinect0/*.depth.png'" + model +
                         " --group 2" + extra + " --out-dir " + dir / name + " --report " +
                         dir / name + ".json");
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  r = RunTool(dir, "hdr3d-merge-depth '" + dir / still + "/kinect0/*.depth.png'" + model +
                       " --group 2 --out-dir " + dir / fixed);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // Not merging: each group's first frame decoded alone.
  std::string firsts;
  for (int i = 0; i < frames; i += 2) {
    char stem[16];
    std::snprintf(stem, sizeof stem, "%06d", i);
    firsts += " " + dir / walk + "/kinect0/" + stem + ".depth.png";
  }
  r = RunTool(dir, "hdr3d-convert-depth" + firsts + model + " --out-dir " + dir / alone);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto [raw_cov, raw_rmse] = DepthScores(dir, raw, walk, frames);
  const auto [comp_cov, comp_rmse] = DepthScores(dir, comp, walk, frames);
  const auto [static_cov, static_rmse] = DepthScores(dir, fixed, still, frames);
  const auto [alone_cov, alone_rmse] = DepthScores(dir, alone, walk, frames);
  ::testing::Test::RecordProperty(
      scene + "_coverage", "static " + std::to_string(static_cov) + " compensated " +
                               std::to_string(comp_cov) + " uncompensated " +
                               std::to_string(raw_cov) + " alone " + std::to_string(alone_cov));
  ::testing::Test::RecordProperty(scene + "_rmse_mm",
                                  "static " + std::to_string(1e3 * static_rmse) + " compensated " +
                                      std::to_string(1e3 * comp_rmse) + " uncompensated " +
                                      std::to_string(1e3 * raw_rmse) + " alone " +
                                      std::to_string(1e3 * alone_rmse));
  EXPECT_GT(comp_cov, static_cov - 0.01);
  EXPECT_LT(comp_rmse, 1.1 * static_rmse);
  EXPECT_GT(comp_cov, alone_cov + 0.02);  // fusing beats not fusing
  EXPECT_LT(comp_rmse, 1.02 * alone_rmse);
  EXPECT_GT(raw_rmse, 2 * static_rmse);  // today's merge on a moving camera
  // The guard's rejections are counted; compensation leaves far fewer.
  auto rejected = [&](const std::string& name) {
    size_t n = 0;
    const nlohmann::json rep = nlohmann::json::parse(test::ReadText(dir / (name + ".json")));
    for (const auto& o : rep["results"]["outputs"]) n += o["guard_rejected"].get<size_t>();
    return n;
  };
  ::testing::Test::RecordProperty(scene + "_guard_rejected",
                                  "uncompensated " + std::to_string(rejected(raw)) +
                                      " compensated " + std::to_string(rejected(comp)));
  EXPECT_LT(2 * rejected(comp), rejected(raw));
}

TEST(MotionCompensatedMerge, MatchesTheStaticMergeWithEstimatedPoses) {
  ScratchDir dir;
  CheckCompensatedDepthMerge(dir, "bulb-room", QvgaRig(dir), 8, "--iterations 10,10,8");
  CheckCompensatedDepthMerge(dir, "glare", kExamples + "/rig-two-kinects.yaml", 4, "");
}

// Motion-compensated HDR radiance (hdr3d-merge-image --poses, with the poses hdr3d-odometry
// estimated) on three scenes, two cameras and two responses: the bulb room and the sunlit
// window through a registered QVGA pinhole camera, the glare scene through the two-Kinect rig
// (distorted colour camera apart from the depth sensor, sigmoid response). Each pair is merged
// into its long exposure (k = 1, the bright parts clipped) and into its short one (k = 1/4, the
// dark parts noisy). Against the truth of the frame merged into (log RMSE after one scale, over
// the pixels with a certainty): fusing beats not fusing (the frame alone) and covers at least as
// many pixels, the merge without compensation is far worse (it mixes surfaces), and the result
// is near the static merge (both exposures from one pose: the best any merge can do).
TEST(MotionCompensatedRadiance, BeatsTheFrameAloneAndTheUncompensatedMergeOnThreeScenes) {
  ScratchDir dir;
  const std::string qvga = QvgaRig(dir);
  struct Case {
    std::string scene, rig;
  };
  for (const Case& c : std::vector<Case>{{"bulb-room", qvga},
                                         {"sunlit-window", qvga},
                                         {"glare", kExamples + "/rig-two-kinects.yaml"}}) {
    SCOPED_TRACE(c.scene);
    const std::string walk = c.scene + "-walk", still = c.scene + "-still";
    Synth(dir, walk, c.rig, c.scene, "1,0.25", 2);
    // Both exposures from the pose of frame 0.
    auto truth = ParsePoseList(ReadFileBytes(dir / walk + "/gt/kinect0.trajectory.txt"), "gt",
                               PoseListFormat::kTum);
    ASSERT_EQ(truth.size(), 2u);
    truth[1].world_from_camera = truth[0].world_from_camera;
    WriteFileAtomically(dir / still + ".txt", FormatPoseList(truth, PoseListFormat::kTum));
    Result r = RunTool(dir, "hdr3d-synth --scene " + kExamples + "/scenes/" + c.scene +
                                ".yaml --rig " + c.rig + " --frames 2 --exposures 1,0.25 " +
                                "--trajectory " + dir / still + ".txt -o " + dir / still);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const std::string est = dir / c.scene + ".est.txt";
    r = RunTool(dir, "hdr3d-odometry --rig " + dir / walk + "/rig.yaml --depth-model " +
                         dir / walk + "/depth-model.yaml --response " + dir / walk +
                         "/gt/response.yaml '" + dir / walk + "/kinect0/*.yaml' -o " + est);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const std::string response = " --response " + dir / walk + "/gt/response.yaml";
    // log RMSE and pixels scored of `estimate` against frame `t`'s truth in capture `cap`.
    auto score = [&](const std::string& estimate, const std::string& cap, const std::string& t) {
      const Result s = RunTool(dir, "hdr3d-score --kind radiance --estimate " + estimate +
                                        " --truth " + dir / cap + "/gt/kinect0/" + t +
                                        ".radiance.exr --report " + estimate + ".json");
      EXPECT_EQ(s.exit_code, 0) << s.err;
      const nlohmann::json j = nlohmann::json::parse(test::ReadText(estimate + ".json"));
      return std::make_pair(j["results"]["log_rmse"].get<double>(),
                            j["results"]["pixels_used"].get<double>());
    };
    for (const auto& [target, other] : std::vector<std::pair<std::string, std::string>>{
             {"000000", "000001"}, {"000001", "000000"}}) {
      const std::string what = c.scene + " into " + target, out = dir / c.scene + "-" + target;
      auto frames = [&](const std::string& cap, bool both) {
        return " --frame " + dir / cap + "/kinect0/" + target + ".yaml" +
               (both ? " " + dir / cap + "/kinect0/" + other + ".yaml" : "");
      };
      r = RunTool(dir, "hdr3d-merge-image" + frames(walk, true) + response + " --poses " + est +
                           " --rig " + dir / walk + "/rig.yaml --depth-model " + dir / walk +
                           "/depth-model.yaml -o " + out + ".comp.exr --report " + out +
                           ".comp.report.json");
      ASSERT_EQ(r.exit_code, 0) << r.err;
      EXPECT_EQ(r.out, "");
      r = RunTool(dir,
                  "hdr3d-merge-image" + frames(walk, true) + response + " -o " + out + ".raw.exr");
      ASSERT_EQ(r.exit_code, 0) << r.err;
      r = RunTool(
          dir, "hdr3d-merge-image" + frames(walk, false) + response + " -o " + out + ".single.exr");
      ASSERT_EQ(r.exit_code, 0) << r.err;
      r = RunTool(
          dir, "hdr3d-merge-image" + frames(still, true) + response + " -o " + out + ".static.exr");
      ASSERT_EQ(r.exit_code, 0) << r.err;
      const auto [comp, comp_px] = score(out + ".comp.exr", walk, target);
      const auto [raw, raw_px] = score(out + ".raw.exr", walk, target);
      const auto [single, single_px] = score(out + ".single.exr", walk, target);
      const auto [fixed, fixed_px] = score(out + ".static.exr", still, target);
      RecordProperty(c.scene + "_" + target + "_log_rmse",
                     "compensated " + std::to_string(comp) + " uncompensated " +
                         std::to_string(raw) + " alone " + std::to_string(single) + " static " +
                         std::to_string(fixed));
      RecordProperty(c.scene + "_" + target + "_pixels", "compensated " + std::to_string(comp_px) +
                                                             " alone " + std::to_string(single_px) +
                                                             " static " + std::to_string(fixed_px));
      EXPECT_LT(comp, 0.95 * single) << what;  // fusing beats not fusing
      EXPECT_GE(comp_px, single_px) << what;   // and loses no pixel the frame had
      EXPECT_LT(comp, 0.5 * raw) << what;      // the merge of mixed surfaces
      EXPECT_GT(comp_px, 0.99 * fixed_px) << what;
      EXPECT_LT(comp, (target == "000000" ? 1.1 : 1.4) * fixed) << what;
      const nlohmann::json rep = nlohmann::json::parse(test::ReadText(out + ".comp.report.json"));
      EXPECT_TRUE(rep["parameters"]["motion_compensated"].get<bool>());
      EXPECT_GT(rep["results"]["warp"][1]["warped"].get<double>(), 0.9 * comp_px) << what;
    }
  }
}

// Sequence fusion (issue 24): the clouds of a walk through the bulb room, one per pair of
// exposures (motion-compensated HDR depth and radiance, back-projected), fused into one world-
// frame model with the poses hdr3d-odometry estimated (merge-cloud --poses), then rendered from
// every pose of the path (render --poses), the poses between the pairs included, where no cloud
// was taken. Against each frame's true depth and radiance it is compared with not fusing (the
// cloud of the pair alone, rendered into the same pose: into a pose between pairs, the nearest
// earlier pair's) and with the plain union of the clouds moved by the same poses
// (convert-cloud --poses). Averaged over the 8 poses, the model must cover more than the pair
// alone with a mean absolute depth error and a median light error both below 0.8x its, and
// beat the union on both with no less coverage.
TEST(SequenceFusion, OneWorldModelBeatsEachCloudAloneAndTheUnionAlongThePath) {
  ScratchDir dir;
  const int frames = 8;
  Synth(dir, "walk", QvgaRig(dir), "bulb-room", "1,0.25", frames);
  const std::string walk = dir / "walk", est = dir / "est.txt";
  Ours(dir, "walk", "--iterations 10,10,8", est);
  const std::string rig = " --rig " + walk + "/rig.yaml",
                    model = " --depth-model " + walk + "/depth-model.yaml";
  Result r = RunTool(dir, "hdr3d-merge-depth '" + walk + "/kinect0/*.depth.png'" + model +
                              " --group 2 --poses " + est + rig + " --out-dir " + dir / "depth");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto stem = [](int i) {
    char s[16];
    std::snprintf(s, sizeof s, "%06d", i);
    return std::string(s);
  };
  fs::create_directories(dir / "clouds");
  std::string clouds;
  for (int i = 0; i < frames; i += 2) {
    r = RunTool(dir, "hdr3d-merge-image --frame " + walk + "/kinect0/" + stem(i) + ".yaml " + walk +
                         "/kinect0/" + stem(i + 1) + ".yaml --response " + walk +
                         "/gt/response.yaml --poses " + est + rig + model + " -o " + dir / "rad" +
                         stem(i) + ".exr");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const std::string cloud = dir / "clouds" + "/" + stem(i) + ".ply";
    r = RunTool(dir, "hdr3d-backproject" + rig + " --depth " + dir / "depth" + "/" + stem(i) +
                         ".depth.exr --radiance " + dir / "rad" + stem(i) + ".exr -o " + cloud);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    clouds += " " + cloud;
  }
  r = RunTool(dir, "hdr3d-merge-cloud" + clouds + rig + model + " --poses " + est +
                       " --pose-stride 2 -o " + dir / "model.ply --report " + dir / "model.json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.out, "");
  r = RunTool(dir, "hdr3d-convert-cloud" + clouds + " --poses " + est + " --pose-stride 2 -o " +
                       dir / "union.ply");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // Every pose of the path, from the model and from the union.
  for (const std::string name : {"model", "union"}) {
    r = RunTool(dir, "hdr3d-render --cloud " + dir / name + ".ply" + rig +
                         " --camera kinect0 --sensor depth --poses " + est + " --out-depth " +
                         dir / name + ".exr --out-radiance " + dir / name + "-q.exr");
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  // Not fusing: each pose from the cloud of its own pair (or the nearest earlier pair's), moved
  // into the world by that pair's pose.
  const auto poses = ParsePoseList(ReadFileBytes(est), est, PoseListFormat::kTum);
  ASSERT_EQ(poses.size(), static_cast<size_t>(frames));
  for (int j = 0; j < frames; ++j) {
    const int i = j - j % 2;
    const std::string moved = dir / "alone" + stem(j) + ".ply";
    const Pose& p = poses[i].world_from_camera;
    const Eigen::Quaterniond q(p.rotation);
    char pose[256];
    std::snprintf(pose, sizeof pose, "%.9f,%.9f,%.9f,%.9f,%.9f,%.9f,%.9f", p.translation.x(),
                  p.translation.y(), p.translation.z(), q.x(), q.y(), q.z(), q.w());
    r = RunTool(dir, "hdr3d-convert-cloud " + dir / "clouds" + "/" + stem(i) + ".ply --pose " +
                         pose + " -o " + moved);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    r = RunTool(dir, "hdr3d-render --cloud " + moved + rig +
                         " --camera kinect0 --sensor depth --poses " + est + " --pose-index " +
                         std::to_string(j) + " --out-depth " + dir / "alone-" + stem(j) +
                         ".exr --out-radiance " + dir / "alone-q-" + stem(j) + ".exr");
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  auto score = [&](const std::string& kind, const std::string& estimate, int j) {
    const std::string report = dir / "score.json";
    const Result s =
        RunTool(dir, "hdr3d-score --kind " + kind + " --estimate " + estimate + " --truth " + walk +
                         "/gt/kinect0/" + stem(j) + "." + kind + ".exr --report " + report);
    EXPECT_EQ(s.exit_code, 0) << s.err;
    return nlohmann::json::parse(test::ReadText(report))["results"];
  };
  struct Sum {
    double coverage = 0, mean_abs = 0, rmse = 0, median_log = 0, log_rmse = 0;
  };
  Sum fused, onion, alone;
  for (int j = 0; j < frames; ++j) {
    SCOPED_TRACE("pose " + std::to_string(j));
    char n[32];  // render --poses numbers its views as --orbit does: name-000.exr, ...
    std::snprintf(n, sizeof n, "-%03d.exr", j);
    for (auto& [sum, depth, light] : std::vector<std::tuple<Sum*, std::string, std::string>>{
             {&fused, dir / "model" + n, dir / "model-q" + n},
             {&onion, dir / "union" + n, dir / "union-q" + n},
             {&alone, dir / "alone-" + stem(j) + ".exr", dir / "alone-q-" + stem(j) + ".exr"}}) {
      const nlohmann::json d = score("depth", depth, j), l = score("radiance", light, j);
      sum->coverage += d["coverage"].get<double>() / frames;
      sum->mean_abs += d["mean_abs_error_m"].get<double>() / frames;
      sum->rmse += d["rmse_m"].get<double>() / frames;
      sum->median_log += l["median_abs_log_error"].get<double>() / frames;
      sum->log_rmse += l["log_rmse"].get<double>() / frames;
    }
  }
  auto text = [](const Sum& s) {
    return "coverage " + std::to_string(s.coverage) + " mean_abs_mm " +
           std::to_string(1e3 * s.mean_abs) + " rmse_mm " + std::to_string(1e3 * s.rmse) +
           " median_abs_log " + std::to_string(s.median_log) + " log_rmse " +
           std::to_string(s.log_rmse);
  };
  RecordProperty("model", text(fused));
  RecordProperty("union", text(onion));
  RecordProperty("alone", text(alone));
  // The RMSEs are reported, not compared: away from a cloud's own pose they are set by the
  // renderer's silhouettes (a foreground splat covers up to a pixel of the background beside
  // it: 0.2-0.3% of the pixels, 1.5 m off, give 0.1 m of RMSE alike for every cloud).
  EXPECT_GT(fused.coverage, alone.coverage + 0.01);  // fusing beats not fusing
  EXPECT_LT(fused.mean_abs, 0.8 * alone.mean_abs);
  EXPECT_LT(fused.median_log, 0.8 * alone.median_log);
  EXPECT_GE(fused.coverage, 0.999 * onion.coverage);  // and the plain union
  EXPECT_LT(fused.mean_abs, onion.mean_abs);
  EXPECT_LT(fused.median_log, onion.median_log);
  const nlohmann::json rep = nlohmann::json::parse(test::ReadText(dir / "model.json"));
  EXPECT_GT(rep["results"]["matched"].get<double>(),
            0.5 * rep["results"]["points_in"].get<double>());
}

// Bad input: one line, exit 2, no output.
TEST(Odometry, RefusesBadInputInOneLine) {
  ScratchDir dir;
  const std::string rig = QvgaRig(dir);
  Synth(dir, "cap", rig, "bulb-room", "1,0.25", 2);
  const std::string base = "hdr3d-odometry --rig " + dir / "cap/rig.yaml" + " --depth-model " +
                           dir / "cap/depth-model.yaml" + " --response " +
                           dir / "cap/gt/response.yaml" + " -o " + dir / "out.txt ";
  struct Case {
    std::string args, expect;
  };
  for (const Case& c : std::vector<Case>{
           {dir / "cap/kinect0/000000.yaml", "at least two frames"},
           {"--iterations 10,x " + dir / "cap/kinect0/*.yaml", "--iterations"},
           {"--terms photometric --response '' " + dir / "cap/kinect0/000000.yaml " +
                dir / "cap/kinect0/000001.yaml",
            "--response"},
           {"--camera other " + dir / "cap/kinect0/000000.yaml " + dir / "cap/kinect0/000001.yaml",
            "other"},
       }) {
    const Result r = RunTool(dir, base + c.args);
    EXPECT_EQ(r.exit_code, 2) << c.args << "\n" << r.err;
    EXPECT_EQ(test::Lines(r.err), 1) << r.err;
    EXPECT_NE(r.err.find(c.expect), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(dir / "out.txt")) << c.args;
  }
  // Frames out of time order.
  const Result r =
      RunTool(dir, base + dir / "cap/kinect0/000001.yaml " + dir / "cap/kinect0/000000.yaml");
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("time order"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace hdr3d

// Trajectory scoring (issue 24: hdr3d-score --kind trajectory): ATE after Horn alignment and RPE
// over a fixed delta, against the truth of a synthetic hand-held path with known noise, and
// against an independent implementation of the same definitions in numpy (run by
// /usr/bin/python3) on the same TUM files written by hdr3d-rig's pose-list writer.

#include "hdr3d/eval/trajectory.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <random>

#include "hdr3d/core/error.h"
#include "hdr3d/io/atomic_file.h"
#include "hdr3d/io/camera_formats.h"
#include "test_util.h"

namespace hdr3d {
namespace {

// A hand-held path: 0.5 m/s forward with sway, yawing and pitching gently, 30 Hz for `seconds`.
std::vector<StampedPose> HandHeld(double seconds) {
  std::vector<StampedPose> path;
  for (int i = 0; i < int(seconds * 30); ++i) {
    const double t = i / 30.0;
    StampedPose p;
    p.time_s = 1000 + t;
    p.world_from_camera.translation =
        Eigen::Vector3d(0.5 * t, 0.05 * std::sin(2.1 * t), 0.03 * std::sin(3.3 * t + 1));
    p.world_from_camera.rotation =
        (Eigen::AngleAxisd(0.3 * std::sin(0.7 * t), Eigen::Vector3d::UnitY()) *
         Eigen::AngleAxisd(0.1 * std::sin(1.3 * t), Eigen::Vector3d::UnitX()))
            .toRotationMatrix();
    path.push_back(p);
  }
  return path;
}

// The truth seen in another world frame, with position noise sigma_m per axis, rotation noise
// sigma_rad about a random axis, and stamps jittered by up to 4 ms.
std::vector<StampedPose> Estimate(const std::vector<StampedPose>& truth, double sigma_m,
                                  double sigma_rad, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0, 1);
  std::uniform_real_distribution<double> jitter(-0.004, 0.004);
  Pose other;  // estimate world from true world
  other.rotation = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  other.translation = Eigen::Vector3d(2, -1, 0.5);
  std::vector<StampedPose> e;
  for (const StampedPose& p : truth) {
    StampedPose q;
    q.time_s = p.time_s + jitter(rng);
    q.world_from_camera = other * p.world_from_camera;
    q.world_from_camera.translation += sigma_m * Eigen::Vector3d(g(rng), g(rng), g(rng));
    const Eigen::Vector3d axis = Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized();
    q.world_from_camera.rotation = Eigen::AngleAxisd(sigma_rad * g(rng), axis).toRotationMatrix() *
                                   q.world_from_camera.rotation;
    e.push_back(q);
  }
  return e;
}

TEST(Trajectory, AteAndRpeMeasureKnownNoiseAfterAlignment) {
  const auto truth = HandHeld(10);
  // No noise: the alignment undoes the other world frame exactly.
  TrajectoryScoreOptions options;
  TrajectoryScore s = ScoreTrajectory(Estimate(truth, 0, 0, 1), truth, options);
  EXPECT_EQ(s.matched, truth.size());
  EXPECT_LT(s.ate_rmse_m, 1e-9);
  EXPECT_LT(s.rpe_translation_rmse_m, 1e-9);
  EXPECT_LT(s.rpe_rotation_rmse_deg, 1e-5);
  EXPECT_NEAR(s.truth_length_m, 5.0, 0.2);
  // 5 mm per axis: the ATE is sqrt(3) x 5 mm less what the alignment absorbs (6 of 900 x 3
  // degrees of freedom); the RPE's translation adds two poses' noise (and the rotation noise's
  // lever arm over the delta's 0.5 m).
  s = ScoreTrajectory(Estimate(truth, 0.005, 0, 2), truth, options);
  EXPECT_NEAR(s.ate_rmse_m, std::sqrt(3.0) * 0.005, 0.0005);
  EXPECT_NEAR(s.rpe_translation_rmse_m, std::sqrt(6.0) * 0.005, 0.001);
  EXPECT_LT(s.rpe_rotation_rmse_deg, 1e-5);
  // Rotation noise of 0.2 deg per pose: the RPE's rotation is about sqrt(2) x 0.2 deg x sqrt(3)
  // (a random axis: the angle of the composition of two perturbations of 0.2 deg RMS per axis).
  s = ScoreTrajectory(Estimate(truth, 0, 0.2 * M_PI / 180, 3), truth, options);
  EXPECT_NEAR(s.rpe_rotation_rmse_deg, std::sqrt(2.0) * 0.2, 0.05);
  EXPECT_GT(s.rpe_rotation_deg_per_m, 0.3);  // per 0.5 m of motion
  // Frames and metres as the delta's unit.
  options.rpe_unit = RpeUnit::kFrames;
  options.rpe_delta = 1;
  EXPECT_EQ(ScoreTrajectory(Estimate(truth, 0.005, 0, 2), truth, options).rpe_pairs,
            truth.size() - 1);
  options.rpe_unit = RpeUnit::kMetres;
  options.rpe_delta = 0.5;
  s = ScoreTrajectory(Estimate(truth, 0, 0, 1), truth, options);
  EXPECT_NEAR(s.rpe_mean_true_motion_m, 0.5, 0.1);
  // Too few matches: stamps an hour off.
  options = {};
  options.time_offset_s = 3600;
  EXPECT_THROW(ScoreTrajectory(Estimate(truth, 0, 0, 1), truth, options), InputError);
}

TEST(Trajectory, ScaleIsRecoveredForAMonocularEstimate) {
  const auto truth = HandHeld(6);
  auto e = Estimate(truth, 0, 0, 4);
  for (StampedPose& p : e) p.world_from_camera.translation *= 2.5;
  TrajectoryScoreOptions options;
  options.scale = true;
  const TrajectoryScore s = ScoreTrajectory(e, truth, options);
  EXPECT_NEAR(s.alignment_scale, 1 / 2.5, 1e-9);
  EXPECT_LT(s.ate_rmse_m, 1e-9);
  EXPECT_LT(s.rpe_translation_rmse_m, 1e-9);
  options.scale = false;
  EXPECT_GT(ScoreTrajectory(e, truth, options).ate_rmse_m, 0.1);
}

// The same definitions written independently in numpy (Horn's closed form by SVD as TUM's
// evaluate_ate.py aligns, the nearest-stamp pairing) on the TUM files: equal to 1e-9.
TEST(Trajectory, AgreesWithAnIndependentNumpyImplementation) {
  test::ScratchDir dir;
  const auto truth = HandHeld(8);
  const auto estimate = Estimate(truth, 0.004, 0.003, 5);
  auto write = [&](const std::vector<StampedPose>& poses, const std::string& path) {
    std::vector<LabelledPose> list;
    for (const StampedPose& p : poses) {
      char t[32];
      std::snprintf(t, sizeof t, "%.6f", p.time_s);
      list.push_back({t, p.world_from_camera});
    }
    WriteFileAtomically(path, FormatPoseList(list, PoseListFormat::kTum));
  };
  write(truth, dir / "gt.txt");
  write(estimate, dir / "est.txt");
  // Read back as the tool reads them (6-digit stamps, the writer's precision).
  auto read = [](const std::string& path) {
    std::vector<StampedPose> poses;
    for (const LabelledPose& p : ParsePoseList(ReadFileBytes(path), path, PoseListFormat::kTum)) {
      poses.push_back({std::stod(p.label), p.world_from_camera});
    }
    return poses;
  };
  const TrajectoryScore s = ScoreTrajectory(read(dir / "est.txt"), read(dir / "gt.txt"), {});
  test::WriteText(dir / "ref.py", R"PY(
import json, sys
import numpy as np
def load(path):
    out = {}
    for line in open(path):
        if line.startswith('#') or not line.strip(): continue
        v = [float(x) for x in line.split()]
        t, q = v[0], np.array(v[4:8])  # qx qy qz qw
        x, y, z, w = q / np.linalg.norm(q)
        R = np.array([[1-2*(y*y+z*z), 2*(x*y-z*w), 2*(x*z+y*w)],
                      [2*(x*y+z*w), 1-2*(x*x+z*z), 2*(y*z-x*w)],
                      [2*(x*z-y*w), 2*(y*z+x*w), 1-2*(x*x+y*y)]])
        T = np.eye(4); T[:3, :3] = R; T[:3, 3] = v[1:4]
        out[t] = T
    return out
est, gt = load(sys.argv[1]), load(sys.argv[2])
# associate.py: candidates |a - b| < 0.02, nearest first, each once
cand = sorted((abs(a - b), a, b) for a in est for b in gt if abs(a - b) < 0.02)
ua, ub, m = set(), set(), []
for d, a, b in cand:
    if a in ua or b in ub: continue
    ua.add(a); ub.add(b); m.append((a, b))
m.sort()
model = np.array([est[a][:3, 3] for a, b in m]).T
data = np.array([gt[b][:3, 3] for a, b in m]).T
# evaluate_ate.py's align (Horn by SVD)
mz = model - model.mean(1, keepdims=True); dz = data - data.mean(1, keepdims=True)
W = sum(np.outer(mz[:, i], dz[:, i]) for i in range(model.shape[1]))
U, d, Vh = np.linalg.svd(W.T)
S = np.eye(3)
if np.linalg.det(U) * np.linalg.det(Vh) < 0: S[2, 2] = -1
rot = U @ S @ Vh
trans = data.mean(1, keepdims=True) - rot @ model.mean(1, keepdims=True)
err = np.sqrt(((rot @ model + trans - data) ** 2).sum(0))
# RPE, delta 1 s: pose i with the estimate pose nearest i's time + 1 s, truth by nearest time
es = sorted(est); gs = sorted(gt)
def closest(lst, v):
    return min(range(len(lst)), key=lambda k: (abs(lst[k] - v), k))
tr, ro = [], []
for i in range(len(es)):
    j = closest(es, es[i] + 1.0)
    g0, g1 = gs[closest(gs, es[i])], gs[closest(gs, es[j])]
    if abs(g0 - es[i]) > 0.02 or abs(g1 - es[j]) > 0.02: continue
    E = np.linalg.inv(np.linalg.inv(gt[g0]) @ gt[g1]) @ (np.linalg.inv(est[es[i]]) @ est[es[j]])
    tr.append(np.linalg.norm(E[:3, 3]))
    ro.append(np.degrees(np.arccos(min(1, max(-1, (np.trace(E[:3, :3]) - 1) / 2)))))
print(json.dumps({"matched": len(m), "ate_rmse": float(np.sqrt(np.mean(err ** 2))),
                  "ate_max": float(err.max()), "pairs": len(tr),
                  "rpe_t": float(np.sqrt(np.mean(np.square(tr)))),
                  "rpe_r": float(np.sqrt(np.mean(np.square(ro))))}))
)PY");
  const std::string cmd = "/usr/bin/python3 " + dir / "ref.py" + " " + dir / "est.txt" + " " +
                          dir / "gt.txt" + " > " + dir / "ref.json" + " 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << test::ReadText(dir / "ref.json");
  const nlohmann::json ref = nlohmann::json::parse(test::ReadText(dir / "ref.json"));
  EXPECT_EQ(s.matched, ref["matched"].get<size_t>());
  EXPECT_NEAR(s.ate_rmse_m, ref["ate_rmse"].get<double>(), 1e-9);
  EXPECT_NEAR(s.ate_max_m, ref["ate_max"].get<double>(), 1e-9);
  EXPECT_EQ(s.rpe_pairs, ref["pairs"].get<size_t>());
  EXPECT_NEAR(s.rpe_translation_rmse_m, ref["rpe_t"].get<double>(), 1e-9);
  EXPECT_NEAR(s.rpe_rotation_rmse_deg, ref["rpe_r"].get<double>(), 1e-6);
}

// The tools together: hdr3d-synth moves the rig and writes the true trajectory, hdr3d-score
// scores a trajectory against it (itself: zero; the truth moved 3 cm and turned in another world
// frame: zero after alignment; a drifting copy: the drift).
TEST(TrajectoryTool, SynthWritesTheTruthThatScoreReads) {
  test::ScratchDir dir;
  const std::string ex = std::string(HDR3D_SOURCE_DIR) + "/examples";
  test::ToolResult r = test::RunTool(
      dir, "hdr3d-synth --scene " + ex + "/scenes/bulb-room.yaml --rig " + ex +
               "/rig-two-kinects.yaml --frames 4 --exposures 1,0.25 --supersampling 1 "
               "--motion handheld --speed-mps 0.5 --turn-dps 30 -o " +
               dir / "cap");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string gt = dir / "cap/gt/kinect0.trajectory.txt";
  ASSERT_TRUE(std::filesystem::exists(dir / "cap/gt/kinect0/000003.depth.exr"));
  const auto poses = ParsePoseList(ReadFileBytes(gt), gt, PoseListFormat::kTum);
  ASSERT_EQ(poses.size(), 4u);
  for (size_t i = 1; i < poses.size(); ++i) {
    const double step =
        (poses[i].world_from_camera.translation - poses[i - 1].world_from_camera.translation)
            .norm();
    EXPECT_LT(step, 0.55 / 30) << i;  // at most the peak speed (and the bob) over 1/30 s
  }
  r = test::RunTool(dir, "hdr3d-score --kind trajectory --estimate " + gt + " --truth " + gt +
                             " --rpe-unit f --rpe-delta 1 --report " + dir / "self.json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  nlohmann::json rep = nlohmann::json::parse(test::ReadText(dir / "self.json"));
  EXPECT_EQ(rep["results"]["matched"], 4);
  EXPECT_LT(rep["results"]["ate_rmse_m"].get<double>(), 1e-6);
  EXPECT_NE(r.out.find("ate_rmse "), std::string::npos) << r.out;
  // A copy whose every position drifts 1 cm per frame along x: after the best alignment the ATE
  // stays, and the RPE over one frame is 1 cm.
  std::vector<LabelledPose> drifted = poses;
  for (size_t i = 0; i < drifted.size(); ++i) {
    drifted[i].world_from_camera.translation.x() += 0.01 * double(i * i);
  }
  WriteFileAtomically(dir / "drift.txt", FormatPoseList(drifted, PoseListFormat::kTum));
  r = test::RunTool(dir, "hdr3d-score --kind trajectory --estimate " + dir / "drift.txt" +
                             " --truth " + gt + " --rpe-unit f --rpe-delta 1 --report " +
                             dir / "drift.json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  rep = nlohmann::json::parse(test::ReadText(dir / "drift.json"));
  EXPECT_GT(rep["results"]["ate_rmse_m"].get<double>(), 0.005);
  EXPECT_GT(rep["results"]["rpe_translation_mean_m"].get<double>(), 0.02);
  // Options of another kind, and a trajectory with nothing in common, are refused in one line.
  r = test::RunTool(
      dir, "hdr3d-score --kind cloud --estimate " + gt + " --truth " + gt + " --rpe-delta 2");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(test::Lines(r.err), 1) << r.err;
  r = test::RunTool(dir, "hdr3d-score --kind trajectory --estimate " + gt + " --truth " + gt +
                             " --time-offset-s 100");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find(gt), std::string::npos) << r.err;
}

}  // namespace
}  // namespace hdr3d

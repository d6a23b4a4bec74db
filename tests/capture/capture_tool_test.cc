// hdr3d-capture end to end through the real libOpenNI2 with the project's test driver
// (tests/capture/driver/), loaded from the build tree: LD_LIBRARY_PATH=<build>/openni2 makes
// libOpenNI2 look for drivers in <build>/openni2/OpenNI2/Drivers (docs/capture.md). The driver
// streams the bulb room through a 160x120 two-Kinect rig; every frame it delivers is what
// synth::SimulateCapture gives for its exposure and frame number, so the recording can be checked
// pixel for pixel.

#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/mount.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <thread>

#include "hdr3d/capture/recording_index.h"
#include "hdr3d/depth/depth_map.h"
#include "hdr3d/io/exr_io.h"
#include "hdr3d/io/frame_io.h"
#include "hdr3d/io/image_io.h"
#include "hdr3d/io/scene_io.h"
#include "hdr3d/io/yaml_io.h"
#include "hdr3d/synth/simulate.h"
#include "test_util.h"

extern char** environ;

namespace hdr3d {
namespace {

namespace fs = std::filesystem;
using capture::ReadRecordingIndex;
using capture::RecordingIndex;
using test::ScratchDir;
using Env = std::map<std::string, std::string>;

std::string Tool(const std::string& name) { return std::string(HDR3D_TOOLS_DIR) + "/" + name; }

// Starts `args` with the environment plus `env`, stdout and stderr into files.
pid_t Spawn(const std::vector<std::string>& args, const Env& env, const std::string& out,
            const std::string& err) {
  std::vector<std::string> vars;
  for (char** e = environ; *e; ++e) {
    const std::string v = *e;
    const std::string key = v.substr(0, v.find('='));
    if (!env.count(key)) vars.push_back(v);
  }
  for (const auto& [k, v] : env) vars.push_back(k + "=" + v);
  std::vector<char*> argv, envp;
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  for (const std::string& v : vars) envp.push_back(const_cast<char*>(v.c_str()));
  envp.push_back(nullptr);
  const pid_t pid = fork();
  if (pid == 0) {
    const int o = open(out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int e = open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int in = open("/dev/null", O_RDONLY);
    dup2(o, 1);
    dup2(e, 2);
    dup2(in, 0);
    execve(argv[0], argv.data(), envp.data());
    _exit(127);
  }
  return pid;
}

// Exit code, or 128 + signal; kills the process after `timeout_s`.
int Wait(pid_t pid, double timeout_s) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  int status = 0;
  while (waitpid(pid, &status, WNOHANG) == 0) {
    if (std::chrono::steady_clock::now() > end) {
      kill(pid, SIGKILL);
      waitpid(pid, &status, 0);
      return -1;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

struct Result {
  int exit_code;
  std::string out, err;
};

Result RunProcess(const ScratchDir& dir, const std::vector<std::string>& args, const Env& env,
                  double timeout_s = 60) {
  const std::string out = dir / ".stdout", err = dir / ".stderr";
  const int rc = Wait(Spawn(args, env, out, err), timeout_s);
  return {rc, test::ReadText(out), test::ReadText(err)};
}

nlohmann::json ReadJson(const std::string& path) {
  return nlohmann::json::parse(test::ReadText(path));
}

std::string Stem(int64_t i) {
  char buf[16];
  std::snprintf(buf, sizeof(buf), "%06d", static_cast<int>(i));
  return buf;
}

double ValidFraction(const cv::Mat1f& depth) {
  return static_cast<double>(cv::countNonZero(depth > 0)) / depth.total();
}

// Every frame the index lists is complete and readable, nothing else of the camera is on disk,
// and no temporary file is left.
void ExpectConsistent(const std::string& out, const RecordingIndex& index) {
  for (const capture::RecordingCameraIndex& c : index.cameras) {
    const std::string dir = out + "/" + c.name;
    int64_t yaml_files = 0;
    for (const auto& e : fs::directory_iterator(dir)) {
      const std::string name = e.path().filename().string();
      EXPECT_EQ(name.find(".tmp"), std::string::npos) << "temporary file left: " << name;
      if (e.path().extension() == ".yaml") ++yaml_files;
    }
    EXPECT_EQ(yaml_files, c.written) << dir;
    for (int64_t i = 0; i < c.settled; ++i) {
      const std::string yaml = dir + "/" + Stem(i) + ".yaml";
      if (!c.IsWritten(i)) {
        EXPECT_FALSE(fs::exists(yaml)) << yaml;
        continue;
      }
      ASSERT_TRUE(fs::exists(yaml)) << yaml;
      const FrameInfo f = ReadFrameYaml(yaml);
      EXPECT_EQ(f.index, i);
      EXPECT_FALSE(ReadColourImage(dir + "/" + f.colour_file).empty()) << f.colour_file;
      EXPECT_FALSE(ReadRawDepthImage(dir + "/" + f.depth_file, DepthImageFormat::kPng16).empty())
          << f.depth_file;
    }
  }
}

// The bulb room (metric millimetre depth, as the driver delivers it) and the two-Kinect rig at a
// quarter of VGA, in a scratch folder.
class CaptureTool : public ::testing::Test {
 protected:
  void SetUp() override {
    const std::string ex = std::string(HDR3D_SOURCE_DIR) + "/examples";
    scene_ = ReadSceneYaml(ex + "/scenes/bulb-room.yaml");
    DepthModel mm = DepthModel::MetricMillimetres();
    mm.r_min_m = 0.3;
    mm.r_max_m = 5.3;
    scene_.sensor.depth_model = mm;
    WriteSceneYaml(dir_ / "scene.yaml", scene_);
    Rig vga = ReadRigYaml(ex + "/rig-two-kinects.yaml");
    for (RigCamera& c : vga.cameras) {
      for (CameraModel* m : {&c.colour, &c.depth}) {
        Intrinsics k = m->intrinsics();
        const double s = 160.0 / k.width;
        k.fx *= s;
        k.fy *= s;
        k.cx = (k.cx + 0.5) * s - 0.5;
        k.cy = (k.cy + 0.5) * s - 0.5;
        k.width = 160;
        k.height = 120;
        *m = CameraModel(k, m->distortion());
      }
    }
    rig_ = vga;
    WriteRigYaml(dir_ / "rig.yaml", rig_);
    env_ = {{"LD_LIBRARY_PATH", HDR3D_OPENNI2_RUNTIME},
            {"HDR3D_SYNTH_SCENE", dir_ / "scene.yaml"},
            {"HDR3D_SYNTH_RIG", dir_ / "rig.yaml"},
            {"HDR3D_SYNTH_DEVICES", "1"},
            {"OPENCV_LOG_LEVEL", "ERROR"}};
#if defined(__SANITIZE_ADDRESS__)
    // The stock OniFile driver leaks ~9 KB that OpenNI2 allocated for it, and is unloaded at
    // shutdown, so LeakSanitizer cannot name (or be told to ignore) its frames: leak checking
    // is off for hdr3d-capture in the sanitizer build; ASan's memory-error checks stay on.
    env_["LSAN_OPTIONS"] = "detect_leaks=0";
#endif
  }

  Result Capture(std::vector<std::string> args, const Env& extra = {}, double timeout_s = 60) {
    args.insert(args.begin(), Tool("hdr3d-capture"));
    Env env = env_;
    for (const auto& [k, v] : extra) env[k] = v;
    return RunProcess(dir_, args, env, timeout_s);
  }

  ScratchDir dir_;
  synth::Scene scene_;
  Rig rig_;
  Env env_;
  // Records until stopped, stops with `sig` mid-way and checks what is left.
  void SignalMidRecording(int sig);
};

TEST_F(CaptureTool, ListsTheDriversDevicesThroughOpenNI) {
  const Result r =
      Capture({"--list", "--report", dir_ / "list.json"}, {{"HDR3D_SYNTH_DEVICES", "2"}});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("hdr3d-synth://0  synth kinect0 (hdr3d)  serial HDR3DSYNTH0"),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("hdr3d-synth://1"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("colour: 160x120 rgb888 @ 15,30,60 fps"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("depth: 160x120 depth-1mm @ 15,30,60 fps"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("controls: exposure gain auto-exposure auto-white-balance"),
            std::string::npos)
      << r.out;
  const nlohmann::json devices = ReadJson(dir_ / "list.json")["results"]["devices"];
  ASSERT_EQ(devices.size(), 2u);
  EXPECT_EQ(devices[1]["serial"], "HDR3DSYNTH1");
  EXPECT_EQ(devices[0]["sensors"].size(), 3u);
  EXPECT_TRUE(devices[0]["sensors"][0]["exposure"]);
}

TEST_F(CaptureTool, RecordsAnAlternatingSequenceThatMergesAndPlaysBack) {
  const std::string out = dir_ / "rec", oni = dir_ / "rec.oni";
  const Result r = Capture({"-o", out, "--rig", dir_ / "rig.yaml", "--frames", "8",
                            "--exposures-ms", "16,4", "--oni", oni, "--report", dir_ / "r.json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err, "") << "quiet on success";
  const RecordingIndex index = ReadRecordingIndex(out + "/recording.yaml");
  ASSERT_EQ(index.cameras.size(), 1u);
  EXPECT_TRUE(index.complete);
  EXPECT_EQ(index.stop_reason, "frames");
  EXPECT_EQ(index.cameras[0].name, "kinect0");
  EXPECT_EQ(index.cameras[0].written, 8);
  EXPECT_EQ(index.cameras[0].settled, 8);
  ExpectConsistent(out, index);
  EXPECT_EQ(ReadRigYaml(out + "/rig.yaml").cameras[0].colour.width(), 160);
  const DepthModel model = ReadDepthModelYaml(out + "/depth-model.yaml");
  EXPECT_EQ(model.encoding, DepthModel::Encoding::kMetric);
  EXPECT_EQ(model.units_per_metre, 1000);
  EXPECT_EQ(model.invalid_code, 0u);
  EXPECT_DOUBLE_EQ(model.r_max_m, 5.3);

  const nlohmann::json report = ReadJson(dir_ / "r.json");
  const nlohmann::json& frames = report["results"]["frames"];
  ASSERT_EQ(frames.size(), 8u);

  // The true frames: what the driver's simulation gives for each frame's exposure and number.
  const synth::RigRays rays(rig_);
  const synth::CameraTruth truth = synth::RenderTruth(scene_, rig_, rays, 0, 1);
  std::vector<cv::Mat> colour(8);
  std::vector<cv::Mat1f> depth(8);
  for (int i = 0; i < 8; ++i) {
    const std::string dir = out + "/kinect0/";
    const FrameInfo f = ReadFrameYaml(dir + Stem(i) + ".yaml");
    // The recorded exposures alternate as asked: 16 ms (k = 1) and 4 ms (k = 0.25).
    const double k = i % 2 == 0 ? 1.0 : 0.25;
    EXPECT_DOUBLE_EQ(f.colour_exposure_k, k) << i;
    EXPECT_DOUBLE_EQ(f.ir_exposure_k, k) << i;
    EXPECT_DOUBLE_EQ(f.exposure_time_s, k * 0.016) << i;
    EXPECT_EQ(frames[i]["colour"]["exposure_ms"], k * 16) << i;
    colour[i] = ReadColourImage(dir + f.colour_file);
    const cv::Mat1w raw = ReadRawDepthImage(dir + f.depth_file, DepthImageFormat::kPng16);
    depth[i] = DecodeDepth(raw, model).depth_m;
    if (i > 0) {
      EXPECT_GT(f.timestamp_s, ReadFrameYaml(dir + Stem(i - 1) + ".yaml").timestamp_s);
    }
    synth::Exposure e;
    e.colour_k = e.ir_k = k;
    const int frame_index = frames[i]["frame_index"];
    const synth::Frame want =
        synth::SimulateCapture(scene_.sensor, truth, e, synth::MixSeed(1, 0, frame_index));
    EXPECT_EQ(cv::norm(colour[i], want.colour, cv::NORM_INF), 0)
        << "frame " << i << " is not the driver's frame " << frame_index << " at k = " << k;
    EXPECT_EQ(cv::norm(raw, want.depth_raw, cv::NORM_INF), 0) << "depth of frame " << i;
  }

  // The images show the exposure change: below clipping, the linear light of the long exposure
  // is 4x the short one's (f^-1(p) = (p/255)^gamma per channel).
  for (int i = 0; i + 1 < 8; i += 2) {
    double sum_long = 0, sum_short = 0;
    int n = 0;
    for (int y = 0; y < colour[i].rows; ++y) {
      for (int x = 0; x < colour[i].cols; ++x) {
        const cv::Vec3b a = colour[i].at<cv::Vec3b>(y, x), b = colour[i + 1].at<cv::Vec3b>(y, x);
        for (int c = 0; c < 3; ++c) {
          if (a[c] < 10 || a[c] > 245 || b[c] < 10 || b[c] > 245) continue;
          const double gamma = scene_.sensor.colour_curve.gamma[2 - c];  // B G R in memory
          sum_long += std::pow(a[c] / 255.0, gamma);
          sum_short += std::pow(b[c] / 255.0, gamma);
          ++n;
        }
      }
    }
    ASSERT_GT(n, 10000);
    EXPECT_NEAR(sum_long / sum_short, 4.0, 0.2) << "frames " << i << ", " << i + 1;
  }

  // hdr3d-merge-depth fills the holes of each exposure, as on hdr3d-synth's output.
  auto merged_fraction = [&](const std::string& a, const std::string& b, const std::string& m,
                             const std::string& exr) {
    const Result mr =
        RunProcess(dir_, {Tool("hdr3d-merge-depth"), a, b, "--depth-model", m, "-o", exr},
                   {{"OPENCV_LOG_LEVEL", "ERROR"}});
    EXPECT_EQ(mr.exit_code, 0) << mr.err;
    return ValidFraction(ReadDepthExr(exr).depth_m);
  };
  const double captured =
      merged_fraction(out + "/kinect0/000000.depth.png", out + "/kinect0/000001.depth.png",
                      out + "/depth-model.yaml", dir_ / "merged.exr");
  const cv::Mat1f merged = ReadDepthExr(dir_ / "merged.exr").depth_m;
  const int best = ValidFraction(depth[0]) >= ValidFraction(depth[1]) ? 0 : 1;
  const double filled =
      static_cast<double>(cv::countNonZero((merged > 0) & (depth[best] == 0))) / merged.total();
  const double union_fraction =
      static_cast<double>(cv::countNonZero((depth[0] > 0) | (depth[1] > 0))) / merged.total();
  EXPECT_GT(filled, 0.01) << "the merge fills holes of the better exposure";
  EXPECT_GE(captured, 0.99 * union_fraction) << "and covers what either exposure measured";
  const Result sr = RunProcess(dir_,
                               {Tool("hdr3d-synth"), "--scene", dir_ / "scene.yaml", "--rig",
                                dir_ / "rig.yaml", "--exposures", "1,0.25", "--frames", "2",
                                "--no-gt", "--supersampling", "1", "-o", dir_ / "synth"},
                               {{"OPENCV_LOG_LEVEL", "ERROR"}});
  ASSERT_EQ(sr.exit_code, 0) << sr.err;
  const double synthetic = merged_fraction(
      dir_ / "synth/kinect0/000000.depth.png", dir_ / "synth/kinect0/000001.depth.png",
      dir_ / "synth/depth-model.yaml", dir_ / "merged-synth.exr");
  EXPECT_NEAR(captured, synthetic, 0.01);
  std::cout << "merged depth valid fraction: capture " << captured << ", hdr3d-synth " << synthetic
            << "; k = 1 alone " << ValidFraction(depth[0]) << ", k = 0.25 alone "
            << ValidFraction(depth[1]) << "; holes of k = 1 filled " << filled << "\n";

  // Playing the .oni back through the same path gives the same frames and exposures.
  ASSERT_TRUE(fs::exists(oni));
  ASSERT_TRUE(fs::exists(oni + ".yaml"));
  const std::string played = dir_ / "played";
  const Result p = Capture(
      {"--playback", oni, "-o", played, "--rig", dir_ / "rig.yaml", "--report", dir_ / "p.json"});
  ASSERT_EQ(p.exit_code, 0) << p.err;
  const RecordingIndex pindex = ReadRecordingIndex(played + "/recording.yaml");
  EXPECT_EQ(pindex.source, "playback");
  ExpectConsistent(played, pindex);
  const nlohmann::json presults = ReadJson(dir_ / "p.json")["results"];
  EXPECT_EQ(presults["unmatched_playback_frames"], 0);
  std::map<int64_t, int64_t> by_timestamp;  // device timestamp -> played frame index
  for (const nlohmann::json& f : presults["frames"]) {
    by_timestamp[f["device_timestamp_us"].get<int64_t>()] = f["index"].get<int64_t>();
  }
  EXPECT_GE(by_timestamp.size(), 8u);  // the file holds every frame, settling ones too
  for (int i = 0; i < 8; ++i) {
    const int64_t ts = frames[i]["device_timestamp_us"];
    ASSERT_TRUE(by_timestamp.count(ts)) << "frame " << i << " is not in the playback";
    const std::string stem = Stem(by_timestamp[ts]);
    const FrameInfo a = ReadFrameYaml(out + "/kinect0/" + Stem(i) + ".yaml");
    const FrameInfo b = ReadFrameYaml(played + "/kinect0/" + stem + ".yaml");
    EXPECT_DOUBLE_EQ(a.colour_exposure_k, b.colour_exposure_k) << i;
    EXPECT_DOUBLE_EQ(a.ir_exposure_k, b.ir_exposure_k) << i;
    EXPECT_EQ(test::ReadText(out + "/kinect0/" + a.colour_file),
              test::ReadText(played + "/kinect0/" + b.colour_file))
        << "colour of frame " << i;
    EXPECT_EQ(test::ReadText(out + "/kinect0/" + a.depth_file),
              test::ReadText(played + "/kinect0/" + b.depth_file))
        << "depth of frame " << i;
  }
}

// A recording goes through examples/Makefile as it is (issue 23): the groups come from its
// recorded exposure sequence (recording.yaml: 2 entries held for 3 frames, a cycle of 6), a
// dropped frame leaves its group incomplete (processed, counted in one warning line) without
// shifting the next, and a real capture has no gt/ (the response is given).
TEST_F(CaptureTool, ARecordingRunsThroughThePipelineInGroupsOfItsRecordedSequence) {
  const std::string out = dir_ / "rec";
  Result r = Capture({"-o", out, "--rig", dir_ / "rig.yaml", "--frames", "12", "--exposures-ms",
                      "16,4", "--hold", "3"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  ASSERT_FALSE(fs::exists(out + "/gt"));
  for (const char* suffix : {".yaml", ".colour.png", ".depth.png"}) {  // frame 4 was dropped
    fs::remove(out + "/kinect0/000004" + std::string(suffix));
  }
  r = RunProcess(dir_, {Tool("hdr3d-groups"), "--capture", out, "-o", dir_ / "plan.json"}, env_);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("1 of 2 group(s) incomplete, planned with the frames present: g000000 "
                       "(kinect0 has 5 of 6 frames)"),
            std::string::npos)
      << r.err;
  const nlohmann::json plan = ReadJson(dir_ / "plan.json");
  EXPECT_EQ(plan["group_size"], 6);
  EXPECT_EQ(plan["group_size_from"], "recording");
  ASSERT_EQ(plan["groups"].size(), 2u);
  EXPECT_EQ(plan["groups"][1]["frames"]["kinect0"]["frames"][0], "kinect0/000006.yaml");
  EXPECT_EQ(plan["groups"][1]["frames"]["kinect0"]["exposure_k"],
            (std::vector<double>{1, 1, 1, 0.25, 0.25, 0.25}));

  WriteResponseYaml(dir_ / "response.yaml", synth::TrueResponse(scene_.sensor));
  r = RunProcess(dir_,
                 {"/usr/bin/make", "--no-print-directory", "-f",
                  std::string(HDR3D_SOURCE_DIR) + "/examples/Makefile", "-j2", "CAPTURE=" + out,
                  std::string("TOOLS=") + HDR3D_TOOLS_DIR, "OUT=" + dir_ / "pipeline",
                  "RESPONSE=" + dir_ / "response.yaml"},
                 env_, 300);
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("2 group(s) x 1 camera(s)"), std::string::npos) << r.out;
  for (const char* g : {"g000000", "g000001"}) {
    const RadianceImage view = ReadRadianceExr(dir_ / "pipeline/" + g + "/view.exr");
    EXPECT_GT(cv::countNonZero(view.certainty > 0), int(view.certainty.total() / 10)) << g;
  }
}

TEST_F(CaptureTool, TwoDevicesBySerialWithTimestampSkew) {
  const std::string out = dir_ / "rec";
  const Result r = Capture({"-o", out, "--device", "hdr3d-synth://0", "--device", "HDR3DSYNTH1",
                            "--frames", "6", "--exposures-ms", "16,16", "--gains", "100,50",
                            "--nd-transmission", "1,0.25", "--report", dir_ / "r.json"},
                           {{"HDR3D_SYNTH_DEVICES", "2"}, {"HDR3D_SYNTH_DEPTH_OFFSET_US", "4000"}});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const RecordingIndex index = ReadRecordingIndex(out + "/recording.yaml");
  ASSERT_EQ(index.cameras.size(), 2u);
  EXPECT_EQ(index.cameras[0].name, "camera0");
  EXPECT_EQ(index.cameras[1].serial, "HDR3DSYNTH1");
  EXPECT_EQ(index.cameras[0].written, 6);
  EXPECT_EQ(index.cameras[1].written, 6);
  ExpectConsistent(out, index);
  // The gain sequence is in k (16 ms at gain 0.5 is k = 0.5), and so is device 1's ND filter.
  const FrameInfo f0 = ReadFrameYaml(out + "/camera0/000001.yaml");
  EXPECT_DOUBLE_EQ(f0.colour_exposure_k, 0.5);
  EXPECT_DOUBLE_EQ(f0.ir_exposure_k, 0.5);
  EXPECT_DOUBLE_EQ(f0.gain, 0.5);
  EXPECT_DOUBLE_EQ(f0.exposure_time_s, 0.016);
  EXPECT_DOUBLE_EQ(ReadFrameYaml(out + "/camera1/000000.yaml").colour_exposure_k, 0.25);
  EXPECT_DOUBLE_EQ(ReadFrameYaml(out + "/camera1/000001.yaml").colour_exposure_k, 0.125);
  EXPECT_DOUBLE_EQ(ReadFrameYaml(out + "/camera1/000001.yaml").nd_transmission, 0.25);
  const nlohmann::json results = ReadJson(dir_ / "r.json")["results"];
  // The driver honours the gain: device 0's frame 1 is its simulation at k = 0.5.
  {
    const synth::RigRays rays(rig_);
    const synth::CameraTruth truth = synth::RenderTruth(scene_, rig_, rays, 0, 1);
    synth::Exposure e;
    e.colour_k = e.ir_k = 0.5;
    const nlohmann::json* frame1 = nullptr;
    for (const nlohmann::json& f : results["frames"]) {
      if (f["camera"] == "camera0" && f["index"] == 1) frame1 = &f;
    }
    ASSERT_NE(frame1, nullptr);
    const int frame_index = (*frame1)["frame_index"];
    const synth::Frame want =
        synth::SimulateCapture(scene_.sensor, truth, e, synth::MixSeed(1, 0, frame_index));
    EXPECT_EQ(
        cv::norm(ReadColourImage(out + "/camera0/" + f0.colour_file), want.colour, cv::NORM_INF),
        0);
  }
  for (int c = 0; c < 2; ++c) {
    const nlohmann::json& skew = results["cameras"][c]["streams"]["depth"]["skew_to_master"];
    EXPECT_GE(skew["pairs"].get<int>(), 6);
    EXPECT_NEAR(skew["mean_abs_us"].get<double>(), 4000, 1) << "depth 4 ms after colour";
  }
  ASSERT_EQ(results["device_skew"].size(), 1u);
  EXPECT_GT(results["device_skew"][0]["pairs"].get<int>(), 0);
}

TEST_F(CaptureTool, ASlowDiskDropsFramesWithACount) {
  const std::string out = dir_ / "rec";
  const Result r = Capture({"-o", out, "--frames", "24", "--queue", "2", "--writers", "1",
                            "--simulate-slow-disk-ms", "100", "--report", dir_ / "r.json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("because the disk did not keep up"), std::string::npos) << r.err;
  const RecordingIndex index = ReadRecordingIndex(out + "/recording.yaml");
  const capture::RecordingCameraIndex& c = index.cameras[0];
  EXPECT_TRUE(index.complete);
  EXPECT_EQ(c.settled, 24);
  EXPECT_GT(c.dropped_queue, 5) << "24 frames at 30 fps into a 10 frames/s disk";
  EXPECT_EQ(c.written + c.dropped_queue + c.dropped_incomplete, 24);
  const nlohmann::json results = ReadJson(dir_ / "r.json")["results"];
  EXPECT_EQ(results["cameras"][0]["dropped_queue"], c.dropped_queue);
  EXPECT_EQ(results["writer"]["dropped_queue"], c.dropped_queue);
  EXPECT_LE(results["writer"]["queue_high_water"].get<int>(), 2);
  ExpectConsistent(out, index);
}

void CaptureTool::SignalMidRecording(int sig) {
  const std::string out = dir_ / "rec";
  Env env = env_;
  const pid_t pid = Spawn({Tool("hdr3d-capture"), "-o", out, "--report", dir_ / "r.json"}, env,
                          dir_ / "out.txt", dir_ / "err.txt");
  // Wait until frames are being written, then signal.
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  size_t yaml = 0;
  while (yaml < 6 && std::chrono::steady_clock::now() < end) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    yaml = 0;
    if (fs::is_directory(out + "/camera0")) {
      for (const auto& e : fs::directory_iterator(out + "/camera0")) {
        yaml += e.path().extension() == ".yaml";
      }
    }
  }
  if (yaml < 6) {
    kill(pid, SIGKILL);
    Wait(pid, 5);
  }
  ASSERT_GE(yaml, 6u) << test::ReadText(dir_ / "err.txt");
  kill(pid, sig);
  ASSERT_EQ(Wait(pid, 30), 0) << test::ReadText(dir_ / "err.txt");
  const RecordingIndex index = ReadRecordingIndex(out + "/recording.yaml");
  EXPECT_TRUE(index.complete);
  EXPECT_EQ(index.stop_reason, sig == SIGINT ? "SIGINT" : "SIGTERM");
  EXPECT_GE(index.cameras[0].written, 6);
  ExpectConsistent(out, index);
  const nlohmann::json results = ReadJson(dir_ / "r.json")["results"];
  EXPECT_EQ(results["stop_reason"], index.stop_reason);
}

TEST_F(CaptureTool, SigintMidRecordingLeavesAReadableConsistentRecording) {
  SignalMidRecording(SIGINT);
}

TEST_F(CaptureTool, SigtermMidRecordingLeavesAReadableConsistentRecording) {
  SignalMidRecording(SIGTERM);
}

// A real full disk: a 1 MiB tmpfs (needs root; skipped otherwise).
TEST_F(CaptureTool, AFullDiskStopsWithAClearMessageAndNothingCorrupt) {
  const std::string mnt = dir_ / "tiny";
  fs::create_directories(mnt);
  if (mount("tmpfs", mnt.c_str(), "tmpfs", 0, "size=1m") != 0) {
    GTEST_SKIP() << "cannot mount a tmpfs here (" << std::strerror(errno)
                 << "); capture_test covers the writer with an injected failure";
  }
  struct Unmount {
    std::string path;
    ~Unmount() { umount2(path.c_str(), MNT_DETACH); }
  } unmount{mnt};
  const std::string out = mnt + "/rec";
  const Result r = Capture({"-o", out, "--min-free-mb", "0"});
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find("disk full"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("all complete and listed in"), std::string::npos) << r.err;
  const RecordingIndex index = ReadRecordingIndex(out + "/recording.yaml");
  EXPECT_GT(index.cameras[0].written, 2);
  ExpectConsistent(out, index);

  // With a reserve, it stops before the disk is full, and the final index says why.
  const std::string mnt2 = dir_ / "tiny2";
  fs::create_directories(mnt2);
  ASSERT_EQ(mount("tmpfs", mnt2.c_str(), "tmpfs", 0, "size=2m"), 0);
  Unmount unmount2{mnt2};
  const Result r2 = Capture({"-o", mnt2 + "/rec", "--min-free-mb", "1"});
  EXPECT_EQ(r2.exit_code, 1) << r2.err;
  EXPECT_NE(r2.err.find("disk nearly full"), std::string::npos) << r2.err;
  const RecordingIndex index2 = ReadRecordingIndex(mnt2 + "/rec/recording.yaml");
  EXPECT_TRUE(index2.complete);
  EXPECT_EQ(index2.stop_reason, "disk full");
  ExpectConsistent(mnt2 + "/rec", index2);
}

TEST_F(CaptureTool, NoDriversIsAClearError) {
  const std::string lib = dir_ / "lib";
  fs::create_directories(lib + "/OpenNI2/Drivers");
  fs::create_symlink(fs::read_symlink(std::string(HDR3D_OPENNI2_RUNTIME) + "/libOpenNI2.so.0"),
                     lib + "/libOpenNI2.so.0");
  const Result r = Capture({"--list"}, {{"LD_LIBRARY_PATH", lib}});
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find("Found no files matching"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(lib + "/OpenNI2/Drivers/lib*.so.0"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace hdr3d

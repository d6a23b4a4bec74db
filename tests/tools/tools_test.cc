// The tools as a user meets them: --help, --version, exit codes, one-line errors, no partial
// outputs, inputs never modified.

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstring>
#include <iostream>
#include <map>
#include <opencv2/imgcodecs.hpp>

#include "hdr3d/io/exr_io.h"
#include "hdr3d/io/frame_io.h"
#include "hdr3d/io/ply_io.h"
#include "hdr3d/io/yaml_io.h"
#include "test_objects.h"
#include "test_util.h"

namespace hdr3d {
namespace {

using test::Lines;
using test::RunTool;
using Result = test::ToolResult;

const std::vector<std::string> kTools = {
    "hdr3d-convert-depth", "hdr3d-info",   "hdr3d-convert-cloud", "hdr3d-synth",  "hdr3d-score",
    "hdr3d-colourmap",     "hdr3d-groups", "hdr3d-rig",           "hdr3d-import", "hdr3d-odometry"};

TEST(Tools, HelpAndVersion) {
  test::ScratchDir dir;
  for (const std::string& tool : kTools) {
    Result help = RunTool(dir, tool + " --help");
    EXPECT_EQ(help.exit_code, 0) << tool;
    EXPECT_NE(help.out.find("--threads"), std::string::npos) << tool;
    EXPECT_NE(help.out.find("--report"), std::string::npos) << tool;
    Result version = RunTool(dir, tool + " --version");
    EXPECT_EQ(version.exit_code, 0) << tool;
    EXPECT_NE(version.out.find(tool + " (hdr3d) "), std::string::npos) << version.out;
    Result bad_flag = RunTool(dir, tool + " --no-such-flag x");
    EXPECT_EQ(bad_flag.exit_code, 2) << tool;
    EXPECT_EQ(Lines(bad_flag.err), 1) << bad_flag.err;
    EXPECT_NE(bad_flag.err.find(tool + ": usage error"), std::string::npos) << bad_flag.err;
  }
}

// Positive and non-negative options refuse what CLI11's own checks let through (NaN) or
// describe with DBL_MAX's 309 digits (a negative value), in a few words on one line.
TEST(Tools, PositiveOptionsRefuseNonFiniteAndNegativeValues) {
  test::ScratchDir dir;
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"nan", "is not finite"},  {"inf", "is not finite"}, {"1e999", "is not finite"},
      {"-1", "is not positive"}, {"0", "is not positive"}, {"abc", "is not a number"}};
  for (const auto& [value, says] : cases) {
    Result r = RunTool(dir, "hdr3d-synth --fps " + value + " -o " + dir / "out");
    EXPECT_EQ(r.exit_code, 2) << value;
    EXPECT_EQ(Lines(r.err), 1) << r.err;
    EXPECT_NE(r.err.find("--fps: Value " + value + " " + says), std::string::npos) << r.err;
    EXPECT_FALSE(std::filesystem::exists(dir / "out")) << value;
  }
}

TEST(ConvertDepth, ConvertsABatchAndWritesAReport) {
  test::ScratchDir dir;
  std::filesystem::create_directories(dir / "in");
  std::filesystem::create_directories(dir / "out");
  for (int i = 0; i < 3; ++i) {
    cv::Mat1w mm(48, 64, static_cast<uint16_t>(1000 + 500 * i));
    mm(0, 0) = 0;
    cv::imwrite(dir / ("in/frame" + std::to_string(i) + ".png"), mm);
  }
  Result r = RunTool(dir, "hdr3d-convert-depth " + dir / "in" + " --out-dir " + dir / "out" +
                              " --report " + dir / "report.json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err, "");  // quiet on success
  EXPECT_EQ(r.out, "");
  for (int i = 0; i < 3; ++i) {
    const DepthMap d = ReadDepthExr(dir / ("out/frame" + std::to_string(i) + ".exr"));
    EXPECT_FLOAT_EQ(d.depth_m(5, 5), 1.0f + 0.5f * i);
    EXPECT_EQ(d.depth_m(0, 0), 0.0f);
    EXPECT_GT(d.certainty(5, 5), 0.0f);
  }
  const std::string report = test::ReadText(dir / "report.json");
  EXPECT_NE(report.find("\"valid_fraction\""), std::string::npos);
  EXPECT_NE(report.find("\"timings_s\""), std::string::npos);
}

// --out-dir is created when missing, as -o DIR is by hdr3d-synth (one vocabulary, docs/tools.md);
// a failing run removes the folders it created.
TEST(ConvertDepth, OutDirIsCreatedAndAFailedRunRemovesIt) {
  test::ScratchDir dir;
  cv::imwrite(dir / "a.png", cv::Mat1w(48, 64, static_cast<uint16_t>(1500)));
  Result r = RunTool(dir, "hdr3d-convert-depth " + dir / "a.png" + " --out-dir " + dir / "new/sub");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err, "");
  EXPECT_FLOAT_EQ(ReadDepthExr(dir / "new/sub/a.exr").depth_m(3, 3), 1.5f);
  test::WriteText(dir / "bad.png", "not a PNG");
  r = RunTool(dir, "hdr3d-convert-depth " + dir / "bad.png" + " --out-dir " + dir / "other/sub");
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("bad.png"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "other")) << "a failed run left its folder";
}

// --verbose names the outputs and the stages in the order they ran: read, merge, write (the
// report's timings_s keys are sorted, and were printed in that order before).
TEST(Verbose, ListsTheStagesInTheOrderTheyRan) {
  test::ScratchDir dir;
  cv::imwrite(dir / "a.png", cv::Mat1w(48, 64, static_cast<uint16_t>(7500)));
  cv::imwrite(dir / "b.png", cv::Mat1w(48, 64, static_cast<uint16_t>(7600)));
  const Result r = RunTool(dir, "hdr3d-merge-depth " + dir / "a.png " + dir / "b.png" +
                                    " --depth-model " + std::string(HDR3D_SOURCE_DIR) +
                                    "/examples/depth-model-tum.yaml -o " + dir / "m.exr --verbose");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const size_t at = r.err.find("stages: ");
  ASSERT_NE(at, std::string::npos) << r.err;
  const std::string line = r.err.substr(at, r.err.find('\n', at) - at);
  const size_t read = line.find("read "), merge = line.find("merge "), write = line.find("write ");
  ASSERT_NE(write, std::string::npos) << line;
  EXPECT_LT(read, merge) << line;
  EXPECT_LT(merge, write) << line;
  EXPECT_NE(r.err.find("wrote " + dir / "m.exr"), std::string::npos) << r.err;
}

// Two runs give the same bytes (no time stamp or uninitialised padding in the EXR). The
// conversion is single-threaded, so --threads is not varied: that would test nothing.
TEST(ConvertDepth, OutputIsByteIdenticalAcrossRuns) {
  test::ScratchDir dir;
  cv::Mat1w raw(120, 160);
  cv::randu(raw, 400, 1100);
  cv::imwrite(dir / "raw.pgm", raw);
  for (const char* run : {"1", "2"}) {
    Result r = RunTool(dir, std::string("hdr3d-convert-depth --format kinect-pgm ") +
                                dir / "raw.pgm" + " -o " + dir / run + ".exr");
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  EXPECT_EQ(test::ReadText(dir / "1.exr"), test::ReadText(dir / "2.exr"));
}

TEST(ConvertDepth, BadInputsExitTwoWithOneLineAndNoOutput) {
  test::ScratchDir dir;
  cv::imwrite(dir / "ok.png", cv::Mat1w(8, 8, 1500));
  cv::imwrite(dir / "eight.png", cv::Mat1b(8, 8, 15));
  test::WriteText(dir / "empty.png", "");
  test::WriteText(dir / "bad-model.yaml",
                  "%YAML:1.0\n---\nformat: hdr3d-depth-model\nversion: 9\n");
  const std::string ok_bytes = test::ReadText(dir / "ok.png");
  struct Case {
    std::string args, fragment;
  };
  const std::vector<Case> cases = {
      {dir / "missing.png -o " + dir / "o.exr", "no such file"},
      {dir / "empty.png -o " + dir / "o.exr", "empty"},
      {dir / "eight.png -o " + dir / "o.exr", "16-bit"},
      {dir / "ok.png -o " + dir / "ok.png", "overwrite an input"},
      {dir / "ok.png --depth-model " + dir / "bad-model.yaml -o " + dir / "o.exr",
       "unknown format version 9"},
      {dir / "ok.png --format tiff16 -o " + dir / "o.exr", "unknown depth image format"},
      {dir / "ok.png " + dir / "ok.png -o " + dir / "o.exr", "exactly one input"},
      {dir / "ok.png", "--out"},
      {dir.path().string() + "/*.nomatch -o " + dir / "o.exr", "matches no files"},
  };
  for (const Case& c : cases) {
    Result r = RunTool(dir, "hdr3d-convert-depth " + c.args);
    EXPECT_EQ(r.exit_code, 2) << c.args << "\n" << r.err;
    EXPECT_EQ(Lines(r.err), 1) << c.args << "\n" << r.err;
    EXPECT_NE(r.err.find(c.fragment), std::string::npos) << c.args << "\n" << r.err;
    EXPECT_FALSE(std::filesystem::exists(dir / "o.exr")) << c.args;
  }
  Result missing_dir =
      RunTool(dir, "hdr3d-convert-depth " + dir / "ok.png" + " -o " + dir / "no/such/dir/o.exr");
  EXPECT_EQ(missing_dir.exit_code, 1) << missing_dir.err;  // a runtime failure, not bad input
  EXPECT_EQ(test::ReadText(dir / "ok.png"), ok_bytes);     // input untouched throughout
  EXPECT_EQ(dir.Count(), 4u);                              // nothing new left behind
}

// Every file below `dir`, relative path -> bytes.
std::map<std::string, std::string> Tree(const std::filesystem::path& dir) {
  std::map<std::string, std::string> files;
  for (const auto& e : std::filesystem::recursive_directory_iterator(dir)) {
    if (e.is_regular_file()) {
      files[std::filesystem::relative(e.path(), dir).string()] = test::ReadText(e.path().string());
    }
  }
  return files;
}

TEST(Synth, SameSeedGivesByteIdenticalCapturesWhateverTheThreadCount) {
  test::ScratchDir dir;
  const std::string common = "hdr3d-synth --scene " + std::string(HDR3D_SOURCE_DIR) +
                             "/examples/scenes/bulb-room.yaml --rig " + HDR3D_SOURCE_DIR +
                             "/examples/rig-two-kinects.yaml --mode nd-pair --exposures 1 "
                             "--nd-transmission 1,0.25 --ir";
  Result a = RunTool(dir, common + " --threads 1 -o " + dir / "a");
  ASSERT_EQ(a.exit_code, 0) << a.err;
  EXPECT_EQ(a.err, "");
  Result b = RunTool(dir, common + " --threads 2 -o " + dir / "b");
  ASSERT_EQ(b.exit_code, 0) << b.err;
  Result c = RunTool(dir, common + " --seed 2 -o " + dir / "c");
  ASSERT_EQ(c.exit_code, 0) << c.err;
  const auto ta = Tree(dir.path() / "a"), tb = Tree(dir.path() / "b"), tc = Tree(dir.path() / "c");
  ASSERT_EQ(ta.size(), tb.size());
  for (const auto& [name, bytes] : ta) EXPECT_TRUE(tb.at(name) == bytes) << name;
  EXPECT_FALSE(tc.at("kinect0/000000.colour.png") == ta.at("kinect0/000000.colour.png"));
  EXPECT_TRUE(tc.at("gt/kinect0.depth.exr") == ta.at("gt/kinect0.depth.exr"));  // truth: no noise
  // The layout: per camera frame YAML + images; gt with the truth.
  for (const char* f :
       {"rig.yaml", "depth-model.yaml", "kinect0/000000.yaml", "kinect0/000000.colour.png",
        "kinect0/000000.depth.png", "kinect1/000000.ir.png", "gt/rig.yaml", "gt/response.yaml",
        "gt/scene.yaml", "gt/points.ply", "gt/kinect1.radiance.exr", "gt/kinect1.measurable.png"}) {
    EXPECT_EQ(ta.count(f), 1u) << f;
  }
  const FrameInfo f1 = ReadFrameYaml((dir.path() / "a/kinect1/000000.yaml").string());
  EXPECT_EQ(f1.nd_transmission, 0.25);
  EXPECT_EQ(f1.colour_exposure_k, 0.25);
  // The captured raw depth decodes with the tool that reads cameras.
  Result conv = RunTool(dir, "hdr3d-convert-depth --format png16 --preset kinect " +
                                 dir / "a/kinect0/000000.depth.png" + " -o " + dir / "d.exr");
  EXPECT_EQ(conv.exit_code, 0) << conv.err;
}

TEST(Synth, BadInputsExitTwo) {
  test::ScratchDir dir;
  const std::string rig = std::string(HDR3D_SOURCE_DIR) + "/examples/rig-two-kinects.yaml";
  const std::string scene = std::string(HDR3D_SOURCE_DIR) + "/examples/scenes/bulb-room.yaml";
  for (const std::string& args :
       {"--rig " + rig + " -o " + dir / "o",                                        // no scene
        "--rig " + rig + " --scene " + dir / "none.yaml -o " + dir / "o",           // missing
        "--rig " + rig + " --scene " + scene + " --exposures 1,0 -o " + dir / "o",  // zero k
        "--rig " + rig + " --scene " + scene + " --exposures 1,nan -o " + dir / "o",
        "--rig " + rig + " --scene " + scene + " --mode nd-pair --nd-transmission 1 -o " +
            dir / "o",
        "--rig " + scene + " --scene " + scene + " -o " + dir / "o",  // a scene as the rig
        "--rig " + rig + " --scene " + scene + " --camera 5 -o " + dir / "o",
        "--rig " + rig + " --scene " + scene + " -o " + std::string(HDR3D_SOURCE_DIR)}) {
    Result r = RunTool(dir, "hdr3d-synth " + args);
    EXPECT_EQ(r.exit_code, 2) << args << "\n" << r.err;
    EXPECT_EQ(Lines(r.err), 1) << r.err;
    EXPECT_FALSE(std::filesystem::exists(dir / "o")) << args;
  }
}

TEST(Info, SummarisesValidFilesAndFlagsInvalidOnes) {
  test::ScratchDir dir;
  WriteRigYaml(dir / "rig.yaml", test::TwoKinectRig());
  WriteDepthModelYaml(dir / "kinect.yaml", DepthModel::KinectDisparity());
  PointCloud7 cloud;
  cloud.points.resize(4);
  for (auto& p : cloud.points) p.z = 1;
  WritePly(dir / "c.ply", cloud);
  test::WriteText(dir / "broken.ply", "ply\nformat ascii 1.0\n");
  Result good = RunTool(
      dir, "hdr3d-info " + dir / "rig.yaml" + " " + dir / "kinect.yaml" + " " + dir / "c.ply");
  EXPECT_EQ(good.exit_code, 0) << good.err;
  EXPECT_EQ(Lines(good.out), 3);
  EXPECT_NE(good.out.find("hdr3d-rig v1, 2 camera(s)"), std::string::npos) << good.out;
  EXPECT_NE(good.out.find("4 points"), std::string::npos) << good.out;
  Result bad = RunTool(dir, "hdr3d-info " + dir / "c.ply" + " " + dir / "broken.ply");
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_EQ(Lines(bad.out), 1);
  EXPECT_EQ(Lines(bad.err), 1);
  EXPECT_NE(bad.err.find(dir / "broken.ply"), std::string::npos) << bad.err;
  // The report records the command line and its schema, and a failed run's report says why.
  Result reported = RunTool(dir, "hdr3d-info " + dir / "c.ply" + " " + dir / "broken.ply" +
                                     " --report " + dir / "r.json");
  EXPECT_EQ(reported.exit_code, 2);
  const std::string report = test::ReadText(dir / "r.json");
  EXPECT_NE(report.find("\"schema_version\": 2"), std::string::npos) << report;
  EXPECT_NE(report.find("\"command_line\": ["), std::string::npos) << report;
  EXPECT_NE(report.find("\"--report\""), std::string::npos) << report;
  Result failed = RunTool(dir, "hdr3d-convert-cloud " + dir / "broken.ply" + " -o " +
                                   dir / "out.ply --report " + dir / "f.json");
  EXPECT_EQ(failed.exit_code, 2);
  EXPECT_FALSE(std::filesystem::exists(dir / "out.ply"));
  const std::string failure = test::ReadText(dir / "f.json");
  EXPECT_NE(failure.find("\"exit_code\": 2"), std::string::npos) << failure;
  EXPECT_NE(failure.find("broken.ply"), std::string::npos) << failure;
  // A bad file first: its name must not reach stdout, glued to the next file's line.
  Result bad_first = RunTool(dir, "hdr3d-info " + dir / "broken.ply" + " " + dir / "c.ply");
  EXPECT_EQ(bad_first.exit_code, 2);
  EXPECT_EQ(bad_first.out.rfind(dir / "c.ply" + ": ", 0), 0u) << bad_first.out;
  EXPECT_EQ(bad_first.out.find("broken"), std::string::npos) << bad_first.out;
}

TEST(ConvertCloud, PlyToAsciiPlyKeepsValues) {
  test::ScratchDir dir;
  PointCloud7 cloud;
  for (int i = 0; i < 10; ++i) {
    Point7 p;
    p.x = 0.1f * i;
    p.z = 2.0f;
    p.light_r = 3.5f * i;
    p.certainty = 1;
    cloud.points.push_back(p);
  }
  WritePly(dir / "in.ply", cloud);
  Result r =
      RunTool(dir, "hdr3d-convert-cloud " + dir / "in.ply" + " -o " + dir / "out.ply" + " --ascii");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const PointCloud7 back = ReadPly(dir / "out.ply");
  ASSERT_EQ(back.size(), 10u);
  EXPECT_EQ(back.points[7].x, cloud.points[7].x);
  EXPECT_EQ(back.points[7].light_r, cloud.points[7].light_r);
  EXPECT_EQ(test::ReadText(dir / "out.ply").find("format ascii 1.0"), 4u);
}

}  // namespace
}  // namespace hdr3d

namespace hdr3d {
namespace {

// The files hdr3d writes, read by the programs users open them in (cv2, Open3D).
TEST(PeerReaders, OpenCvAndOpen3dReadWhatWeWrite) {
  if (!std::filesystem::exists("/usr/bin/python3")) GTEST_SKIP() << "no /usr/bin/python3";
  test::ScratchDir dir;
  const Rig rig = test::TwoKinectRig();
  WriteRigYaml(dir / "rig.yaml", rig);
  std::string json = "{\"cameras\": [";
  auto list = [](const auto& values) {
    std::string s = "[";
    char buf[64];
    for (size_t i = 0; i < values.size(); ++i) {
      std::snprintf(buf, sizeof(buf), "%.17g", static_cast<double>(values[i]));
      s += (i ? ", " : "") + std::string(buf);
    }
    return s + "]";
  };
  for (size_t i = 0; i < rig.cameras.size(); ++i) {
    const RigCamera& c = rig.cameras[i];
    const Eigen::Matrix3d k = c.colour.intrinsics().Matrix();
    std::vector<double> kv, rv, tv;
    for (int r = 0; r < 3; ++r) {
      for (int col = 0; col < 3; ++col) {
        kv.push_back(k(r, col));
        rv.push_back(c.ref_from_depth.rotation(r, col));
      }
      tv.push_back(c.ref_from_depth.translation(r));
    }
    const auto d = c.colour.distortion().AsArray();
    json += std::string(i ? ", " : "") + "{\"name\": \"" + c.name +
            "\", \"colour_K\": " + list(kv) +
            ", \"colour_dist\": " + list(std::vector<double>(d.begin(), d.end())) +
            ", \"ref_R\": " + list(rv) + ", \"ref_t\": " + list(tv) + "}";
  }
  json += "]";
  RadianceImage radiance;
  radiance.light.create(2, 3, CV_32FC3);
  std::vector<float> bgr;
  for (int i = 0; i < 18; ++i) bgr.push_back(0.001f * static_cast<float>(i * i * i) + 0.5f);
  std::memcpy(radiance.light.ptr<float>(), bgr.data(), bgr.size() * sizeof(float));
  radiance.certainty = cv::Mat1f(2, 3, 1.0f);
  WriteRadianceExr(dir / "radiance.exr", radiance);
  json += ", \"radiance_bgr\": " + list(bgr);
  PointCloud7 cloud;
  std::vector<float> xyz;
  std::vector<int> rgb;
  for (int i = 0; i < 50; ++i) {
    Point7 p;
    p.x = 0.01f * i;
    p.y = -0.02f * i;
    p.z = 1.0f + 0.003f * i;
    p.light_r = 1.0f * i;
    p.light_g = 0.5f;
    p.light_b = 0.1f;
    p.light_certainty = 1;
    p.certainty = 1;
    cloud.points.push_back(p);
  }
  AssignDisplayColours(&cloud, DisplayColours::kNormalised);
  std::vector<Normal> normals;
  std::vector<float> nxyz, light_r;
  std::vector<int> cams;
  for (size_t i = 0; i < cloud.size(); ++i) {
    Point7& p = cloud.points[i];
    p.camera_id = static_cast<uint16_t>(i % 3);
    const float a = 0.05f * static_cast<float>(i);
    normals.push_back({std::sin(a), 0.0f, -std::cos(a)});
    xyz.insert(xyz.end(), {p.x, p.y, p.z});
    rgb.insert(rgb.end(), {p.red, p.green, p.blue});
    nxyz.insert(nxyz.end(), {normals.back().x, normals.back().y, normals.back().z});
    cams.push_back(p.camera_id);
    light_r.push_back(p.light_r);
  }
  WritePly(dir / "cloud.ply", cloud, PlyEncoding::kBinaryLittleEndian, &normals);
  json += ", \"xyz\": " + list(xyz) + ", \"rgb\": " + list(rgb) + ", \"normals\": " + list(nxyz) +
          ", \"camera\": " + list(cams) + ", \"light_r\": " + list(light_r) + "}";
  test::WriteText(dir / "expected.json", json);
  const std::string cmd = "/usr/bin/python3 " + std::string(HDR3D_SOURCE_DIR) +
                          "/tests/peers/read_with_peers.py " + dir.path().string() + " > " +
                          dir / "peers.log" + " 2>&1";
  const int status = std::system(cmd.c_str());
  const int code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  const std::string log = test::ReadText(dir / "peers.log");
  if (code == 77) GTEST_SKIP() << log;
  EXPECT_EQ(code, 0) << log;
  std::cout << log;
}

// hdr3d-colourmap: a depth ramp of known values through the grey map lands on the codes its
// range says, holes stay black, the bar is beside it, and the default range is the percentiles.
TEST(Colourmap, DepthRampGreyCodesHolesAndBar) {
  test::ScratchDir dir;
  DepthMap depth;
  depth.depth_m.create(20, 101);
  for (int x = 0; x < 101; ++x) depth.depth_m.col(x).setTo(1.0f + 0.04f * x);  // 1 .. 5 m
  depth.depth_m(5, 50) = 0;                                                    // a hole
  depth.certainty = cv::Mat1f(depth.depth_m.size(), 1.0f);
  depth.certainty.setTo(0, depth.depth_m == 0);
  depth.count = cv::Mat1b(depth.depth_m.size(), uchar{1});
  depth.count.setTo(0, depth.depth_m == 0);
  WriteDepthExr(dir / "d.exr", depth);
  Result r = RunTool(dir, "hdr3d-colourmap " + dir / "d.exr" + " -o " + dir / "g.png" +
                              " --map grey --range 1,5 --no-bar --report " + dir / "g.json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const cv::Mat g = cv::imread(dir / "g.png");
  ASSERT_EQ(g.size(), depth.depth_m.size());
  for (int x = 0; x < 101; x += 10) {
    EXPECT_NEAR(g.at<cv::Vec3b>(0, x)[1], std::lround(255 * 0.04 * x / 4), 1) << x;
  }
  EXPECT_EQ(g.at<cv::Vec3b>(5, 50), cv::Vec3b(0, 0, 0));
  Result bar = RunTool(dir, "hdr3d-colourmap " + dir / "d.exr" + " -o " + dir / "b.png" +
                                " --report " + dir / "b.json");
  ASSERT_EQ(bar.exit_code, 0) << bar.err;
  EXPECT_GT(cv::imread(dir / "b.png").cols, 101 + 20);
  const std::string report = test::ReadText(dir / "b.json");
  // 1st and 99th percentiles of 2019 values spread evenly over 1 .. 5 m.
  const size_t lo = report.find("\"lo\": "), hi = report.find("\"hi\": ");
  ASSERT_NE(lo, std::string::npos);
  EXPECT_NEAR(std::stod(report.substr(lo + 6)), 1.04, 0.02);
  EXPECT_NEAR(std::stod(report.substr(hi + 6)), 4.96, 0.02);
  Result bad = RunTool(dir, "hdr3d-colourmap " + dir / "d.exr --channel light -o " + dir / "x.png");
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_EQ(Lines(bad.err), 1) << bad.err;
  EXPECT_NE(bad.err.find("Z, certainty, count"), std::string::npos) << bad.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "x.png"));
}

}  // namespace
}  // namespace hdr3d

namespace hdr3d {
namespace {

// Depth people can open (issue 22): hdr3d-convert-depth exports raw images and depth EXRs to
// 16-bit millimetre PNG/TIFF, which OpenCV and Open3D read back to the same millimetres; a
// single-channel EXR written by OpenCV ('Y') is read as depth; an output's type follows its
// extension, and an extension that names no depth type is refused.
TEST(ConvertDepth, ExportsMillimetresThatOpenCvAndOpen3dRead) {
  test::ScratchDir dir;
  cv::Mat1w mm(30, 40);
  cv::randu(mm, 300, 9000);
  mm(3, 4) = 0;  // a hole
  cv::imwrite(dir / "raw.png", mm);
  // Raw -> EXR -> PNG and raw -> TIFF: the millimetres come back exactly.
  ASSERT_EQ(
      RunTool(dir, "hdr3d-convert-depth " + dir / "raw.png" + " -o " + dir / "d.exr").exit_code, 0);
  Result r = RunTool(dir, "hdr3d-convert-depth " + dir / "d.exr" + " -o " + dir / "back.png");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  ASSERT_EQ(RunTool(dir, "hdr3d-convert-depth " + dir / "raw.png" + " -o " + dir / "direct.tif")
                .exit_code,
            0);
  for (const char* f : {"back.png", "direct.tif"}) {
    const cv::Mat back = cv::imread(dir / f, cv::IMREAD_ANYDEPTH);
    ASSERT_EQ(back.type(), CV_16UC1) << f;
    EXPECT_EQ(cv::countNonZero(back != mm), 0) << f;
  }
  // --out-dir with --out-ext.
  r = RunTool(
      dir, "hdr3d-convert-depth " + dir / "d.exr" + " --out-dir " + dir / "mm" + " --out-ext .png");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(test::ReadText(dir / "mm/d.png"), test::ReadText(dir / "back.png"));

  // OpenCV's own single-channel float EXR ('Y', metres) is read as depth.
  if (std::filesystem::exists("/usr/bin/python3")) {
    const std::string py =
        "OPENCV_IO_ENABLE_OPENEXR=1 /usr/bin/python3 -c \"import cv2, numpy as np, sys; "
        "d = np.zeros((3, 5), np.float32); d[1, 2] = 1.25; d[2, 4] = 2.5; "
        "sys.exit(0 if cv2.imwrite('" +
        dir / "cv.exr" + "', d) else 1)\"";
    ASSERT_EQ(std::system(py.c_str()), 0);
    r = RunTool(dir, "hdr3d-convert-depth " + dir / "cv.exr" + " -o " + dir / "cv.png");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const cv::Mat1w cv_mm = cv::imread(dir / "cv.png", cv::IMREAD_ANYDEPTH);
    EXPECT_EQ(cv_mm(1, 2), 1250);
    EXPECT_EQ(cv_mm(2, 4), 2500);
    EXPECT_EQ(cv::countNonZero(cv_mm), 2);

    // Open3D reads the exported PNG to the same millimetres.
    const std::string o3d =
        "/usr/bin/python3 -c \"import sys, numpy as np\ntry:\n import open3d as o3d\nexcept "
        "ImportError:\n sys.exit(77)\nimport cv2\na = np.asarray(o3d.io.read_image('" +
        dir / "back.png" + "'))\nb = cv2.imread('" + dir / "raw.png" +
        "', cv2.IMREAD_ANYDEPTH)\nsys.exit(0 if a.dtype == np.uint16 and (a == b).all() else "
        "1)\" > " +
        dir / "o3d.log" + " 2>&1";
    const int status = std::system(o3d.c_str());
    const int code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    if (code != 77) {
      EXPECT_EQ(code, 0) << test::ReadText(dir / "o3d.log");
    }
  }
}

TEST(ConvertDepth, AnOutputTypeFollowsItsExtensionOrIsRefused) {
  test::ScratchDir dir;
  cv::imwrite(dir / "raw.png", cv::Mat1w(8, 8, uint16_t{1000}));
  for (const char* name : {"out.jpg", "out.ply", "out"}) {
    const Result r = RunTool(dir, "hdr3d-convert-depth " + dir / "raw.png" + " -o " + dir / name);
    EXPECT_EQ(r.exit_code, 2) << name;
    EXPECT_EQ(Lines(r.err), 1) << r.err;
    EXPECT_NE(r.err.find("unknown depth output type"), std::string::npos) << r.err;
    EXPECT_FALSE(std::filesystem::exists(dir / name)) << name;
  }
  // Beyond 65.535 m a millimetre image cannot hold the depth: refused, naming the input.
  DepthMap far;
  far.depth_m = cv::Mat1f(4, 4, 70.0f);
  far.certainty = cv::Mat1f(4, 4, 1.0f);
  WriteDepthExr(dir / "far.exr", far);
  const Result r = RunTool(dir, "hdr3d-convert-depth " + dir / "far.exr" + " -o " + dir / "f.png");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("far.exr"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("65.535 m"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "f.png"));
}

}  // namespace
}  // namespace hdr3d

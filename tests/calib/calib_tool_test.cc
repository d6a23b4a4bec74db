// hdr3d-calibrate as a user meets it: image lists, a stereo pair, and bad input (no board
// anywhere, mismatched sizes, a corrupt image among good ones).

#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "calib/calib_test_util.h"
#include "hdr3d/io/frame_io.h"
#include "hdr3d/io/yaml_io.h"
#include "test_util.h"

namespace hdr3d {
namespace {

Eigen::Matrix3d K() {
  Eigen::Matrix3d k;
  k << 610, 0, 322.5, 0, 608, 236.5, 0, 0, 1;
  return k;
}

// `count` drawn board images board%02d.png in `folder` (9x6, 30 mm squares, 640x480).
std::vector<std::string> WriteBoards(const std::string& folder, int count) {
  std::filesystem::create_directories(folder);
  calib::Checkerboard board;
  board.square_m = 0.03;
  std::vector<std::string> paths;
  const std::vector<Pose> poses = test::VariedBoardPoses(board, count);
  for (int i = 0; i < count; ++i) {
    char name[32];
    std::snprintf(name, sizeof(name), "/board%02d.png", i);
    paths.push_back(folder + name);
    cv::imwrite(paths.back(), test::DrawBoard(board, K(), poses[i], {640, 480}));
  }
  return paths;
}

TEST(CalibrateTool, HelpAndVersion) {
  test::ScratchDir dir;
  const test::ToolResult help = test::RunTool(dir, "hdr3d-calibrate --help");
  EXPECT_EQ(help.exit_code, 0);
  for (const char* flag : {"--capture", "--images", "--right-images", "--board", "--square-m",
                           "--fix-aspect", "--fix-k3", "--zero-tangential", "--robust-loss-px",
                           "--residuals-png", "--report", "--threads"}) {
    EXPECT_NE(help.out.find(flag), std::string::npos) << flag;
  }
  const test::ToolResult version = test::RunTool(dir, "hdr3d-calibrate --version");
  EXPECT_EQ(version.exit_code, 0);
  EXPECT_NE(version.out.find("hdr3d-calibrate (hdr3d) "), std::string::npos);
}

TEST(CalibrateTool, SingleSensorFromAGlob) {
  test::ScratchDir dir;
  WriteBoards(dir / "in", 8);
  const test::ToolResult r = test::RunTool(
      dir, "hdr3d-calibrate --images '" + (dir / "in") + "/board*.png' --square-m 0.03 " +
               "--fix-k3 --zero-tangential -o " + (dir / "camera.yaml") + " --report " +
               (dir / "report.json") + " --residuals-png " + (dir / "residuals.png"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err, "");
  EXPECT_EQ(r.out, "");
  const VirtualCamera cam = ReadVirtualCameraYaml(dir / "camera.yaml");
  EXPECT_NEAR(cam.model.intrinsics().fx, 610, 1.0);
  EXPECT_NEAR(cam.model.intrinsics().fy, 608, 1.0);
  EXPECT_NEAR(cam.model.intrinsics().cx, 322.5, 1.0);
  EXPECT_NEAR(cam.model.intrinsics().cy, 236.5, 1.0);
  EXPECT_EQ(cam.model.distortion().k3, 0);
  EXPECT_EQ(cam.model.distortion().p1, 0);
  const nlohmann::json res = nlohmann::json::parse(test::ReadText(dir / "report.json"))["results"];
  EXPECT_EQ(res["mode"], "images");
  EXPECT_LT(res["rms_px"].get<double>(), 0.1);
  EXPECT_EQ(res["sensors"][0]["views"].size(), 8u);
  EXPECT_GT(res["sensors"][0]["sigma"]["fx"].get<double>(), 0);
  EXPECT_EQ(res["sensors"][0]["sigma"]["k3"].get<double>(), 0);
  const cv::Mat png = cv::imread(dir / "residuals.png");
  EXPECT_GT(png.cols, 400);
}

TEST(CalibrateTool, NoBoardAnywhereIsOneLineAndExitTwo) {
  test::ScratchDir dir;
  std::filesystem::create_directories(dir / "in");
  for (int i = 0; i < 3; ++i) {
    cv::imwrite(dir / ("in/blank" + std::to_string(i) + ".png"), cv::Mat1b(480, 640, uchar(90)));
  }
  const test::ToolResult r = test::RunTool(dir, "hdr3d-calibrate --images " + (dir / "in") +
                                                    " --square-m 0.03 -o " + (dir / "camera.yaml"));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(test::Lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("no 9x6 board found in any of the 3 images"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "camera.yaml"));
}

TEST(CalibrateTool, MismatchedImageSizesAreExitTwo) {
  test::ScratchDir dir;
  std::vector<std::string> paths = WriteBoards(dir / "in", 5);
  cv::Mat small;
  cv::resize(cv::imread(paths[3]), small, {320, 240});
  cv::imwrite(paths[3], small);
  const test::ToolResult r = test::RunTool(dir, "hdr3d-calibrate --images " + (dir / "in") +
                                                    " --square-m 0.03 -o " + (dir / "camera.yaml"));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(test::Lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("board03.png"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("320x240"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "camera.yaml"));
}

TEST(CalibrateTool, ACorruptImageAmongGoodOnesIsSkippedWithAWarning) {
  test::ScratchDir dir;
  std::vector<std::string> paths = WriteBoards(dir / "in", 6);
  test::WriteText(paths[2], "this is not a PNG");
  const test::ToolResult r =
      test::RunTool(dir, "hdr3d-calibrate --images " + (dir / "in") + " --square-m 0.03 -o " +
                             (dir / "camera.yaml") + " --report " + (dir / "report.json"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(test::Lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("warning"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("board02.png"), std::string::npos) << r.err;
  const nlohmann::json res = nlohmann::json::parse(test::ReadText(dir / "report.json"))["results"];
  ASSERT_EQ(res["skipped_images"].size(), 1u);
  EXPECT_NE(res["skipped_images"][0]["image"].get<std::string>().find("board02.png"),
            std::string::npos);
  EXPECT_EQ(res["sensors"][0]["views"].size(), 5u);
  EXPECT_NEAR(ReadVirtualCameraYaml(dir / "camera.yaml").model.intrinsics().fx, 610, 1.0);
  // --quiet silences the warning.
  const test::ToolResult q =
      test::RunTool(dir, "hdr3d-calibrate -q --images " + (dir / "in") + " --square-m 0.03 -o " +
                             (dir / "camera2.yaml"));
  EXPECT_EQ(q.exit_code, 0);
  EXPECT_EQ(q.err, "");
}

TEST(CalibrateTool, UsageErrors) {
  test::ScratchDir dir;
  WriteBoards(dir / "in", 3);
  const std::string in = " --images " + (dir / "in") + " ";
  for (const std::string& args :
       {in + "-o " + (dir / "x.yaml"),                               // no --square-m
        in + "--square-m 0.03 --board 9by6 -o " + (dir / "x.yaml"),  // bad board
        in + "--square-m 0.03 --right-images " + (dir / "in") + " -o " + (dir / "x.yaml"),
        std::string(" --square-m 0.03 -o ") + (dir / "x.yaml"),    // no input
        in + "--square-m 0.03 -o " + (dir / "in/board00.png")}) {  // output = input
    const test::ToolResult r = test::RunTool(dir, "hdr3d-calibrate" + args);
    EXPECT_EQ(r.exit_code, 2) << args << "\n" << r.err;
    EXPECT_EQ(test::Lines(r.err), 1) << args << "\n" << r.err;
  }
}

// A one-camera capture whose colour and IR images are the same drawings (so colour_from_depth
// is the identity), in the capture layout.
void WriteCapture(const std::string& capture, int views) {
  Rig rig;
  RigCamera cam;
  cam.name = "cam";
  cam.colour = CameraModel({500, 500, 0, 319.5, 239.5, 640, 480}, {});
  cam.depth = cam.colour;
  rig.cameras.push_back(cam);
  std::filesystem::create_directories(capture + "/cam");
  WriteRigYaml(capture + "/rig.yaml", rig);
  calib::Checkerboard board;
  board.square_m = 0.03;
  const std::vector<Pose> poses = test::VariedBoardPoses(board, views);
  for (int v = 0; v < views; ++v) {
    char stem[16];
    std::snprintf(stem, sizeof(stem), "%06d", v);
    const cv::Mat1b image = test::DrawBoard(board, K(), poses[v], {640, 480});
    cv::Mat1w ir;
    image.convertTo(ir, CV_16U, 1023.0 / 255.0);
    cv::Mat colour;
    cv::cvtColor(image, colour, cv::COLOR_GRAY2BGR);
    FrameInfo info;
    info.camera = "cam";
    info.index = v;
    info.colour_file = std::string(stem) + ".colour.png";
    info.ir_file = std::string(stem) + ".ir.png";
    cv::imwrite(capture + "/cam/" + info.colour_file, colour);
    cv::imwrite(capture + "/cam/" + info.ir_file, ir);
    WriteFrameYaml(capture + "/cam/" + stem + ".yaml", info);
  }
}

TEST(CalibrateTool, CaptureFolder) {
  test::ScratchDir dir;
  const std::string capture = dir / "capture";
  WriteCapture(capture, 6);
  const std::string args = "hdr3d-calibrate --capture " + capture + " --square-m 0.03 -o " +
                           (dir / "rig.yaml") + " --report " + (dir / "report.json");
  test::ToolResult r = test::RunTool(dir, args);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err, "");
  const Rig rig = ReadRigYaml(dir / "rig.yaml");
  ASSERT_EQ(rig.cameras.size(), 1u);
  EXPECT_EQ(rig.cameras[0].name, "cam");
  EXPECT_NEAR(rig.cameras[0].colour.intrinsics().fx, 610, 1.0);
  EXPECT_NEAR(rig.cameras[0].depth.intrinsics().fy, 608, 1.0);
  EXPECT_LT(rig.cameras[0].colour_from_depth.translation.norm(), 1e-4);

  // Without rig.yaml: the camera folders name the cameras and the images give the sizes; the
  // same calibration.
  std::filesystem::rename(capture + "/rig.yaml", dir / "moved-rig.yaml");
  r = test::RunTool(
      dir, "hdr3d-calibrate --capture " + capture + " --square-m 0.03 -o " + (dir / "rig2.yaml"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(test::ReadText(dir / "rig2.yaml"), test::ReadText(dir / "rig.yaml"));
  std::filesystem::rename(dir / "moved-rig.yaml", capture + "/rig.yaml");

  // One corrupt IR image: skipped with a warning.
  test::WriteText(capture + "/cam/000002.ir.png", "garbage");
  r = test::RunTool(dir, args);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(test::Lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("000002.ir.png"), std::string::npos) << r.err;
  const nlohmann::json res = nlohmann::json::parse(test::ReadText(dir / "report.json"))["results"];
  ASSERT_EQ(res["skipped_images"].size(), 1u);
  EXPECT_EQ(res["skipped_images"][0]["sensor"], "cam/depth");
  EXPECT_EQ(res["skipped_images"][0]["view"], 2);

  // An image whose size disagrees with rig.yaml.
  cv::imwrite(capture + "/cam/000003.colour.png", cv::Mat3b(240, 320, cv::Vec3b(0, 0, 0)));
  r = test::RunTool(dir, "hdr3d-calibrate -q" + args.substr(args.find(' ')));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(test::Lines(r.err), 1) << r.err;  // -q: the error only, not the warning
  EXPECT_NE(r.err.find("000003.colour.png: image is 320x240"), std::string::npos) << r.err;

  // A rig camera without a folder.
  std::filesystem::rename(capture + "/cam", capture + "/other");
  r = test::RunTool(dir, args);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(test::Lines(r.err), 1) << r.err;
}

TEST(CalibrateTool, RealStereoPair) {
  HDR3D_REQUIRE_DEV_DATA("opencv_stereo_chessboard");
  test::ScratchDir dir;
  const std::string data = test::DevDataDir() + "/opencv_stereo_chessboard";
  const test::ToolResult r = test::RunTool(
      dir, "hdr3d-calibrate --images '" + data + "/left*.jpg' --right-images '" + data +
               "/right*.jpg' --board 9x6 --square-m 0.025 -o " + (dir / "left.yaml") +
               " --out-right " + (dir / "right.yaml") + " --report " + (dir / "report.json") +
               " --residuals-png " + (dir / "residuals.png") + " --compare-pairwise");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const VirtualCamera left = ReadVirtualCameraYaml(dir / "left.yaml");
  const VirtualCamera right = ReadVirtualCameraYaml(dir / "right.yaml");
  EXPECT_TRUE(left.ref_from_camera.Matrix().isIdentity(0));
  // ref = the left camera; the right camera sits 83.6 mm to its right (+x).
  EXPECT_NEAR(right.ref_from_camera.translation.norm(), 0.0836, 0.001);
  EXPECT_GT(right.ref_from_camera.translation.x(), 0.08);
  const nlohmann::json res = nlohmann::json::parse(test::ReadText(dir / "report.json"))["results"];
  EXPECT_EQ(res["mode"], "stereo");
  EXPECT_NEAR(res["baseline_m"].get<double>(), 0.0836, 0.001);
  EXPECT_NEAR(res["pairwise"]["baseline_m"].get<double>(), 0.0836, 0.001);
  EXPECT_EQ(res["sensors"].size(), 2u);
  EXPECT_TRUE(res["extrinsics"][0]["sigma"]["translation_m"].is_array());
}

}  // namespace
}  // namespace hdr3d

// Your own data in (issue 22): rigs without a calibration (hdr3d-rig: flags, presets, other tools'
// camera files, pose lists), registered back-projection from four numbers, built-in responses,
// exposure lists in the layouts people keep; and the README's worked examples on the real sets
// in ../shared/data/dev, run with hdr3d commands only (no YAML written by the test).

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <unordered_set>

#include "hdr3d/camera/rgbd_presets.h"
#include "hdr3d/io/camera_formats.h"
#include "hdr3d/io/exr_io.h"
#include "hdr3d/io/frame_io.h"
#include "hdr3d/io/ply_io.h"
#include "hdr3d/io/yaml_io.h"
#include "test_util.h"

namespace hdr3d {
namespace {

using test::RunTool;
using Result = test::ToolResult;

// Runs /usr/bin/python3 on `script`; returns its exit code (77: a module is missing).
int Python(const test::ScratchDir& dir, const std::string& script, std::string* log) {
  test::WriteText(dir / "check.py", script);
  const std::string cmd = "/usr/bin/python3 " + dir / "check.py" + " > " + dir / "py.log" + " 2>&1";
  const int status = std::system(cmd.c_str());
  *log = test::ReadText(dir / "py.log");
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

TEST(RigTool, ExportsToRosOpenCvAndOpen3dAndReadsThemBackBitIdentical) {
  test::ScratchDir dir;
  // A distorted camera with awkward decimals.
  Result r = RunTool(dir,
                     "hdr3d-rig --fx 517.30000000000001 --fy 516.5 --cx 318.6 --cy 255.3 "
                     "--width 640 --height 480 --distortion 0.2624,-0.9531,-0.0054,0.0026,"
                     "1.1633 --name tum -o " +
                         dir / "rig.yaml");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err, "");
  const Rig rig = ReadRigYaml(dir / "rig.yaml");
  ASSERT_EQ(rig.cameras.size(), 1u);
  EXPECT_EQ(rig.cameras[0].colour.intrinsics().fx, 517.3);
  EXPECT_EQ(rig.cameras[0].depth.distortion().k3, 1.1633);
  for (const char* format : {"ros", "opencv", "colmap"}) {
    const std::string f = format;
    const std::string ext = f == "ros" ? ".yaml" : f == "opencv" ? ".yml" : ".txt";
    const std::string file = dir / (std::string("cam_") + format + ext);
    r = RunTool(dir, "hdr3d-rig --rig " + dir / "rig.yaml" + " --export " + format + " -o " + file);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    r = RunTool(dir, "hdr3d-rig --import " + file + " --name tum -o " + dir / "back.yaml");
    ASSERT_EQ(r.exit_code, 0) << format << ": " << r.err;
    EXPECT_EQ(test::ReadText(dir / "back.yaml"), test::ReadText(dir / "rig.yaml")) << format;
  }
  // Open3D has no distortion: exporting a distorted model is refused, one line, nothing written.
  r = RunTool(dir, "hdr3d-rig --rig " + dir / "rig.yaml" + " --export open3d -o " + dir / "o.json");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("distortion"), std::string::npos) << r.err;
  EXPECT_EQ(test::Lines(r.err), 1) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "o.json"));
  // An undistorted one round-trips through Open3D's JSON.
  ASSERT_EQ(RunTool(dir, "hdr3d-rig --camera-preset primesense -o " + dir / "ps.yaml").exit_code,
            0);
  ASSERT_EQ(
      RunTool(dir, "hdr3d-rig --rig " + dir / "ps.yaml" + " --export open3d -o " + dir / "ps.json")
          .exit_code,
      0);
  ASSERT_EQ(
      RunTool(dir, "hdr3d-rig --import " + dir / "ps.json" + " -o " + dir / "ps2.yaml").exit_code,
      0);
  EXPECT_EQ(test::ReadText(dir / "ps2.yaml"), test::ReadText(dir / "ps.yaml"));

  // Their own readers: python3-opencv's FileStorage and python3-open3d.
  std::string log;
  const int cv_code = Python(
      dir,
      "import sys, cv2, numpy as np\n"
      "fs = cv2.FileStorage('" +
          dir / "cam_opencv.yml" +
          "', cv2.FILE_STORAGE_READ)\n"
          "k = fs.getNode('camera_matrix').mat(); d = fs.getNode('distortion_coefficients').mat()\n"
          "ok = k[0, 0] == 517.3 and k[1, 2] == 255.3 and abs(d[4, 0] - 1.1633) == 0 and "
          "fs.getNode('image_width').real() == 640\n"
          "sys.exit(0 if ok else 1)\n",
      &log);
  EXPECT_EQ(cv_code, 0) << log;
  const int o3d_code = Python(
      dir,
      "import sys\ntry:\n import open3d as o3d\nexcept ImportError:\n sys.exit(77)\n"
      "c = o3d.io.read_pinhole_camera_intrinsic('" +
          dir / "ps.json" +
          "')\n"
          "fx, fy = c.get_focal_length(); cx, cy = c.get_principal_point()\n"
          "sys.exit(0 if (c.width, c.height, fx, fy, cx, cy) == (640, 480, 525, 525, 319.5, 239.5) "
          "else 1)\n",
      &log);
  if (o3d_code != 77) {
    EXPECT_EQ(o3d_code, 0) << log;
  }
  // COLMAP's principal point is ours + 0.5 (its pixel (0, 0) is the top-left pixel's corner).
  const std::string colmap = test::ReadText(dir / "cam_colmap.txt");
  EXPECT_NE(colmap.find("1 FULL_OPENCV 640 480 517.29999999999995 516.5 319.10000000000002 "
                        "255.80000000000001 0.26240000000000002"),
            std::string::npos)
      << colmap;
  // And COLMAP's own model_converter reads it, when Debian's colmap is installed.
  if (std::filesystem::exists("/usr/bin/colmap")) {
    std::filesystem::create_directories(dir / "model");
    std::filesystem::copy_file(dir / "cam_colmap.txt", dir / "model/cameras.txt");
    test::WriteText(dir / "model/images.txt", "");
    test::WriteText(dir / "model/points3D.txt", "");
    const std::string cmd = "colmap model_converter --input_path " + dir / "model" +
                            " --output_path " + dir / "model" + " --output_type BIN > " +
                            dir / "colmap.log" + " 2>&1";
    EXPECT_EQ(std::system(cmd.c_str()), 0) << test::ReadText(dir / "colmap.log");
    EXPECT_TRUE(std::filesystem::exists(dir / "model/cameras.bin"));
  }
}

// A colour-depth pair with its extrinsic: Kalibr's camchain and OpenCV's stereo calibration files.
TEST(RigTool, SensorPairsRoundTripThroughKalibrAndOpenCvStereo) {
  test::ScratchDir dir;
  // A camchain as Kalibr writes it (PyYAML block style: sequences at the key's indentation,
  // which OpenCV's YAML reader refuses), cam0 the IR camera.
  test::WriteText(dir / "camchain.yaml",
                  "cam0:\n  cam_overlaps: [1]\n  camera_model: pinhole\n"
                  "  distortion_coeffs: [-0.0913, 0.2875, 0.0012, -0.0007]\n"
                  "  distortion_model: radtan\n  intrinsics: [583.12, 582.77, 318.41, 241.06]\n"
                  "  resolution: [640, 480]\n  rostopic: /camera/ir/image\n"
                  "cam1:\n  T_cn_cnm1:\n"
                  "  - [0.9999641102492554, 0.0016858664850920913, -0.0083027746934094, "
                  "-0.02512837211451543]\n"
                  "  - [-0.0017140862891046986, 0.9999927750501775, -0.003392897823193638, "
                  "0.00013042611416432545]\n"
                  "  - [0.008296994733551397, 0.003407007725199942, 0.9999597752793619, "
                  "-0.0019416361716286626]\n"
                  "  - [0.0, 0.0, 0.0, 1.0]\n  cam_overlaps: [0]\n  camera_model: pinhole\n"
                  "  distortion_coeffs: [0.2281, -0.6318, 0.0004, 0.0011]\n"
                  "  distortion_model: radtan\n  intrinsics: [521.47, 521.9, 325.2, 248.3]\n"
                  "  resolution: [640, 480]\n  rostopic: /camera/rgb/image_color\n");
  Result r = RunTool(
      dir, "hdr3d-rig --import " + dir / "camchain.yaml" + " --name kinect -o " + dir / "rig.yaml");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Rig rig = ReadRigYaml(dir / "rig.yaml");
  ASSERT_EQ(rig.cameras.size(), 1u);
  const RigCamera& c = rig.cameras[0];
  EXPECT_EQ(c.depth.intrinsics().fx, 583.12);
  EXPECT_EQ(c.colour.intrinsics().cy, 248.3);
  EXPECT_EQ(c.colour.distortion().k2, -0.6318);
  EXPECT_EQ(c.colour_from_depth.translation.x(), -0.02512837211451543);  // T is colour from IR
  EXPECT_EQ(c.colour_from_depth.rotation(1, 2), -0.003392897823193638);
  // --first-sensor colour: cam0 is colour, the extrinsic inverted.
  r = RunTool(dir, "hdr3d-rig --import " + dir / "camchain.yaml" +
                       " --first-sensor colour --name kinect -o " + dir / "swapped.yaml");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const RigCamera s = ReadRigYaml(dir / "swapped.yaml").cameras[0];
  EXPECT_EQ(s.colour.intrinsics().fx, 583.12);
  EXPECT_LT(
      (s.colour_from_depth.Matrix() * c.colour_from_depth.Matrix() - Eigen::Matrix4d::Identity())
          .cwiseAbs()
          .maxCoeff(),
      1e-14);

  // Both formats read back bit-identical, both sensor orders.
  for (const char* format : {"kalibr", "opencv-stereo"}) {
    for (const char* first : {"depth", "colour"}) {
      const std::string file = dir / (std::string(format) + "-" + first + ".yml");
      r = RunTool(dir, "hdr3d-rig --rig " + dir / "rig.yaml" + " --export " + format +
                           " --first-sensor " + first + " -o " + file);
      ASSERT_EQ(r.exit_code, 0) << r.err;
      r = RunTool(dir, "hdr3d-rig --import " + file + " --first-sensor " + first +
                           " --name kinect -o " + dir / "back.yaml");
      ASSERT_EQ(r.exit_code, 0) << format << ": " << r.err;
      if (std::string(first) == "depth") {
        EXPECT_EQ(test::ReadText(dir / "back.yaml"), test::ReadText(dir / "rig.yaml")) << format;
      } else {  // two inversions: within rounding
        const RigCamera b = ReadRigYaml(dir / "back.yaml").cameras[0];
        EXPECT_LT(
            (b.colour_from_depth.Matrix() - c.colour_from_depth.Matrix()).cwiseAbs().maxCoeff(),
            1e-14)
            << format;
        EXPECT_EQ(b.colour.intrinsics().fx, c.colour.intrinsics().fx) << format;
      }
    }
  }
  // A distorted model with k3 (the example rig's) exports to OpenCV stereo bit-identically; to
  // Kalibr (no k3) it is refused, in one line, writing nothing.
  const std::string example = std::string(HDR3D_SOURCE_DIR) + "/examples/rig-two-kinects.yaml";
  r = RunTool(dir, "hdr3d-rig --rig " + example + " --camera kinect1 --export opencv-stereo -o " +
                       dir / "k1.yml");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = RunTool(dir,
              "hdr3d-rig --import " + dir / "k1.yml" + " --name kinect1 -o " + dir / "k1.yaml");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  {
    const RigCamera a = ReadRigYaml(example).cameras[1],
                    b = ReadRigYaml(dir / "k1.yaml").cameras[0];
    EXPECT_EQ(a.colour.distortion().AsArray(), b.colour.distortion().AsArray());
    EXPECT_EQ(a.depth.intrinsics().fx, b.depth.intrinsics().fx);
    EXPECT_EQ(a.colour_from_depth.Matrix(), b.colour_from_depth.Matrix());
  }
  r = RunTool(dir, "hdr3d-rig --rig " + example + " --camera kinect1 --export kalibr -o " +
                       dir / "k1k.yaml");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("k3"), std::string::npos) << r.err;
  EXPECT_EQ(test::Lines(r.err), 1);
  EXPECT_FALSE(std::filesystem::exists(dir / "k1k.yaml"));

  // stereo_calib's own two files (intrinsics.yml: M1 D1 M2 D2; extrinsics.yml: R T R1 R2 P1 P2
  // Q), written by python3-opencv as the sample writes them: no image size, T in millimetres.
  std::string log;
  const int write_code =
      Python(dir,
             "import cv2, numpy as np\n"
             "fs = cv2.FileStorage('" +
                 dir / "intrinsics.yml" +
                 "', cv2.FILE_STORAGE_WRITE)\n"
                 "fs.write('M1', np.array([[583.12, 0, 318.41], [0, 582.77, 241.06], [0, 0, 1]]))\n"
                 "fs.write('D1', np.array([[-0.0913, 0.2875, 0.0012, -0.0007, 0.0]]))\n"
                 "fs.write('M2', np.array([[521.47, 0, 325.2], [0, 521.9, 248.3], [0, 0, 1]]))\n"
                 "fs.write('D2', np.array([[0.2281, -0.6318, 0.0004, 0.0011, 0.0]]))\n"
                 "fs.release()\n"
                 "fs = cv2.FileStorage('" +
                 dir / "extrinsics.yml" +
                 "', cv2.FILE_STORAGE_WRITE)\n"
                 "R = cv2.Rodrigues(np.array([0.0034, -0.0083, -0.0017]))[0]\n"
                 "fs.write('R', R)\nfs.write('T', np.array([[-25.1], [0.13], [-1.94]]))\n"
                 "for k in ('R1', 'R2'): fs.write(k, np.eye(3))\n"
                 "for k in ('P1', 'P2'): fs.write(k, np.zeros((3, 4)))\n"
                 "fs.write('Q', np.zeros((4, 4)))\nfs.release()\n"
                 "np.save('" +
                 dir / "R.npy" + "', R)\n",
             &log);
  ASSERT_EQ(write_code, 0) << log;
  r = RunTool(dir, "hdr3d-rig --import " + dir / "intrinsics.yml" + " " + dir / "extrinsics.yml" +
                       " -o " + dir / "stereo.yaml");
  EXPECT_EQ(r.exit_code, 2);  // no size
  EXPECT_NE(r.err.find("--width"), std::string::npos) << r.err;
  r = RunTool(dir, "hdr3d-rig --import " + dir / "intrinsics.yml" + " " + dir / "extrinsics.yml" +
                       " --width 640 --height 480 --translation-unit-m 0.001 -o " +
                       dir / "stereo.yaml");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const RigCamera st = ReadRigYaml(dir / "stereo.yaml").cameras[0];
  EXPECT_EQ(st.depth.intrinsics().fx, 583.12);
  EXPECT_EQ(st.colour.distortion().k1, 0.2281);
  EXPECT_NEAR(st.colour_from_depth.translation.x(), -0.0251, 1e-15);
  EXPECT_NEAR(st.colour_from_depth.translation.z(), -0.00194, 1e-15);
  EXPECT_NEAR(Eigen::AngleAxisd(st.colour_from_depth.rotation).angle(),
              std::sqrt(0.0034 * 0.0034 + 0.0083 * 0.0083 + 0.0017 * 0.0017), 1e-12);

  // Their own readers: PyYAML (Kalibr reads its camchain with it) and OpenCV's FileStorage.
  const int read_code =
      Python(dir,
             "import sys, yaml, cv2, numpy as np\n"
             "k = yaml.safe_load(open('" +
                 dir / "kalibr-depth.yml" +
                 "'))\n"
                 "T = np.array(k['cam1']['T_cn_cnm1'])\n"
                 "ok = k['cam0']['intrinsics'] == [583.12, 582.77, 318.41, 241.06] and "
                 "k['cam1']['distortion_coeffs'] == [0.2281, -0.6318, 0.0004, 0.0011] and "
                 "T[0, 3] == -0.02512837211451543 and T[1, 2] == -0.003392897823193638\n"
                 "fs = cv2.FileStorage('" +
                 dir / "opencv-stereo-depth.yml" +
                 "', cv2.FILE_STORAGE_READ)\n"
                 "ok = ok and fs.getNode('M1').mat()[0, 0] == 583.12 and "
                 "fs.getNode('T').mat()[0, 0] == -0.02512837211451543 and "
                 "fs.getNode('image_width').real() == 640\n"
                 "sys.exit(0 if ok else 1)\n",
             &log);
  EXPECT_EQ(read_code, 0) << log;
}

// OpenCV's stereo chessboard pair: hdr3d-calibrate's two sensor files assemble into one camera
// (no YAML written by hand), and OpenCV's own sample outputs import.
TEST(RigTool, CalibratedSensorsAndOpenCvSampleFilesAssembleIntoARig) {
  HDR3D_REQUIRE_DEV_DATA("opencv_stereo_chessboard");
  test::ScratchDir dir;
  const std::string d = test::DevDataDir() + "/opencv_stereo_chessboard/";
  Result r = RunTool(dir, "hdr3d-calibrate --images '" + d + "left*.jpg' --right-images '" + d +
                              "right*.jpg' --board 9x6 --square-m 0.025 -o " + dir / "left.yaml" +
                              " --out-right " + dir / "right.yaml");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = RunTool(dir, "hdr3d-rig --import " + dir / "left.yaml" + " " + dir / "right.yaml" +
                       " --name stereo -o " + dir / "rig.yaml");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const RigCamera c = ReadRigYaml(dir / "rig.yaml").cameras[0];
  const VirtualCamera left = ReadVirtualCameraYaml(dir / "left.yaml"),
                      right = ReadVirtualCameraYaml(dir / "right.yaml");
  EXPECT_EQ(c.depth.intrinsics().fx, left.model.intrinsics().fx);  // the first file: depth
  EXPECT_EQ(c.colour.intrinsics().fx, right.model.intrinsics().fx);
  EXPECT_LT((c.colour_from_depth.Matrix() - right.ref_from_camera.Inverse().Matrix())
                .cwiseAbs()
                .maxCoeff(),
            1e-15);
  // The baseline PROVENANCE gives for this pair: 3.345 squares of 25 mm.
  EXPECT_NEAR(c.colour_from_depth.translation.norm(), 0.0836, 0.001);
  EXPECT_LT(c.colour_from_depth.translation.x(), 0);  // right from left: the left camera is at -x
  // OpenCV's calibration sample output (one camera) imports with its published numbers.
  r = RunTool(dir, "hdr3d-rig --import " + d + "left_intrinsics.yml -o " + dir / "l.yaml");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NEAR(ReadRigYaml(dir / "l.yaml").cameras[0].colour.intrinsics().fx, 535.9157, 1e-4);
  // Its old stereo_calib intrinsics.yml has no R and T (its extrinsics.yml is not shipped).
  r = RunTool(dir, "hdr3d-rig --import " + d + "intrinsics.yml --width 640 --height 480 -o " +
                       dir / "s.yaml");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("'R': missing"), std::string::npos) << r.err;
}

TEST(RigTool, PlacesOneCameraPerPoseOfATumTrajectoryOrARedwoodLog) {
  test::ScratchDir dir;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<Pose> world_from_camera;
  std::string tum, log;
  for (int i = 0; i < 4; ++i) {
    Eigen::Quaterniond q(1, 0.2 * u(rng), 0.2 * u(rng), 0.2 * u(rng));
    q.normalize();
    Pose p;
    p.rotation = q.toRotationMatrix();
    p.translation = {u(rng), u(rng), 1 + u(rng)};
    world_from_camera.push_back(p);
    char line[256];
    std::snprintf(line, sizeof line, "%.6f %.17g %.17g %.17g %.17g %.17g %.17g %.17g\n",
                  1305031102.1 + i / 30.0, p.translation.x(), p.translation.y(), p.translation.z(),
                  q.x(), q.y(), q.z(), q.w());
    tum += line;
    log += std::to_string(i) + " " + std::to_string(i) + " " + std::to_string(i + 1) + "\n";
    for (int row = 0; row < 4; ++row) {
      const Eigen::Matrix4d m = p.Matrix();
      std::snprintf(line, sizeof line, "%.17g %.17g %.17g %.17g\n", m(row, 0), m(row, 1), m(row, 2),
                    m(row, 3));
      log += line;
    }
  }
  test::WriteText(dir / "traj.txt", "# timestamp tx ty tz qx qy qz qw\n" + tum);
  test::WriteText(dir / "traj.log", log);
  for (const char* list : {"traj.txt", "traj.log"}) {
    const Result r = RunTool(dir, "hdr3d-rig --camera-preset tum-fr1 --poses " + dir / list +
                                      " --name f -o " + dir / "rig.yaml");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const Rig rig = ReadRigYaml(dir / "rig.yaml");
    ASSERT_EQ(rig.cameras.size(), 4u) << list;
    EXPECT_EQ(rig.cameras[2].name, "f00002");
    const Pose ref_from_world = world_from_camera[0].Inverse();
    for (int i = 0; i < 4; ++i) {
      const Pose want = ref_from_world * world_from_camera[i];
      EXPECT_LT((rig.cameras[i].ref_from_depth.Matrix() - want.Matrix()).cwiseAbs().maxCoeff(),
                1e-9)
          << list << " camera " << i;
      EXPECT_EQ(rig.cameras[i].colour.intrinsics().fx, 517.3);
    }
    // And back out as a pose list, relative to the first camera.
    ASSERT_EQ(
        RunTool(dir, "hdr3d-rig --rig " + dir / "rig.yaml" + " --export tum -o " + dir / "out.txt")
            .exit_code,
        0);
    const auto back =
        ParsePoseList(test::ReadText(dir / "out.txt"), "out.txt", PoseListFormat::kTum);
    ASSERT_EQ(back.size(), 4u);
    EXPECT_LT((back[3].world_from_camera.Matrix() - rig.cameras[3].ref_from_depth.Matrix())
                  .cwiseAbs()
                  .maxCoeff(),
              1e-12);
    // COLMAP's images.txt: camera from world, inverted each way; read back as the same rig.
    ASSERT_EQ(RunTool(dir, "hdr3d-rig --rig " + dir / "rig.yaml" + " --export colmap-images -o " +
                               dir / "images.txt")
                  .exit_code,
              0);
    const std::string images = test::ReadText(dir / "images.txt");
    EXPECT_NE(images.find(" 1 f00002\n\n"), std::string::npos) << images;
    ASSERT_EQ(RunTool(dir, "hdr3d-rig --camera-preset tum-fr1 --name f --poses " +
                               dir / "images.txt" + " -o " + dir / "colmap-rig.yaml")
                  .exit_code,
              0);
    const Rig colmap_rig = ReadRigYaml(dir / "colmap-rig.yaml");
    ASSERT_EQ(colmap_rig.cameras.size(), 4u);
    for (int i = 0; i < 4; ++i) {
      EXPECT_LT(
          (colmap_rig.cameras[i].ref_from_depth.Matrix() - rig.cameras[i].ref_from_depth.Matrix())
              .cwiseAbs()
              .maxCoeff(),
          1e-12)
          << i;
    }
  }
  // An images.txt as COLMAP writes it (points lines, one empty): the camera centre is -R^T t.
  test::WriteText(dir / "colmap.txt",
                  "# Image list with two lines of data per image:\n"
                  "#   IMAGE_ID, QW, QX, QY, QZ, TX, TY, TZ, CAMERA_ID, NAME\n"
                  "#   POINTS2D[] as (X, Y, POINT3D_ID)\n"
                  "1 0.70710678118654757 0 0.70710678118654757 0 1 2 3 1 a.jpg\n"
                  "12.5 7.25 -1 100.5 90 4\n"
                  "2 1 0 0 0 -1 0 0 1 b.jpg\n\n");
  const auto colmap = ParsePoseList(test::ReadText(dir / "colmap.txt"), "colmap.txt",
                                    SniffPoseListFormat(test::ReadText(dir / "colmap.txt"), "c"));
  ASSERT_EQ(colmap.size(), 2u);
  EXPECT_EQ(colmap[0].label, "a.jpg");
  // 90 degrees about y: R = [0 0 1; 0 1 0; -1 0 0], C = -R^T (1, 2, 3) = (3, -2, -1).
  EXPECT_LT((colmap[0].world_from_camera.translation - Eigen::Vector3d(3, -2, -1)).norm(), 1e-12);
  EXPECT_LT((colmap[1].world_from_camera.translation - Eigen::Vector3d(1, 0, 0)).norm(), 1e-15);
  // A broken list: one line naming the file and the line.
  test::WriteText(dir / "bad.txt", "1 2 3 4 0 0 0 1\n1 2 3 4 5 6 x 8\n");
  const Result r = RunTool(dir, "hdr3d-rig --fx 500 --width 64 --height 48 --poses " +
                                    dir / "bad.txt" + " -o " + dir / "x.yaml");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("bad.txt: line 2"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "x.yaml"));
}

// Issue 22's acceptance: a registered frame back-projected from four numbers equals eq. 4
// evaluated directly, and each point's colour is the image's RGB (clipped pixels included).
TEST(Backproject, ARegisteredFrameFromFourNumbersIsEq4WithTheImagesOwnRgb) {
  test::ScratchDir dir;
  cv::Mat1w mm(480, 640);
  cv::Mat3b bgr(480, 640);
  cv::RNG rng(22);
  rng.fill(mm, cv::RNG::UNIFORM, 400, 6000);
  rng.fill(bgr, cv::RNG::UNIFORM, 0, 256);
  for (int v = 0; v < 480; v += 7) mm(v, (v * 13) % 640) = 0;  // holes
  bgr(100, 100) = cv::Vec3b(255, 255, 255);                    // clipped in every channel
  bgr(101, 100) = cv::Vec3b(0, 0, 0);
  cv::imwrite(dir / "d.png", mm);
  cv::imwrite(dir / "c.png", bgr);
  const Result r =
      RunTool(dir,
              "hdr3d-backproject --fx 525 --fy 525 --cx 320 --cy 240 "
              "--registered --preset mm --depth " +
                  dir / "d.png" + " --colour " + dir / "c.png" + " -o " + dir / "c.ply");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const PointCloud7 cloud = ReadPly(dir / "c.ply");
  size_t i = 0, checked = 0;
  double worst_m = 0;
  int worst_rgb = 0;
  for (int v = 0; v < 480; ++v) {
    for (int u = 0; u < 640; ++u) {
      if (mm(v, u) == 0) continue;
      ASSERT_LT(i, cloud.size());
      const Point7& p = cloud.points[i++];
      const double z = mm(v, u) / 1000.0;
      worst_m = std::max({worst_m, std::abs(p.x - (u - 320) * z / 525),
                          std::abs(p.y - (v - 240) * z / 525), std::abs(p.z - z)});
      const cv::Vec3b c = bgr(v, u);
      if (worst_rgb == 0 && (p.red != c[2] || p.green != c[1] || p.blue != c[0])) {
        ADD_FAILURE() << "pixel (" << u << ", " << v << "): PLY " << int(p.red) << " "
                      << int(p.green) << " " << int(p.blue) << ", image " << int(c[2]) << " "
                      << int(c[1]) << " " << int(c[0]) << ", light " << p.light_r << " "
                      << p.light_certainty;
      }
      worst_rgb = std::max(
          {worst_rgb, std::abs(p.red - c[2]), std::abs(p.green - c[1]), std::abs(p.blue - c[0])});
      ++checked;
    }
  }
  EXPECT_EQ(i, cloud.size());
  EXPECT_GT(checked, 300000u);
  EXPECT_LE(worst_m, 1e-6);
  EXPECT_EQ(worst_rgb, 0);
  // Without --registered, colour from four numbers is refused (one line, no output).
  const Result no = RunTool(dir, "hdr3d-backproject --fx 525 --preset mm --depth " + dir / "d.png" +
                                     " --colour " + dir / "c.png" + " -o " + dir / "n.ply");
  EXPECT_EQ(no.exit_code, 2);
  EXPECT_NE(no.err.find("--registered"), std::string::npos) << no.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "n.ply"));
}

TEST(Responses, TheBuiltInCurvesDecodeTheirStandards) {
  const Response s = Response::Srgb(8, 3), r = Response::Rec709(8, 3);
  ASSERT_NO_THROW(s.Validate("srgb"));
  ASSERT_NO_THROW(r.Validate("rec709"));
  // Published values: sRGB code 128 is 21.586% linear light (IEC 61966-2-1), code 10 lies on
  // the linear toe (10 / 255 / 12.92); Rec. 709's signal 0.5 is 25.96% light.
  EXPECT_NEAR(s.inverse[0][128], 0.2158605, 1e-6);
  EXPECT_NEAR(s.inverse[2][10], 0.0030353, 1e-6);
  EXPECT_NEAR(Response::Rec709(16, 1).inverse[0][32768], 0.25958, 1e-4);
  EXPECT_EQ(Response::Srgb(16, 1).inverse[0].back(), 1.0f);
  for (int p : {0, 5, 10, 11, 64, 128, 200, 255}) {
    const double v = p / 255.0;
    const double srgb = v <= 0.04045 ? v / 12.92 : std::pow((v + 0.055) / 1.055, 2.4);
    const double rec = v < 0.081 ? v / 4.5 : std::pow((v + 0.099) / 1.099, 1 / 0.45);
    EXPECT_NEAR(s.inverse[1][p], srgb, 1e-7) << p;
    EXPECT_NEAR(r.inverse[1][p], rec, 1e-7) << p;
  }
  // Re-encoding each code's light gives the code back: the curve is the standard's, not a fit.
  for (int p = 0; p < 256; ++p) {
    const double q = s.inverse[0][p];
    const double e = q <= 0.0031308 ? 12.92 * q : 1.055 * std::pow(q, 1 / 2.4) - 0.055;
    EXPECT_EQ(std::lround(e * 255), p);
  }
  EXPECT_EQ(s.certainty[0].front(), 0);
  EXPECT_EQ(s.certainty[0].back(), 0);
  EXPECT_GT(s.certainty[0][128], s.certainty[0][3]);  // a dark code says less about the light
}

// A built-in response takes the images' bit depth: a 16-bit sRGB PNG decodes per 16-bit code.
TEST(Responses, ABuiltInResponseTakesTheImagesBitDepth) {
  test::ScratchDir dir;
  cv::Mat3w image(4, 5, cv::Vec3w(1000, 30000, 65000));
  cv::imwrite(dir / "c16.png", image);
  const Result r = RunTool(dir, "hdr3d-merge-image " + dir / "c16.png" +
                                    " --exposures 1 --response srgb -o " + dir / "r.exr");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const RadianceImage q = ReadRadianceExr(dir / "r.exr");
  auto srgb = [](double v) {
    return v <= 0.04045 ? v / 12.92 : std::pow((v + 0.055) / 1.055, 2.4);
  };
  const cv::Vec3f l = q.light.at<cv::Vec3f>(2, 3);  // B, G, R
  EXPECT_NEAR(l[0], srgb(1000 / 65535.0), 1e-6);
  EXPECT_NEAR(l[1], srgb(30000 / 65535.0), 1e-6);
}

// A camera's bracketed JPEGs: their EXIF (written by exiftool, the metadata tool photographers
// use) gives the exposures: time x ISO x aperture, relative to the first.
TEST(ExposureLists, ExifTimeIsoAndApertureOfJpegs) {
  if (!std::filesystem::exists("/usr/bin/exiftool")) {
    GTEST_SKIP() << "exiftool (libimage-exiftool-perl) is not installed: scripts/install-deps";
  }
  test::ScratchDir dir;
  cv::RNG rng(5);
  // (time, f-number, ISO) of each shot; k relative to the first: 1, 1/4 x 2 (ISO 200), 1/16 x 4
  // (f/4 from f/8) -> 1, 0.5, 0.25.
  const char* tags[3][3] = {{"1/8", "8", "100"}, {"1/32", "8", "200"}, {"1/128", "4", "100"}};
  std::string images;
  for (int i = 0; i < 3; ++i) {
    cv::Mat3b m(24, 32);
    rng.fill(m, cv::RNG::UNIFORM, 20, 230);
    const std::string f = dir / ("shot" + std::to_string(i) + ".jpg");
    cv::imwrite(f, m);
    const std::string cmd = std::string("exiftool -q -overwrite_original -ExposureTime=") +
                            tags[i][0] + " -FNumber=" + tags[i][1] + " -ISO=" + tags[i][2] + " " +
                            f + " > " + dir / "exif.log" + " 2>&1";
    ASSERT_EQ(std::system(cmd.c_str()), 0) << test::ReadText(dir / "exif.log");
    images += " " + f;
  }
  Result r = RunTool(dir, "hdr3d-merge-image" + images + " --exposures exif --response srgb -o " +
                              dir / "exif.exr");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = RunTool(dir, "hdr3d-merge-image" + images + " --exposures 0.125,0.0625,0.03125 " +
                       "--response srgb -o " + dir / "given.exr");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(test::ReadText(dir / "exif.exr"), test::ReadText(dir / "given.exr"));
  // The same for an import: each frame's exposure_k.
  r = RunTool(dir, "hdr3d-import --colour" + images + " --exposures exif -o " + dir / "cap");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_DOUBLE_EQ(ReadFrameYaml(dir / "cap/camera/000002.yaml").colour_exposure_k, 0.03125);
  // A photo without EXIF is refused, naming it.
  cv::imwrite(dir / "plain.jpg", cv::Mat3b(24, 32, cv::Vec3b(9, 9, 9)));
  r = RunTool(dir, "hdr3d-merge-image" + images + " " + dir / "plain.jpg" +
                       " --exposures exif --response srgb -o " + dir / "x.exr");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("plain.jpg: has no EXIF ExposureTime"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "x.exr"));
}

TEST(ExposureLists, DebevecsImageListAndNamedListsGiveTheImagesAndTheirExposures) {
  test::ScratchDir dir;
  cv::RNG rng(3);
  std::vector<std::string> names = {"a.png", "b.png", "c.png"};
  for (const std::string& n : names) {
    cv::Mat3b m(24, 32);
    rng.fill(m, cv::RNG::UNIFORM, 20, 230);
    cv::imwrite(dir / n, m);
  }
  test::WriteText(dir / "times.txt", "1\n1/4\n0.0625\n");
  test::WriteText(dir / "named.txt", "c.png 1/16\na.png 1\nb.png 0.25\n");
  test::WriteText(dir / "image_list.txt",
                  "# Filename exposure 1/shutter_speed f/stop gain(db) ND_filters\n"
                  "a.png 2 0.5 8 0 0\nb.png 1 1 16 6.0206 0\nc.png 0.125 8 8 0 0\n");
  const std::string images = dir / "a.png" + " " + dir / "b.png" + " " + dir / "c.png";
  ASSERT_EQ(RunTool(dir, "hdr3d-merge-image " + images + " --exposure-file " + dir / "times.txt" +
                             " --response srgb -o " + dir / "ref.exr")
                .exit_code,
            0);
  // Named in another order; and the images read from the list itself.
  Result r = RunTool(dir, "hdr3d-merge-image " + images + " --exposure-file " + dir / "named.txt" +
                              " --response srgb -o " + dir / "named.exr");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(test::ReadText(dir / "named.exr"), test::ReadText(dir / "ref.exr"));
  r = RunTool(dir, "hdr3d-merge-image --exposure-file " + dir / "named.txt" +
                       " --response srgb -o " + dir / "listed.exr");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // The list's order differs (c, a, b): the same merge, whose result does not depend on order
  // beyond float rounding.
  const RadianceImage ref = ReadRadianceExr(dir / "ref.exr"),
                      listed = ReadRadianceExr(dir / "listed.exr");
  EXPECT_LT(cv::norm(ref.light, listed.light, cv::NORM_INF),
            1e-6 * cv::norm(ref.light, cv::NORM_INF));
  // Debevec's layout: k = time x (N1/N)^2 x 10^(dB/20): 2 x 1, 1 x 1/4 x 2 (6.02 dB), 0.125.
  // Relative to times.txt (1, 1/4, 1/16) every k is twice as large: the radiance halves.
  r = RunTool(dir, "hdr3d-merge-image --exposure-file " + dir / "image_list.txt" +
                       " --response srgb -o " + dir / "debevec.exr");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const RadianceImage deb = ReadRadianceExr(dir / "debevec.exr");
  EXPECT_LT(cv::norm(deb.light * 2, ref.light, cv::NORM_INF),
            1e-4 * cv::norm(ref.light, cv::NORM_INF));
  // Refused, one line each: ND filters of unknown strength, a list naming only some images.
  test::WriteText(dir / "nd.txt", "a.png 2 0.5 8 0 1\n");
  r = RunTool(dir, "hdr3d-merge-image --exposure-file " + dir / "nd.txt" + " --response srgb -o " +
                       dir / "x.exr");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("nd.txt: line 1: ND_filters"), std::string::npos) << r.err;
  test::WriteText(dir / "two.txt", "a.png 1\nb.png 0.25\n");
  r = RunTool(dir, "hdr3d-estimate-response " + images + " --exposure-file " + dir / "two.txt" +
                       " -o " + dir / "x.yaml");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("does not list the image"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "x.exr"));
  EXPECT_FALSE(std::filesystem::exists(dir / "x.yaml"));
}

// --- the README's worked examples on real data ------------------------------------------------

// A TUM RGB-D pair: a cloud per frame from the fr2 preset, rendered into its own camera.
TEST(OwnData, TumPairFromRawFilesToCloudsAndARender) {
  HDR3D_REQUIRE_DEV_DATA("rgbd_tum_fr2_pair_slambook");
  test::ScratchDir dir;
  const std::string d = test::DevDataDir() + "/rgbd_tum_fr2_pair_slambook/";
  Result r = RunTool(dir, "hdr3d-rig --camera-preset tum-fr2 -o " + dir / "rig.yaml");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = RunTool(dir, "hdr3d-backproject --rig " + dir / "rig.yaml" + " --preset tum --depth " + d +
                       "1_depth.png --colour " + d + "1.png -o " + dir / "1.ply");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // Without a rig file: the same cloud from the preset alone.
  r = RunTool(dir, "hdr3d-backproject --camera-preset tum-fr2 --depth " + d +
                       "1_depth.png --colour " + d + "1.png -o " + dir / "1b.ply");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(test::ReadText(dir / "1.ply"), test::ReadText(dir / "1b.ply"));
  r = RunTool(dir, "hdr3d-render --cloud " + dir / "1.ply" + " --rig " + dir / "rig.yaml" +
                       " --camera camera --out-depth " + dir / "r.exr" + " --png " + dir / "r.png");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // The render into the frame's own camera keeps its coverage and its depth (1 mm).
  const cv::Mat raw = cv::imread(d + "1_depth.png", cv::IMREAD_ANYDEPTH);
  const DepthMap rendered = ReadDepthExr(dir / "r.exr");
  int measured = 0, kept = 0, off = 0;
  for (int v = 0; v < raw.rows; ++v) {
    for (int u = 0; u < raw.cols; ++u) {
      const double z = raw.at<uint16_t>(v, u) / 5000.0;
      if (z == 0) continue;
      ++measured;
      const float zr = rendered.depth_m(v, u);
      if (zr > 0) {
        ++kept;
        off += std::abs(zr - z) > 0.001 + 0.01 * z;
      }
    }
  }
  EXPECT_GT(kept, 0.99 * measured);
  EXPECT_LT(off, 0.01 * measured);
}

// The share of a's voxels (side `side_m`) that hold a point of b too.
double SharedVoxels(const PointCloud7& a, const PointCloud7& b, double side_m) {
  auto key = [&](const Point7& p) {
    const int64_t x = int64_t(std::floor(p.x / side_m)), y = int64_t(std::floor(p.y / side_m)),
                  z = int64_t(std::floor(p.z / side_m));
    return (x * 73856093) ^ (y * 19349663) ^ (z * 83492791);
  };
  std::unordered_set<int64_t> va, vb;
  for (const Point7& p : a.points) va.insert(key(p));
  for (const Point7& p : b.points) vb.insert(key(p));
  size_t shared = 0;
  for (int64_t k : va) shared += vb.count(k);
  return va.empty() ? 0 : double(shared) / double(va.size());
}

// Redwood frames with their odometry.log: one rig from the preset and the poses, a cloud per
// frame, merged in the world of frame 0, rendered.
TEST(OwnData, RedwoodFramesWithPosesMergeIntoOneCloud) {
  HDR3D_REQUIRE_DEV_DATA("rgbd_open3d_testdata");
  test::ScratchDir dir;
  const std::string d = test::DevDataDir() + "/rgbd_open3d_testdata/redwood_synthetic/";
  Result r = RunTool(dir, "hdr3d-rig --import " + d + "camera_primesense.json --poses " + d +
                              "odometry.log --name frame -o " + dir / "rig.yaml");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::string clouds;
  size_t total = 0;
  for (int i = 0; i < 5; ++i) {
    const std::string n = "0000" + std::to_string(i);
    const std::string ply = dir / (n + ".ply");
    r = RunTool(dir, "hdr3d-backproject --rig " + dir / "rig.yaml" + " --camera frame" +
                         n.substr(0, 5) + " --preset mm --depth " + d + "depth/" + n +
                         ".png --colour " + d + "color/" + n + ".jpg -o " + ply);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    total += ReadPly(ply).size();
    clouds += " " + ply;
  }
  r = RunTool(dir, "hdr3d-merge-cloud" + clouds + " --rig " + dir / "rig.yaml" +
                       " --preset mm --report " + dir / "m.json" + " -o " + dir / "merged.ply");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(ReadPly(dir / "merged.ply").size(), total);  // fusion moves points, drops none
  std::ifstream report(dir / "m.json");
  const double matched = nlohmann::json::parse(report)["results"]["matched_fraction"];
  // The same frames without their poses (each cloud in its own camera's frame): the views no
  // longer line up, so far fewer points find a partner. The poses are applied, and the right
  // way round.
  std::string unposed;
  ASSERT_EQ(
      RunTool(dir, "hdr3d-rig --import " + d + "camera_primesense.json -o " + dir / "one.yaml")
          .exit_code,
      0);
  for (int i = 0; i < 5; ++i) {
    const std::string n = "0000" + std::to_string(i);
    const std::string ply = dir / (n + "u.ply");
    r = RunTool(dir, "hdr3d-backproject --rig " + dir / "one.yaml" + " --preset mm --depth " + d +
                         "depth/" + n + ".png --colour " + d + "color/" + n + ".jpg -o " + ply);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    unposed += " " + ply;
  }

  EXPECT_GT(matched, 0.5);
  // The unposed clouds moved by the same poses with hdr3d-convert-cloud lie in Redwood's world:
  // frame 0's world pose times the rig's clouds (which lie in frame 0's camera frame).
  r = RunTool(dir, "hdr3d-convert-cloud" + unposed + " --poses " + d + "odometry.log -o " +
                       dir / "world.ply");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const PointCloud7 world = ReadPly(dir / "world.ply");
  ASSERT_EQ(world.size(), total);
  Pose world_from_0;
  world_from_0.translation = {2, 2, -0.3};  // odometry.log's first pose: identity rotation
  size_t at = 0;
  double worst = 0;
  for (int i = 0; i < 5; ++i) {
    for (const Point7& p : ReadPly(dir / ("0000" + std::to_string(i) + ".ply")).points) {
      const Eigen::Vector3d want = world_from_0 * Eigen::Vector3d(p.x, p.y, p.z);
      const Point7& q = world.points[at++];
      worst = std::max(worst, (want - Eigen::Vector3d(q.x, q.y, q.z)).cwiseAbs().maxCoeff());
      ASSERT_EQ(q.certainty, p.certainty);
    }
  }
  EXPECT_LT(worst, 2e-6);
  // Frame 4's cloud through the rig lies on frame 0's surfaces: of frame 0's 2 cm voxels, the
  // share that frame 4 fills too (PROVENANCE: 84% with the poses, 28% without).
  const double posed = SharedVoxels(ReadPly(dir / "00000.ply"), ReadPly(dir / "00004.ply"), 0.02);
  const double unposed_share =
      SharedVoxels(ReadPly(dir / "00000u.ply"), ReadPly(dir / "00004u.ply"), 0.02);
  EXPECT_GT(posed, 0.75);
  EXPECT_LT(unposed_share, 0.4);
  r = RunTool(dir, "hdr3d-render --cloud " + dir / "merged.ply" + " --rig " + dir / "rig.yaml" +
                       " --camera frame00002 --png " + dir / "r.png --out-depth " + dir / "r.exr");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(std::filesystem::exists(dir / "r.png"));
  // The same frames as a sequence (issue 24): the one camera's clouds and the trajectory
  // (merge-cloud --poses) fuse as the rig of one camera per pose does (the same partners and
  // mixed pixels), in Redwood's world frame; seen from pose 2 (render --poses) the model is the
  // rig's seen from its camera frame00002 (float rounding apart).
  r = RunTool(dir, "hdr3d-merge-cloud" + unposed + " --rig " + dir / "one.yaml" +
                       " --preset mm --poses " + d + "odometry.log --report " + dir / "w.json" +
                       " -o " + dir / "sequence.ply");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json rig_way = nlohmann::json::parse(test::ReadText(dir / "m.json"))["results"];
  const nlohmann::json pose_way = nlohmann::json::parse(test::ReadText(dir / "w.json"))["results"];
  for (const char* field : {"points_in", "points_out", "matched", "flying"}) {
    EXPECT_EQ(pose_way[field], rig_way[field]) << field;
  }
  EXPECT_GT(rig_way["flying"].get<int>(), 0);
  r = RunTool(dir, "hdr3d-render --cloud " + dir / "sequence.ply" + " --rig " + dir / "one.yaml" +
                       " --camera camera --poses " + d +
                       "odometry.log --pose-index 2 --out-depth " + dir / "s.exr");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = RunTool(dir, "hdr3d-score --kind depth --estimate " + dir / "s.exr" + " --truth " +
                       dir / "r.exr" + " --report " + dir / "s.json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json same = nlohmann::json::parse(test::ReadText(dir / "s.json"))["results"];
  EXPECT_GT(same["coverage"].get<double>(), 0.9999);
  EXPECT_LT(same["mean_abs_error_m"].get<double>(), 2e-4);
  EXPECT_LT(same["outlier_fraction"].get<double>(), 1e-4);
}

// hdr3d-convert-cloud's transforms keep every hdr3d field; the voxel merge is certainty-weighted.
TEST(ConvertCloud, MovesConcatenatesCropsAndVoxelsKeepingEveryField) {
  test::ScratchDir dir;
  PointCloud7 a, b;
  auto point = [](float x, float y, float z, float c, float lc, float light, uint16_t cam) {
    Point7 p;
    p.x = x, p.y = y, p.z = z, p.certainty = c, p.light_certainty = lc;
    p.light_r = p.light_g = p.light_b = light;
    p.exposure_k = 0.5f;
    p.camera_id = cam;
    return p;
  };
  // Two points in one 10 cm voxel (certainties 1 and 3), one far away.
  a.points = {point(0.01f, 0.02f, 1.01f, 1, 2, 0.2f, 0), point(0.05f, 0.06f, 1.05f, 3, 0, 0.9f, 1)};
  b.points = {point(0.5f, 0.5f, 2.5f, 2, 1, 0.4f, 2)};
  WritePly(dir / "a.ply", a);
  WritePly(dir / "b.ply", b);
  Result r = RunTool(dir, "hdr3d-convert-cloud " + dir / "a.ply" + " " + dir / "b.ply" +
                              " --voxel-m 0.1 -o " + dir / "v.ply");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const PointCloud7 v = ReadPly(dir / "v.ply");
  ASSERT_EQ(v.size(), 2u);
  EXPECT_NEAR(v.points[0].x, (0.01 * 1 + 0.05 * 3) / 4, 1e-7);
  EXPECT_NEAR(v.points[0].z, (1.01 * 1 + 1.05 * 3) / 4, 1e-6);
  EXPECT_EQ(v.points[0].certainty, 4);
  EXPECT_FLOAT_EQ(v.points[0].light_r, 0.2f);  // only the first point's light is certain
  EXPECT_EQ(v.points[0].light_certainty, 2);
  EXPECT_EQ(v.points[0].camera_id, 1);  // the more certain point's camera
  EXPECT_FLOAT_EQ(v.points[1].z, 2.5f);
  // A pose (90 degrees about z, then 1 m along x) and a crop that keeps only b's point.
  r = RunTool(dir, "hdr3d-convert-cloud " + dir / "a.ply" + " " + dir / "b.ply" +
                       " --pose 1,0,0,0,0,0.70710678118654757,0.70710678118654757 --crop-m "
                       "0,0,2,1,1,3 -o " +
                       dir / "m.ply");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const PointCloud7 m = ReadPly(dir / "m.ply");
  ASSERT_EQ(m.size(), 1u);
  EXPECT_NEAR(m.points[0].x, 1 - 0.5, 1e-6);
  EXPECT_NEAR(m.points[0].y, 0.5, 1e-6);
  EXPECT_EQ(m.points[0].camera_id, 2);
  EXPECT_EQ(m.points[0].exposure_k, 0.5f);
  // One pose per input, or refused.
  test::WriteText(dir / "one.txt", "0 0 0 0 0 0 0 1\n");
  r = RunTool(dir, "hdr3d-convert-cloud " + dir / "a.ply" + " " + dir / "b.ply" + " --poses " +
                       dir / "one.txt" + " -o " + dir / "x.ply");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("lists 1 poses for 2 input(s) (expected 2)"), std::string::npos) << r.err;
}

// Open3D's single frames of NYU Depth v2 (raw disparity), SUN RGB-D (bit-rotated mm) and TUM
// (x5000), each from raw files to a coloured cloud and a render with the PrimeSense preset
// Open3D itself uses for them; NYU decodes as Open3D decodes it.
// A PCD as PCL's normal estimation writes it (PointXYZINormal, ASCII): its normals and curvature
// reach the PLY (normals turned with --pose), its certainties come from a depth preset.
TEST(ConvertCloud, APcdKeepsItsNormalsAndFieldsAndTakesCertaintiesFromADepthModel) {
  test::ScratchDir dir;
  test::WriteText(dir / "n.pcd",
                  "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\n"
                  "FIELDS x y z intensity normal_x normal_y normal_z curvature\n"
                  "SIZE 4 4 4 4 4 4 4 4\nTYPE F F F F F F F F\nCOUNT 1 1 1 1 1 1 1 1\n"
                  "WIDTH 3\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 3\nDATA ascii\n"
                  "0 0 1 0.5 0 0 -1 0.01\n0.1 0 1.5 0.25 nan nan nan nan\n"
                  "0.2 0.1 2 0.75 0 1 0 0.03\n");
  Result r = RunTool(
      dir, "hdr3d-convert-cloud " + dir / "n.pcd" + " --preset mm --ascii -o " + dir / "n.ply");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err, "");
  const std::string ply = test::ReadText(dir / "n.ply");
  EXPECT_NE(ply.find("property float nx\nproperty float ny\nproperty float nz\n"
                     "property float curvature\nend_header\n"),
            std::string::npos)
      << ply;
  const PointCloud7 cloud = ReadPly(dir / "n.ply");
  ASSERT_EQ(cloud.size(), 3u);
  const DepthModel mm = DepthModel::MetricMillimetres();
  for (const Point7& p : cloud.points) EXPECT_EQ(p.certainty, mm.Certainty(p.z));
  EXPECT_EQ(cloud.points[2].light_g, 0.75f);  // intensity as light
  EXPECT_NE(ply.find("\n0.2 0.1 2 0.75 0.75 0.75 1 "), std::string::npos);
  EXPECT_NE(ply.find(" 0 1 0 0.03\n"), std::string::npos);  // normal, curvature
  EXPECT_NE(ply.find(" 0 0 0 nan\n"), std::string::npos);   // PCL's NaN normal: unknown
  // A half turn about z moves the normal with the points.
  r = RunTool(dir, "hdr3d-convert-cloud " + dir / "n.pcd" + " --pose 0,0,0,0,0,1,0 --ascii -o " +
                       dir / "turned.ply");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(test::ReadText(dir / "turned.ply").find("\n-0.2 -0.1 2 0.75 0.75 0.75 1 1 1 0 "),
            std::string::npos);
  EXPECT_NE(test::ReadText(dir / "turned.ply").find(" 0 -1 0 0.03\n"), std::string::npos);
  // A voxel downsample cannot keep them: said, not silent.
  r = RunTool(dir, "hdr3d-convert-cloud " + dir / "n.pcd" + " --voxel-m 0.01 -o " + dir / "v.ply");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("not written"), std::string::npos) << r.err;
  // A PLY has its own certainties.
  r = RunTool(dir, "hdr3d-convert-cloud " + dir / "n.ply" + " --preset mm -o " + dir / "p.ply");
  EXPECT_EQ(r.exit_code, 2);
}

TEST(OwnData, NyuSunAndTumFramesFromRawFilesToACloudAndARender) {
  HDR3D_REQUIRE_DEV_DATA("rgbd_open3d_testdata");
  test::ScratchDir dir;
  const std::string d = test::DevDataDir() + "/rgbd_open3d_testdata/other_formats/";
  ASSERT_EQ(RunTool(dir, "hdr3d-rig --camera-preset primesense -o " + dir / "rig.yaml").exit_code,
            0);
  struct Set {
    const char *name, *depth, *colour, *format, *preset;
  };
  for (const Set& s : {Set{"nyu", "NYU_depth.pgm", "NYU_color.ppm", "kinect-pgm-le", "nyu"},
                       Set{"sun", "SUN_depth.png", "SUN_color.jpg", "sun-rgbd", "mm"},
                       Set{"tum", "TUM_depth.png", "TUM_color.png", "png16", "tum"}}) {
    const std::string ply = dir / (std::string(s.name) + ".ply");
    Result r = RunTool(dir, "hdr3d-backproject --rig " + dir / "rig.yaml" + " --format " +
                                s.format + " --preset " + s.preset + " --depth " + d + s.depth +
                                " --colour " + d + s.colour + " -o " + ply);
    ASSERT_EQ(r.exit_code, 0) << s.name << ": " << r.err;
    const PointCloud7 cloud = ReadPly(ply);
    EXPECT_GT(cloud.size(), 100000u) << s.name;
    size_t coloured = 0;
    for (const Point7& p : cloud.points) coloured += p.light_certainty > 0;
    EXPECT_GT(coloured, cloud.size() * 9 / 10) << s.name;
    r = RunTool(dir, "hdr3d-render --cloud " + ply + " --rig " + dir / "rig.yaml" +
                         " --camera camera --png " + dir / (std::string(s.name) + ".png"));
    ASSERT_EQ(r.exit_code, 0) << s.name << ": " << r.err;
  }
  // NYU: r = 351.3 / (1092.5 - d) for the raw little-endian codes, as Open3D's
  // create_from_nyu_format (to float rounding; its 7 m cut aside, the preset keeps 0.3-10 m).
  const std::string raw_text = test::ReadText(d + "NYU_depth.pgm");
  ASSERT_EQ(RunTool(dir, "hdr3d-convert-depth --format kinect-pgm-le --preset nyu " + d +
                             "NYU_depth.pgm -o " + dir / "nyu.exr")
                .exit_code,
            0);
  const DepthMap z = ReadDepthExr(dir / "nyu.exr");
  const size_t header = raw_text.size() - size_t(z.width()) * z.height() * 2;
  int checked = 0;
  double worst = 0;
  for (int v = 0; v < z.height(); ++v) {
    for (int u = 0; u < z.width(); ++u) {
      const size_t at = header + 2 * (size_t(v) * z.width() + u);
      const int code = uint8_t(raw_text[at]) | (uint8_t(raw_text[at + 1]) << 8);
      const double want = code == 2047 ? 0 : 351.3 / (1092.5 - code);
      if (want < 0.3 || want > 10) continue;
      worst = std::max(worst, std::abs(z.depth_m(v, u) - want));
      ++checked;
    }
  }
  EXPECT_GT(checked, 200000);
  EXPECT_LT(worst, 1e-5);
}

// The memorial Wyckoff set: Debevec's own image_list.txt gives the images and exposures.
// NYU Depth v2's raw frames: the nyu preset's two sensors and extrinsic (from the toolbox's
// camera_params.m) put the depth map's edges on the colour image's edges, better than treating
// the frame as registered or taking the toolbox's translation with its own sign; and a raw scene
// folder imports paired as get_synched_frames.m pairs it.
TEST(OwnData, NyuPresetAlignsDepthEdgesWithColourEdgesAndRawScenesImport) {
  HDR3D_REQUIRE_DEV_DATA("rgbd_open3d_testdata");
  test::ScratchDir dir;
  const std::string d = test::DevDataDir() + "/rgbd_open3d_testdata/other_formats/";
  ASSERT_EQ(RunTool(dir, "hdr3d-convert-depth --format kinect-pgm-le --preset nyu " + d +
                             "NYU_depth.pgm -o " + dir / "nyu.exr")
                .exit_code,
            0);
  ASSERT_EQ(RunTool(dir, "hdr3d-rig --camera-preset nyu -o " + dir / "rig.yaml").exit_code, 0);
  const RigCamera nyu = ReadRigYaml(dir / "rig.yaml").cameras[0];
  const DepthMap z = ReadDepthExr(dir / "nyu.exr");
  cv::Mat grey, gx, gy, gradient;
  cv::cvtColor(cv::imread(d + "NYU_color.ppm"), grey, cv::COLOR_BGR2GRAY);
  grey.convertTo(grey, CV_64F);
  cv::Sobel(grey, gx, CV_64F, 1, 0);
  cv::Sobel(grey, gy, CV_64F, 0, 1);
  cv::magnitude(gx, gy, gradient);
  // Depth edges: pixels beside a jump of more than 10 cm.
  std::vector<cv::Point> edges;
  for (int v = 1; v + 1 < z.height(); ++v) {
    for (int u = 1; u + 1 < z.width(); ++u) {
      const float c = z.depth_m(v, u);
      if (c <= 0) continue;
      for (const cv::Point o :
           {cv::Point(1, 0), cv::Point(-1, 0), cv::Point(0, 1), cv::Point(0, -1)}) {
        const float n = z.depth_m(v + o.y, u + o.x);
        if (n > 0 && std::abs(n - c) > 0.1f) {
          edges.push_back({u, v});
          break;
        }
      }
    }
  }
  ASSERT_GT(edges.size(), 5000u);
  // The mean colour gradient where the depth edges land in the colour image.
  auto score = [&](const CameraModel& depth, const CameraModel& colour, const Pose& c_from_d) {
    double sum = 0;
    int n = 0;
    for (const cv::Point& e : edges) {
      Eigen::Vector3d ray;
      Eigen::Vector2d px;
      if (!depth.Unproject({e.x, e.y}, &ray)) continue;
      const Eigen::Vector3d p =
          c_from_d.rotation * (ray * z.depth_m(e.y, e.x)) + c_from_d.translation;
      if (!colour.Project(p, &px) || !colour.InImage(px)) continue;
      sum += gradient.at<double>(int(std::lround(px.y())), int(std::lround(px.x())));
      ++n;
    }
    EXPECT_GT(n, int(edges.size() * 9 / 10));
    return sum / n;
  };
  const double preset = score(nyu.depth, nyu.colour, nyu.colour_from_depth);
  const double registered = score(nyu.colour, nyu.colour, Pose::Identity());
  Pose flipped = nyu.colour_from_depth;
  flipped.translation = -flipped.translation;  // the toolbox's T as written
  const double toolbox_sign = score(nyu.depth, nyu.colour, flipped);
  RecordProperty("preset", std::to_string(preset));
  RecordProperty("registered", std::to_string(registered));
  RecordProperty("toolbox_sign", std::to_string(toolbox_sign));
  EXPECT_GT(preset, 1.3 * registered) << preset << " vs " << registered;
  EXPECT_GT(preset, 1.1 * toolbox_sign) << preset << " vs " << toolbox_sign;
  // No baseline along x does much better (measured: -3 cm 96.4, the preset's -2.5 cm 96.2).
  double best = 0;
  for (int cm = -6; cm <= 6; ++cm) {
    Pose p = nyu.colour_from_depth;
    p.translation.x() = cm / 100.0;
    best = std::max(best, score(nyu.depth, nyu.colour, p));
  }
  RecordProperty("best_baseline_x", std::to_string(best));
  EXPECT_GT(preset, 0.98 * best) << preset << " vs " << best;

  // A raw scene folder (the frame linked under NYU's names): each depth frame takes the colour
  // frame nearest in time, the accelerometer dump is ignored.
  const std::string scene = dir / "bedroom_0001";
  std::filesystem::create_directories(scene);
  for (const char* t : {"1315403270.612296", "1315403270.645500", "1315403270.679100"}) {
    std::filesystem::create_symlink(d + "NYU_depth.pgm", scene + "/d-" + t + "-3850931981.pgm");
  }
  for (const char* t : {"1315403270.600000", "1315403270.630000", "1315403270.700000"}) {
    std::filesystem::create_symlink(d + "NYU_color.ppm", scene + "/r-" + t + "-3851931981.ppm");
  }
  test::WriteText(scene + "/a-1315403270.610000-3852931981.dump", "");
  Result r = RunTool(dir, "hdr3d-import --nyu " + scene + " -o " + dir / "cap");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const char* colour_of[3] = {"r-1315403270.600000", "r-1315403270.630000", "r-1315403270.700000"};
  for (int i = 0; i < 3; ++i) {
    const std::string stem = dir / ("cap/camera/00000" + std::to_string(i));
    const FrameInfo f = ReadFrameYaml(stem + ".yaml");
    EXPECT_EQ(f.depth_format, "kinect-pgm-le");
    EXPECT_NE(std::filesystem::read_symlink(stem + ".colour.ppm").string().find(colour_of[i]),
              std::string::npos)
        << i;
  }
  EXPECT_EQ(ReadRigYaml(dir / "cap/rig.yaml").cameras[0].colour_from_depth.Matrix(),
            nyu.colour_from_depth.Matrix());
  r = RunTool(dir, "hdr3d-backproject --rig " + dir / "cap/rig.yaml" + " --depth-model " +
                       dir / "cap/depth-model.yaml" + " --frame " + dir / "cap/camera/000000.yaml" +
                       " --response srgb -o " + dir / "nyu.ply");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const PointCloud7 cloud = ReadPly(dir / "nyu.ply");
  size_t coloured = 0;
  for (const Point7& p : cloud.points) coloured += p.light_certainty > 0;
  EXPECT_GT(cloud.size(), 200000u);
  EXPECT_GT(coloured, cloud.size() * 9 / 10);
}

TEST(OwnData, MemorialWyckoffSetFromItsImageList) {
  HDR3D_REQUIRE_DEV_DATA("hdr_debevec_memorial");
  test::ScratchDir dir;
  const std::string d = test::DevDataDir() + "/hdr_debevec_memorial/";
  Result r = RunTool(dir, "hdr3d-estimate-response --exposure-file " + d +
                              "memorial.hdr_image_list.txt --mask-colour 0,0,255 -o " +
                              dir / "response.yaml");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = RunTool(dir, "hdr3d-merge-image --exposure-file " + d + "memorial.hdr_image_list.txt" +
                       " --response " + dir / "response.yaml" + " -o " + dir / "memorial.exr" +
                       " --tonemap " + dir / "memorial.png");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // The same as naming the images and their times by hand.
  std::string images;
  for (int i = 61; i <= 76; ++i) images += " " + d + "memorial00" + std::to_string(i) + ".png";
  r = RunTool(dir, "hdr3d-merge-image" + images + " --exposure-file " + d + "shutter_times.txt" +
                       " --response " + dir / "response.yaml" + " -o " + dir / "byhand.exr");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(test::ReadText(dir / "memorial.exr"), test::ReadText(dir / "byhand.exr"));
  EXPECT_TRUE(std::filesystem::exists(dir / "memorial.png"));
}

}  // namespace
}  // namespace hdr3d

namespace hdr3d {
namespace {

// A TUM RGB-D sequence folder: rgb.txt and depth.txt at 30 Hz with offsets, a dropped colour
// frame and a stray one; paired as TUM's associate.py pairs them.
TEST(Import, ATumSequenceIsPairedByTimestampAndLinkedInPlace) {
  test::ScratchDir dir;
  const std::string seq = dir / "rgbd_dataset_freiburg3_test";
  std::filesystem::create_directories(seq + "/rgb");
  std::filesystem::create_directories(seq + "/depth");
  std::string rgb = "# color images\n# timestamp filename\n", depth = "# depth maps\n";
  const cv::Mat3b colour(48, 64, cv::Vec3b(40, 90, 160));
  const cv::Mat1w mm(48, 64, uint16_t(5000 * 1.5));
  for (int i = 0; i < 6; ++i) {
    const double td = 100.0 + i / 30.0, tc = td + 0.004 * (i % 3) - 0.003;
    char name[64];
    std::snprintf(name, sizeof name, "%.6f.png", td);
    cv::imwrite(seq + "/depth/" + name, mm);
    depth += std::to_string(td).substr(0, 10) + " depth/" + name + "\n";
    if (i == 3) continue;  // a dropped colour frame: depth 3 is left unpaired
    std::snprintf(name, sizeof name, "%.6f.png", tc);
    cv::imwrite(seq + "/rgb/" + name, colour);
    char line[128];
    std::snprintf(line, sizeof line, "%.6f rgb/%s\n", tc, name);
    rgb += line;
  }
  cv::imwrite(seq + "/rgb/stray.png", colour);
  rgb += "200.000000 rgb/stray.png\n";
  test::WriteText(seq + "/rgb.txt", rgb);
  test::WriteText(seq + "/depth.txt", depth);
  Result r = RunTool(
      dir, "hdr3d-import --tum " + seq + " --report " + dir / "r.json" + " -o " + dir / "cap");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err, "");
  std::ifstream report(dir / "r.json");
  const nlohmann::json j = nlohmann::json::parse(report);
  EXPECT_EQ(j["results"]["frames"], 5);
  EXPECT_EQ(j["results"]["unpaired_depth"], 1);
  EXPECT_EQ(j["results"]["unpaired_colour"], 1);
  // The folder name gives the fr3 preset and TUM's depth scale.
  const Rig rig = ReadRigYaml(dir / "cap/rig.yaml");
  EXPECT_EQ(rig.cameras[0].colour.intrinsics().fx, 535.4);
  EXPECT_EQ(ReadDepthModelYaml(dir / "cap/depth-model.yaml").units_per_metre, 5000);
  // Frame 3 is depth 4 (depth 3 had no colour): linked, not copied.
  const FrameInfo f3 = ReadFrameYaml(dir / "cap/camera/000003.yaml");
  EXPECT_NEAR(f3.timestamp_s, 4 / 30.0, 1e-5);
  const std::filesystem::path link = dir / ("cap/camera/" + f3.depth_file);
  ASSERT_TRUE(std::filesystem::is_symlink(link));
  EXPECT_NE(std::filesystem::read_symlink(link).string().find("depth/100.133333.png"),
            std::string::npos);
  // Into an existing non-empty folder: refused, nothing touched.
  r = RunTool(dir, "hdr3d-import --tum " + seq + " -o " + dir / "cap");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("not empty"), std::string::npos) << r.err;
}

// Redwood frames imported run through the pipeline (examples/Makefile) unchanged: a real capture
// with no gt/, decoded with the srgb response.
TEST(Import, RedwoodFramesRunThroughThePipeline) {
  HDR3D_REQUIRE_DEV_DATA("rgbd_open3d_testdata");
  test::ScratchDir dir;
  const std::string d = test::DevDataDir() + "/rgbd_open3d_testdata/redwood_synthetic";
  Result r = RunTool(dir, "hdr3d-import --redwood " + d + " -o " + dir / "cap");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Rig rig = ReadRigYaml(dir / "cap/rig.yaml");
  EXPECT_EQ(rig.cameras[0].depth.intrinsics().fx, 525);  // from its camera_primesense.json
  const std::string make = "make -s -f " + std::string(HDR3D_SOURCE_DIR) +
                           "/examples/Makefile TOOLS=" + std::string(HDR3D_TOOLS_DIR) +
                           " CAPTURE=" + dir / "cap" + " OUT=" + dir / "out" +
                           " RESPONSE=srgb G=1 > " + dir / "make.log" + " 2>&1";
  ASSERT_EQ(std::system(make.c_str()), 0) << test::ReadText(dir / "make.log");
  // Every frame became a cloud of all its valid depth pixels, and a view.
  for (int i = 0; i < 5; ++i) {
    const std::string g = dir / ("out/g00000" + std::to_string(i));
    EXPECT_TRUE(std::filesystem::exists(g + "/view.png")) << g;
    const cv::Mat raw =
        cv::imread(d + "/depth/0000" + std::to_string(i) + ".png", cv::IMREAD_ANYDEPTH);
    int valid = 0;
    for (int v = 0; v < raw.rows; ++v) {
      for (int u = 0; u < raw.cols; ++u) {
        const int c = raw.at<uint16_t>(v, u);
        valid += c >= 300 && c <= 10000;  // the mm preset's range, 0.3-10 m
      }
    }
    EXPECT_EQ(ReadPly(g + "/merged.ply").size(), static_cast<size_t>(valid)) << g;
  }
}

}  // namespace
}  // namespace hdr3d

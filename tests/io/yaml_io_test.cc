// YAML formats: exact round trips and a clear error for every class of bad input.

#include "hdr3d/io/yaml_io.h"

#include <gtest/gtest.h>

#include <regex>

#include "hdr3d/core/error.h"
#include "test_objects.h"
#include "test_util.h"

namespace hdr3d {
namespace {

void ExpectSameModel(const CameraModel& a, const CameraModel& b) {
  EXPECT_EQ(a.intrinsics().fx, b.intrinsics().fx);
  EXPECT_EQ(a.intrinsics().fy, b.intrinsics().fy);
  EXPECT_EQ(a.intrinsics().skew, b.intrinsics().skew);
  EXPECT_EQ(a.intrinsics().cx, b.intrinsics().cx);
  EXPECT_EQ(a.intrinsics().cy, b.intrinsics().cy);
  EXPECT_EQ(a.intrinsics().width, b.intrinsics().width);
  EXPECT_EQ(a.intrinsics().height, b.intrinsics().height);
  EXPECT_EQ(a.distortion().AsArray(), b.distortion().AsArray());
}

TEST(RigYaml, RoundTripsExactly) {
  test::ScratchDir dir;
  const Rig rig = test::TwoKinectRig();
  WriteRigYaml(dir / "rig.yaml", rig);
  const Rig back = ReadRigYaml(dir / "rig.yaml");
  ASSERT_EQ(back.cameras.size(), 2u);
  for (size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(back.cameras[i].name, rig.cameras[i].name);
    ExpectSameModel(back.cameras[i].colour, rig.cameras[i].colour);
    ExpectSameModel(back.cameras[i].depth, rig.cameras[i].depth);
    EXPECT_EQ(back.cameras[i].colour_from_depth.Matrix(),
              rig.cameras[i].colour_from_depth.Matrix());
    EXPECT_EQ(back.cameras[i].ref_from_depth.Matrix(), rig.cameras[i].ref_from_depth.Matrix());
  }
  EXPECT_EQ(dir.Count(), 1u);  // no temporary left behind
}

TEST(ResponseYaml, RoundTripsExactlyAt8And12Bits) {
  test::ScratchDir dir;
  for (int bits : {8, 12}) {
    const Response r = test::CurvedResponse(bits);
    WriteResponseYaml(dir / "response.yaml", r);
    const Response back = ReadResponseYaml(dir / "response.yaml");
    EXPECT_EQ(back.bits, bits);
    EXPECT_EQ(back.method, r.method);
    EXPECT_EQ(back.inverse, r.inverse);
    EXPECT_EQ(back.certainty, r.certainty);
  }
  const Response grey = Response::Linear(10, 1);
  WriteResponseYaml(dir / "grey.yaml", grey);
  EXPECT_EQ(ReadResponseYaml(dir / "grey.yaml").inverse, grey.inverse);
}

TEST(DepthModelYaml, RoundTripsBothEncodings) {
  test::ScratchDir dir;
  for (const DepthModel& m : {DepthModel::KinectDisparity(), DepthModel::MetricTum()}) {
    WriteDepthModelYaml(dir / "depth.yaml", m);
    const DepthModel back = ReadDepthModelYaml(dir / "depth.yaml");
    EXPECT_EQ(back.Describe(), m.Describe());
    EXPECT_EQ(back.alpha, m.alpha);
    EXPECT_EQ(back.beta, m.beta);
    EXPECT_EQ(back.units_per_metre, m.units_per_metre);
    EXPECT_EQ(back.invalid_code, m.invalid_code);
    EXPECT_EQ(back.sigma_at_1m_m, m.sigma_at_1m_m);
  }
}

TEST(VirtualCameraYaml, RoundTrips) {
  test::ScratchDir dir;
  const VirtualCamera v = test::EyeCamera();
  WriteVirtualCameraYaml(dir / "eye.yaml", v);
  const VirtualCamera back = ReadVirtualCameraYaml(dir / "eye.yaml");
  EXPECT_EQ(back.name, v.name);
  ExpectSameModel(back.model, v.model);
  EXPECT_EQ(back.ref_from_camera.Matrix(), v.ref_from_camera.Matrix());
}

// Applies a regex replacement to a valid rig file and expects an InputError whose message
// contains `expected` and names the file.
void ExpectRigError(const std::string& pattern, const std::string& replacement,
                    const std::string& expected) {
  const std::string good = FormatRigYaml(test::TwoKinectRig());
  const std::string bad = std::regex_replace(good, std::regex(pattern), replacement,
                                             std::regex_constants::format_first_only);
  ASSERT_NE(bad, good) << "pattern did not match: " << pattern;
  try {
    ParseRigYaml(bad, "bad-rig.yaml");
    ADD_FAILURE() << "accepted: " << pattern;
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("bad-rig.yaml"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(expected), std::string::npos)
        << "message: " << e.what() << "\nexpected to contain: " << expected;
  }
}

TEST(RigYaml, BadInputsGiveNamedErrors) {
  ExpectRigError("version: 1", "version: 7", "unknown format version 7");
  ExpectRigError("format: hdr3d-rig", "format: hdr3d-response", "expected 'hdr3d-rig'");
  ExpectRigError("format: hdr3d-rig\n", "", "format");
  ExpectRigError("name: kinect0", "name: 17", "cameras[0].name");
  ExpectRigError("name: kinect1", "name: kinect0", "duplicate camera name");
  ExpectRigError("width: 640", "width: \"wide\"", "cameras[0].colour.width");
  ExpectRigError("\\s+height: 480", "", "cameras[0].colour.height");
  ExpectRigError("data: \\[ 5\\.2510000000000002e\\+02", "data: [ .nan", "NaN");
  ExpectRigError("data: \\[ 5\\.25[^,]*", "data: [ -5.", "fx");
  ExpectRigError("rows: 3(\\s+)cols: 3", "rows: 2$1cols: 3", "cameras[0].colour.camera_matrix");
  ExpectRigError("translation_m:", "translation_cm:", "translation_m");
}

TEST(RigYaml, RejectsNonRotations) {
  Rig rig = test::TwoKinectRig();
  std::string text = FormatRigYaml(rig);
  // Scale one rotation row: no longer orthonormal.
  rig.cameras[1].colour_from_depth.rotation.row(0) *= 1.01;
  EXPECT_THROW(FormatRigYaml(rig), InputError);  // the writer validates too
  const std::string bad = std::regex_replace(
      text, std::regex("rotation: !!opencv-matrix\\s+rows: 3\\s+cols: 3\\s+dt: d\\s+data: \\[ "),
      "$&2.", std::regex_constants::format_first_only);
  ASSERT_NE(bad, text);
  EXPECT_THROW(ParseRigYaml(bad, "r.yaml"), InputError);
}

TEST(YamlReaders, RejectEmptyMalformedAndMissingFiles) {
  test::ScratchDir dir;
  EXPECT_THROW(ParseRigYaml("", "empty.yaml"), InputError);
  EXPECT_THROW(ParseRigYaml("%YAML:1.0\n---\ncameras: [ {", "broken.yaml"), InputError);
  EXPECT_THROW(ParseRigYaml("just a string", "str.yaml"), InputError);
  EXPECT_THROW(
      ParseDepthModelYaml("%YAML:1.0\n---\nformat: hdr3d-depth-model\nversion: 1\n", "m.yaml"),
      InputError);
  EXPECT_THROW(ReadRigYaml(dir / "absent.yaml"), InputError);
  EXPECT_THROW(ReadRigYaml(dir.path().string()), InputError);  // a directory
  try {
    ReadRigYaml(dir / "absent.yaml");
  } catch (const InputError& e) {
    EXPECT_EQ(e.source(), dir / "absent.yaml");
  }
}

TEST(ResponseYaml, RejectsNonMonotonicAndWrongLength) {
  Response r = test::CurvedResponse(8);
  std::string text = FormatResponseYaml(r);
  r.inverse[1][100] = r.inverse[1][99] - 0.01f;
  EXPECT_THROW(FormatResponseYaml(r), InputError);
  const std::string short_table = std::regex_replace(text, std::regex("bits: 8"), "bits: 9");
  EXPECT_THROW(ParseResponseYaml(short_table, "r.yaml"), InputError);
  const std::string bad_channels =
      std::regex_replace(text, std::regex("channels: RGB"), "channels: CMYK");
  EXPECT_THROW(ParseResponseYaml(bad_channels, "r.yaml"), InputError);
}

TEST(DepthModelYaml, RejectsBadValues) {
  const std::string text = FormatDepthModelYaml(DepthModel::KinectDisparity());
  for (const auto& [pattern, replacement] : std::vector<std::pair<std::string, std::string>>{
           {"alpha: -", "alpha: "},
           {"encoding: disparity", "encoding: tof"},
           {"certainty: paper", "certainty: magic"},
           {"r_max_m: [^\\n]+", "r_max_m: 0.1"},
           {"invalid_code: 2047", "invalid_code: -1"}}) {
    const std::string bad = std::regex_replace(text, std::regex(pattern), replacement);
    ASSERT_NE(bad, text) << pattern;
    EXPECT_THROW(ParseDepthModelYaml(bad, "m.yaml"), InputError) << pattern;
  }
}

TEST(RigYaml, RefusesNamesOpenCvCannotStore) {
  // FileStorage writes a string starting with '[' as a structure: refuse it at write time.
  for (const std::string name : {"[a]", "{b}", "two\nlines", "", "'", "'quoted'", "\"x"}) {
    Rig rig = test::TwoKinectRig();
    rig.cameras[1].name = name;
    EXPECT_THROW(FormatRigYaml(rig), InputError) << name;
  }
  Rig rig = test::TwoKinectRig();
  rig.cameras[1].name = "kinect with ND 0.9";
  EXPECT_EQ(ParseRigYaml(FormatRigYaml(rig), "r.yaml").cameras[1].name, rig.cameras[1].name);
  // Control characters do not round-trip through OpenCV (it writes \x01 and reads "\x011" as
  // one escape): refused at write time, and read back as a named error.
  rig.cameras[1].name = std::string("a\x01") + "1";
  EXPECT_THROW(FormatRigYaml(rig), InputError);
  std::string text = FormatRigYaml(test::TwoKinectRig());
  const std::string name = test::TwoKinectRig().cameras[1].name;
  text.replace(text.find(name), name.size(), "\"k\\x011\"");
  try {
    ParseRigYaml(text, "r.yaml");
    FAIL() << "accepted a control character";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("control character"), std::string::npos) << e.what();
  }
}

TEST(YamlSniff, NamesTheFormat) {
  EXPECT_EQ(SniffYamlFormat(FormatRigYaml(test::TwoKinectRig())), "hdr3d-rig");
  EXPECT_EQ(SniffYamlFormat(FormatDepthModelYaml(DepthModel::KinectDisparity())),
            "hdr3d-depth-model");
  EXPECT_EQ(SniffYamlFormat("garbage: [ {"), "");
  EXPECT_EQ(SniffYamlFormat(""), "");
}

}  // namespace
}  // namespace hdr3d

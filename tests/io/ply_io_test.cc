// PLY: exact round trips, PCL's reader as the independent reference, foreign files, bad input.

#include "hdr3d/io/ply_io.h"

#include <gtest/gtest.h>
#include <pcl/PCLPointCloud2.h>
#include <pcl/console/print.h>
#include <pcl/io/ply_io.h>

#include <cstring>
#include <random>

#include "hdr3d/core/error.h"
#include "hdr3d/io/atomic_file.h"
#include "test_util.h"

namespace hdr3d {
namespace {

PointCloud7 TestCloud(size_t n) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> pos(-3.f, 3.f), light(0.f, 500.f), unit(0.01f, 1.f);
  PointCloud7 c;
  for (size_t i = 0; i < n; ++i) {
    Point7 p;
    p.x = pos(rng);
    p.y = pos(rng);
    p.z = 0.3f + std::abs(pos(rng));
    p.light_r = light(rng);
    p.light_g = light(rng) * 1e-4f;  // a wide dynamic range must survive exactly
    p.light_b = light(rng);
    p.exposure_k = unit(rng) * 16;
    p.certainty = unit(rng) * 300;
    p.light_certainty = i % 5 == 0 ? 0.0f : unit(rng);
    p.camera_id = static_cast<uint16_t>(i % 3);
    c.points.push_back(p);
  }
  AssignDisplayColours(&c, DisplayColours::kNormalised);
  return c;
}

void ExpectSame(const PointCloud7& a, const PointCloud7& b) {
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    const Point7 &p = a.points[i], &q = b.points[i];
    ASSERT_EQ(p.x, q.x) << i;
    ASSERT_EQ(p.y, q.y);
    ASSERT_EQ(p.z, q.z);
    ASSERT_EQ(p.light_r, q.light_r);
    ASSERT_EQ(p.light_g, q.light_g);
    ASSERT_EQ(p.light_b, q.light_b);
    ASSERT_EQ(p.exposure_k, q.exposure_k);
    ASSERT_EQ(p.certainty, q.certainty);
    ASSERT_EQ(p.light_certainty, q.light_certainty);
    ASSERT_EQ(p.camera_id, q.camera_id);
    ASSERT_EQ(p.red, q.red);
    ASSERT_EQ(p.green, q.green);
    ASSERT_EQ(p.blue, q.blue);
  }
}

TEST(Ply, RoundTripsExactlyBinaryAndAscii) {
  test::ScratchDir dir;
  const PointCloud7 cloud = TestCloud(1000);
  WritePly(dir / "b.ply", cloud);
  ExpectSame(ReadPly(dir / "b.ply"), cloud);
  WritePly(dir / "a.ply", cloud, PlyEncoding::kAscii);
  ExpectSame(ReadPly(dir / "a.ply"), cloud);
  WritePly(dir / "empty.ply", PointCloud7{});
  EXPECT_EQ(ReadPly(dir / "empty.ply").size(), 0u);
}

// camera is uchar while every id fits, int beyond; normals are appended when given and skipped on
// reading; files of earlier versions (camera ushort, 41-byte records) still read exactly.
TEST(Ply, CameraTypeNormalsAndTheOldLayout) {
  PointCloud7 cloud = TestCloud(50);
  for (PlyEncoding enc : {PlyEncoding::kBinaryLittleEndian, PlyEncoding::kAscii}) {
    std::string bytes = FormatPly(cloud, enc);
    EXPECT_NE(bytes.find("property uchar camera\n"), std::string::npos);
    ExpectSame(ParsePly(bytes, "u8"), cloud);
    PointCloud7 many = cloud;
    many.points[7].camera_id = 300;
    bytes = FormatPly(many, enc);
    EXPECT_NE(bytes.find("property int camera\n"), std::string::npos);
    ExpectSame(ParsePly(bytes, "i32"), many);
    std::vector<Normal> normals(cloud.size());
    for (size_t i = 0; i < normals.size(); ++i) normals[i] = {0.6f, 0.0f, -0.8f * (i % 2 ? 1 : -1)};
    bytes = FormatPly(cloud, enc, &normals);
    EXPECT_NE(bytes.find("property uchar blue\nproperty float nx\nproperty float ny\n"
                         "property float nz\nend_header\n"),
              std::string::npos);
    ExpectSame(ParsePly(bytes, "normals"), cloud);
    const std::vector<Normal> too_few(3);
    EXPECT_THROW(FormatPly(cloud, enc, &too_few), RuntimeError);
  }
  // The 41-byte records of format version 1 before camera became uchar.
  std::string old = FormatPly(cloud);
  const size_t header_end = old.find("end_header\n") + 11;
  std::string header = old.substr(0, header_end);
  header.replace(header.find("uchar camera"), 12, "ushort camera");
  std::string body;
  for (size_t i = 0; i < cloud.size(); ++i) {
    const char* rec = old.data() + header_end + i * 40;
    body.append(rec, 36);
    const uint16_t id = cloud.points[i].camera_id;
    body.append(reinterpret_cast<const char*>(&id), 2);
    body.append(rec + 37, 3);
  }
  ExpectSame(ParsePly(header + body, "old"), cloud);
}

TEST(Ply, PclReadsIdenticalValues) {
  pcl::console::setVerbosityLevel(pcl::console::L_ERROR);
  test::ScratchDir dir;
  const PointCloud7 cloud = TestCloud(777);
  for (PlyEncoding enc : {PlyEncoding::kBinaryLittleEndian, PlyEncoding::kAscii}) {
    WritePly(dir / "c.ply", cloud, enc);
    pcl::PCLPointCloud2 pc;
    pcl::PLYReader reader;
    ASSERT_EQ(reader.read(dir / "c.ply", pc), 0);
    ASSERT_EQ(static_cast<size_t>(pc.width) * pc.height, cloud.size());
    auto offset = [&](const std::string& name) {
      for (const auto& f : pc.fields) {
        if (f.name == name) return static_cast<int>(f.offset);
      }
      return -1;
    };
    const int ox = offset("x"), oy = offset("y"), oz = offset("z"), olr = offset("light_r"),
              olg = offset("light_g"), ocert = offset("certainty"), ocam = offset("camera"),
              orgb = offset("rgb");
    ASSERT_GE(ox, 0);
    ASSERT_GE(olr, 0);
    ASSERT_GE(olg, 0);
    ASSERT_GE(ocert, 0);
    ASSERT_GE(ocam, 0);
    ASSERT_GE(orgb, 0);  // PCL packs red green blue into one rgb field
    // camera is uchar (ids up to 255) or int, never ushort, which Open3D's tensor reader drops.
    uint8_t cam_type = 0;
    for (const auto& f : pc.fields) {
      if (f.name == "camera") cam_type = f.datatype;
    }
    ASSERT_TRUE(cam_type == pcl::PCLPointField::UINT8 || cam_type == pcl::PCLPointField::INT32);
    for (size_t i = 0; i < cloud.size(); ++i) {
      const uint8_t* rec = pc.data.data() + i * pc.point_step;
      float x, y, z, lr, lg, cert;
      int32_t cam = 0;
      uint32_t rgb;
      std::memcpy(&x, rec + ox, 4);
      std::memcpy(&y, rec + oy, 4);
      std::memcpy(&z, rec + oz, 4);
      std::memcpy(&lr, rec + olr, 4);
      std::memcpy(&lg, rec + olg, 4);
      std::memcpy(&cert, rec + ocert, 4);
      if (cam_type == pcl::PCLPointField::UINT8) {
        cam = rec[ocam];
      } else {
        std::memcpy(&cam, rec + ocam, 4);
      }
      std::memcpy(&rgb, rec + orgb, 4);
      const Point7& p = cloud.points[i];
      ASSERT_EQ(x, p.x) << i;
      ASSERT_EQ(y, p.y);
      ASSERT_EQ(z, p.z);
      ASSERT_EQ(lr, p.light_r);
      ASSERT_EQ(lg, p.light_g);
      ASSERT_EQ(cert, p.certainty);
      ASSERT_EQ(cam, p.camera_id);
      ASSERT_EQ((rgb >> 16) & 0xff, p.red);
      ASSERT_EQ((rgb >> 8) & 0xff, p.green);
      ASSERT_EQ(rgb & 0xff, p.blue);
    }
  }
}

TEST(Ply, ReadsForeignCloudsWithFacesAndOtherOrders) {
  // ASCII mesh from another tool: faces before vertices, doubles, extra properties, CRLF.
  const std::string ascii =
      "ply\r\nformat ascii 1.0\r\ncomment made elsewhere\r\nelement face 1\r\n"
      "property list uchar int vertex_indices\r\nelement vertex 3\r\nproperty double z\r\n"
      "property double x\r\nproperty double y\r\nproperty float nx\r\nproperty uchar red\r\n"
      "property uchar green\r\nproperty uchar blue\r\nend_header\r\n3 0 1 2\r\n"
      "1.5 0.1 0.2 0 255 128 0\r\n2.5 -0.1 0.3 1 0 0 0\r\n3.5 0 0 0 10 20 30\r\n";
  const PointCloud7 a = ParsePly(ascii, "mesh.ply");
  ASSERT_EQ(a.size(), 3u);
  EXPECT_FLOAT_EQ(a.points[0].x, 0.1f);
  EXPECT_FLOAT_EQ(a.points[0].z, 1.5f);
  EXPECT_EQ(a.points[0].red, 255);
  // The display colour is taken as light with the sRGB curve undone: 128 -> 0.2158.
  EXPECT_NEAR(a.points[0].light_g, 0.21586, 1e-4);
  EXPECT_EQ(a.points[0].light_r, 1.0f);
  EXPECT_EQ(a.points[2].blue, 30);
  EXPECT_EQ(a.points[1].exposure_k, 1.0f);

  // Binary big-endian with an int16 property.
  std::string be =
      "ply\nformat binary_big_endian 1.0\nelement vertex 2\nproperty float x\n"
      "property float y\nproperty float z\nproperty short camera\nend_header\n";
  auto put_be = [&](const void* v, size_t n) {
    const char* c = static_cast<const char*>(v);
    for (size_t i = 0; i < n; ++i) be += c[n - 1 - i];
  };
  for (int i = 0; i < 2; ++i) {
    const float xyz[3] = {1.0f + i, -2.0f, 0.5f};
    for (float v : xyz) put_be(&v, 4);
    const int16_t cam = static_cast<int16_t>(4 + i);
    put_be(&cam, 2);
  }
  const PointCloud7 b = ParsePly(be, "be.ply");
  ASSERT_EQ(b.size(), 2u);
  EXPECT_EQ(b.points[1].x, 2.0f);
  EXPECT_EQ(b.points[1].y, -2.0f);
  EXPECT_EQ(b.points[1].camera_id, 5);
  EXPECT_EQ(b.points[1].light_certainty, 0.0f);  // no colour at all
}

TEST(Ply, AsciiWithOneCharacterValuesAndNoFinalNewline) {
  const PointCloud7 c = ParsePly(
      "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\n"
      "property float z\nend_header\n1 2 3\n4 5 6",
      "tiny.ply");
  ASSERT_EQ(c.size(), 2u);
  EXPECT_EQ(c.points[1].z, 6.0f);
}

TEST(Ply, BadInputsGiveNamedErrors) {
  const std::string good = FormatPly(TestCloud(10));
  auto expect_error = [](const std::string& bytes, const std::string& fragment) {
    try {
      ParsePly(bytes, "bad.ply");
      ADD_FAILURE() << "accepted input expected to fail with: " << fragment;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("bad.ply"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos)
          << e.what() << " (expected: " << fragment << ")";
    }
  };
  expect_error("", "not a PLY file");
  expect_error("plx\nformat ascii 1.0\n", "not a PLY file");
  expect_error(good.substr(0, 60), "end_header");
  expect_error(good.substr(0, good.size() - 7), "too short");
  std::string bomb = good;
  bomb.replace(bomb.find("element vertex 10"), 17, "element vertex 4000000000");
  expect_error(bomb, "too short");
  std::string wrong_type = good;
  wrong_type.replace(wrong_type.find("property float x"), 16, "property quad x");
  expect_error(wrong_type, "unknown property type");
  std::string no_xyz = good;
  no_xyz.replace(no_xyz.find("property float x"), 16, "property float w");
  expect_error(no_xyz, "lacks x");
  expect_error(
      "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
      "property float z\nend_header\n0 nan 1\n",
      "not a finite");
  expect_error(
      "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
      "property float z\nend_header\n0 abc 1\n",
      "not a number");
  expect_error("ply\nformat ascii 2.0\nelement vertex 0\nend_header\n", "format");
  expect_error(
      "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
      "property float z\nproperty int red\nend_header\n0 0 1 300\n",
      "0..255");
}

TEST(Ply, WriterRefusesInvalidCloudsAndLeavesNothing) {
  test::ScratchDir dir;
  PointCloud7 cloud = TestCloud(5);
  cloud.points[3].z = NAN;
  EXPECT_THROW(WritePly(dir / "bad.ply", cloud), InputError);
  cloud.points[3].z = 1;
  cloud.points[2].exposure_k = 0;
  EXPECT_THROW(WritePly(dir / "bad.ply", cloud), InputError);
  EXPECT_EQ(dir.Count(), 0u);
}

}  // namespace
}  // namespace hdr3d

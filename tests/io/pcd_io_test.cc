// PCD through PCL: values as PCL wrote them, organised-cloud holes dropped, bad files refused.

#include "hdr3d/io/pcd_io.h"

#include <gtest/gtest.h>
#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>

#include <cmath>

#include "hdr3d/core/error.h"
#include "test_util.h"

namespace hdr3d {
namespace {

pcl::PointCloud<pcl::PointXYZRGB> PclCloud() {
  pcl::PointCloud<pcl::PointXYZRGB> c;
  c.width = 4;
  c.height = 3;  // organised, as a depth camera driver produces
  c.points.resize(12);
  for (int i = 0; i < 12; ++i) {
    auto& p = c.points[i];
    p.x = 0.1f * i;
    p.y = -0.05f * i;
    p.z = 1.0f + 0.01f * i;
    p.r = static_cast<uint8_t>(20 * i);
    p.g = 255;
    p.b = static_cast<uint8_t>(i);
  }
  c.points[5].x = c.points[5].y = c.points[5].z = std::numeric_limits<float>::quiet_NaN();
  c.is_dense = false;
  return c;
}

TEST(Pcd, ReadsWhatPclWritesAsciiAndBinary) {
  test::ScratchDir dir;
  const auto pcl_cloud = PclCloud();
  pcl::io::savePCDFileASCII(dir / "a.pcd", pcl_cloud);
  pcl::io::savePCDFileBinary(dir / "b.pcd", pcl_cloud);
  pcl::io::savePCDFileBinaryCompressed(dir / "c.pcd", pcl_cloud);
  for (const char* name : {"a.pcd", "b.pcd", "c.pcd"}) {
    const PointCloud7 cloud = ReadPcd(dir / name);
    ASSERT_EQ(cloud.size(), 11u) << name;  // the NaN point is dropped
    for (size_t j = 0; j < cloud.size(); ++j) {
      const int i = j < 5 ? static_cast<int>(j) : static_cast<int>(j) + 1;
      const Point7& p = cloud.points[j];
      EXPECT_FLOAT_EQ(p.x, pcl_cloud.points[i].x) << name;
      EXPECT_FLOAT_EQ(p.z, pcl_cloud.points[i].z) << name;
      EXPECT_EQ(p.red, pcl_cloud.points[i].r) << name;
      EXPECT_EQ(p.green, 255) << name;
      EXPECT_EQ(p.blue, pcl_cloud.points[i].b) << name;
      EXPECT_FLOAT_EQ(p.light_g, 1.0f);
      EXPECT_EQ(p.light_certainty, 1.0f);
    }
  }
}

// Every field PCL wrote: intensity as light, normals, curvature and a label as extra fields,
// hdr3d's own fields read back as written, certainties from a depth model.
TEST(Pcd, KeepsEveryFieldPclWrote) {
  test::ScratchDir dir;
  pcl::PointCloud<pcl::PointXYZINormal> c;
  c.width = 5;
  c.height = 1;
  c.points.resize(5);
  for (int i = 0; i < 5; ++i) {
    auto& p = c.points[i];
    p.x = 0.1f * i;
    p.y = 0.2f;
    p.z = 0.5f + 0.75f * i;
    p.intensity = 0.125f * i;
    p.normal_x = 0;
    p.normal_y = i % 2 ? 1.0f : 0.0f;
    p.normal_z = i % 2 ? 0.0f : -1.0f;
    p.curvature = 0.01f * i;
  }
  c.points[3].normal_x = std::numeric_limits<float>::quiet_NaN();  // PCL: "not computed"
  pcl::io::savePCDFileBinary(dir / "n.pcd", c);
  const DepthModel mm = DepthModel::MetricMillimetres();
  const PcdCloud r = ReadPcdFields(dir / "n.pcd", &mm);
  ASSERT_EQ(r.cloud.size(), 5u);
  ASSERT_EQ(r.normals.size(), 5u);
  ASSERT_EQ(r.extras.size(), 1u);
  EXPECT_EQ(r.extras[0].name, "curvature");
  for (int i = 0; i < 5; ++i) {
    const Point7& p = r.cloud.points[i];
    EXPECT_EQ(p.light_r, 0.125f * i);
    EXPECT_EQ(p.light_b, 0.125f * i);
    EXPECT_EQ(p.light_certainty, 1.0f);
    EXPECT_EQ(p.certainty, mm.Certainty(p.z)) << i;  // 0 beyond the model's range
    EXPECT_EQ(r.extras[0].values[i], 0.01f * i);
    if (i != 3) {
      EXPECT_EQ(r.normals[i].y, c.points[i].normal_y);
      EXPECT_EQ(r.normals[i].z, c.points[i].normal_z);
    }
  }
  EXPECT_EQ(r.normals[3].x, 0.0f);  // unknown
  EXPECT_EQ(r.normals[3].y, 0.0f);
  EXPECT_GT(r.cloud.points[1].certainty, 0.0f);
  EXPECT_EQ(r.cloud.points[4].certainty, mm.Certainty(3.5f));
  // Without a model, certainty 1.
  EXPECT_EQ(ReadPcdFields(dir / "n.pcd").cloud.points[4].certainty, 1.0f);

  // A label (uint32) beside the colour is kept as an extra field.
  pcl::PointCloud<pcl::PointXYZRGBL> l;
  l.width = 2;
  l.height = 1;
  l.points.resize(2);
  l.points[0].x = 1;
  l.points[0].z = 2;
  l.points[0].label = 7;
  l.points[1].z = 3;
  l.points[1].label = 65536;
  pcl::io::savePCDFileASCII(dir / "l.pcd", l);
  const PcdCloud lr = ReadPcdFields(dir / "l.pcd");
  ASSERT_EQ(lr.extras.size(), 1u);
  EXPECT_EQ(lr.extras[0].name, "label");
  EXPECT_EQ(lr.extras[0].values[0], 7.0f);
  EXPECT_EQ(lr.extras[0].values[1], 65536.0f);
  EXPECT_TRUE(lr.normals.empty());

  // The PLY carries them after hdr3d's properties, and hdr3d's reader skips them.
  const std::string ply = FormatPly(r.cloud, PlyEncoding::kAscii, &r.normals, &r.extras);
  EXPECT_NE(ply.find("property float nx\nproperty float ny\nproperty float nz\nproperty float "
                     "curvature\nend_header"),
            std::string::npos);
  const PointCloud7 back =
      ParsePly(FormatPly(r.cloud, PlyEncoding::kBinaryLittleEndian, &r.normals, &r.extras), "mem");
  ASSERT_EQ(back.size(), 5u);
  EXPECT_EQ(back.points[2].z, r.cloud.points[2].z);
  EXPECT_EQ(back.points[2].certainty, r.cloud.points[2].certainty);
}

TEST(Pcd, BadFilesAreRefused) {
  test::ScratchDir dir;
  EXPECT_THROW(ReadPcd(dir / "missing.pcd"), InputError);
  test::WriteText(dir / "junk.pcd", "not a point cloud\n");
  EXPECT_THROW(ReadPcd(dir / "junk.pcd"), InputError);
  pcl::io::savePCDFileBinary(dir / "b.pcd", PclCloud());
  const std::string good = test::ReadText(dir / "b.pcd");
  test::WriteText(dir / "cut.pcd", good.substr(0, good.size() - 40));
  EXPECT_THROW(ReadPcd(dir / "cut.pcd"), InputError);
  std::string bomb = good;
  const size_t at = bomb.find("POINTS 12");
  ASSERT_NE(at, std::string::npos);
  bomb.replace(at, 9, "POINTS 999999999");
  const size_t w = bomb.find("WIDTH 4");
  bomb.replace(w, 7, "WIDTH 333333333");
  test::WriteText(dir / "bomb.pcd", bomb);
  EXPECT_THROW(ReadPcd(dir / "bomb.pcd"), InputError);
}

}  // namespace
}  // namespace hdr3d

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

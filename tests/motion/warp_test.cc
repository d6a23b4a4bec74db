// WarpColour (issue 24's motion-compensated radiance merge) on scenes with known answers: a
// fronto-parallel plane seen after a sideways step (the image shifts by exactly f t / Z pixels),
// a nearer patch the source saw in front of the plane (occlusion), clipped codes, and the
// distorted colour camera of the two-Kinect rig (a warp through the identity returns the image).

#include "hdr3d/motion/warp.h"

#include <gtest/gtest.h>

#include <opencv2/core.hpp>
#include <string>

#include "hdr3d/core/error.h"
#include "hdr3d/io/yaml_io.h"

namespace hdr3d {
namespace {

// A textured 8-bit BGR image with codes 20..235 (no clipped code).
cv::Mat Texture(int w, int h) {
  cv::Mat image(h, w, CV_8UC3);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      for (int c = 0; c < 3; ++c) {
        image.at<cv::Vec3b>(y, x)[c] = static_cast<uint8_t>(20 + (x * 7 + y * 13 + c * 50) % 216);
      }
    }
  }
  return image;
}

TEST(WarpColour, SidewaysStepShiftsAPlaneByFocalTimesStepOverDepth) {
  const CameraModel camera({262.5, 262.5, 0, 159.5, 119.5, 320, 240}, {});
  const cv::Mat source = Texture(320, 240);
  const float z = 2.0f;
  const cv::Mat1f depth(240, 320, z);
  // The camera moved 3 pixels' worth to the right between source and target: target_from_source
  // translates points by -t, so target pixel u shows source pixel u + 3.
  Pose target_from_source;
  target_from_source.translation.x() = -3.0 * z / 262.5;
  cv::Mat1b present;
  ColourWarpStats stats;
  const cv::Mat warped =
      WarpColour(source, depth, depth, camera, target_from_source, 256, &present, &stats);
  int wrong = 0;
  for (int y = 0; y < 240; ++y) {
    for (int x = 0; x < 316; ++x) {
      ASSERT_EQ(present(y, x), 255) << x << "," << y;
      wrong += warped.at<cv::Vec3b>(y, x) != source.at<cv::Vec3b>(y, x + 3);
    }
    for (int x = 318; x < 320; ++x) EXPECT_EQ(present(y, x), 0) << x << "," << y;
  }
  EXPECT_EQ(wrong, 0);
  EXPECT_GE(stats.outside, size_t{3 * 240});
  EXPECT_LE(stats.outside, size_t{4 * 240});
  EXPECT_EQ(stats.warped + stats.outside, size_t{320 * 240});
  EXPECT_EQ(stats.occluded, 0u);

  // A patch 1 m in front of the plane in the source's depth: the plane behind it is hidden from
  // the source, so those target pixels take no sample (and nothing else is lost).
  cv::Mat1f source_depth = depth.clone();
  source_depth(cv::Rect(100, 80, 40, 30)).setTo(1.0f);
  const cv::Mat hidden =
      WarpColour(source, source_depth, depth, camera, target_from_source, 256, &present, &stats);
  for (int y = 0; y < 240; ++y) {
    for (int x = 0; x < 316; ++x) {
      // Target x sees source x + 3, give or take a rounding: its bilinear taps are x + 2 or
      // x + 3 and the next, rows y - 1 or y and the next.
      const bool behind = y >= 78 && y <= 110 && x + 3 >= 98 && x + 3 <= 140;
      if (x + 3 >= 100 && x + 3 < 139 && y >= 80 && y < 109) {
        EXPECT_EQ(present(y, x), 0) << x << "," << y;
      } else if (!behind) {
        EXPECT_EQ(present(y, x), 255) << x << "," << y;
      }
    }
  }
  EXPECT_GE(stats.occluded, size_t{39 * 29});
  EXPECT_LE(stats.occluded, size_t{43 * 33});

  // A clipped source pixel: every sample it takes part in is clipped (255), none is a mix.
  cv::Mat bright = source.clone();
  bright.at<cv::Vec3b>(50, 60) = cv::Vec3b(255, 255, 255);
  Pose half = target_from_source;
  half.translation.x() = -2.5 * z / 262.5;  // half-pixel offsets: two taps per sample in x
  const cv::Mat clipped = WarpColour(bright, depth, depth, camera, half, 256, &present, &stats);
  int touched = 0;
  for (int y = 48; y < 53; ++y) {
    for (int x = 55; x < 60; ++x) {
      const cv::Vec3b v = clipped.at<cv::Vec3b>(y, x);
      if (v == cv::Vec3b(255, 255, 255)) ++touched;
      for (int c = 0; c < 3; ++c) EXPECT_LT(v[c] == 255 ? 0 : v[c], 236) << x << "," << y;
    }
  }
  EXPECT_GE(touched, 2);
  EXPECT_LE(touched, 4);

  // Sizes that do not match are refused.
  EXPECT_THROW(WarpColour(source, depth, cv::Mat1f(10, 10, 1.0f), camera, half, 256, &present),
               InputError);
  EXPECT_THROW(WarpColour(source(cv::Rect(0, 0, 100, 100)).clone(), depth, depth, camera, half, 256,
                          &present),
               InputError);
}

TEST(WarpColour, IdentityThroughADistortedCameraReturnsTheImage) {
  const Rig rig = ReadRigYaml(std::string(HDR3D_SOURCE_DIR) + "/examples/rig-two-kinects.yaml");
  const CameraModel& colour = rig.cameras[0].colour;
  ASSERT_FALSE(colour.distortion().IsZero());
  const cv::Mat source = Texture(colour.width(), colour.height());
  const cv::Mat1f depth(colour.height(), colour.width(), 1.5f);
  cv::Mat1b present;
  ColourWarpStats stats;
  const cv::Mat warped =
      WarpColour(source, depth, depth, colour, Pose::Identity(), 256, &present, &stats);
  // Undistorted rays projected back through the distortion land on their own pixel (to well
  // under a pixel): each sample is its own code, give or take the bilinear rounding of 1.
  int off = 0;
  for (int y = 0; y < colour.height(); ++y) {
    for (int x = 0; x < colour.width(); ++x) {
      if (present(y, x) == 0) continue;
      const cv::Vec3b a = warped.at<cv::Vec3b>(y, x), b = source.at<cv::Vec3b>(y, x);
      for (int c = 0; c < 3; ++c) off += std::abs(int(a[c]) - int(b[c])) > 1;
    }
  }
  EXPECT_EQ(off, 0);
  EXPECT_GE(stats.warped, size_t(0.99 * colour.width() * colour.height()));
}

}  // namespace
}  // namespace hdr3d

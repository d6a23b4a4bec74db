// HDR radiance merging against the synthetic truth and Debevec's own memorial.hdr.

#include "hdr3d/photometric/merge_radiance.h"

#include <gtest/gtest.h>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "hdr3d/eval/score.h"
#include "hdr3d/io/atomic_file.h"
#include "hdr3d/io/scene_io.h"
#include "hdr3d/io/yaml_io.h"
#include "hdr3d/photometric/response_estimation.h"
#include "hdr3d/synth/simulate.h"
#include "test_util.h"

namespace hdr3d {
namespace {

TEST(MergeRadiance, BeatsEverySingleExposureOnItsOwnUnclippedPixels) {
  const std::string ex = std::string(HDR3D_SOURCE_DIR) + "/examples";
  const synth::Scene scene = ReadSceneYaml(ex + "/scenes/bulb-room.yaml");
  const Rig rig = ReadRigYaml(ex + "/rig-two-kinects.yaml");
  const synth::RigRays rays(rig);
  const synth::CameraTruth truth = synth::RenderTruth(scene, rig, rays, 0, 1);
  const Response response = synth::TrueResponse(scene.sensor);
  std::vector<cv::Mat> images;
  std::vector<double> exposures = {1.0, 1.0 / 8, 1.0 / 64};
  for (size_t i = 0; i < exposures.size(); ++i) {
    synth::Exposure e;
    e.colour_k = e.ir_k = exposures[i];
    images.push_back(synth::SimulateCapture(scene.sensor, truth, e, 50 + i).colour);
  }
  RadianceImage truth_radiance{truth.radiance.clone(), cv::Mat1f(truth.radiance.size(), 1.0f)};
  const RadianceImage merged = MergeRadiance(images, exposures, response);
  EXPECT_NO_THROW(merged.Validate("merged"));
  const RadianceScore all = ScoreRadiance(merged, truth_radiance, cv::Mat1b());
  std::cout << "bulb-room merged (k = 1, 1/8, 1/64): log-RMSE " << all.log_rmse << " over "
            << all.pixels_used << " pixels";
  for (size_t i = 0; i < images.size(); ++i) {
    const RadianceImage single = MergeRadiance({images[i]}, {exposures[i]}, response);
    const cv::Mat1b unclipped = single.certainty > 0;
    const RadianceScore s = ScoreRadiance(single, truth_radiance, unclipped);
    const RadianceScore m = ScoreRadiance(merged, truth_radiance, unclipped);
    std::cout << "; k=" << exposures[i] << " alone " << s.log_rmse << " vs merged " << m.log_rmse
              << " on its " << cv::countNonZero(unclipped) << " unclipped pixels";
    EXPECT_LT(m.log_rmse, s.log_rmse) << "exposure " << i;
  }
  std::cout << "\n";
  // Tonemapped, the HDR image clips fewer pixels than the best single exposure.
  auto clipped = [](const cv::Mat& bgr) {
    cv::Mat grey;
    cv::cvtColor(bgr, grey, cv::COLOR_BGR2GRAY);
    return cv::countNonZero(grey >= 255) + cv::countNonZero(grey <= 0);
  };
  const cv::Mat tonemapped = Tonemap(merged);
  int best = 1 << 30;
  for (const cv::Mat& im : images) best = std::min(best, clipped(im));
  std::cout << "clipped pixels: tonemapped HDR " << clipped(tonemapped) << ", best single " << best
            << "\n";
  EXPECT_LT(clipped(tonemapped), best);
  EXPECT_EQ(cv::norm(Tonemap(merged), tonemapped, cv::NORM_INF), 0);  // deterministic
}

TEST(MergeRadiance, MemorialAgreesWithDebevecsOwnRadianceMap) {
  HDR3D_REQUIRE_DEV_DATA("hdr_debevec_memorial");
  const std::string d = test::DevDataDir() + "/hdr_debevec_memorial/";
  WyckoffSet set;
  for (int i = 0; i < 16; ++i) {
    char name[32];
    std::snprintf(name, sizeof(name), "memorial%04d.png", 61 + i);
    set.images.push_back(cv::imread(d + name));
    set.exposures.push_back(32.0 / std::pow(2.0, i));
  }
  cv::Mat1b mask(set.images[0].size(), 255);
  for (const cv::Mat& im : set.images) {
    cv::Mat blue;
    cv::inRange(im, cv::Scalar(0, 0, 255), cv::Scalar(0, 0, 255), blue);
    mask.setTo(0, blue);
  }
  set.mask = mask;
  const Response response = EstimateResponseRobertson(set, {}).response;
  const RadianceImage merged = MergeRadiance(set.images, set.exposures, response);
  // memorial.hdr has a VIEW= line before "#?RADIANCE", which OpenCV's reader rejects: skip it.
  const std::string bytes = ReadFileBytes(d + "memorial.hdr");
  const size_t start = bytes.find("#?RADIANCE");
  ASSERT_NE(start, std::string::npos);
  const std::string trimmed = bytes.substr(start);
  const cv::Mat reference = cv::imdecode(
      cv::Mat(1, static_cast<int>(trimmed.size()), CV_8U, const_cast<char*>(trimmed.data())),
      cv::IMREAD_UNCHANGED);
  ASSERT_EQ(reference.size(), merged.light.size());
  // Pearson correlation of log luminance where both are positive and the pixel is not border.
  double n = 0, sa = 0, sb = 0, saa = 0, sbb = 0, sab = 0;
  for (int y = 0; y < reference.rows; ++y) {
    for (int x = 0; x < reference.cols; ++x) {
      if (!mask(y, x)) continue;
      const cv::Vec3f r = reference.at<cv::Vec3f>(y, x), m = merged.light.at<cv::Vec3f>(y, x);
      const double lr = 0.0722 * r[0] + 0.7152 * r[1] + 0.2126 * r[2];
      const double lm = 0.0722 * m[0] + 0.7152 * m[1] + 0.2126 * m[2];
      if (!(lr > 0) || !(lm > 0)) continue;
      const double a = std::log(lr), b = std::log(lm);
      n += 1;
      sa += a;
      sb += b;
      saa += a * a;
      sbb += b * b;
      sab += a * b;
    }
  }
  const double r = (n * sab - sa * sb) / std::sqrt((n * saa - sa * sa) * (n * sbb - sb * sb));
  std::cout << "memorial: log-luminance correlation with memorial.hdr " << r << " over " << n
            << " pixels\n";
  EXPECT_GE(r, 0.995);
}

}  // namespace
}  // namespace hdr3d

// HDR radiance merging against the synthetic truth and Debevec's own memorial.hdr.

#include "hdr3d/photometric/merge_radiance.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/photo.hpp>

#include "hdr3d/core/error.h"
#include "hdr3d/eval/score.h"
#include "hdr3d/io/atomic_file.h"
#include "hdr3d/io/scene_io.h"
#include "hdr3d/io/yaml_io.h"
#include "hdr3d/photometric/response_estimation.h"
#include "hdr3d/photometric/tonemap.h"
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
}

// Byte equality of two radiance images (light and certainty planes).
void ExpectSameBits(const RadianceImage& a, const RadianceImage& b, const std::string& what) {
  ASSERT_EQ(a.light.size(), b.light.size()) << what;
  ASSERT_EQ(a.light.type(), b.light.type()) << what;
  ASSERT_TRUE(a.light.isContinuous() && b.light.isContinuous() && a.certainty.isContinuous() &&
              b.certainty.isContinuous());
  long long light_diff = 0, cert_diff = 0;
  const auto *la = a.light.ptr<uint32_t>(), *lb = b.light.ptr<uint32_t>();
  for (size_t i = 0; i < a.light.total() * a.light.channels(); ++i) light_diff += la[i] != lb[i];
  const auto *ca = a.certainty.ptr<uint32_t>(), *cb = b.certainty.ptr<uint32_t>();
  for (size_t i = 0; i < a.certainty.total(); ++i) cert_diff += ca[i] != cb[i];
  EXPECT_EQ(light_diff, 0) << what << ": light values that differ in any bit";
  EXPECT_EQ(cert_diff, 0) << what << ": certainty values that differ in any bit";
}

MergeRadianceOptions With(MergeRadianceOptions::Method method) {
  MergeRadianceOptions o;
  o.method = method;
  return o;
}

// One exposure: a whole image goes through a per-code table, an image with fewer pixels than
// codes through the per-pixel path. Both agree bit for bit, and with q = f^-1(p) / k and
// certainty(p) computed here from the response (clipped codes: the bound, certainty 0).
TEST(MergeRadiance, SingleExposureTableAgreesWithThePerPixelPathAndTheResponse) {
  const std::string ex = std::string(HDR3D_SOURCE_DIR) + "/examples";
  const synth::Scene scene = ReadSceneYaml(ex + "/scenes/bulb-room.yaml");
  const Response response = synth::TrueResponse(scene.sensor);
  cv::Mat image(64, 64, CV_8UC3);  // every code in every channel, 16 times
  for (int y = 0; y < 64; ++y) {
    for (int x = 0; x < 64; ++x) {
      for (int c = 0; c < 3; ++c) {
        image.at<cv::Vec3b>(y, x)[c] = static_cast<uint8_t>((y * 64 + x + 77 * c) % 256);
      }
    }
  }
  const double k = 0.3;
  const RadianceImage whole = MergeRadiance({image}, {k}, response);
  long long clipped = 0;
  for (int y0 = 0; y0 < 64; y0 += 15) {
    for (int x0 = 0; x0 < 64; x0 += 15) {
      const cv::Rect tile(x0, y0, std::min(15, 64 - x0), std::min(15, 64 - y0));  // < 256 pixels
      const RadianceImage part = MergeRadiance({image(tile).clone()}, {k}, response);
      ExpectSameBits(part, RadianceImage{whole.light(tile).clone(), whole.certainty(tile).clone()},
                     "tile at " + std::to_string(x0) + ", " + std::to_string(y0));
    }
  }
  // The former weighting: certainty(p) from the response's table.
  MergeRadianceOptions by_certainty;
  by_certainty.weighting = MergeRadianceOptions::Weighting::kCertainty;
  const RadianceImage old_weights = MergeRadiance({image}, {k}, response, by_certainty);
  const ResponseNoise noise = response.EffectiveNoise();
  ASSERT_EQ(noise.source, "synthetic ground truth");
  for (int y = 0; y < 64; ++y) {
    for (int x = 0; x < 64; ++x) {
      double certainty = 0, inverse_variance = 0;
      for (int c = 0; c < 3; ++c) {
        const int p = image.at<cv::Vec3b>(y, x)[c], rc = response.ChannelForBgrIndex(c);
        const double q = response.inverse[rc][p] / k;
        EXPECT_NEAR(whole.light.at<cv::Vec3f>(y, x)[c], q, 1e-6 * q + 1e-30)
            << "code " << p << " channel " << c;
        EXPECT_NEAR(old_weights.light.at<cv::Vec3f>(y, x)[c], q, 1e-6 * q + 1e-30);
        certainty += response.certainty[rc][p];
        clipped += response.certainty[rc][p] == 0;
        // Noise-optimal: 1 / var(q) = k^2 / var(x), unless the code's noise band reaches the
        // clip (3 sigma), where the sample counts as clipped.
        const double x_p = response.inverse[rc][p];
        const double var = noise.Variance(x_p, response.CodeWidth(rc, p));
        if (p > 0 && x_p + 3 * std::sqrt(var) < response.ClipLevel(rc)) {
          inverse_variance += k * k / var;
        }
      }
      EXPECT_NEAR(old_weights.certainty(y, x), certainty / 3, 1e-6);
      EXPECT_NEAR(whole.certainty(y, x), inverse_variance / 3, 1e-4 * inverse_variance / 3);
    }
  }
  EXPECT_GT(clipped, 0);  // the clipped-code fallback was exercised
  cv::Mat wide(1000, 1, CV_16UC1, cv::Scalar(3));
  wide.at<uint16_t>(999) = 256;  // beyond the 8-bit response
  EXPECT_THROW(MergeRadiance({wide}, {1.0}, synth::TrueResponse(scene.sensor)), InputError);
}

// Every code pair of every channel once: a 256 x 256 BGR pair with p1 = row, p2 = column
// (channels shifted so that they do not see the same pair at the same pixel).
void AllCodePairs(cv::Mat* a, cv::Mat* b) {
  a->create(256, 256, CV_8UC3);
  b->create(256, 256, CV_8UC3);
  for (int y = 0; y < 256; ++y) {
    for (int x = 0; x < 256; ++x) {
      for (int c = 0; c < 3; ++c) {
        a->at<cv::Vec3b>(y, x)[c] = static_cast<uint8_t>((y + 85 * c) % 256);
        b->at<cv::Vec3b>(y, x)[c] = static_cast<uint8_t>((x + 31 * c) % 256);
      }
    }
  }
}

TEST(MergeRadiance, ComparametricTableIsBitIdenticalToTheGeneralMerge) {
  using Method = MergeRadianceOptions::Method;
  // Every code pair of every channel once: a 256 x 256 image pair with p1 = row, p2 = column
  // (channels shifted so that they do not see the same pair at the same pixel), through the
  // synthetic sensor's non-linear response. This covers the clipped-everywhere fallback too.
  const std::string ex = std::string(HDR3D_SOURCE_DIR) + "/examples";
  const synth::Scene scene = ReadSceneYaml(ex + "/scenes/bulb-room.yaml");
  const Response response = synth::TrueResponse(scene.sensor);
  cv::Mat a, b;
  AllCodePairs(&a, &b);
  for (const std::vector<double>& k :
       std::vector<std::vector<double>>{{1.0, 0.25}, {0.125, 1.0}, {1.0, 1.0}, {3.0, 1.0 / 7}}) {
    const std::string what =
        "all code pairs, k = " + std::to_string(k[0]) + ", " + std::to_string(k[1]);
    const RadianceImage general = MergeRadiance({a, b}, k, response, With(Method::kGeneral));
    ExpectSameBits(MergeRadiance({a, b}, k, response, With(Method::kComparametricTable)), general,
                   what);
    ExpectSameBits(ComparametricMergeTable(k[0], k[1], response).Merge(a, b), general, what);
  }
  // A rendered VGA pair of the bulb room (clipped bulb, dark corners), where kAuto takes the table.
  const Rig rig = ReadRigYaml(ex + "/rig-two-kinects.yaml");
  const synth::RigRays rays(rig);
  const synth::CameraTruth truth = synth::RenderTruth(scene, rig, rays, 0, 1);
  std::vector<cv::Mat> pair;
  const std::vector<double> k = {1.0, 0.25};
  for (size_t i = 0; i < 2; ++i) {
    synth::Exposure e;
    e.colour_k = e.ir_k = k[i];
    pair.push_back(synth::SimulateCapture(scene.sensor, truth, e, 70 + i).colour);
  }
  EXPECT_TRUE(MergeRadianceUsesTable(pair, response));
  const RadianceImage general = MergeRadiance(pair, k, response, With(Method::kGeneral));
  ExpectSameBits(MergeRadiance(pair, k, response), general, "bulb room VGA");
  // One channel (grey), and 16-bit codes of a 10-bit response through the general table lookup.
  std::vector<cv::Mat> grey(2);
  for (int i = 0; i < 2; ++i) cv::extractChannel(pair[i], grey[i], 1);
  Response g = response;
  g.inverse = {response.inverse[1]};
  g.certainty = {response.certainty[1]};
  ExpectSameBits(MergeRadiance(grey, k, g, With(Method::kComparametricTable)),
                 MergeRadiance(grey, k, g, With(Method::kGeneral)), "grey VGA");
  const Response ten = Response::Linear(10, 1);
  cv::Mat a16(1024, 1024, CV_16UC1), b16(1024, 1024, CV_16UC1);
  for (int y = 0; y < 1024; ++y) {
    for (int x = 0; x < 1024; ++x) {
      a16.at<uint16_t>(y, x) = static_cast<uint16_t>(y);
      b16.at<uint16_t>(y, x) = static_cast<uint16_t>(x);
    }
  }
  EXPECT_FALSE(MergeRadianceUsesTable({a16, b16}, ten));  // kAuto: 8 bits at most
  ExpectSameBits(MergeRadiance({a16, b16}, {1.0, 0.0625}, ten, With(Method::kComparametricTable)),
                 MergeRadiance({a16, b16}, {1.0, 0.0625}, ten, With(Method::kGeneral)),
                 "all 10-bit code pairs");
  // What the table refuses.
  EXPECT_FALSE(MergeRadianceUsesTable({pair[0], pair[1], pair[0]}, response));
  EXPECT_THROW(MergeRadiance({pair[0], pair[1], pair[0]}, {1, 0.5, 0.25}, response,
                             With(Method::kComparametricTable)),
               InputError);
  EXPECT_THROW(ComparametricMergeTable(1, 0.5, Response::Linear(12, 1)), InputError);
  EXPECT_THROW(ComparametricMergeTable(1, 0, response), InputError);
  cv::Mat too_high = a16.clone();
  too_high.at<uint16_t>(5, 5) = 1024;
  EXPECT_THROW(ComparametricMergeTable(1, 0.5, ten).Merge(too_high, b16), InputError);
  EXPECT_THROW(ComparametricMergeTable(1, 0.5, response).Merge(grey[0], grey[1]), InputError);
}

// The masked merge (motion compensation's): with every sample present it is the general merge
// bit for bit; an absent sample takes no part (the merge of the others, bit for bit, clipped
// fallback included); no sample at all gives 0; and the reference test drops exactly the samples
// that contradict image 0's by more than its sigmas.
TEST(MergeRadiance, MaskedMergeLeavesOutAbsentAndContradictingSamples) {
  using Method = MergeRadianceOptions::Method;
  const std::string ex = std::string(HDR3D_SOURCE_DIR) + "/examples";
  const Response response =
      synth::TrueResponse(ReadSceneYaml(ex + "/scenes/bulb-room.yaml").sensor);
  cv::Mat a, b;
  AllCodePairs(&a, &b);
  const std::vector<double> k = {1.0, 0.25};
  const RadianceImage both = MergeRadiance({a, b}, k, response, With(Method::kGeneral));
  const cv::Mat1b all(a.size(), uint8_t{255}), none(a.size(), uint8_t{0});
  ExpectSameBits(MergeRadianceMasked({a, b}, {cv::Mat1b(), cv::Mat1b()}, k, response), both,
                 "empty masks");
  ExpectSameBits(MergeRadianceMasked({a, b}, {all, all}, k, response), both, "all present");
  // b absent everywhere: a alone (its exposure, its clipped bound); a absent: b alone.
  ExpectSameBits(MergeRadianceMasked({a, b}, {all, none}, k, response),
                 MergeRadiance({a}, {k[0]}, response, With(Method::kGeneral)), "b absent");
  ExpectSameBits(MergeRadianceMasked({a, b}, {none, all}, k, response),
                 MergeRadiance({b}, {k[1]}, response, With(Method::kGeneral)), "a absent");
  // Absent on the left half only: the left is a's, the right both's.
  cv::Mat1b half = all.clone();
  half(cv::Rect(0, 0, 128, 256)).setTo(0);
  const RadianceImage mixed = MergeRadianceMasked({a, b}, {all, half}, k, response);
  const RadianceImage alone = MergeRadiance({a}, {k[0]}, response, With(Method::kGeneral));
  const cv::Rect left(0, 0, 128, 256), right(128, 0, 128, 256);
  ExpectSameBits(RadianceImage{mixed.light(left).clone(), mixed.certainty(left).clone()},
                 RadianceImage{alone.light(left).clone(), alone.certainty(left).clone()}, "left");
  ExpectSameBits(RadianceImage{mixed.light(right).clone(), mixed.certainty(right).clone()},
                 RadianceImage{both.light(right).clone(), both.certainty(right).clone()}, "right");
  const RadianceImage empty = MergeRadianceMasked({a, b}, {none, none}, k, response);
  EXPECT_EQ(cv::countNonZero(empty.certainty), 0);
  EXPECT_EQ(cv::norm(empty.light, cv::NORM_INF), 0.0);

  // The reference test: b the same light as a (b's codes predicted from a's merge-free light,
  // within a code), and on a 32 x 32 block a different surface (4x brighter). With the test, the
  // block's samples of b are dropped (the block is a's alone) and almost none elsewhere.
  cv::Mat grey_a(128, 128, CV_8UC1), grey_b(128, 128, CV_8UC1);
  Response g = response;
  g.inverse = {response.inverse[1]};
  g.certainty = {response.certainty[1]};
  const std::vector<float>& inv = g.inverse[0];
  auto code_of = [&](double x) {
    const auto it = std::lower_bound(inv.begin(), inv.end(), static_cast<float>(x));
    return static_cast<uint8_t>(std::min<ptrdiff_t>(it - inv.begin(), 254));
  };
  for (int y = 0; y < 128; ++y) {
    for (int x = 0; x < 128; ++x) {
      const double q = 0.05 + 0.5 * (x + 128 * y) / (128.0 * 128.0);  // codes well inside
      grey_a.at<uint8_t>(y, x) = code_of(q * 1.0);
      const bool other = x >= 48 && x < 80 && y >= 48 && y < 80;
      grey_b.at<uint8_t>(y, x) = code_of((other ? 4 * q : q) * 0.5);
    }
  }
  MergeRadianceOptions test;
  test.reference_consistency_sigmas = 3;
  size_t dropped = 0;
  const cv::Mat1b all_g(grey_a.size(), uint8_t{255});
  const RadianceImage guarded =
      MergeRadianceMasked({grey_a, grey_b}, {all_g, all_g}, {1.0, 0.5}, g, test, &dropped);
  const RadianceImage a_only = MergeRadiance({grey_a}, {1.0}, g, With(Method::kGeneral));
  const cv::Rect block(48, 48, 32, 32);
  ExpectSameBits(RadianceImage{guarded.light(block).clone(), guarded.certainty(block).clone()},
                 RadianceImage{a_only.light(block).clone(), a_only.certainty(block).clone()},
                 "contradicting block");
  EXPECT_GE(dropped, size_t{32 * 32});
  EXPECT_LT(dropped, size_t{32 * 32 + 64}) << "samples of the same light were dropped";
  // Without the test the block's merge is pulled towards the other surface.
  const RadianceImage unguarded =
      MergeRadianceMasked({grey_a, grey_b}, {all_g, all_g}, {1.0, 0.5}, g);
  EXPECT_GT(cv::norm(unguarded.light(block), a_only.light(block), cv::NORM_INF), 0.05);
  EXPECT_THROW(MergeRadianceMasked({a, b}, {all}, k, response), InputError);
  EXPECT_THROW(MergeRadianceMasked({a, b}, {all, cv::Mat1b(3, 3, uint8_t{1})}, k, response),
               InputError);
  EXPECT_THROW(
      MergeRadianceMasked({a, b}, {all, all}, k, response, With(Method::kComparametricTable)),
      InputError);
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
  const Response response = EstimateResponseNoiseWls(set, {}).response;
  const RadianceImage merged = MergeRadiance(set.images, set.exposures, response);
  // A real pair (memorial0063 and memorial0066, 3 stops apart): the comparametric table gives
  // the general merge's bits.
  {
    const std::vector<cv::Mat> pair = {set.images[2], set.images[5]};
    const std::vector<double> k = {set.exposures[2], set.exposures[5]};
    EXPECT_TRUE(MergeRadianceUsesTable(pair, response));
    ExpectSameBits(MergeRadiance(pair, k, response),
                   MergeRadiance(pair, k, response, With(MergeRadianceOptions::Method::kGeneral)),
                   "memorial pair");
  }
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
  EXPECT_GE(r, 0.996);

  // Self-consistency: each exposure's codes predicted from the merged light times its k through
  // the response, against the codes it shows (unclipped samples); no worse than OpenCV's
  // MergeRobertson through OpenCV's own CalibrateRobertson response of these images, the table
  // OpenCV's tests keep (opencv_ref/calibrate_robertson.csv; computing it here takes 19 s, and
  // Robertson.MatchesOpenCvOnTheMemorialSetAndStaysMonotonic checks it against Debian's OpenCV).
  std::vector<float> times(set.exposures.begin(), set.exposures.end());
  cv::Mat cv_response(256, 1, CV_32FC3, cv::Scalar::all(0)), cv_merged;
  {
    std::ifstream csv(d + "opencv_ref/calibrate_robertson.csv");
    std::string line;
    int rows = 0;
    for (; rows < 256 && std::getline(csv, line); ++rows) {
      cv::Vec3f& v = cv_response.at<cv::Vec3f>(rows);
      ASSERT_EQ(std::sscanf(line.c_str(), "%f; %f; %f", &v[0], &v[1], &v[2]), 3) << line;
    }
    ASSERT_EQ(rows, 256);
  }
  cv::createMergeRobertson()->process(set.images, cv_merged, times, cv_response);
  std::vector<std::vector<float>> cv_inverse(3, std::vector<float>(256));  // B G R
  for (int c = 0; c < 3; ++c) {
    for (int p = 0; p < 256; ++p) {
      const float v = cv_response.at<cv::Vec3f>(p)[c];  // NaN at codes OpenCV never saw
      cv_inverse[c][p] = std::max(std::isfinite(v) ? v : 0.0f, p > 0 ? cv_inverse[c][p - 1] : 0);
    }
  }
  const std::vector<std::vector<float>> our_inverse = {response.inverse[2], response.inverse[1],
                                                       response.inverse[0]};
  auto consistency = [&](const cv::Mat& light, const std::vector<std::vector<float>>& inverse) {
    double sq = 0;
    long long count = 0;
    for (size_t i = 0; i < set.images.size(); ++i) {
      for (int y = 0; y < light.rows; ++y) {
        for (int x = 0; x < light.cols; ++x) {
          if (!mask(y, x)) continue;
          const cv::Vec3b code = set.images[i].at<cv::Vec3b>(y, x);
          const cv::Vec3f q = light.at<cv::Vec3f>(y, x);
          for (int c = 0; c < 3; ++c) {
            if (code[c] == 0 || code[c] == 255) continue;
            const std::vector<float>& f = inverse[c];
            const float target = static_cast<float>(q[c] * set.exposures[i]);
            int p = static_cast<int>(std::lower_bound(f.begin(), f.end(), target) - f.begin());
            if (p > 0 && (p == 256 || target - f[p - 1] < f[p] - target)) --p;
            p = std::min(p, 255);
            sq += double(p - code[c]) * (p - code[c]);
            ++count;
          }
        }
      }
    }
    return std::sqrt(sq / count);
  };
  const double ours = consistency(merged.light, our_inverse);
  const double opencv = consistency(cv_merged, cv_inverse);
  std::cout << "memorial self-consistency (RMS code error of each exposure predicted from the "
               "merge): hdr3d "
            << ours << ", OpenCV MergeRobertson " << opencv << "\n";
  EXPECT_LE(ours, opencv);
}

}  // namespace
}  // namespace hdr3d

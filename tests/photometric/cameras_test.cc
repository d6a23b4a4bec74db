// HDR colour on cameras the estimators were not tuned on: hdr3d-synth's gamma, Mann-sigmoid and
// EMoR-like responses, on a glare scene (half the image near or beyond clipping at k = 1), a
// bulb room, a sunlit room and a dim room. Every fusion is compared with the naive baselines
// (Debevec's hat-weighted merge, hdr3d's former certainty weights, each exposure alone), and every
// estimated response with the ideal merge through the true response and noise model.

#include <gtest/gtest.h>

#include <opencv2/core.hpp>

#include "hdr3d/eval/score.h"
#include "hdr3d/io/scene_io.h"
#include "hdr3d/io/yaml_io.h"
#include "hdr3d/photometric/comparagram.h"
#include "hdr3d/photometric/merge_radiance.h"
#include "hdr3d/photometric/response_estimation.h"
#include "hdr3d/synth/simulate.h"

namespace hdr3d {
namespace {

using Weighting = MergeRadianceOptions::Weighting;

std::string Examples() { return std::string(HDR3D_SOURCE_DIR) + "/examples"; }

// The camera models the tests vary. Sigmoid: the glare scene's own (different per channel);
// EMoR-like: a film-like mean curve bent differently per channel.
synth::ColourCurve Curve(const std::string& model) {
  synth::ColourCurve c;
  if (model == "sigmoid") {
    c.model = synth::ColourCurve::Model::kSigmoid;
    c.a = {0.95, 0.9, 0.85};
    c.b = {1.2, 1.0, 0.8};
    c.c = {0.48, 0.5, 0.55};
  } else if (model == "emor") {
    c.model = synth::ColourCurve::Model::kEmor;
    c.h1 = {0.1, 0.05, -0.05};
    c.h2 = {-0.05, 0.04, 0.06};
    c.h3 = {0.03, -0.03, 0.02};
  } else {
    c.gamma = {2.2, 2.1, 2.3};
  }
  return c;
}

// One camera of the shipped rig looking at a scene: its truth, rendered once per scene.
struct View {
  synth::Scene scene;
  synth::CameraTruth truth;
  RadianceImage truth_radiance;
};

const View& ViewOf(const std::string& scene_name) {
  static std::map<std::string, View> views;
  auto it = views.find(scene_name);
  if (it != views.end()) return it->second;
  View v;
  v.scene = ReadSceneYaml(Examples() + "/scenes/" + scene_name + ".yaml");
  const Rig rig = ReadRigYaml(Examples() + "/rig-two-kinects.yaml");
  const synth::RigRays rays(rig);
  v.truth = synth::RenderTruth(v.scene, rig, rays, 0, 1);
  v.truth_radiance = {v.truth.radiance.clone(), cv::Mat1f(v.truth.radiance.size(), 1.0f)};
  return views.emplace(scene_name, std::move(v)).first->second;
}

std::vector<cv::Mat> Shoot(const View& v, const synth::SensorModel& sensor,
                           const std::vector<double>& exposures, uint64_t seed) {
  std::vector<cv::Mat> images;
  for (size_t i = 0; i < exposures.size(); ++i) {
    synth::Exposure e;
    e.colour_k = e.ir_k = exposures[i];
    images.push_back(synth::SimulateCapture(sensor, v.truth, e, seed + i).colour);
  }
  return images;
}

// Pixels with any channel at the top code: the ones only HDR can recover.
cv::Mat1b ClippedPixels(const cv::Mat& image) {
  cv::Mat1b out(image.size(), 0);
  for (int y = 0; y < image.rows; ++y) {
    for (int x = 0; x < image.cols; ++x) {
      const cv::Vec3b v = image.at<cv::Vec3b>(y, x);
      if (v[0] == 255 || v[1] == 255 || v[2] == 255) out(y, x) = 255;
    }
  }
  return out;
}

struct Errors {
  double all, clipped;
};

Errors Score(const std::vector<cv::Mat>& images, const std::vector<double>& k,
             const Response& response, Weighting weighting, const View& v, const cv::Mat1b& clip) {
  MergeRadianceOptions o;
  o.weighting = weighting;
  const RadianceImage merged = MergeRadiance(images, k, response, o);
  return {ScoreRadiance(merged, v.truth_radiance).log_rmse,
          ScoreRadiance(merged, v.truth_radiance, clip).log_rmse};
}

const std::vector<double> kMergeExposures = {1, 0.25, 1.0 / 16};

TEST(NoiseOptimalMerge, BeatsTheHatMergeAndTheFormerWeightsOnEveryCameraAndScene) {
  for (const std::string scene : {"glare", "bulb-room", "sunlit-window"}) {
    const View& v = ViewOf(scene);
    for (const std::string model : {"gamma", "sigmoid", "emor"}) {
      synth::SensorModel sensor = v.scene.sensor;
      sensor.colour_curve = Curve(model);
      const Response truth = synth::TrueResponse(sensor);
      const std::vector<cv::Mat> images = Shoot(v, sensor, kMergeExposures, 50);
      const cv::Mat1b clip = ClippedPixels(images[0]);
      const Errors noise = Score(images, kMergeExposures, truth, Weighting::kNoiseOptimal, v, clip);
      const Errors hat = Score(images, kMergeExposures, truth, Weighting::kHat, v, clip);
      const Errors former = Score(images, kMergeExposures, truth, Weighting::kCertainty, v, clip);
      std::cout << scene << " / " << model << " (true response), log-RMSE all | clipped at k=1 ("
                << cv::countNonZero(clip) << " px): noise-optimal " << noise.all << " | "
                << noise.clipped << ", hat " << hat.all << " | " << hat.clipped << ", former "
                << former.all << " | " << former.clipped << "\n";
      EXPECT_LT(noise.all, hat.all) << scene << " " << model;
      EXPECT_LT(noise.clipped, hat.clipped) << scene << " " << model;
      EXPECT_LT(noise.all, former.all) << scene << " " << model;
      EXPECT_LT(noise.clipped, former.clipped) << scene << " " << model;
      // And fusing beats not fusing: on each exposure's own unclipped pixels, the merge is
      // better than that exposure alone (for one camera model per scene, to keep the suite
      // fast).
      const std::string checked = scene == "glare"       ? "sigmoid"
                                  : scene == "bulb-room" ? "emor"
                                                         : "gamma";
      for (size_t i = 0; model == checked && i < images.size(); ++i) {
        const RadianceImage single = MergeRadiance({images[i]}, {kMergeExposures[i]}, truth);
        const cv::Mat1b unclipped = single.certainty > 0;
        const RadianceImage merged = MergeRadiance(images, kMergeExposures, truth);
        EXPECT_LT(ScoreRadiance(merged, v.truth_radiance, unclipped).log_rmse,
                  ScoreRadiance(single, v.truth_radiance, unclipped).log_rmse)
            << scene << " " << model << " exposure " << i;
      }
    }
  }
}

// RMS of log2(estimate / truth) (stops) after one global scale, over the codes a sample pins
// down: seen by at least 20 pixels of the set, with a per-sample signal-to-noise ratio of at
// least 10 under the true noise model (below that, E[x | code] depends on the scene's light
// distribution more than on the camera: no estimator can recover the nominal curve there).
double StopsRms(const Response& estimate, const Response& truth, const WyckoffSet& set) {
  std::vector<std::vector<double>> count(3, std::vector<double>(truth.levels(), 0));
  for (const cv::Mat& im : set.images) {
    for (int y = 0; y < im.rows; ++y) {
      for (int x = 0; x < im.cols; ++x) {
        for (int c = 0; c < 3; ++c) count[2 - c][im.at<cv::Vec3b>(y, x)[c]] += 1;
      }
    }
  }
  std::vector<double> d;
  for (int c = 0; c < 3; ++c) {
    for (int p = 1; p < truth.levels() - 1; ++p) {
      const double x = truth.inverse[c][p];
      const double sigma = std::sqrt(truth.noise.shot * x + truth.noise.read);
      if (count[c][p] < 20 || sigma > 0.1 * x || !(estimate.inverse[c][p] > 0)) continue;
      d.push_back(std::log2(estimate.inverse[c][p] / x));
    }
  }
  std::vector<double> s = d;
  std::nth_element(s.begin(), s.begin() + s.size() / 2, s.end());
  const double m = s[s.size() / 2];
  double sq = 0;
  for (double v : d) sq += (v - m) * (v - m);
  return std::sqrt(sq / d.size());
}

struct EstimateCase {
  std::string model;
  std::vector<double> wyckoff;
};

TEST(NoiseWls, GlareSceneOnNonGammaCamerasMergesWithinTheIdealMerge) {
  const View& v = ViewOf("glare");
  const std::vector<EstimateCase> cases = {
      {"sigmoid", {1, 0.5, 0.25, 0.125, 1.0 / 16}},
      {"emor", {1, 0.5, 0.25, 0.125, 1.0 / 16}},
      {"sigmoid", kMergeExposures},  // few exposures: the merge's own three
  };
  for (const EstimateCase& ec : cases) {
    synth::SensorModel sensor = v.scene.sensor;
    sensor.colour_curve = Curve(ec.model);
    const Response truth = synth::TrueResponse(sensor);
    WyckoffSet set;
    set.images = Shoot(v, sensor, ec.wyckoff, 900);
    set.exposures = ec.wyckoff;
    const ResponseEstimate estimate = EstimateResponseNoiseWls(set, {});
    const std::string what =
        ec.model + " camera, " + std::to_string(ec.wyckoff.size()) + "-exposure Wyckoff set";
    EXPECT_TRUE(estimate.converged) << what;
    EXPECT_TRUE(estimate.response.noise.known()) << what;
    const double stops = StopsRms(estimate.response, truth, set);
    // The merge: the ideal one (true response and noise model) against ours (estimated from the
    // scene's own Wyckoff set), and the baselines through the same estimate.
    const std::vector<cv::Mat> images = Shoot(v, sensor, kMergeExposures, 50);
    const cv::Mat1b clip = ClippedPixels(images[0]);
    const Errors ideal = Score(images, kMergeExposures, truth, Weighting::kNoiseOptimal, v, clip);
    const Errors ours =
        Score(images, kMergeExposures, estimate.response, Weighting::kNoiseOptimal, v, clip);
    const Errors hat = Score(images, kMergeExposures, estimate.response, Weighting::kHat, v, clip);
    // hdr3d's previous default: Robertson's estimate, normalised per channel at code 128.
    const ResponseEstimate robertson = EstimateResponseRobertson(set, {});
    std::cout << "glare, " << what << ": f^-1 " << stops << " stops RMS (" << estimate.iterations
              << " rounds); noise shot " << estimate.response.noise.shot << " (true "
              << truth.noise.shot << "); log-RMSE all | clipped at k=1: ideal " << ideal.all
              << " | " << ideal.clipped << ", estimated " << ours.all << " | " << ours.clipped
              << ", hat merge " << hat.all << " | " << hat.clipped << "; Robertson estimate "
              << StopsRms(robertson.response, truth, set) << " stops, converged "
              << robertson.converged << "\n";
    EXPECT_LT(stops, 0.05) << what;
    EXPECT_LT(ours.all - ideal.all, 0.01) << what;
    EXPECT_LT(ours.clipped - ideal.clipped, 0.01) << what;
    EXPECT_LT(ours.all, hat.all) << what;
    EXPECT_LT(ours.clipped, hat.clipped) << what;
    // The noise is fitted through the estimated curve, whose small errors add to it or hide it
    // (through the true curve it is within 10%: EstimateNoise's test).
    EXPECT_GT(estimate.response.noise.shot, 0.5 * truth.noise.shot) << what;
    EXPECT_LT(estimate.response.noise.shot, 2 * truth.noise.shot) << what;
  }
}

TEST(NoiseWls, ReportsNarrowAndUnconvergedFitsInsteadOfStayingSilent) {
  // A dim room: the Wyckoff set never rises above about code 115.
  const View& dim = ViewOf("dim-room");
  WyckoffSet set;
  set.exposures = {1, 0.5, 0.25, 0.125, 1.0 / 16};
  set.images = Shoot(dim, dim.scene.sensor, set.exposures, 10);
  const ResponseEstimate narrow = EstimateResponseNoiseWls(set, {});
  const std::vector<std::string> warnings = AssessEstimate(narrow);
  for (const std::string& w : warnings) std::cout << "dim-room: " << w << "\n";
  ASSERT_EQ(warnings.size(), 3u);
  for (const std::string& w : warnings) EXPECT_NE(w.find("narrow fit"), std::string::npos) << w;
  EXPECT_LT(narrow.highest_observed[1], 130);
  // The file records what was observed: one run per channel, from the darkest to the highest.
  ASSERT_EQ(narrow.response.observed_runs.size(), 3u);
  EXPECT_EQ(narrow.response.observed_runs[1].back(), narrow.highest_observed[1]);
  const Response reread = ParseResponseYaml(FormatResponseYaml(narrow.response), "test");
  EXPECT_EQ(reread.observed_runs, narrow.response.observed_runs);
  EXPECT_EQ(reread.noise.shot, narrow.response.noise.shot);
  EXPECT_EQ(reread.noise.source, narrow.response.noise.source);

  // Robertson on the glare scene stops at its iteration cap: said, not silent.
  const View& glare = ViewOf("glare");
  WyckoffSet g;
  g.exposures = {1, 0.5, 0.25, 0.125, 1.0 / 16};
  g.images = Shoot(glare, glare.scene.sensor, g.exposures, 900);
  const ResponseEstimate robertson = EstimateResponseRobertson(g, {});
  EXPECT_FALSE(robertson.converged);
  const std::vector<std::string> r = AssessEstimate(robertson);
  ASSERT_FALSE(r.empty());
  EXPECT_NE(r[0].find("did not converge"), std::string::npos) << r[0];
  // The default converges there, and its fit is not narrow.
  EXPECT_TRUE(AssessEstimate(EstimateResponseNoiseWls(g, {})).empty());
}

TEST(EstimateNoise, RecoversTheSimulatedSensorThroughTheTrueResponse) {
  const View& v = ViewOf("glare");
  for (const std::string model : {"gamma", "sigmoid"}) {
    synth::SensorModel sensor = v.scene.sensor;
    sensor.colour_curve = Curve(model);
    WyckoffSet set;
    set.exposures = {1, 0.5, 0.25, 0.125};
    set.images = Shoot(v, sensor, set.exposures, 300);
    const Response truth = synth::TrueResponse(sensor);
    const ResponseNoise fitted = EstimateNoise(set, truth);
    std::cout << model << ": fitted shot " << fitted.shot << " read " << fitted.read << " relative "
              << fitted.relative << " (true " << truth.noise.shot << ", " << truth.noise.read
              << ", 0)\n";
    EXPECT_NEAR(fitted.shot, truth.noise.shot, 0.1 * truth.noise.shot) << model;
    EXPECT_LT(fitted.relative, 1e-4) << model;  // a 1% floor would be 1e-4
  }
}

TEST(WhiteBalance, OneNormalisationKeepsAGreyChartGreyAndAGreyPatchFixesTheRest) {
  // The response chart: a grey wall in white light, seen by a camera whose channels have
  // different gammas. Normalised per channel at code 128 (hdr3d's former rule), the wall comes
  // out coloured; normalised at the shared full well it stays grey.
  const View& chart = ViewOf("wyckoff-chart");
  WyckoffSet set;
  set.exposures = {1, 0.5, 0.25, 0.125, 1.0 / 16};
  set.images = Shoot(chart, chart.scene.sensor, set.exposures, 70);
  const ResponseEstimate estimate = EstimateResponseNoiseWls(set, {});
  const RadianceImage merged = MergeRadiance(set.images, set.exposures, estimate.response);
  // Colour of the wall: the geometric mean of each channel's light (B G R).
  auto colour = [&](const RadianceImage& r) {
    const std::vector<double> g = WhiteBalanceGains(r.light, r.certainty, cv::Rect());
    return std::array<double, 2>{std::log(1 / g[0]), std::log(1 / g[2])};  // ln R/G, ln B/G
  };
  const std::array<double, 2> ours = colour(merged);
  Response per_code_128 = estimate.response;
  for (auto& f : per_code_128.inverse) {
    const float at = f[128];
    for (float& v : f) v /= at;
  }
  const std::array<double, 2> former =
      colour(MergeRadiance(set.images, set.exposures, per_code_128));
  std::cout << "grey chart, ln(R/G), ln(B/G): full-well normalisation " << ours[0] << ", "
            << ours[1] << "; per channel at code 128 " << former[0] << ", " << former[1] << "\n";
  EXPECT_LT(std::abs(ours[0]), 0.02);
  EXPECT_LT(std::abs(ours[1]), 0.02);
  EXPECT_GT(std::max(std::abs(former[0]), std::abs(former[1])), 0.05);

  // A grey patch under warm light (bulb-room's white box): after its gains the patch is grey,
  // and the gains are recorded (and composed) in the response.
  Response balanced = estimate.response;
  const std::vector<double> gains = {1.1, 1.0, 0.8};
  ApplyWhiteBalance(&balanced, gains, "grey-patch 1,2,3,4");
  const RadianceImage after = MergeRadiance(set.images, set.exposures, balanced);
  const std::array<double, 2> tinted = colour(after);
  EXPECT_NEAR(tinted[0], ours[0] + std::log(1.1), 1e-3);
  EXPECT_NEAR(tinted[1], ours[1] + std::log(0.8), 1e-3);
  const std::vector<double> undo = WhiteBalanceGains(after.light, after.certainty, cv::Rect());
  ApplyWhiteBalance(&balanced, undo, "grey-world");
  const std::array<double, 2> grey = colour(MergeRadiance(set.images, set.exposures, balanced));
  EXPECT_LT(std::abs(grey[0]), 1e-3);
  EXPECT_LT(std::abs(grey[1]), 1e-3);
  ASSERT_EQ(balanced.white_balance_gains.size(), 3u);
  EXPECT_NEAR(balanced.white_balance_gains[0], 1.1 * undo[0], 1e-12);
  const Response reread = ParseResponseYaml(FormatResponseYaml(balanced), "test");
  EXPECT_EQ(reread.white_balance, "grey-world");
  EXPECT_EQ(reread.white_balance_gains, balanced.white_balance_gains);
}

TEST(ExposureRatio, DarkPairsStayUnbiasedThroughTheTrueAndTheEstimatedResponse) {
  const View& dim = ViewOf("dim-room");
  const std::vector<cv::Mat> pair = Shoot(dim, dim.scene.sensor, {1, 0.25, 1.0 / 16}, 1);
  WyckoffSet set;
  set.exposures = {1, 0.5, 0.25, 0.125, 1.0 / 16};
  set.images = Shoot(dim, dim.scene.sensor, set.exposures, 10);
  const Response truth = synth::TrueResponse(dim.scene.sensor);
  const Response estimated = EstimateResponseNoiseWls(set, {}).response;
  for (const Response* r : {&truth, &estimated}) {
    const double quarter = EstimateExposureRatio(pair[0], pair[1], {}, *r).ratio;
    const double sixteenth = EstimateExposureRatio(pair[0], pair[2], {}, *r).ratio;
    std::cout << "dim-room pairs through the " << (r == &truth ? "true" : "estimated")
              << " response: 1 -> 1/4 " << quarter << ", 1 -> 1/16 " << sixteenth << "\n";
    EXPECT_NEAR(quarter, 0.25, 0.02 * 0.25);
    EXPECT_NEAR(sixteenth, 1.0 / 16, 0.02 / 16);
    // The order of the images does not matter.
    EXPECT_NEAR(EstimateExposureRatio(pair[2], pair[0], {}, *r).ratio, 1 / sixteenth,
                1e-6 / sixteenth);
  }
}

}  // namespace
}  // namespace hdr3d

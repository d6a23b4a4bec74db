// hdr3d-estimate-response: the colour response f^-1 of a camera from a Wyckoff set (noise-weighted
// least squares by default, Robertson or Debevec on request), with the sensor's noise model, or
// the distance response of its depth sensor (paper eq. 6) from raw codes at known distances.

#include <algorithm>
#include <opencv2/core.hpp>

#include "common/response_report.h"
#include "common/tool.h"
#include "hdr3d/core/error.h"
#include "hdr3d/depth/depth_model_fit.h"
#include "hdr3d/io/atomic_file.h"
#include "hdr3d/io/image_io.h"
#include "hdr3d/io/response_inputs.h"
#include "hdr3d/io/yaml_io.h"
#include "hdr3d/photometric/response_pipeline.h"

using namespace hdr3d;

int main(int argc, char** argv) {
  tool::Tool t("hdr3d-estimate-response",
               "Estimate a camera's response. --kind colour (default): the inverse response "
               "f^-1 per channel with its certainty and the sensor's noise model (shot, read, "
               "relative; fitted to the set) from a Wyckoff set (one static scene at several "
               "known exposures), for 8- to 16-bit images, every channel normalised at the full "
               "well (f^-1 = 1 at the top code: a grey surface stays grey), optionally white "
               "balanced. A fit that did not converge or saw a narrow range of codes is reported "
               "on stderr (one line each) and in the report. --kind distance: alpha and beta of "
               "r = 1/(alpha d + beta) (paper eq. 6), or the scale of metric depth, from raw "
               "depth images and true depth maps.");
  std::string kind = "colour", capture, camera, exposures_text, exposure_file, mask_text, out, plot;
  std::vector<std::string> images, raw, truth;
  int bits = 0, iterations = 0, invalid_code = -1;
  std::string encoding = "disparity", method = "noise-wls", white_balance = "none", grey_patch;
  ResponsePipelineOptions options;  // the flags' defaults are the library's
  int &stride = options.robertson.sample_stride, &refine_rounds = options.refine_exposure_rounds;
  int &samples = options.debevec.samples, &samples_per_code = options.noise_wls.samples_per_code;
  double &threshold = options.robertson.threshold, &lambda = options.debevec.lambda;
  double &smoothness = options.noise_wls.smoothness, &tolerance = options.noise_wls.tolerance;
  cli::App& app = t.app();
  app.add_option("--kind", kind, "colour or distance")
      ->check(cli::IsMember({"colour", "distance"}))
      ->capture_default_str();
  app.add_option("images", images,
                 "colour: the images of the Wyckoff set (globs, folders, @list); none when "
                 "--exposure-file names them");
  app.add_option("--capture", capture,
                 "colour: a capture folder (docs/capture-layout.md) instead "
                 "of images; exposures come from its frame YAML");
  app.add_option("--camera", camera,
                 "colour: the rig camera whose frames are used (its folder in --capture)");
  app.add_option("--exposures", exposures_text,
                 "colour: comma-separated exposures k (or times in s), one per image, e.g. "
                 "32,16,8 or 1/2,1/4; or exif: each JPEG's EXIF time x ISO x aperture");
  app.add_option("--exposure-file", exposure_file,
                 "colour: exposures, one line per image: k or the time in s (decimal or fraction "
                 "1/32), or IMAGE VALUE (images matched by name, or read from the list's folder "
                 "when no image is given), or Debevec's image_list.txt (docs/formats.md)");
  app.add_option("--mask-colour", mask_text,
                 "colour: B,G,R of a fill colour to ignore wherever any image shows it (e.g. "
                 "0,0,255 for the memorial set's blue border)");
  app.add_option("--method", method,
                 "colour: noise-wls (Debevec & Malik's log-domain least squares over samples "
                 "stratified by code, reweighted by each sample's signal-to-noise ratio under the "
                 "noise model fitted to the set, until the curve settles; robust on glare, dark "
                 "and few-exposure sets: docs/tools.md), robertson (OpenCV's CalibrateRobertson "
                 "generalised to 16 bits; fails on glare scenes) or debevec (OpenCV's "
                 "CalibrateDebevec: --samples pixels on a grid)")
      ->check(cli::IsMember({"noise-wls", "robertson", "debevec"}))
      ->capture_default_str();
  app.add_option("--samples-per-code", samples_per_code,
                 "colour, noise-wls: pixels showing each code (in any image) at most")
      ->capture_default_str()
      ->check(cli::Range(1, 10000));
  app.add_option("--smoothness", smoothness,
                 "colour, noise-wls: weight of the second-difference term, relative to the data "
                 "weight per code")
      ->capture_default_str()
      ->check(cli::Range(1e-6, 1e9));
  app.add_option("--tolerance", tolerance,
                 "colour, noise-wls: converged when no well-observed code's ln f^-1 moves more "
                 "than this between rounds")
      ->capture_default_str()
      ->check(cli::Range(1e-9, 1.0));
  app.add_option("--white-balance", white_balance,
                 "colour: none; grey-world (the mean light of the Wyckoff set's merge is grey); "
                 "grey-patch (the mean light of --grey-patch is grey). The gains are multiplied "
                 "into f^-1 and recorded in the file")
      ->check(cli::IsMember({"none", "grey-world", "grey-patch"}))
      ->capture_default_str();
  app.add_option("--grey-patch", grey_patch,
                 "colour, --white-balance grey-patch: X,Y,W,H of a grey surface, pixels");
  app.add_option("--refine-exposures", refine_rounds,
                 "colour, robertson: treat the exposures as approximate and refine them over N "
                 "rounds (the ratio of the longest to the shortest is kept: images alone fix "
                 "exposures only up to one exponent)")
      ->check(cli::Range(0, 100));
  app.add_option("--samples", samples, "colour, debevec: pixels sampled on a grid")
      ->capture_default_str()
      ->check(cli::Range(2, 1000000));
  app.add_option("--lambda", lambda, "colour, debevec: smoothness weight")->capture_default_str();
  app.add_option("--bits", bits, "colour: code range of 16-bit images holding fewer bits (10, 12)")
      ->check(cli::Range(1, 16));
  app.add_option("--sample-stride", stride,
                 "colour: use every n-th row and column (1 = every pixel; 2 is 4x faster)")
      ->capture_default_str()
      ->check(cli::Range(1, 64));
  app.add_option("--max-iterations", iterations,
                 "colour: iterations at most (robertson; noise-wls: reweighting rounds, default "
                 "8)")
      ->check(cli::Range(1, 10000));
  app.add_option("--threshold", threshold,
                 "colour: stop a channel when the sum over all codes of |change| of f^-1 "
                 "(normalised to 1 at the middle code) falls below this, as OpenCV does")
      ->capture_default_str();
  app.add_option("--raw", raw, "distance: raw depth images (16-bit PNG of codes)");
  app.add_option("--truth", truth, "distance: true depth EXR per raw image (Z in metres)");
  app.add_option("--encoding", encoding, "distance: disparity or metric")
      ->check(cli::IsMember({"disparity", "metric"}))
      ->capture_default_str();
  app.add_option("--invalid-code", invalid_code,
                 "distance: the raw code meaning no depth (default 2047 disparity, 0 metric)");
  app.add_option("-o,--out", out, "Output YAML: hdr3d-response (colour) or hdr3d-depth-model")
      ->required();
  app.add_option("--plot", plot, "colour: also draw f^-1 and certainty per channel to this PNG");

  return t.Run(argc, argv, [&] {
    t.Stage("read");
    if (kind == "distance") {
      if (raw.empty() || raw.size() != truth.size()) {
        throw InputError("--raw", "give as many --truth maps as --raw images (at least one)");
      }
      std::vector<std::string> inputs = raw;
      inputs.insert(inputs.end(), truth.begin(), truth.end());
      t.DeclareIO(inputs, {out});
      const DepthModel::Encoding enc = encoding == "disparity" ? DepthModel::Encoding::kDisparity
                                                               : DepthModel::Encoding::kMetric;
      const uint32_t invalid = invalid_code >= 0 ? static_cast<uint32_t>(invalid_code)
                               : enc == DepthModel::Encoding::kDisparity ? 2047u
                                                                         : 0u;
      const DepthFitInput pairs = ReadDepthFitInput(raw, truth);
      const DepthModelFit fit = FitDepthModel(pairs.codes, pairs.depths_m, enc, invalid);
      WriteDepthModelYaml(out, fit.model);
      t.report()["results"] = tool::DepthModelFitReport(fit);
      return;
    }

    WyckoffSet set;
    std::vector<std::string> files;
    if (!capture.empty()) {
      if (camera.empty()) throw InputError("--camera", "needed with --capture");
      if (!images.empty()) throw InputError("--capture", "give images or --capture, not both");
      const CaptureColourFrames frames = ReadCaptureColourFrames(capture, camera);
      files = frames.files;
      set.exposures = frames.exposures;
      if (bits == 0 && frames.bits > 8) bits = frames.bits;  // 10/12-bit codes in 16-bit PNGs
    } else {
      if (exposure_file.empty() && exposures_text.empty()) {
        throw InputError("--exposures", "give --exposures, --exposure-file or --capture");
      }
      const ImageExposures listed = ResolveImageExposures(
          tool::ExpandInputs(images, tool::kColourImageExtensions), exposures_text, exposure_file);
      files = listed.files;
      set.exposures = listed.exposures;
    }
    std::vector<std::string> inputs = files;
    if (!exposure_file.empty()) inputs.push_back(exposure_file);
    std::vector<std::string> outputs = {out};
    if (!plot.empty()) outputs.push_back(plot);
    t.DeclareIO(inputs, outputs);
    if (!plot.empty()) CheckImageOutputName(plot);
    ReadWyckoffImages(files, &set);
    set.bits = bits;
    if (!mask_text.empty()) {
      int b = 0, g = 0, r = 0;
      if (std::sscanf(mask_text.c_str(), "%d,%d,%d", &b, &g, &r) != 3) {
        throw InputError("--mask-colour", "expected B,G,R, e.g. 0,0,255");
      }
      set.mask = FillColourMask(set.images, cv::Scalar(b, g, r), "--mask-colour");
    }
    try {
      set.Validate();
    } catch (const Error& e) {
      // The exposure checks name "exposures" as their source (response_estimation.cc).
      const bool about_exposures = e.field() == "exposures" || e.source() == "exposures";
      throw InputError(
          about_exposures ? (exposure_file.empty() ? "--exposures" : exposure_file) : files.front(),
          e.reason());
    }
    if (white_balance == "grey-patch" && grey_patch.empty()) {
      throw InputError("--grey-patch", "needed with --white-balance grey-patch");
    }
    if (!grey_patch.empty() && white_balance != "grey-patch") {
      throw InputError("--grey-patch", "needs --white-balance grey-patch");
    }
    cv::Rect& patch = options.grey_patch;
    if (!grey_patch.empty()) {
      if (std::sscanf(grey_patch.c_str(), "%d,%d,%d,%d", &patch.x, &patch.y, &patch.width,
                      &patch.height) != 4 ||
          patch.width <= 0 || patch.height <= 0 || patch.x < 0 || patch.y < 0 ||
          patch.x + patch.width > set.images[0].cols ||
          patch.y + patch.height > set.images[0].rows) {
        throw InputError("--grey-patch", "expected X,Y,W,H inside the " +
                                             std::to_string(set.images[0].cols) + "x" +
                                             std::to_string(set.images[0].rows) + " images");
      }
    }
    if (method != "noise-wls" &&
        (samples_per_code != NoiseWlsOptions().samples_per_code ||
         smoothness != NoiseWlsOptions().smoothness || tolerance != NoiseWlsOptions().tolerance)) {
      throw InputError("--method",
                       "--samples-per-code, --smoothness and --tolerance need "
                       "--method noise-wls");
    }
    if (method != "robertson" && refine_rounds > 0) {
      throw InputError("--refine-exposures", "needs --method robertson");
    }
    // The white balance needs colour; said before the estimation, which takes the longest.
    if (white_balance != "none" && set.images[0].channels() != 3) {
      throw InputError("--white-balance", "needs 3-channel images");
    }
    options.method = ParseResponseMethod(method, "--method");
    options.white_balance = ParseWhiteBalance(white_balance, "--white-balance");
    options.white_balance_method =
        white_balance == "grey-patch" ? "grey-patch " + grey_patch : white_balance;
    t.Stage("estimate");
    const auto start = std::chrono::steady_clock::now();
    const ResponsePipelineResult result = RunResponsePipeline(set, options);
    t.Time("estimate",
           std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
    const Response& r = result.estimate.response;
    WriteResponseYaml(out, r);
    if (!plot.empty()) WriteImage(plot, DrawResponse(r));
    t.report()["parameters"] = {{"method", method},
                                {"refine_exposures", refine_rounds},
                                {"samples", samples},
                                {"lambda", lambda},
                                {"samples_per_code", samples_per_code},
                                {"smoothness", smoothness},
                                {"tolerance", tolerance},
                                {"max_iterations", iterations},
                                {"threshold", threshold},
                                {"sample_stride", stride},
                                {"white_balance", white_balance},
                                {"grey_patch", grey_patch},
                                {"bits", r.bits}};
    t.report()["results"] =
        tool::ResponseResultsReport(method, result, set.exposures, refine_rounds > 0);
    for (const std::string& n : result.notes) t.Info(n);
    for (const std::string& w : result.warnings) t.Warn(w);
  });
}

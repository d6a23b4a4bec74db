// hdr3d-comparagram: the joint histogram of two differently exposed images (paper §III-A) or
// two depth maps (Fig. 7-8), its ridge, and the exposure ratio through a known response.

#include <filesystem>
#include <fstream>
#include <iostream>
#include <opencv2/core.hpp>
#include <sstream>

#include "common/tool.h"
#include "hdr3d/core/error.h"
#include "hdr3d/depth/depth_map.h"
#include "hdr3d/io/atomic_file.h"
#include "hdr3d/io/exr_io.h"
#include "hdr3d/io/image_io.h"
#include "hdr3d/io/yaml_io.h"
#include "hdr3d/photometric/comparagram.h"

static int ToolMain(int argc, char** argv) {
  using namespace hdr3d;
  tool::Tool t("hdr3d-comparagram",
               "Comparagram of two differently exposed images of one scene: cell (a, b) counts "
               "the pixels with value a in IMAGE1 and b in IMAGE2, per channel; its ridge is the "
               "comparametric function g. With --response, the exposure ratio k2/k1. With "
               "--kind depth, two depth EXRs: where both are valid, g(d) = d should hold (paper "
               "Fig. 7-8), and the fraction off the diagonal is reported.");
  std::string image1, image2, kind = "image", response_path, mask_text, counts_path, plot_path;
  int bins = 0, min_count = 20;
  double tolerance_m = 0.0, relative_tolerance = 0.03;
  bool keep_saturated = false;
  cli::App& app = t.app();
  app.add_option("image1", image1, "First image (colour/grey 8- or 16-bit, or depth EXR)")
      ->required();
  app.add_option("image2", image2, "Second image, same size and type")->required();
  app.add_option("--kind", kind, "image or depth")
      ->check(cli::IsMember({"image", "depth"}))
      ->capture_default_str();
  app.add_option("--response", response_path,
                 "image: response YAML (or srgb, rec709, linear: built-in 8-bit curves); reports "
                 "the exposure ratio k2/k1 (median of "
                 "f^-1(b)/f^-1(a) over well-exposed pixels)");
  app.add_option("--mask-colour", mask_text, "image: B,G,R of a fill colour to ignore");
  app.add_flag("--keep-saturated", keep_saturated,
               "image: count pixels at the top code too (default: excluded)");
  app.add_option("--bins", bins, "Bins per axis (default 1024 for 16-bit images, 256 otherwise)")
      ->check(cli::Range(2, 8192));
  app.add_option("--min-count", min_count, "Pixels a bin needs for a ridge value")
      ->capture_default_str();
  app.add_option("--tolerance-m", tolerance_m, "depth: |d1 - d2| allowed, metres (plus relative)")
      ->capture_default_str();
  app.add_option("--relative-tolerance", relative_tolerance,
                 "depth: |d1 - d2| allowed as a fraction of the depth")
      ->capture_default_str();
  app.add_option("--counts", counts_path,
                 "Write the counts as CSV: channel,bin1,bin2,value1,value2,count (non-zero cells)");
  app.add_option("--plot", plot_path,
                 "Write a PNG per channel (log counts; ridge in red; with --response the predicted "
                 "comparametric function in blue; diagonal in green); with "
                 "several channels, _R _G _B are inserted before the extension");

  return t.Run(argc, argv, [&] {
    std::vector<std::string> inputs = {image1, image2};
    if (!response_path.empty() && !IsResponsePreset(response_path)) {
      inputs.push_back(response_path);
    }
    // Plot names: one per channel, _R _G _B before the extension (known once the images are read).
    auto plot_name = [&](int channel, int channels) {
      if (channels != 3) return plot_path;
      const std::filesystem::path p(plot_path);
      const char* suffix[] = {"_R", "_G", "_B"};
      return (p.parent_path() / (p.stem().string() + suffix[channel] + p.extension().string()))
          .string();
    };
    std::vector<std::string> outputs;
    if (!counts_path.empty()) outputs.push_back(counts_path);
    if (!plot_path.empty()) {
      for (int ch = 0; ch < 3; ++ch) outputs.push_back(plot_name(ch, 3));
      outputs.push_back(plot_path);
    }
    t.DeclareIO(inputs, outputs);
    if (!plot_path.empty()) CheckImageOutputName(plot_path);
    t.report()["parameters"] = {{"kind", kind},
                                {"bins", bins},
                                {"min_count", min_count},
                                {"keep_saturated", keep_saturated},
                                {"tolerance_m", tolerance_m},
                                {"relative_tolerance", relative_tolerance}};
    ComparagramOptions o;
    o.bins = bins;
    o.min_count = min_count;
    Comparagram c;
    nlohmann::json results;
    std::vector<std::vector<double>> predicted;
    if (kind == "depth") {
      const DepthMap d1 = ReadDepthExr(image1), d2 = ReadDepthExr(image2);
      if (d1.depth_m.size() != d2.depth_m.size())
        throw InputError(image2, "size differs from " + image1);
      const DepthAgreement a =
          CompareDepths(d1.depth_m, d2.depth_m, tolerance_m, relative_tolerance);
      o.exclude_zero = true;
      c = ComputeComparagram(d1.depth_m, d2.depth_m, {}, o);
      results["joint_pixels"] = a.joint_pixels;
      results["off_diagonal_fraction"] = a.off_diagonal_fraction;
      results["median_abs_difference_m"] = a.median_abs_difference_m;
      if (!t.quiet()) {
        std::cout << "joint pixels " << a.joint_pixels << "\noff_diagonal_fraction "
                  << a.off_diagonal_fraction << "\nmedian_abs_difference "
                  << a.median_abs_difference_m << " m\n";
      }
    } else {
      const cv::Mat a = ReadColourImage(image1), b = ReadColourImage(image2);
      if (a.size() != b.size() || a.type() != b.type()) {
        throw InputError(image2, "differs in size or type from " + image1);
      }
      o.exclude_saturated = !keep_saturated;
      cv::Mat1b mask;
      if (!mask_text.empty()) {
        int bb = 0, gg = 0, rr = 0;
        if (std::sscanf(mask_text.c_str(), "%d,%d,%d", &bb, &gg, &rr) != 3) {
          throw InputError("--mask-colour", "expected B,G,R, e.g. 0,0,255");
        }
        o.use_fill_colour = true;
        o.fill_colour = cv::Scalar(bb, gg, rr);
        mask = cv::Mat1b(a.size(), 255);
        for (const cv::Mat* im : {&a, &b}) {
          cv::Mat hit;
          cv::inRange(*im, o.fill_colour, o.fill_colour, hit);
          mask.setTo(0, hit);
        }
      }
      c = ComputeComparagram(a, b, mask, o);
      if (!response_path.empty()) {
        const Response response =
            ReadResponse(response_path, a.depth() == CV_16U ? 16 : 8, a.channels());
        const RatioEstimate r = EstimateExposureRatio(a, b, mask, response);
        results["exposure_ratio"] = r.ratio;
        results["exposure_ratio_log_spread"] = r.spread;
        results["ratio_samples"] = r.pixels;
        nlohmann::json fitted = nlohmann::json::array();
        for (int ch = 0; ch < response.channels(); ++ch) {
          predicted.push_back(PredictedComparametric(c, response, ch, r.ratio));
          nlohmann::json g = nlohmann::json::array();
          for (double v : predicted.back())
            g.push_back(std::isfinite(v) ? nlohmann::json(v) : nlohmann::json());
          fitted.push_back(g);
        }
        // g(a) = f(ratio * f^-1(a)) per channel and image-1 bin: the comparametric function the
        // response and the estimated ratio predict (null where it leaves the response's range).
        results["comparametric_function"] = fitted;
        if (!t.quiet()) std::cout << "exposure ratio k2/k1 " << r.ratio << "\n";
      }
    }
    results["pixels_used"] = c.pixels_used;
    results["bins"] = c.bins;
    results["max_value"] = c.max_value;
    nlohmann::json ridges = nlohmann::json::array();
    for (const auto& ridge : c.ridge) {
      nlohmann::json r = nlohmann::json::array();
      for (double v : ridge) r.push_back(std::isfinite(v) ? nlohmann::json(v) : nlohmann::json());
      ridges.push_back(r);
    }
    results["ridge"] = ridges;  // per channel, per image-1 bin: median image-2 value (null: few)
    t.report()["results"] = results;
    if (!counts_path.empty()) {
      std::ostringstream csv;
      csv << "channel,bin1,bin2,value1,value2,count\n";
      const char* names[] = {"R", "G", "B"};
      for (size_t ch = 0; ch < c.counts.size(); ++ch) {
        for (int b2 = 0; b2 < c.bins; ++b2) {
          for (int b1 = 0; b1 < c.bins; ++b1) {
            const double n = c.counts[ch](b2, b1);
            if (n == 0) continue;
            csv << (c.counts.size() == 3 ? names[ch] : "Y") << "," << b1 << "," << b2 << ","
                << c.BinCentre(b1) << "," << c.BinCentre(b2) << "," << static_cast<long long>(n)
                << "\n";
          }
        }
      }
      WriteFileAtomically(counts_path, csv.str());
    }
    if (!plot_path.empty()) {
      for (size_t ch = 0; ch < c.counts.size(); ++ch) {
        const std::string path = plot_name(static_cast<int>(ch), static_cast<int>(c.counts.size()));
        WriteImage(path,
                   DrawComparagram(c, static_cast<int>(ch), c.ridge[ch],
                                   ch < predicted.size() ? predicted[ch] : std::vector<double>()));
      }
    }
  });
}

int main(int argc, char** argv) { return hdr3d::tool::Main(argc, argv, ToolMain); }

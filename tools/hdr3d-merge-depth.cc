// hdr3d-merge-depth: differently exposed depth maps of one camera -> one HDR depth map with
// fewer holes (paper §III-B, eq. 8), guarded against averaging across two surfaces.

#include <opencv2/core.hpp>

#include "common/tool.h"
#include "hdr3d/core/error.h"
#include "hdr3d/depth/merge_depth.h"
#include "hdr3d/io/exr_io.h"
#include "hdr3d/io/image_io.h"
#include "hdr3d/io/yaml_io.h"

int main(int argc, char** argv) {
  using namespace hdr3d;
  tool::Tool t("hdr3d-merge-depth",
               "Merge N >= 2 depth maps of one camera taken at different exposures into one depth "
               "EXR: per pixel the certainty-weighted mean of the valid estimates (paper eq. 8, "
               "certainty from the depth model, eq. 7 or inverse variance), using only estimates "
               "within --consistency-sigmas of the most certain one so that a depth edge or a "
               "reflection never yields a depth between two surfaces. Inputs are depth EXR "
               "(hdr3d-convert-depth) or raw depth images (decoded with --depth-model).");
  std::vector<std::string> args;
  std::string model_path, out, rule = "certainty", format_name = "png16";
  double consistency = 3.0, disparity_sigma = 0.5;
  CLI::App& app = t.app();
  app.add_option("inputs", args, "Depth maps (EXR or raw PNG/PGM), folders, globs or @list.txt")
      ->required();
  app.add_option("--depth-model", model_path,
                 "Depth model YAML of the sensor (hdr3d-depth-model): decodes raw inputs and gives "
                 "each estimate's noise for the surface guard")
      ->required();
  app.add_option("--format", format_name, "Raw inputs: png16, kinect-pgm-le, kinect-pgm, sun-rgbd")
      ->capture_default_str();
  app.add_option("--rule", rule,
                 "certainty: eq. 8 with the surface guard; first-valid: the first input with "
                 "depth wins (librealsense's rule, for comparison)")
      ->check(CLI::IsMember({"certainty", "first-valid"}))
      ->capture_default_str();
  app.add_option("--consistency-sigmas", consistency,
                 "Surface guard: join estimates within this many combined standard deviations of "
                 "the most certain one")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_option("--disparity-sigma-codes", disparity_sigma,
                 "Disparity noise per estimate, codes (sigma_r = this * |alpha| * r^2); metric "
                 "models use their sigma_at_1m_m")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_option("-o,--out", out, "Output depth EXR (Z, certainty, count)")->required();

  return t.Run(argc, argv, [&] {
    const std::vector<std::string> inputs =
        tool::ExpandInputs(args, {".exr", ".png", ".pgm", ".tif", ".tiff"});
    if (inputs.size() < 2) throw InputError("inputs", "need at least 2 depth maps to merge");
    std::vector<std::string> declared = inputs;
    declared.push_back(model_path);
    t.DeclareIO(declared, {out});
    const DepthModel model = ReadDepthModelYaml(model_path);
    const DepthImageFormat format = ParseDepthImageFormat(format_name, "--format");
    std::vector<DepthMap> maps;
    nlohmann::json per_input = nlohmann::json::array();
    for (const std::string& in : inputs) {
      const bool exr = in.size() > 4 && in.substr(in.size() - 4) == ".exr";
      maps.push_back(exr ? ReadDepthExr(in) : DecodeDepth(ReadRawDepthImage(in, format), model));
      if (maps.back().depth_m.size() != maps.front().depth_m.size()) {
        throw InputError(in, "size differs from " + inputs.front());
      }
      per_input.push_back({{"input", in},
                           {"valid_fraction", double(cv::countNonZero(maps.back().depth_m)) /
                                                  maps.back().depth_m.total()}});
    }
    MergeDepthOptions options;
    options.rule = rule == "certainty" ? MergeDepthOptions::Rule::kCertaintyWeighted
                                       : MergeDepthOptions::Rule::kFirstValid;
    options.consistency_sigmas = consistency;
    options.disparity_sigma_codes = disparity_sigma;
    const auto start = std::chrono::steady_clock::now();
    const DepthMap merged = MergeDepth(maps, model, options);
    t.Time("merge",
           std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
    WriteDepthExr(out, merged);
    cv::Mat joined_several = merged.count >= 2;
    t.report()["parameters"] = {{"rule", rule},
                                {"consistency_sigmas", consistency},
                                {"disparity_sigma_codes", disparity_sigma},
                                {"depth_model", model.Describe()}};
    t.report()["results"] = {
        {"inputs", per_input},
        {"valid_fraction", double(cv::countNonZero(merged.depth_m)) / merged.depth_m.total()},
        {"joined_two_or_more_fraction",
         double(cv::countNonZero(joined_several)) / merged.depth_m.total()}};
  });
}

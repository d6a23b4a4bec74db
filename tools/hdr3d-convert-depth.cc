// hdr3d-convert-depth: raw depth images from cameras and datasets -> hdr3d depth EXR
// (Z in metres + certainty), through a depth model (paper eq. 6-7).

#include <algorithm>
#include <filesystem>

#include "common/tool.h"
#include "hdr3d/core/error.h"
#include "hdr3d/depth/depth_map.h"
#include "hdr3d/io/exr_io.h"
#include "hdr3d/io/image_io.h"
#include "hdr3d/io/yaml_io.h"

static int ToolMain(int argc, char** argv) {
  using namespace hdr3d;
  tool::Tool t("hdr3d-convert-depth",
               "Decode raw depth images (OpenNI/Kinect millimetre PNG, TUM x5000 PNG, Kinect raw "
               "11-bit disparity PGM as in NYU Depth v2, SUN RGB-D) into hdr3d depth EXR files: "
               "channel Z in metres (0 = no depth) and the certainty of each depth. Or export "
               "depth (raw images or depth EXRs: hdr3d's, or any single-channel EXR in metres) "
               "to 16-bit millimetre PNG or TIFF (round(1000 Z), 0 = no depth: the TUM, Open3D "
               "and OpenNI convention, which every image reader opens). The output's type "
               "follows its extension.");
  std::vector<std::string> args;
  std::string format_name = "png16", model_path, preset, out, out_dir, out_ext = ".exr";
  std::string exr_compression;  // its default: tool::AddExrCompressionOption
  cli::App& app = t.app();
  app.add_option("inputs", args,
                 "Raw depth images or depth EXRs, folders of them, glob patterns or @list.txt")
      ->required();
  app.add_option("--format", format_name,
                 "How the image stores raw codes: png16 (16-bit codes as stored), kinect-pgm-le "
                 "(11-bit disparity, little-endian PGM: NYU), kinect-pgm (big-endian PGM), "
                 "sun-rgbd (bit-rotated millimetres)")
      ->capture_default_str();
  auto* model_opt = app.add_option("--depth-model", model_path,
                                   "Depth model YAML (hdr3d-depth-model) turning codes into metres "
                                   "and certainty");
  tool::AddDepthPresetOption(app, preset, model_opt, "kinect for the kinect formats, mm otherwise");
  auto* out_opt = app.add_option(
      "-o,--out", out,
      "Output (only with exactly one input): .exr a depth EXR, .png/.tif/.tiff 16-bit "
      "millimetres; any other extension is refused");
  app.add_option("--out-dir", out_dir,
                 "Output folder (created if missing): one <input stem><--out-ext> per input")
      ->excludes(out_opt);
  app.add_option("--out-ext", out_ext,
                 "With --out-dir: the outputs' type, .exr (depth EXR) or .png/.tif (16-bit "
                 "millimetres)")
      ->check(cli::IsMember({".exr", ".png", ".tif", ".tiff"}))
      ->capture_default_str();
  tool::AddExrCompressionOption(app, exr_compression);
  return t.Run(argc, argv, [&] {
    const DepthImageFormat format = ParseDepthImageFormat(format_name, "--format");
    const ExrCompression compression = ParseExrCompression(exr_compression, "--exr-compression");
    const bool kinect =
        format == DepthImageFormat::kKinectPgm || format == DepthImageFormat::kKinectPgmLE;
    DepthModel model;
    if (!model_path.empty()) {
      model = ReadDepthModelYaml(model_path);
    } else {
      if (preset.empty()) preset = kinect ? "kinect" : "mm";
      model = DepthModel::Preset(preset, "--preset");
    }
    if (kinect && model.encoding != DepthModel::Encoding::kDisparity) {
      throw InputError("--format", "Kinect raw disparity needs a disparity depth model");
    }
    const std::vector<std::string> inputs =
        tool::ExpandInputs(args, {".png", ".pgm", ".tif", ".tiff", ".exr"});
    if (out.empty() && out_dir.empty()) throw InputError("--out", "give --out or --out-dir");
    if (!out.empty() && inputs.size() != 1) {
      throw InputError("--out", "takes exactly one input; use --out-dir for " +
                                    std::to_string(inputs.size()) + " inputs");
    }
    std::vector<std::string> outputs;
    for (const std::string& in : inputs) {
      outputs.push_back(out.empty() ? tool::OutputInDir(out_dir, in, out_ext) : out);
      const std::string ext = tool::Extension(outputs.back());
      if (ext != ".exr" && ext != ".png" && ext != ".tif" && ext != ".tiff") {
        throw InputError(outputs.back(),
                         "unknown depth output type (expected .exr, or .png/.tif/.tiff for 16-bit "
                         "millimetres)");
      }
    }
    std::vector<std::string> declared = inputs;
    if (!model_path.empty()) declared.push_back(model_path);
    t.DeclareIO(declared, outputs,
                out_dir.empty() ? std::vector<std::string>{} : std::vector<std::string>{out_dir});
    t.report()["parameters"] = {{"format", ToString(format)}, {"depth_model", model.Describe()}};

    tool::Progress progress(t, "converting", inputs.size());
    nlohmann::json frames = nlohmann::json::array();
    for (size_t i = 0; i < inputs.size(); ++i) {
      const DepthMap depth = tool::Extension(inputs[i]) == ".exr"
                                 ? ReadDepthExr(inputs[i])
                                 : DecodeDepth(ReadRawDepthImage(inputs[i], format), model);
      size_t lost = 0;
      if (tool::Extension(outputs[i]) == ".exr") {
        WriteDepthExr(outputs[i], depth, compression);
      } else {
        WriteImage(outputs[i], EncodeMillimetres(depth.depth_m, inputs[i], &lost));
      }
      std::vector<float> valid;
      valid.reserve(depth.depth_m.total());
      for (float z : depth.depth_m) {
        if (z > 0) valid.push_back(z);
      }
      nlohmann::json frame = {{"input", inputs[i]},
                              {"output", outputs[i]},
                              {"width", depth.width()},
                              {"height", depth.height()},
                              {"valid_fraction", double(valid.size()) / depth.depth_m.total()},
                              {"below_1mm", lost}};
      if (!valid.empty()) {
        std::nth_element(valid.begin(), valid.begin() + valid.size() / 2, valid.end());
        frame["median_m"] = valid[valid.size() / 2];
        frame["min_m"] = *std::min_element(valid.begin(), valid.end());
        frame["max_m"] = *std::max_element(valid.begin(), valid.end());
      }
      t.Info(QuoteName(inputs[i]) + " -> " + QuoteName(outputs[i]));
      frames.push_back(frame);
      progress.Step(i + 1);
    }
    t.report()["results"]["frames"] = frames;
  });
}

int main(int argc, char** argv) { return hdr3d::tool::Main(argc, argv, ToolMain); }

// hdr3d-tonemap: a radiance EXR -> an 8-bit PNG for display.

#include <opencv2/core.hpp>

#include "common/tool.h"
#include "hdr3d/io/exr_io.h"
#include "hdr3d/io/image_io.h"
#include "hdr3d/photometric/tonemap.h"

static int ToolMain(int argc, char** argv) {
  using namespace hdr3d;
  tool::Tool t("hdr3d-tonemap",
               "Tonemap a radiance EXR (hdr3d-merge-image, or any R G B / Y float EXR) to an "
               "8-bit PNG for display. Default: a deterministic global operator (Reinhard: the "
               "log-average luminance maps to --key, L' = L / (1 + L), sRGB curve); others with "
               "--operator. Every operator is deterministic.");
  std::string in, out, op_name = "reinhard";
  double key = 0.18, gamma = 2.2, saturation = 1.0;
  t.app().add_option("input", in, "Radiance EXR")->required();
  t.app().add_option("-o,--out", out, "Output PNG (or any 8-bit format by extension)")->required();
  t.app()
      .add_option("--operator", op_name,
                  "reinhard: Reinhard's global operator, sRGB; linear: one exposure, the "
                  "log-average luminance at --key, clipped, sRGB; log: display value linear in "
                  "log luminance between its 0.1th and 99.9th percentiles; drago, mantiuk, "
                  "reinhard-devlin: OpenCV's TonemapDrago (bias 0.85), TonemapMantiuk (scale "
                  "0.7), TonemapReinhard (intensity 0, light adaptation 1, colour adaptation 0), "
                  "with --gamma")
      ->check(cli::IsMember({"reinhard", "linear", "log", "drago", "mantiuk", "reinhard-devlin"}))
      ->capture_default_str();
  t.app()
      .add_option("--key", key, "reinhard, linear: the log-average luminance maps to this")
      ->capture_default_str()
      ->check(cli::Range(0.001, 1.0));
  t.app()
      .add_option("--gamma", gamma, "drago, mantiuk, reinhard-devlin: display gamma")
      ->capture_default_str()
      ->check(cli::Range(0.1, 10.0));
  t.app()
      .add_option("--saturation", saturation, "drago, mantiuk: colour saturation")
      ->capture_default_str()
      ->check(cli::Range(0.0, 10.0));
  return t.Run(argc, argv, [&] {
    t.DeclareIO({in}, {out});
    CheckImageOutputName(out);
    TonemapOptions options;
    options.op = ParseTonemapOperator(op_name, "--operator");
    options.key = key;
    options.gamma = gamma;
    options.saturation = saturation;
    const auto seconds = [](std::chrono::steady_clock::time_point since) {
      return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
    };
    t.Stage("read", in);
    auto start = std::chrono::steady_clock::now();
    const RadianceImage radiance = ReadRadianceExr(in);
    t.Time("read", seconds(start));
    t.Stage("tonemap", in);
    start = std::chrono::steady_clock::now();
    const cv::Mat display = Tonemap(radiance, options);
    t.Time("tonemap", seconds(start));
    t.Stage("write", out);
    start = std::chrono::steady_clock::now();
    WriteImage(out, display);
    t.Time("write", seconds(start));
    t.report()["parameters"] = {
        {"operator", op_name}, {"key", key}, {"gamma", gamma}, {"saturation", saturation}};
    // What the picture shows: its size and how much of it the operator clipped to black or white
    // (a pixel counts when any channel is at 0, or at 255).
    cv::Mat flat = display.reshape(1, display.rows * display.cols);
    cv::Mat lowest, highest;
    cv::reduce(flat, lowest, 1, cv::REDUCE_MIN);
    cv::reduce(flat, highest, 1, cv::REDUCE_MAX);
    const double pixels = static_cast<double>(display.total());
    t.report()["results"] = {{"width", display.cols},
                             {"height", display.rows},
                             {"black_fraction", cv::countNonZero(lowest == 0) / pixels},
                             {"white_fraction", cv::countNonZero(highest == 255) / pixels}};
  });
}

int main(int argc, char** argv) { return hdr3d::tool::Main(argc, argv, ToolMain); }

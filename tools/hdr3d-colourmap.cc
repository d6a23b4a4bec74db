// hdr3d-colourmap: one channel of a depth EXR, radiance EXR or count image -> a false-colour PNG
// with a labelled colour bar (docs/tools.md).

#include <cmath>
#include <filesystem>
#include <opencv2/core.hpp>

#include "common/tool.h"
#include "hdr3d/core/error.h"
#include "hdr3d/io/atomic_file.h"
#include "hdr3d/io/exr_io.h"
#include "hdr3d/io/image_io.h"
#include "hdr3d/photometric/colour_map.h"

static int ToolMain(int argc, char** argv) {
  using namespace hdr3d;
  tool::Tool t("hdr3d-colourmap",
               "Draw one channel of a depth EXR (Z in metres, certainty, count), a radiance EXR "
               "(luminance, certainty) or a one-channel 8/16-bit image (e.g. hdr3d-render's "
               "coverage counts) as a false-colour PNG with a labelled colour bar, holes (depth "
               "0, count 0, invalid) black, so that it can be looked at in any image viewer.");
  std::string in, out, channel, map_name = "turbo", label;
  std::vector<double> range;
  bool log_scale = false, reverse = false, no_bar = false;
  cli::App& app = t.app();
  app.add_option("input", in, "Depth EXR, radiance EXR, or a one-channel PNG/TIFF/PGM")->required();
  app.add_option("-o,--out", out, "Output PNG (or any 8-bit format by extension)")->required();
  app.add_option("--channel", channel,
                 "Depth EXR: Z (default), certainty or count; radiance EXR: luminance (default; "
                 "Rec. 709 weights of the light) or certainty; images: value (default)");
  app.add_option("--range", range,
                 "LO,HI: the values at the bar's ends (in the channel's units); default: the 1st "
                 "and 99th percentiles of the drawn pixels")
      ->delimiter(',');
  app.add_flag("--log", log_scale, "Colour by log10 of the value (pixels <= 0 are holes)");
  app.add_option("--map", map_name, "Colour map: turbo, viridis, inferno or grey")
      ->check(cli::IsMember({"turbo", "viridis", "inferno", "grey"}, {{"gray", "grey"}}))
      ->capture_default_str();
  app.add_flag("--reverse", reverse, "Reverse the map (e.g. near = red for depth)");
  app.add_flag("--no-bar", no_bar, "The picture alone, without the colour bar");
  app.add_option("--label", label,
                 "The colour bar's label (default: the channel and its unit, e.g. 'Z (m)')");
  return t.Run(argc, argv, [&] {
    t.DeclareIO({in}, {out});
    CheckImageOutputName(out);
    if (!range.empty() && range.size() != 2) {
      throw InputError("--range",
                       "expected LO,HI, got " + std::to_string(range.size()) + " values");
    }
    ColourMapOptions options;
    options.map = ParseColourMapName(map_name, "--map");
    options.log10 = log_scale;
    options.reverse = reverse;
    options.colour_bar = !no_bar;
    if (range.size() == 2) {
      options.lo = range[0];
      options.hi = range[1];
      if (!(range[1] > range[0])) throw InputError("--range", "needs LO < HI");
    }
    cv::Mat1f values;
    cv::Mat1b valid;
    const std::string bytes = ReadFileBytes(in, size_t{1} << 31);
    const std::string kind = SniffExrKind(bytes);
    auto refuse_channel = [&](const std::string& allowed) {
      throw InputError("--channel",
                       "'" + channel + "' is not a channel of " + in + " (a " +
                           (kind.empty() ? std::string("one-channel image") : kind + " EXR") +
                           ": " + allowed + ")");
    };
    const std::string ext = tool::Extension(in);
    // A .exr that is neither kind: the depth reader says what is wrong with it.
    if (kind.empty() && ext == ".exr") ParseDepthExr(bytes, in);
    if (kind == "depth") {
      const DepthMap depth = ParseDepthExr(bytes, in);
      if (channel.empty() || channel == "Z") {
        values = depth.depth_m;
        valid = depth.depth_m > 0;
        options.label = "Z (m)";
      } else if (channel == "certainty") {
        values = depth.certainty;
        valid = depth.depth_m > 0;
        options.label = "depth certainty";
      } else if (channel == "count") {
        depth.count.convertTo(values, CV_32F);
        valid = depth.count > 0;
        options.label = "samples per pixel";
      } else {
        refuse_channel("Z, certainty, count");
      }
    } else if (kind == "radiance") {
      const RadianceImage radiance = ParseRadianceExr(bytes, in);
      if (channel.empty() || channel == "luminance") {
        if (radiance.light.channels() == 3) {
          cv::transform(radiance.light, values, cv::Matx13f(0.0722f, 0.7152f, 0.2126f));  // BGR
        } else {
          values = radiance.light;
        }
        valid = radiance.certainty > 0;
        options.label = log_scale ? "luminance q (log)" : "luminance q";
      } else if (channel == "certainty") {
        values = radiance.certainty;
        options.label = "light certainty";
      } else {
        refuse_channel("luminance, certainty");
      }
    } else {
      if (!channel.empty() && channel != "value") refuse_channel("value");
      const cv::Mat image = DecodeColourImage(bytes, in);
      if (image.channels() != 1) {
        throw InputError(in, "has " + std::to_string(image.channels()) +
                                 " channels; hdr3d-colourmap draws one (a depth or radiance EXR, "
                                 "or a grey image)");
      }
      image.convertTo(values, CV_32F);
      valid = values > 0;
      options.label = "value";
    }
    if (!label.empty()) options.label = label;
    const ColourMapResult result = ColourMap(values, valid, options, in);
    WriteImage(out, result.picture);
    t.report()["parameters"] = {{"channel", channel.empty() ? "default" : channel},
                                {"map", map_name},
                                {"log", log_scale},
                                {"reverse", reverse}};
    t.report()["results"] = {{"lo", result.lo},
                             {"hi", result.hi},
                             {"drawn_pixels", result.valid},
                             {"width", result.picture.cols},
                             {"height", result.picture.rows}};
  });
}

int main(int argc, char** argv) { return hdr3d::tool::Main(argc, argv, ToolMain); }

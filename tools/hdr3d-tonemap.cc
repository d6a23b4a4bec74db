// hdr3d-tonemap: a radiance EXR -> an 8-bit sRGB PNG for display.

#include "common/tool.h"
#include "hdr3d/io/exr_io.h"
#include "hdr3d/io/image_io.h"
#include "hdr3d/photometric/merge_radiance.h"

int main(int argc, char** argv) {
  using namespace hdr3d;
  tool::Tool t("hdr3d-tonemap",
               "Tonemap a radiance EXR (hdr3d-merge-image, or any R G B / Y float EXR) to an "
               "8-bit sRGB PNG with a deterministic global operator (Reinhard: the log-average "
               "luminance maps to --key, L' = L / (1 + L)).");
  std::string in, out;
  double key = 0.18;
  t.app().add_option("input", in, "Radiance EXR")->required();
  t.app().add_option("-o,--out", out, "Output PNG (or any 8-bit format by extension)")->required();
  t.app()
      .add_option("--key", key, "The log-average luminance maps to this")
      ->capture_default_str()
      ->check(CLI::Range(0.001, 1.0));
  return t.Run(argc, argv, [&] {
    t.DeclareIO({in}, {out});
    WriteImage(out, Tonemap(ReadRadianceExr(in), key));
  });
}

// hdr3d-convert-cloud: PLY or PCD point cloud -> hdr3d PLY (binary or ASCII).

#include <filesystem>

#include "common/tool.h"
#include "hdr3d/core/error.h"
#include "hdr3d/io/pcd_io.h"
#include "hdr3d/io/ply_io.h"

int main(int argc, char** argv) {
  using namespace hdr3d;
  tool::Tool t("hdr3d-convert-cloud",
               "Convert a point cloud (hdr3d or foreign PLY, PCL PCD) into a hdr3d PLY: x y z in "
               "metres, light, exposure, certainty, camera id and an 8-bit display colour.");
  std::string in, out;
  bool ascii = false, recolour = false;
  cli::App& app = t.app();
  app.add_option("input", in, "Input cloud (.ply or .pcd)")->required();
  app.add_option("-o,--out", out, "Output PLY")->required();
  app.add_flag("--ascii", ascii, "Write ASCII PLY instead of binary little-endian");
  app.add_flag("--recolour", recolour,
               "Recompute the display colour from the light (99th-percentile luminance -> white, "
               "sRGB curve)");
  return t.Run(argc, argv, [&] {
    t.DeclareIO({in}, {out});
    std::string ext = std::filesystem::path(in).extension().string();
    for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    PointCloud7 cloud;
    if (ext == ".pcd") {
      cloud = ReadPcd(in);
    } else if (ext == ".ply") {
      cloud = ReadPly(in);
    } else {
      throw InputError(in, "unknown point cloud type (expected .ply or .pcd)");
    }
    if (recolour) AssignDisplayColours(&cloud);
    WritePly(out, cloud, ascii ? PlyEncoding::kAscii : PlyEncoding::kBinaryLittleEndian);
    t.report()["results"]["points"] = cloud.size();
  });
}

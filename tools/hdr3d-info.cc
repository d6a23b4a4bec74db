// hdr3d-info: validate hdr3d files and print a one-line summary of each.

#include <filesystem>
#include <iostream>
#include <opencv2/core.hpp>
#include <sstream>

#include "common/tool.h"
#include "hdr3d/capture/oni_frame_log.h"
#include "hdr3d/capture/recording_index.h"
#include "hdr3d/core/error.h"
#include "hdr3d/io/atomic_file.h"
#include "hdr3d/io/exr_io.h"
#include "hdr3d/io/frame_io.h"
#include "hdr3d/io/pcd_io.h"
#include "hdr3d/io/ply_io.h"
#include "hdr3d/io/scene_io.h"
#include "hdr3d/io/yaml_io.h"

namespace {

using hdr3d::InputError;
using nlohmann::json;

std::string Model(const hdr3d::CameraModel& m) {
  std::ostringstream s;
  s.precision(6);
  const auto& k = m.intrinsics();
  s << k.width << "x" << k.height << " f=(" << k.fx << "," << k.fy << ") c=(" << k.cx << "," << k.cy
    << ")";
  return s.str();
}

// Reads and validates one file; returns the summary line and fills `info`.
std::string Describe(const std::string& path, json* info) {
  using namespace hdr3d;
  const std::string ext = hdr3d::tool::Extension(path);
  std::ostringstream s;
  s.precision(6);
  if (ext == ".yaml" || ext == ".yml") {
    const std::string text = ReadFileBytes(path, size_t{64} << 20);
    const std::string format = SniffYamlFormat(text);
    (*info)["kind"] = format;
    if (format == "hdr3d-rig") {
      const Rig rig = ParseRigYaml(text, path);
      s << "hdr3d-rig v1, " << rig.cameras.size() << " camera(s):";
      for (const RigCamera& c : rig.cameras) {
        s << " " << c.name << " [colour " << Model(c.colour) << "; depth " << Model(c.depth)
          << "; ref_from_depth t=(" << c.ref_from_depth.translation.transpose() << ") m]";
      }
      (*info)["cameras"] = rig.cameras.size();
    } else if (format == "hdr3d-response") {
      const Response r = ParseResponseYaml(text, path);
      s << "hdr3d-response v1, " << r.bits << "-bit, " << r.channels() << " channel(s), method "
        << r.method;
      (*info)["bits"] = r.bits;
      (*info)["channels"] = r.channels();
    } else if (format == "hdr3d-depth-model") {
      const DepthModel m = ParseDepthModelYaml(text, path);
      s << "hdr3d-depth-model v1, " << m.Describe();
      (*info)["model"] = m.Describe();
    } else if (format == "hdr3d-virtual-camera") {
      const VirtualCamera v = ParseVirtualCameraYaml(text, path);
      s << "hdr3d-virtual-camera v1, " << v.name << " " << Model(v.model);
    } else if (format == "hdr3d-scene") {
      const synth::Scene scene = ParseSceneYaml(text, path);
      s << "hdr3d-scene v1, " << scene.name << ": " << scene.objects.size() << " object(s), "
        << scene.materials.size() << " material(s), " << scene.lights.size() << " light(s), "
        << "depth " << scene.sensor.depth_model.Describe();
    } else if (format == "hdr3d-frame") {
      const FrameInfo f = ParseFrameYaml(text, path);
      s << "hdr3d-frame v1, camera " << f.camera << " frame " << f.index << " t=" << f.timestamp_s
        << " s, colour k=" << f.colour_exposure_k << ", ir k=" << f.ir_exposure_k;
    } else if (format == "hdr3d-boards") {
      const BoardViews b = ReadBoardsYaml(path);
      s << "hdr3d-boards v1, " << b.board.cols << "x" << b.board.rows << " inner corners of "
        << b.board.square_m << " m, " << b.ref_from_board.size() << " view(s)";
    } else if (format == "hdr3d-recording") {
      const capture::RecordingIndex r = capture::ParseRecordingIndex(text, path);
      int64_t written = 0, dropped = 0;
      for (const auto& c : r.cameras)
        written += c.written, dropped += c.dropped_queue + c.dropped_incomplete;
      s << "hdr3d-recording v1, " << r.cameras.size() << " camera(s), " << written
        << " frame(s) written, " << dropped << " dropped, "
        << (r.complete ? "complete" : "incomplete") << " (" << r.stop_reason << ")";
    } else if (format == "hdr3d-oni-frames") {
      const capture::OniFrameLog log = capture::ParseOniFrameLog(text, path);
      size_t frames = 0;
      for (const auto& st : log.streams) frames += st.frames.size();
      s << "hdr3d-oni-frames v1, camera " << log.camera << ", " << log.streams.size()
        << " stream(s), " << frames << " frame(s)";
    } else {
      CheckYamlText(text, path);  // a malformed file: say where
      throw InputError(path, "format",
                       "not a hdr3d YAML file (need format: hdr3d-rig, hdr3d-response, "
                       "hdr3d-depth-model, hdr3d-virtual-camera, hdr3d-scene, hdr3d-frame, "
                       "hdr3d-boards, hdr3d-recording or hdr3d-oni-frames)");
    }
  } else if (ext == ".exr") {
    const std::string bytes = ReadFileBytes(path);
    const std::string kind = SniffExrKind(bytes);
    (*info)["kind"] = kind;
    if (kind == "depth") {
      const DepthMap d = ParseDepthExr(bytes, path);
      const int valid = cv::countNonZero(d.depth_m);
      double lo = 0, hi = 0;
      cv::minMaxLoc(d.depth_m, nullptr, &hi);
      cv::minMaxLoc(d.depth_m, &lo, nullptr, nullptr, nullptr, d.depth_m > 0);
      s << "depth EXR " << d.width() << "x" << d.height() << ", "
        << 100.0 * valid / d.depth_m.total() << "% valid, Z " << lo << ".." << hi << " m";
      if (!d.model.empty()) s << ", model: " << d.model;
      (*info)["width"] = d.width();
      (*info)["height"] = d.height();
      (*info)["valid_fraction"] = double(valid) / d.depth_m.total();
    } else if (kind == "radiance") {
      const RadianceImage r = ParseRadianceExr(bytes, path);
      double hi = 0;
      cv::minMaxLoc(r.light.reshape(1), nullptr, &hi);
      s << "radiance EXR " << r.light.cols << "x" << r.light.rows << ", " << r.light.channels()
        << " channel(s), max light " << hi;
      (*info)["width"] = r.light.cols;
      (*info)["height"] = r.light.rows;
    } else {
      throw InputError(path, "not a depth or radiance EXR (need channel Z, or R G B / Y)");
    }
  } else if (ext == ".ply" || ext == ".pcd") {
    const PointCloud7 cloud = ext == ".ply" ? ReadPly(path) : ReadPcd(path);
    (*info)["kind"] = ext == ".ply" ? "ply" : "pcd";
    (*info)["points"] = cloud.size();
    s << (ext == ".ply" ? "PLY" : "PCD") << " point cloud, " << cloud.size() << " points";
    if (!cloud.points.empty()) {
      Eigen::Vector3f lo = Eigen::Vector3f::Constant(1e30f), hi = -lo;
      for (const Point7& p : cloud.points) {
        lo = lo.cwiseMin(Eigen::Vector3f(p.x, p.y, p.z));
        hi = hi.cwiseMax(Eigen::Vector3f(p.x, p.y, p.z));
      }
      s << ", bounds (" << lo.transpose() << ") .. (" << hi.transpose() << ") m";
    }
  } else {
    throw InputError(path, "unknown file type (expected .yaml, .yml, .exr, .ply or .pcd)");
  }
  return s.str();
}

}  // namespace

int main(int argc, char** argv) {
  hdr3d::tool::Tool t("hdr3d-info",
                      "Validate hdr3d files (rig, response, depth model and virtual camera YAML; "
                      "depth and radiance EXR; PLY and PCD point clouds) and print one summary "
                      "line per file on stdout. Every problem found is printed on stderr; the "
                      "exit code is 2 when any file is invalid.");
  std::vector<std::string> files;
  t.app().add_option("files", files, "Files to check")->required();
  int invalid = 0;
  const int rc = t.Run(argc, argv, [&] {
    t.DeclareIO(files, {});
    json results = json::array();
    for (const std::string& f : files) {
      json info = {{"file", f}};
      try {
        // Described first: a bad file's name must not reach stdout before its error does. One
        // line per file: the name quoted as the error lines quote it, and no control character
        // of the file's own text (a camera name, an EXR attribute) printed raw.
        const std::string summary = Describe(f, &info);
        std::cout << hdr3d::QuoteName(f) << ": " << hdr3d::EscapeControls(summary) << "\n";
        info["valid"] = true;
      } catch (const hdr3d::Error& e) {
        std::cerr << t.name() << ": error: " << e.what() << "\n";
        info["valid"] = false;
        info["error"] = e.what();
        ++invalid;
      }
      results.push_back(info);
    }
    t.report()["results"]["files"] = results;
    t.report()["results"]["invalid"] = invalid;
  });
  return rc != 0 ? rc : (invalid > 0 ? 2 : 0);
}

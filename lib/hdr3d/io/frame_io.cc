#include "hdr3d/io/frame_io.h"

#include "hdr3d/io/image_io.h"
#include "hdr3d/io/yaml_detail.h"

namespace hdr3d {
using namespace yaml_detail;  // NOLINT: this file implements the format

namespace {

void CheckFileName(const std::string& name, const std::string& source, const char* field) {
  if (name.empty()) return;
  if (name[0] == '/' || name.find("..") != std::string::npos) {
    throw InputError(source, field, "must be a file name relative to the frame's folder");
  }
}

}  // namespace

void FrameInfo::Validate(const std::string& source) const {
  if (camera.empty()) throw InputError(source, "camera", "must not be empty");
  if (index < 0) throw InputError(source, "index", "must be >= 0");
  if (!std::isfinite(timestamp_s) || timestamp_s < 0) {
    throw InputError(source, "timestamp_s", "must be finite and >= 0");
  }
  for (auto [value, name] :
       {std::pair{colour_exposure_k, "colour.exposure_k"},
        std::pair{ir_exposure_k, "depth.ir_exposure_k"}, std::pair{gain, "colour.gain"},
        std::pair{nd_transmission, "colour.nd_transmission"}}) {
    if (!std::isfinite(value) || !(value > 0)) throw InputError(source, name, "must be > 0");
  }
  if (!std::isfinite(exposure_time_s) || exposure_time_s < 0) {
    throw InputError(source, "colour.exposure_time_s", "must be >= 0 (0 = unknown)");
  }
  if (colour_bits < 1 || colour_bits > 16) throw InputError(source, "colour.bits", "must be 1..16");
  if (colour_file.empty() && depth_file.empty() && ir_file.empty()) {
    throw InputError(source, "colour/depth/ir", "a frame needs at least one image");
  }
  CheckFileName(colour_file, source, "colour.file");
  CheckFileName(depth_file, source, "depth.file");
  CheckFileName(ir_file, source, "ir.file");
  if (!depth_file.empty()) ParseDepthImageFormat(depth_format, source);
}

std::string FormatFrameYaml(const FrameInfo& f) {
  f.Validate("frame");
  cv::FileStorage fs = OpenForWriting("hdr3d-frame");
  fs << "camera" << SafeString(f.camera, "camera") << "index" << f.index << "timestamp_s"
     << f.timestamp_s;
  if (!f.colour_file.empty()) {
    fs << "colour"
       << "{";
    fs << "file" << SafeString(f.colour_file, "colour.file") << "exposure_k" << f.colour_exposure_k
       << "exposure_time_s" << f.exposure_time_s << "gain" << f.gain << "nd_transmission"
       << f.nd_transmission << "bits" << f.colour_bits;
    fs << "}";
  }
  if (!f.depth_file.empty()) {
    fs << "depth"
       << "{";
    fs << "file" << SafeString(f.depth_file, "depth.file") << "format" << f.depth_format
       << "ir_exposure_k" << f.ir_exposure_k;
    fs << "}";
  }
  if (!f.ir_file.empty()) {
    fs << "ir"
       << "{";
    fs << "file" << SafeString(f.ir_file, "ir.file") << "exposure_k" << f.ir_exposure_k;
    fs << "}";
  }
  return Release(fs);
}

FrameInfo ParseFrameYaml(const std::string& text, const std::string& source) {
  cv::FileStorage fs = OpenForReading(text, source);
  NodeReader r(source);
  cv::FileNode root = CheckHeader(fs, r, "hdr3d-frame");
  FrameInfo f;
  f.camera = r.String(root, "camera", "");
  f.index = r.Int(root, "index", "");
  f.timestamp_s = r.Real(root, "timestamp_s", "");
  auto has = [&](const char* key) { return !root[key].empty() && !root[key].isNone(); };
  if (has("colour")) {
    cv::FileNode c = root["colour"];
    f.colour_file = r.String(c, "file", "colour");
    f.colour_exposure_k = r.Real(c, "exposure_k", "colour");
    f.exposure_time_s = r.OptionalReal(c, "exposure_time_s", "colour", 0);
    f.gain = r.OptionalReal(c, "gain", "colour", 1);
    f.nd_transmission = r.OptionalReal(c, "nd_transmission", "colour", 1);
    f.colour_bits = r.Int(c, "bits", "colour");
  }
  if (has("depth")) {
    cv::FileNode d = root["depth"];
    f.depth_file = r.String(d, "file", "depth");
    f.depth_format = r.String(d, "format", "depth");
    f.ir_exposure_k = r.Real(d, "ir_exposure_k", "depth");
  }
  if (has("ir")) {
    cv::FileNode d = root["ir"];
    f.ir_file = r.String(d, "file", "ir");
    f.ir_exposure_k = r.Real(d, "exposure_k", "ir");
  }
  f.Validate(source);
  return f;
}

bool FramesWithoutTimes(const std::vector<FrameInfo>& frames) {
  for (const FrameInfo& info : frames) {
    if (info.timestamp_s != frames.front().timestamp_s) return false;
  }
  return true;
}

void CheckFrameCamera(const FrameInfo& frame, const std::string& path, const std::string& camera,
                      const std::string& why) {
  if (frame.camera != camera) {
    throw InputError(path, "camera",
                     "the frame is of camera '" + frame.camera + "', not of " + why);
  }
}

FrameInfo ReadFrameYaml(const std::string& path) {
  return ReadYamlFile<FrameInfo>(path, ParseFrameYaml);
}

void WriteFrameYaml(const std::string& path, const FrameInfo& frame) {
  WriteFileAtomically(path, FormatFrameYaml(frame));
}

}  // namespace hdr3d

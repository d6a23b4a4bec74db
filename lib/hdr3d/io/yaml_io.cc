#include "hdr3d/io/yaml_io.h"

#include <cmath>
#include <opencv2/core.hpp>
#include <set>

#include "hdr3d/core/error.h"
#include "hdr3d/io/atomic_file.h"
#include "hdr3d/io/yaml_detail.h"

namespace hdr3d {
using namespace yaml_detail;  // NOLINT: this file implements the formats

// --- rig -------------------------------------------------------------------------------------

std::string FormatRigYaml(const Rig& rig) {
  rig.Validate("rig");
  cv::FileStorage fs = OpenForWriting("hdr3d-rig");
  fs << "reference" << SafeString(rig.cameras[0].name, "reference");
  fs << "cameras"
     << "[";
  for (const RigCamera& c : rig.cameras) {
    fs << "{";
    fs << "name" << SafeString(c.name, "cameras.name");
    WriteCameraModel(fs, "colour", c.colour);
    WriteCameraModel(fs, "depth", c.depth);
    WritePose(fs, "colour_from_depth", c.colour_from_depth);
    WritePose(fs, "ref_from_depth", c.ref_from_depth);
    fs << "}";
  }
  fs << "]";
  return Release(fs);
}

Rig ParseRigYaml(const std::string& text, const std::string& source) {
  cv::FileStorage fs = OpenForReading(text, source);
  NodeReader r(source);
  cv::FileNode root = CheckHeader(fs, r, "hdr3d-rig");
  cv::FileNode cams = r.Child(root, "cameras", "");
  if (!cams.isSeq() || cams.size() == 0) {
    throw InputError(source, "cameras", "expected a non-empty list of cameras");
  }
  if (cams.size() > 64) throw InputError(source, "cameras", "more than 64 cameras");
  Rig rig;
  int i = 0;
  for (const cv::FileNode& node : cams) {
    const std::string path = "cameras[" + std::to_string(i++) + "]";
    RigCamera c;
    c.name = r.String(node, "name", path);
    c.colour = ReadCameraModel(r, node, "colour", path);
    c.depth = ReadCameraModel(r, node, "depth", path);
    c.colour_from_depth = ReadPose(r, node, "colour_from_depth", path);
    c.ref_from_depth = ReadPose(r, node, "ref_from_depth", path);
    rig.cameras.push_back(std::move(c));
  }
  cv::FileNode reference = root["reference"];
  if (!reference.empty() && !reference.isNone()) {
    if (!reference.isString() || static_cast<std::string>(reference) != rig.cameras[0].name) {
      throw InputError(source, "reference", "must name the first camera");
    }
  }
  rig.Validate(source);
  return rig;
}

Rig ReadRigYaml(const std::string& path) { return ReadYamlFile<Rig>(path, ParseRigYaml); }

void WriteRigYaml(const std::string& path, const Rig& rig) {
  WriteFileAtomically(path, FormatRigYaml(rig));
}

// --- response --------------------------------------------------------------------------------

namespace {

bool Has(const cv::FileNode& node, const std::string& key) {
  const cv::FileNode n = node[key];
  return !n.empty() && !n.isNone();
}

// observed_R, observed_G, observed_B (or observed_Y): the runs of observed codes per channel.
std::string ObservedKey(int channels, int c) {
  return channels == 3 ? std::string("observed_") + "RGB"[c] : std::string("observed_Y");
}

}  // namespace

std::string FormatResponseYaml(const Response& response) {
  response.Validate("response");
  cv::FileStorage fs = OpenForWriting("hdr3d-response");
  fs << "bits" << response.bits;
  fs << "channels" << (response.channels() == 3 ? "RGB" : "Y");
  fs << "method" << SafeString(response.method, "method");
  cv::Mat1f inverse(response.channels(), response.levels());
  cv::Mat1f certainty(response.channels(), response.levels());
  for (int c = 0; c < response.channels(); ++c) {
    for (int p = 0; p < response.levels(); ++p) {
      inverse(c, p) = response.inverse[c][p];
      certainty(c, p) = response.certainty[c][p];
    }
  }
  fs << "inverse" << inverse << "certainty" << certainty;
  if (response.noise.known()) {
    fs << "noise_shot" << response.noise.shot << "noise_read" << response.noise.read;
    fs << "noise_relative" << response.noise.relative;
    fs << "noise_source" << SafeString(response.noise.source, "noise_source");
  }
  if (!response.normalisation.empty()) {
    fs << "normalisation" << SafeString(response.normalisation, "normalisation");
  }
  if (!response.white_balance_gains.empty()) {
    fs << "white_balance" << SafeString(response.white_balance, "white_balance");
    fs << "white_balance_gains" << response.white_balance_gains;
  }
  for (int c = 0; c < static_cast<int>(response.observed_runs.size()); ++c) {
    fs << ObservedKey(response.channels(), c) << response.observed_runs[c];
  }
  return Release(fs);
}

Response ParseResponseYaml(const std::string& text, const std::string& source) {
  cv::FileStorage fs = OpenForReading(text, source);
  NodeReader r(source);
  cv::FileNode root = CheckHeader(fs, r, "hdr3d-response");
  Response response;
  response.bits = r.Int(root, "bits", "");
  if (response.bits < 1 || response.bits > 16) throw InputError(source, "bits", "must be 1..16");
  const std::string channels = r.String(root, "channels", "");
  int n = 0;
  if (channels == "RGB") {
    n = 3;
  } else if (channels == "Y") {
    n = 1;
  } else {
    throw InputError(source, "channels", "must be 'RGB' or 'Y', got '" + channels + "'");
  }
  response.method = r.String(root, "method", "");
  cv::Mat1d inverse = r.Matrix(root, "inverse", "", n, response.levels());
  cv::Mat1d certainty = r.Matrix(root, "certainty", "", n, response.levels());
  response.inverse.assign(n, std::vector<float>(response.levels()));
  response.certainty.assign(n, std::vector<float>(response.levels()));
  for (int c = 0; c < n; ++c) {
    for (int p = 0; p < response.levels(); ++p) {
      response.inverse[c][p] = static_cast<float>(inverse(c, p));
      response.certainty[c][p] = static_cast<float>(certainty(c, p));
    }
  }
  if (Has(root, "noise_shot") || Has(root, "noise_read") || Has(root, "noise_source")) {
    response.noise.shot = r.Real(root, "noise_shot", "");
    response.noise.read = r.Real(root, "noise_read", "");
    response.noise.relative = r.OptionalReal(root, "noise_relative", "", 0.0);
    response.noise.source = r.String(root, "noise_source", "");
    if (response.noise.source.empty()) {
      throw InputError(source, "noise_source", "must not be empty");
    }
  }
  if (Has(root, "normalisation")) response.normalisation = r.String(root, "normalisation", "");
  if (Has(root, "white_balance_gains") || Has(root, "white_balance")) {
    response.white_balance = r.String(root, "white_balance", "");
    response.white_balance_gains = r.Numbers(root, "white_balance_gains", "");
  }
  for (int c = 0; c < n; ++c) {
    const std::string key = ObservedKey(n, c);
    if (!Has(root, key)) {
      if (c > 0 && !response.observed_runs.empty()) {
        throw InputError(source, key, "missing: give the observed codes of every channel or none");
      }
      continue;
    }
    if (c > 0 && response.observed_runs.empty()) {
      throw InputError(source, ObservedKey(n, 0),
                       "missing: give the observed codes of every channel or none");
    }
    std::vector<int> runs;
    for (double v : r.Numbers(root, key, "")) {
      if (v != std::floor(v) || v < 0 || v >= response.levels()) {
        throw InputError(source, key, "expected codes 0.." + std::to_string(response.levels() - 1));
      }
      runs.push_back(static_cast<int>(v));
    }
    response.observed_runs.push_back(runs);
  }
  response.Validate(source);
  return response;
}

Response ReadResponseYaml(const std::string& path) {
  return ReadYamlFile<Response>(path, ParseResponseYaml);
}

bool IsResponsePreset(const std::string& name) {
  return name == "srgb" || name == "rec709" || name == "linear";
}

Response ReadResponse(const std::string& file_or_preset) {
  return ReadResponse(file_or_preset, 8, 3);
}

Response ReadResponse(const std::string& file_or_preset, int bits, int channels) {
  if (file_or_preset == "srgb") return Response::Srgb(bits, channels);
  if (file_or_preset == "rec709") return Response::Rec709(bits, channels);
  if (file_or_preset == "linear") return Response::Linear(bits, channels);
  return ReadResponseYaml(file_or_preset);
}

void WriteResponseYaml(const std::string& path, const Response& response) {
  WriteFileAtomically(path, FormatResponseYaml(response));
}

// --- depth model -----------------------------------------------------------------------------

std::string FormatDepthModelYaml(const DepthModel& m) {
  m.Validate("depth model");
  cv::FileStorage fs = OpenForWriting("hdr3d-depth-model");
  WriteDepthModelFields(fs, m);
  return Release(fs);
}

DepthModel ParseDepthModelYaml(const std::string& text, const std::string& source) {
  cv::FileStorage fs = OpenForReading(text, source);
  NodeReader r(source);
  cv::FileNode root = CheckHeader(fs, r, "hdr3d-depth-model");
  return ReadDepthModelFields(r, root, "");
}

DepthModel ReadDepthModelYaml(const std::string& path) {
  return ReadYamlFile<DepthModel>(path, ParseDepthModelYaml);
}

void WriteDepthModelYaml(const std::string& path, const DepthModel& model) {
  WriteFileAtomically(path, FormatDepthModelYaml(model));
}

// --- virtual camera --------------------------------------------------------------------------

std::string FormatVirtualCameraYaml(const VirtualCamera& camera) {
  camera.Validate("virtual camera");
  cv::FileStorage fs = OpenForWriting("hdr3d-virtual-camera");
  fs << "name" << SafeString(camera.name, "name");
  WriteCameraModel(fs, "camera", camera.model);
  WritePose(fs, "ref_from_camera", camera.ref_from_camera);
  return Release(fs);
}

VirtualCamera ParseVirtualCameraYaml(const std::string& text, const std::string& source) {
  cv::FileStorage fs = OpenForReading(text, source);
  NodeReader r(source);
  cv::FileNode root = CheckHeader(fs, r, "hdr3d-virtual-camera");
  VirtualCamera camera;
  camera.name = r.String(root, "name", "");
  camera.model = ReadCameraModel(r, root, "camera", "");
  camera.ref_from_camera = ReadPose(r, root, "ref_from_camera", "");
  camera.Validate(source);
  return camera;
}

VirtualCamera ReadVirtualCameraYaml(const std::string& path) {
  return ReadYamlFile<VirtualCamera>(path, ParseVirtualCameraYaml);
}

void WriteVirtualCameraYaml(const std::string& path, const VirtualCamera& camera) {
  WriteFileAtomically(path, FormatVirtualCameraYaml(camera));
}

void CheckYamlText(const std::string& text, const std::string& source) {
  CheckYamlShape(text, source);
}

std::string SniffYamlFormat(const std::string& text) {
  try {
    CheckYamlShape(text, "");  // OpenCV's parser can hang on other shapes (yaml_detail.h)
    cv::FileStorage fs;
    if (!fs.open(text,
                 cv::FileStorage::READ | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_YAML)) {
      return "";
    }
    cv::FileNode root = fs.root();
    if (!root.isMap()) return "";
    cv::FileNode format = root["format"];
    return format.isString() ? static_cast<std::string>(format) : "";
  } catch (...) {
    return "";
  }
}

}  // namespace hdr3d

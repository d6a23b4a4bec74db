#include "hdr3d/io/capture_layout.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <map>
#include <utility>

#include "hdr3d/core/error.h"

namespace hdr3d {
namespace fs = std::filesystem;

std::string FrameStem(int64_t index) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%06lld", static_cast<long long>(index));
  return buf;
}

int64_t FrameIndexOfYamlName(const std::string& file_name) {
  const size_t suffix = sizeof(kFrameYamlSuffix) - 1;
  if (file_name.size() < 6 + suffix ||
      file_name.compare(file_name.size() - suffix, suffix, kFrameYamlSuffix) != 0) {
    return -1;
  }
  const std::string digits = file_name.substr(0, file_name.size() - suffix);
  if (digits.size() > 18 || digits.find_first_not_of("0123456789") != std::string::npos) {
    return -1;
  }
  const int64_t index = std::stoll(digits);
  return FrameStem(index) == digits ? index : -1;  // one name per frame: no extra zeros
}

void CheckCameraFolderName(const std::string& name, const std::string& source,
                           const std::string& field) {
  if (name.empty() || name == "gt" || name[0] == '.' ||
      name.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_-.") !=
          std::string::npos) {
    throw InputError(source, field,
                     "'" + name +
                         "' cannot name a capture folder (use letters, digits, '_', '-', '.'; not "
                         "'gt', not starting with '.')");
  }
}

void RemoveFrameFiles(const std::string& camera_dir, int64_t index) {
  for (const char* suffix : {kFrameYamlSuffix, kColourSuffix, kDepthSuffix, kIrSuffix}) {
    std::remove((fs::path(camera_dir) / (FrameStem(index) + suffix)).string().c_str());
  }
}

std::vector<std::string> ScanCameraFrames(const std::string& camera_dir) {
  std::vector<std::pair<int64_t, std::string>> frames;
  for (const auto& entry : fs::directory_iterator(camera_dir)) {
    // Hidden names (a running writer's temporaries, ".hdr3d.tmp...") never match a frame name.
    const int64_t index = FrameIndexOfYamlName(entry.path().filename().string());
    if (index >= 0 && entry.is_regular_file()) frames.emplace_back(index, entry.path().string());
  }
  std::sort(frames.begin(), frames.end());
  std::vector<std::string> paths;
  for (auto& f : frames) paths.push_back(std::move(f.second));
  return paths;
}

CaptureViews ReadCaptureViews(const std::string& capture_dir,
                              const std::vector<std::string>& cameras) {
  CaptureViews views;
  std::vector<std::map<int, FrameInfo>> frames(cameras.size());
  for (size_t c = 0; c < cameras.size(); ++c) {
    const fs::path cam_dir = fs::path(capture_dir) / cameras[c];
    if (!fs::is_directory(cam_dir)) {
      throw InputError(cam_dir.string(), "no folder for rig camera '" + cameras[c] + "'");
    }
    for (const std::string& path : ScanCameraFrames(cam_dir.string())) {
      const FrameInfo info = ReadFrameYaml(path);
      CheckFrameCamera(info, path, cameras[c], "the folder of camera '" + cameras[c] + "'");
      views.frame_files.push_back(path);
      frames[c][info.index] = info;
      views.indices.push_back(info.index);
    }
    if (frames[c].empty()) {
      throw InputError(cam_dir.string(), "holds no frames (NNNNNN.yaml)");
    }
  }
  std::sort(views.indices.begin(), views.indices.end());
  views.indices.erase(std::unique(views.indices.begin(), views.indices.end()), views.indices.end());
  views.colour.resize(cameras.size());
  views.ir.resize(cameras.size());
  for (size_t c = 0; c < cameras.size(); ++c) {
    const fs::path cam_dir = fs::path(capture_dir) / cameras[c];
    for (int index : views.indices) {
      const auto it = frames[c].find(index);
      std::string ir, colour;
      if (it != frames[c].end()) {
        if (!it->second.ir_file.empty()) ir = (cam_dir / it->second.ir_file).string();
        if (!it->second.colour_file.empty()) colour = (cam_dir / it->second.colour_file).string();
      }
      views.ir[c].push_back(ir);
      views.colour[c].push_back(colour);
    }
  }
  return views;
}

}  // namespace hdr3d

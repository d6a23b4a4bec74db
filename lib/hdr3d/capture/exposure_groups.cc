#include "hdr3d/capture/exposure_groups.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>

#include "hdr3d/capture/recording_index.h"
#include "hdr3d/core/error.h"
#include "hdr3d/io/capture_layout.h"
#include "hdr3d/io/yaml_io.h"

namespace hdr3d::capture {

namespace fs = std::filesystem;

namespace {

bool SameExposure(double a, double b, double tolerance) {
  return std::abs(a - b) <= tolerance * std::max(std::abs(a), std::abs(b));
}

// Each frame is compared with the frame one period earlier (when that one was not dropped), from
// the first frame that has one: a wrong period fails at its first mismatch, so the scan over all
// periods stays about linear in the number of frames even for a sequence that never repeats.
bool HasPeriod(const std::vector<CameraExposures>& cameras, int64_t period, double tolerance) {
  for (const CameraExposures& c : cameras) {
    const auto& n = c.numbers;
    for (auto it = std::lower_bound(n.begin(), n.end(), n.empty() ? 0 : n.front() + period);
         it != n.end(); ++it) {
      const auto earlier = std::lower_bound(n.begin(), it, *it - period);
      if (earlier == it || *earlier != *it - period) continue;
      if (!SameExposure(c.exposure_k[size_t(earlier - n.begin())],
                        c.exposure_k[size_t(it - n.begin())], tolerance)) {
        return false;
      }
    }
  }
  return true;
}

}  // namespace

int ExposurePeriod(const std::vector<CameraExposures>& cameras, double tolerance) {
  int64_t last = 0;
  for (const CameraExposures& c : cameras) {
    if (!c.numbers.empty()) last = std::max(last, c.numbers.back());
  }
  for (int64_t p = 1; p <= last; ++p) {
    if (HasPeriod(cameras, p, tolerance)) return int(std::min<int64_t>(p, 1 << 30));
  }
  return int(std::min<int64_t>(last + 1, 1 << 30));
}

ExposureGrouping FormExposureGroups(const std::vector<CameraExposures>& cameras,
                                    const ExposureGroupOptions& options,
                                    const std::string& source) {
  if (options.group_size < 0) {
    throw InputError("--group-size", "must be >= 0 (0 = from the capture)");
  }
  if (!(options.exposure_tolerance >= 0 && options.exposure_tolerance < 1)) {
    throw InputError("--exposure-tolerance", "must be in [0, 1)");
  }
  ExposureGrouping grouping;
  size_t frames = 0;
  for (const CameraExposures& c : cameras) {
    if (c.numbers.size() != c.exposure_k.size()) {
      throw InputError(source, "camera '" + c.camera + "': numbers and exposures differ in count");
    }
    if (!std::is_sorted(c.numbers.begin(), c.numbers.end()) ||
        std::adjacent_find(c.numbers.begin(), c.numbers.end()) != c.numbers.end() ||
        (!c.numbers.empty() && c.numbers.front() < 0)) {
      throw InputError(source, "camera '" + c.camera + "': frame numbers not increasing");
    }
    frames += c.numbers.size();
    if (!c.numbers.empty()) grouping.cameras.push_back(c.camera);
  }
  if (frames == 0) throw InputError(source, "holds no frames (camera/NNNNNN.yaml)");
  if (options.group_size > 0) {
    grouping.group_size = options.group_size;
    grouping.size_from = "option";
  } else if (options.recorded_cycle > 0) {
    grouping.group_size = options.recorded_cycle;
    grouping.size_from = "recording";
  } else {
    grouping.group_size = ExposurePeriod(cameras, options.exposure_tolerance);
    grouping.size_from = "exposures";
  }
  const int64_t size = grouping.group_size;
  std::map<int64_t, ExposureGroup> groups;
  for (const CameraExposures& c : cameras) {
    for (int64_t n : c.numbers) {
      ExposureGroup& g = groups[n / size];
      g.number = n / size;
      if (g.cameras.empty() || g.cameras.back() != c.camera) {
        g.cameras.push_back(c.camera);
        g.frames.emplace_back();
      }
      g.frames.back().push_back(n);
    }
  }
  const size_t all_cameras = grouping.cameras.size();
  for (auto& [number, g] : groups) {
    g.complete = g.cameras.size() == all_cameras;
    for (const auto& f : g.frames) g.complete = g.complete && int64_t(f.size()) == size;
    grouping.groups.push_back(std::move(g));
  }
  grouping.empty_groups = grouping.groups.back().number - grouping.groups.front().number + 1 -
                          int64_t(grouping.groups.size());
  return grouping;
}

CaptureFrames ReadCaptureFrames(const std::string& capture_dir) {
  if (!fs::is_directory(capture_dir)) {
    throw InputError(capture_dir, fs::exists(capture_dir) ? "is not a folder (a capture is one)"
                                                          : "no such capture folder");
  }
  CaptureFrames out;
  const std::string rig_path = (fs::path(capture_dir) / "rig.yaml").string();
  if (!fs::exists(rig_path)) {
    throw InputError(capture_dir, "has no rig.yaml: not a capture (docs/capture-layout.md)");
  }
  const Rig rig = ReadRigYaml(rig_path);
  out.files_read.push_back(rig_path);
  const std::string index_path = (fs::path(capture_dir) / "recording.yaml").string();
  if (fs::exists(index_path)) {
    const RecordingIndex index = ReadRecordingIndex(index_path);
    out.files_read.push_back(index_path);
    if (!index.sequence.empty()) out.recorded_cycle = int(index.sequence.size()) * index.hold;
  }
  for (const RigCamera& rc : rig.cameras) {
    const fs::path dir = fs::path(capture_dir) / rc.name;
    if (!fs::is_directory(dir)) continue;  // sequence mode: only one camera captured
    CaptureFrames::Camera camera;
    camera.name = rc.name;
    for (const std::string& path : ScanCameraFrames(dir.string())) {
      FrameInfo info = ReadFrameYaml(path);
      CheckFrameCamera(info, path, rc.name, "the folder of camera '" + rc.name + "'");
      const std::string file = fs::path(path).filename().string();
      if (info.index != FrameIndexOfYamlName(file)) {
        throw InputError(path, "index",
                         std::to_string(info.index) + ", but the file is frame " + file);
      }
      out.files_read.push_back(path);
      camera.yaml.push_back(rc.name + "/" + file);
      camera.frames.push_back(std::move(info));
    }
    if (!camera.frames.empty()) out.cameras.push_back(std::move(camera));
  }
  if (out.cameras.empty()) {
    throw InputError(
        capture_dir,
        "holds no frames: no folder of a camera of its rig.yaml has NNNNNN.yaml files");
  }
  return out;
}

}  // namespace hdr3d::capture

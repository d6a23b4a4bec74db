#include "hdr3d/calib/calibration_input.h"

#include <algorithm>
#include <filesystem>
#include <map>
#include <opencv2/core/mat.hpp>

#include "hdr3d/core/error.h"
#include "hdr3d/io/capture_layout.h"
#include "hdr3d/io/image_io.h"
#include "hdr3d/io/yaml_io.h"

namespace hdr3d::calib {
namespace fs = std::filesystem;

std::vector<SkippedImage> DetectBoards(const Checkerboard& board, const DetectOptions& options,
                                       std::vector<SensorImages>* sensors,
                                       const DetectCallbacks& callbacks) {
  auto warn = [&](const std::string& m) {
    if (callbacks.warn) callbacks.warn(m);
  };
  auto info = [&](const std::string& m) {
    if (callbacks.info) callbacks.info(m);
  };
  std::vector<SkippedImage> skipped;
  std::vector<std::pair<size_t, int>> jobs;  // (sensor, view)
  for (size_t s = 0; s < sensors->size(); ++s) {
    SensorImages& in = (*sensors)[s];
    in.observations.views.assign(in.images.size(), {});
    for (size_t v = 0; v < in.images.size(); ++v) {
      if (!in.images[v].empty()) jobs.emplace_back(s, static_cast<int>(v));
    }
  }
  std::map<size_t, std::string> first_image;
  size_t unreadable = 0;  // images that could not be read, and the first of them
  std::pair<std::string, std::string> first_unreadable;
  const size_t batch = 8;
  for (size_t start = 0; start < jobs.size(); start += batch) {
    std::vector<cv::Mat> images;
    std::vector<std::string> sources;
    std::vector<std::pair<size_t, int>> batch_jobs;
    for (size_t j = start; j < std::min(jobs.size(), start + batch); ++j) {
      SensorImages& in = (*sensors)[jobs[j].first];
      const std::string& path = in.images[jobs[j].second];
      cv::Mat image;
      try {
        image = ReadColourImage(path);
      } catch (const InputError& e) {
        // A file that is not there (a typo, a wrong folder) is an input error; a corrupt or
        // unreadable image among good ones is skipped (docs/calibrate.md).
        std::error_code ec;
        if (!fs::exists(path, ec) || fs::is_directory(path, ec)) throw;
        warn("skipping " + QuoteName(path) + ": " + e.reason());
        skipped.push_back({in.name, path, e.reason(), jobs[j].second});
        if (unreadable++ == 0) first_unreadable = {path, e.reason()};
        continue;
      }
      if (in.width == 0) {
        in.width = image.cols;
        in.height = image.rows;
        first_image[jobs[j].first] = path;
      } else if (image.cols != in.width || image.rows != in.height) {
        const auto first = first_image.find(jobs[j].first);
        throw InputError(
            path, "image is " + std::to_string(image.cols) + "x" + std::to_string(image.rows) +
                      " but " +
                      (first != first_image.end() ? first->second : in.name + " (rig.yaml)") +
                      " is " + std::to_string(in.width) + "x" + std::to_string(in.height) +
                      "; every image of one sensor must have the same size");
      }
      images.push_back(std::move(image));
      sources.push_back(path);
      batch_jobs.push_back(jobs[j]);
    }
    const std::vector<Detection> found = DetectCornersMany(images, board, options, sources);
    for (size_t i = 0; i < found.size(); ++i) {
      SensorImages& in = (*sensors)[batch_jobs[i].first];
      if (found[i].found) {
        in.observations.views[batch_jobs[i].second] = found[i].corners;
        info(QuoteName(sources[i]) + ": board found (refinement window " +
             std::to_string(2 * found[i].subpix_half_window_px + 1) + " px)");
      } else {
        skipped.push_back({in.name, sources[i], found[i].reason, batch_jobs[i].second});
        info(QuoteName(sources[i]) + ": " + found[i].reason);
      }
    }
    if (callbacks.progress) callbacks.progress(std::min(jobs.size(), start + batch), jobs.size());
  }
  for (SensorImages& in : *sensors) {
    in.observations.width = in.width;
    in.observations.height = in.height;
  }
  size_t boards = 0, images = 0;
  for (const SensorImages& in : *sensors) {
    for (const Corners& c : in.observations.views) boards += !c.empty();
    for (const std::string& p : in.images) images += !p.empty();
  }
  if (boards == 0 && unreadable == images && images > 0) {
    throw InputError(first_unreadable.first,
                     first_unreadable.second +
                         (images > 1 ? " (and none of the other images could be read)" : ""));
  }
  if (boards == 0) {
    throw InputError(sensors->size() == 1 ? "--images" : "input",
                     "no " + std::to_string(board.cols) + "x" + std::to_string(board.rows) +
                         " board found in any of the " + std::to_string(images) +
                         " images (check --board: inner corners COLSxROWS)");
  }
  return skipped;
}

CalibrationInput ReadCalibrationCapture(const std::string& dir) {
  CalibrationInput in;
  const std::string rig_path = (fs::path(dir) / "rig.yaml").string();
  std::error_code ec;
  const bool sizes_from_rig = fs::exists(rig_path, ec);
  if (sizes_from_rig) {
    in.rig = ReadRigYaml(rig_path);
    in.files.push_back(rig_path);
  } else {
    // No rig.yaml: the cameras are the capture's camera folders that hold frames, by name; the
    // sensors' sizes come from their first images.
    if (!fs::is_directory(dir, ec)) throw InputError(dir, "no such capture folder");
    std::vector<std::string> names;
    for (const auto& e : fs::directory_iterator(dir)) {
      const std::string name = e.path().filename().string();
      if (!e.is_directory(ec)) continue;
      try {
        CheckCameraFolderName(name, dir);
      } catch (const InputError&) {
        continue;
      }
      if (!ScanCameraFrames(e.path().string()).empty()) names.push_back(name);
    }
    std::sort(names.begin(), names.end());
    if (names.empty()) {
      throw InputError(dir, "has no rig.yaml and no camera folder with frames");
    }
    Rig names_only;  // only the names are used (Calibrate names the cameras after them)
    for (const std::string& n : names) {
      RigCamera c;
      c.name = n;
      names_only.cameras.push_back(c);
    }
    in.rig = names_only;
  }
  const Rig& rig = *in.rig;
  std::vector<std::string> names;
  for (const RigCamera& cam : rig.cameras) names.push_back(cam.name);
  CaptureViews views = ReadCaptureViews(dir, names);
  in.files.insert(in.files.end(), views.frame_files.begin(), views.frame_files.end());
  in.frame_of_view = views.indices;
  for (size_t c = 0; c < rig.cameras.size(); ++c) {
    const RigCamera& cam = rig.cameras[c];
    SensorImages depth, colour;
    depth.name = cam.name + "/depth";
    depth.width = sizes_from_rig ? cam.depth.width() : 0;
    depth.height = sizes_from_rig ? cam.depth.height() : 0;
    depth.images = std::move(views.ir[c]);
    colour.name = cam.name + "/colour";
    colour.width = sizes_from_rig ? cam.colour.width() : 0;
    colour.height = sizes_from_rig ? cam.colour.height() : 0;
    colour.images = std::move(views.colour[c]);
    for (size_t v = 0; v < views.indices.size(); ++v) {
      if (!depth.images[v].empty()) in.files.push_back(depth.images[v]);
      if (!colour.images[v].empty()) in.files.push_back(colour.images[v]);
    }
    if (std::all_of(depth.images.begin(), depth.images.end(),
                    [](const std::string& p) { return p.empty(); })) {
      throw InputError((fs::path(dir) / cam.name).string(),
                       "no IR images (ir_file) in the frames: the depth sensor cannot be "
                       "calibrated (hdr3d-synth --mode checkerboard writes them)");
    }
    in.sensors.push_back(std::move(depth));
    in.sensors.push_back(std::move(colour));
  }
  return in;
}

CalibrationInput CalibrationImageLists(const std::vector<std::string>& images,
                                       const std::vector<std::string>& right_images,
                                       const std::string& images_option,
                                       const std::string& right_option) {
  CalibrationInput in;
  SensorImages first;
  first.name = right_images.empty() ? "camera" : "left";
  first.images = images;
  in.sensors.push_back(first);
  if (!right_images.empty()) {
    if (right_images.size() != images.size()) {
      throw InputError(right_option, std::to_string(right_images.size()) + " images, but " +
                                         images_option + " has " + std::to_string(images.size()) +
                                         " (pairs are matched by position)");
    }
    SensorImages second;
    second.name = "right";
    second.images = right_images;
    in.sensors.push_back(second);
    in.files = right_images;
  }
  in.files.insert(in.files.end(), images.begin(), images.end());
  for (size_t v = 0; v < images.size(); ++v) in.frame_of_view.push_back(static_cast<int>(v));
  return in;
}

}  // namespace hdr3d::calib

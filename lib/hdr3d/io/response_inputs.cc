#include "hdr3d/io/response_inputs.h"

#include <algorithm>
#include <filesystem>

#include "hdr3d/core/error.h"
#include "hdr3d/io/atomic_file.h"
#include "hdr3d/io/capture_layout.h"
#include "hdr3d/io/exif_exposure.h"
#include "hdr3d/io/exr_io.h"
#include "hdr3d/io/frame_io.h"
#include "hdr3d/io/image_io.h"

namespace hdr3d {

namespace fs = std::filesystem;

CaptureColourFrames ReadCaptureColourFrames(const std::string& capture_dir,
                                            const std::string& camera) {
  CaptureColourFrames frames;
  const fs::path folder = fs::path(capture_dir) / camera;
  if (!fs::is_directory(folder)) throw InputError(folder.string(), "no such camera folder");
  for (const std::string& y : ScanCameraFrames(folder.string())) {
    const FrameInfo f = ReadFrameYaml(y);
    CheckFrameCamera(f, y, camera, "the folder of camera '" + camera + "'");
    if (f.colour_file.empty()) continue;
    frames.files.push_back((folder / f.colour_file).string());
    frames.exposures.push_back(f.colour_exposure_k);
    frames.bits = f.colour_bits;
  }
  if (frames.files.empty()) {
    throw InputError(folder.string(), "holds no frames with a colour image");
  }
  return frames;
}

ImageExposures ResolveImageExposures(const std::vector<std::string>& files,
                                     const std::string& exposures_text,
                                     const std::string& exposure_file) {
  if (!exposure_file.empty() && !exposures_text.empty()) {
    throw InputError("--exposures", "give --exposures or --exposure-file, not both");
  }
  ImageExposures out;
  if (exposures_text == "exif") {  // each image's EXIF: time x ISO x aperture
    if (files.empty()) throw InputError("--exposures", "exif needs the images");
    std::vector<ExifExposure> exif;
    for (const std::string& f : files) {
      const std::optional<ExifExposure> e = ParseExifExposure(ReadFileBytes(f), f);
      if (!e) throw InputError(f, "has no EXIF ExposureTime (--exposures exif)");
      exif.push_back(*e);
    }
    out.files = files;
    out.exposures = RelativeExposures(exif, files);
    return out;
  }
  if (exposure_file.empty()) {
    if (exposures_text.empty())
      throw InputError("--exposures", "give --exposures or --exposure-file");
    std::string lines = exposures_text;
    std::replace(lines.begin(), lines.end(), ',', '\n');
    out.files = files;
    out.exposures = ParseExposureList(lines, "--exposures");
  } else {
    const std::vector<ExposureEntry> entries =
        ParseExposureEntries(ReadFileBytes(exposure_file, 1 << 20), exposure_file);
    if (entries.front().image.empty()) {
      out.files = files;
      for (const ExposureEntry& e : entries) out.exposures.push_back(e.exposure);
    } else if (files.empty()) {
      const fs::path dir = fs::path(exposure_file).parent_path();
      for (const ExposureEntry& e : entries) {
        out.files.push_back((dir / e.image).lexically_normal().string());
        out.exposures.push_back(e.exposure);
      }
    } else {
      for (const std::string& f : files) {
        const std::string name = fs::path(f).filename().string();
        const ExposureEntry* found = nullptr;
        for (const ExposureEntry& e : entries) {
          if (e.image == f || fs::path(e.image).filename().string() == name) {
            if (found != nullptr) {
              throw InputError(exposure_file, "lists '" + name + "' twice");
            }
            found = &e;
          }
        }
        if (found == nullptr) throw InputError(exposure_file, "does not list the image " + f);
        out.files.push_back(f);
        out.exposures.push_back(found->exposure);
      }
    }
  }
  if (out.files.empty()) throw InputError("images", "no images given");
  if (out.files.size() != out.exposures.size()) {
    throw InputError(exposure_file.empty() ? "--exposures" : exposure_file,
                     std::to_string(out.exposures.size()) + " exposures for " +
                         std::to_string(out.files.size()) + " images");
  }
  return out;
}

void ReadWyckoffImages(const std::vector<std::string>& files, WyckoffSet* set) {
  for (const std::string& f : files) {
    set->images.push_back(ReadColourImage(f));
    if (set->images.back().size() != set->images.front().size() ||
        set->images.back().type() != set->images.front().type()) {
      throw InputError(f, "differs in size or type from " + files.front());
    }
  }
}

DepthFitInput ReadDepthFitInput(const std::vector<std::string>& raw,
                                const std::vector<std::string>& truth) {
  DepthFitInput input;
  for (size_t i = 0; i < raw.size(); ++i) {
    input.codes.push_back(ReadRawDepthImage(raw[i], DepthImageFormat::kPng16));
    input.depths_m.push_back(ReadDepthExr(truth.at(i)).depth_m);
    if (input.codes.back().size() != input.depths_m.back().size()) {
      throw InputError(truth[i], "size differs from " + raw[i]);
    }
  }
  return input;
}

}  // namespace hdr3d

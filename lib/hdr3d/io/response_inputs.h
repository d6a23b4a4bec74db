#pragma once
// Reading the inputs of a response estimation: a Wyckoff set's images (from files, or from one
// camera of a capture, docs/capture-layout.md, with the exposures of its frame YAML) and the
// raw-code / true-depth pairs of a depth-model fit.

#include <opencv2/core/mat.hpp>
#include <string>
#include <vector>

#include "hdr3d/photometric/response_estimation.h"

namespace hdr3d {

// The colour images of one camera's frames in a capture, in frame order.
struct CaptureColourFrames {
  std::vector<std::string> files;  // paths of the colour images
  std::vector<double> exposures;   // each frame's colour_exposure_k
  int bits = 0;                    // colour_bits of the last frame
};

// Throws InputError when `capture_dir`/`camera` is no folder or holds no frame with a colour
// image.
CaptureColourFrames ReadCaptureColourFrames(const std::string& capture_dir,
                                            const std::string& camera);

// The images of a Wyckoff set with their exposures, from a tool's arguments: `files` (expanded
// image paths, may be empty), `exposures_text` (--exposures: comma-separated values) and
// `exposure_file` (--exposure-file, any layout ParseExposureEntries reads). Give one of the two.
// `exposures_text` "exif": each of `files`' EXIF exposure (RelativeExposures), every file must
// have one.
// A list that names its images gives the exposure of each of `files` by file name (any order;
// every file must be listed), or, when `files` is empty, the images themselves (relative to
// the list's folder, in the list's order). Throws InputError naming the option or file.
struct ImageExposures {
  std::vector<std::string> files;
  std::vector<double> exposures;
};
ImageExposures ResolveImageExposures(const std::vector<std::string>& files,
                                     const std::string& exposures_text,
                                     const std::string& exposure_file);

// Reads `files` into set->images. Throws InputError naming a file whose size or type differs
// from the first's.
void ReadWyckoffImages(const std::vector<std::string>& files, WyckoffSet* set);

// Raw depth codes (16-bit PNG) and the true depth (EXR, Z in metres) of the same views.
struct DepthFitInput {
  std::vector<cv::Mat1w> codes;
  std::vector<cv::Mat1f> depths_m;
};

// Reads raw[i] with truth[i] (as many of each). Throws InputError naming a truth map whose size
// differs from its raw image's.
DepthFitInput ReadDepthFitInput(const std::vector<std::string>& raw,
                                const std::vector<std::string>& truth);

}  // namespace hdr3d

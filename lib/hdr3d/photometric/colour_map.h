#pragma once
// False-colour pictures of one-channel data (depth in metres, certainty, point counts) with a
// labelled colour bar, so that a depth map or a coverage count can be looked at in any image
// viewer (docs/tools.md, hdr3d-colourmap).

#include <opencv2/core/mat.hpp>
#include <string>

namespace hdr3d {

enum class ColourMapName { kTurbo, kViridis, kInferno, kGrey };
ColourMapName ParseColourMapName(const std::string& name, const std::string& option);

struct ColourMapOptions {
  ColourMapName map = ColourMapName::kTurbo;
  // The values at the bar's two ends; lo == hi (the default 0, 0): the 1st and 99th percentiles
  // of the valid values (their minimum and maximum when there are fewer than 100).
  double lo = 0, hi = 0;
  bool log10 = false;      // map log10(value) (valid values must then be > 0)
  bool reverse = false;    // hi at the map's start (e.g. near = warm for depth)
  std::string label;       // the bar's label, e.g. "Z (m)"
  bool colour_bar = true;  // a bar with ticks on the right; false: the image alone
};

struct ColourMapResult {
  cv::Mat picture;        // 8-bit BGR; invalid pixels black
  double lo = 0, hi = 0;  // the range used
  long long valid = 0;    // pixels drawn in colour
};

// `values` CV_32F one channel; `valid` CV_8U (non-zero = draw), or empty: finite values (and, for
// log10, > 0). Values outside [lo, hi] take the end colours. Throws InputError naming `source`
// when no pixel is valid or the range is empty or not finite.
ColourMapResult ColourMap(const cv::Mat1f& values, const cv::Mat1b& valid,
                          const ColourMapOptions& options, const std::string& source);

}  // namespace hdr3d

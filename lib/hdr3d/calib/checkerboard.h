#pragma once
// Checkerboard targets and their detection in colour and IR images (OpenCV's detector with
// sub-pixel refinement), for geometric calibration (paper §II: Zhang's method). Pure functions:
// no file I/O, no printing.

#include <Eigen/Core>
#include <opencv2/core/mat.hpp>
#include <string>
#include <vector>

namespace hdr3d::calib {

// Detected image points of one board in one image, in pixels (pixel (0, 0) is the centre of
// the top-left pixel), in board order: row by row, `cols` per row. Empty = board not seen.
using Corners = std::vector<Eigen::Vector2d>;

// A planar checkerboard: `cols` x `rows` inner corners, squares of `square_m` metres. Its frame
// (as in synth::Board): the first inner corner at the origin, x along a row of corners, y from
// row to row, z = x × y pointing away from a camera that sees the printed side. Square (0, 0),
// the one between corners 0, 1, cols and cols + 1, is black.
struct Checkerboard {
  int cols = 9, rows = 6;
  double square_m = 0.025;

  int CornerCount() const { return cols * rows; }
  // Inner corners in the board frame, metres, in board order (z = 0).
  std::vector<Eigen::Vector3d> ObjectPoints() const;
  // True when the pattern looks different after a half turn (cols + rows odd, e.g. 9x6): then
  // every sensor of a rig numbers the corners the same way, whatever its roll.
  bool Asymmetric() const { return (cols + rows) % 2 == 1; }
  // Throws InputError naming `source` unless 2 <= cols, rows <= 100 and square_m > 0 is finite.
  void Validate(const std::string& source) const;
};

// Parses "COLSxROWS" (inner corners, e.g. "9x6"). Throws InputError naming `option`.
Checkerboard ParseBoardSize(const std::string& text, double square_m, const std::string& option);

struct DetectOptions {
  // Half size of the cornerSubPix search window (the window is 2 n + 1 pixels wide). 0 = from
  // the detected board: 0.4 x the smallest distance between neighbouring corners, 2..11 px (11
  // is OpenCV's sample value for large squares; a window wider than a square pulls corners).
  int subpix_half_window_px = 0;
  // Code that maps to white for 16-bit images: IR images of the capture layout hold 10-bit
  // codes (full scale 1023) in 16-bit PNGs. 0 = the largest code in the image. 8-bit images
  // are used as they are.
  int max_code = 0;
  // OpenCV's CALIB_CB_FAST_CHECK: quickly gives up on images without a board.
  bool fast_check = true;
};

struct Detection {
  bool found = false;
  std::string reason;             // why not found (empty when found)
  Corners corners;                // board order (see Checkerboard), only when found
  int subpix_half_window_px = 0;  // the window used
  // False when the board is symmetric under a half turn (cols + rows even) and the numbering
  // could only be fixed by image position (corner 0 nearest the top-left).
  bool orientation_from_pattern = false;
};

// Finds the board in an 8- or 16-bit, 1- or 3-channel (B, G, R) image. Never throws on images
// without a board (found = false with a reason); throws InputError naming `source` for images
// of another type. Corners are refined on the full-precision grey image and numbered in board
// order: the printed side seen from the front (corner 1 - corner 0 and corner `cols` - corner 0
// turn clockwise in the image) and square (0, 0) dark, so that synchronised sensors of a rig
// agree on the numbering whatever their roll.
Detection DetectCorners(const cv::Mat& image, const Checkerboard& board,
                        const DetectOptions& options, const std::string& source = "image");

// DetectCorners over many images, one after another (see checkerboard.cc: the calibration
// after a parallel detection was not bit-reproducible). sources[i] names images[i] in errors
// (may be empty).
std::vector<Detection> DetectCornersMany(const std::vector<cv::Mat>& images,
                                         const Checkerboard& board, const DetectOptions& options,
                                         const std::vector<std::string>& sources = {});

}  // namespace hdr3d::calib

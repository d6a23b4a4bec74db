#include "hdr3d/calib/checkerboard.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "hdr3d/core/error.h"

namespace hdr3d::calib {
namespace {

// Mean of the float image over a 3x3 pixel neighbourhood of `p` (bilinear), or NaN outside.
double SampleMean(const cv::Mat1f& grey, const Eigen::Vector2d& p) {
  double sum = 0;
  int n = 0;
  for (int dy = -1; dy <= 1; ++dy) {
    for (int dx = -1; dx <= 1; ++dx) {
      const double x = p.x() + dx, y = p.y() + dy;
      const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
      if (x0 < 0 || y0 < 0 || x0 + 1 >= grey.cols || y0 + 1 >= grey.rows) continue;
      const double fx = x - x0, fy = y - y0;
      sum += (1 - fy) * ((1 - fx) * grey(y0, x0) + fx * grey(y0, x0 + 1)) +
             fy * ((1 - fx) * grey(y0 + 1, x0) + fx * grey(y0 + 1, x0 + 1));
      ++n;
    }
  }
  return n > 0 ? sum / n : std::nan("");
}

// Numbers the corners in board order (see DetectCorners). Returns true when the half-turn
// ambiguity was resolved by the pattern's colours.
bool Canonicalise(const cv::Mat1f& grey, const Checkerboard& board, Corners* corners) {
  const int cols = board.cols, rows = board.rows;
  auto at = [&](int r, int c) -> Eigen::Vector2d& { return (*corners)[r * cols + c]; };
  // Front side: x (along a row) turns clockwise into y (down the rows) in the image.
  const Eigen::Vector2d dx = at(0, 1) - at(0, 0), dy = at(1, 0) - at(0, 0);
  if (dx.x() * dy.y() - dx.y() * dy.x() < 0) {
    for (int r = 0; r < rows; ++r) {
      for (int c = 0; c < cols / 2; ++c) std::swap(at(r, c), at(r, cols - 1 - c));
    }
  }
  if (board.Asymmetric()) {
    // Squares with (i + j) even have the colour of square (0, 0), which must be dark.
    double even = 0, odd = 0;
    int n_even = 0, n_odd = 0;
    for (int j = 0; j + 1 < rows; ++j) {
      for (int i = 0; i + 1 < cols; ++i) {
        const Eigen::Vector2d centre =
            0.25 * (at(j, i) + at(j, i + 1) + at(j + 1, i) + at(j + 1, i + 1));
        const double v = SampleMean(grey, centre);
        if (std::isnan(v)) continue;
        if ((i + j) % 2 == 0) {
          even += v;
          ++n_even;
        } else {
          odd += v;
          ++n_odd;
        }
      }
    }
    if (n_even > 0 && n_odd > 0) {
      if (even / n_even > odd / n_odd) std::reverse(corners->begin(), corners->end());
      return true;
    }
  }
  // Symmetric board: corner 0 is the end nearer the image's top-left.
  if (corners->back().sum() < corners->front().sum()) {
    std::reverse(corners->begin(), corners->end());
  }
  return false;
}

}  // namespace

std::vector<Eigen::Vector3d> Checkerboard::ObjectPoints() const {
  std::vector<Eigen::Vector3d> points;
  points.reserve(CornerCount());
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) points.emplace_back(c * square_m, r * square_m, 0.0);
  }
  return points;
}

void Checkerboard::Validate(const std::string& source) const {
  if (cols < 2 || rows < 2 || cols > 100 || rows > 100) {
    throw InputError(source, "a board needs 2..100 inner corners per side, got " +
                                 std::to_string(cols) + "x" + std::to_string(rows));
  }
  if (!std::isfinite(square_m) || !(square_m > 0)) {
    throw InputError(source, "the square size must be a finite length > 0 metres");
  }
}

Checkerboard ParseBoardSize(const std::string& text, double square_m, const std::string& option) {
  Checkerboard board;
  char extra = 0;
  if (std::sscanf(text.c_str(), "%dx%d%c", &board.cols, &board.rows, &extra) != 2) {
    throw InputError(option, "expected COLSxROWS inner corners, e.g. 9x6, got '" + text + "'");
  }
  board.square_m = square_m;
  board.Validate(option);
  return board;
}

Detection DetectCorners(const cv::Mat& image, const Checkerboard& board,
                        const DetectOptions& options, const std::string& source) {
  if (image.empty()) throw InputError(source, "empty image");
  if ((image.depth() != CV_8U && image.depth() != CV_16U) ||
      (image.channels() != 1 && image.channels() != 3)) {
    throw InputError(source, "board detection needs an 8- or 16-bit image with 1 or 3 channels");
  }
  cv::Mat grey_native;
  if (image.channels() == 3) {
    cv::cvtColor(image, grey_native, cv::COLOR_BGR2GRAY);
  } else {
    grey_native = image;
  }
  // Full-precision grey in 0..255 for refinement and the colour test; 8-bit for the detector.
  double scale = 1;
  if (image.depth() == CV_16U) {
    double max_code = options.max_code;
    if (max_code <= 0) cv::minMaxLoc(grey_native, nullptr, &max_code);
    scale = max_code > 0 ? 255.0 / max_code : 1.0;
  }
  cv::Mat1f grey;
  grey_native.convertTo(grey, CV_32F, scale);
  cv::Mat1b grey8;
  grey.convertTo(grey8, CV_8U);

  Detection d;
  std::vector<cv::Point2f> found;
  int flags = cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE;
  if (options.fast_check) flags |= cv::CALIB_CB_FAST_CHECK;
  if (!cv::findChessboardCorners(grey8, {board.cols, board.rows}, found, flags) ||
      static_cast<int>(found.size()) != board.CornerCount()) {
    d.reason = "no " + std::to_string(board.cols) + "x" + std::to_string(board.rows) +
               " board found (not in view, partly out of view, too small or blurred)";
    return d;
  }
  int half = options.subpix_half_window_px;
  if (half <= 0) {
    double spacing = 1e30;
    for (int r = 0; r < board.rows; ++r) {
      for (int c = 0; c < board.cols; ++c) {
        const cv::Point2f p = found[r * board.cols + c];
        if (c + 1 < board.cols)
          spacing = std::min(spacing, cv::norm(found[r * board.cols + c + 1] - p));
        if (r + 1 < board.rows)
          spacing = std::min(spacing, cv::norm(found[(r + 1) * board.cols + c] - p));
      }
    }
    half = std::clamp(static_cast<int>(std::lround(0.4 * spacing)), 2, 11);
  }
  for (const cv::Point2f& p : found) {
    if (p.x < half + 1 || p.y < half + 1 || p.x > image.cols - half - 2 ||
        p.y > image.rows - half - 2) {
      d.reason = "board touches the image border (a corner is within the " +
                 std::to_string(2 * half + 1) + " px refinement window of it)";
      return d;
    }
  }
  cv::cornerSubPix(grey, found, {half, half}, {-1, -1},
                   {cv::TermCriteria::EPS | cv::TermCriteria::COUNT, 100, 1e-4});
  d.corners.reserve(found.size());
  for (const cv::Point2f& p : found) {
    if (!std::isfinite(p.x) || !std::isfinite(p.y)) {
      d.reason = "sub-pixel refinement failed";
      d.corners.clear();
      return d;
    }
    d.corners.emplace_back(p.x, p.y);
  }
  d.orientation_from_pattern = Canonicalise(grey, board, &d.corners);
  d.subpix_half_window_px = half;
  d.found = true;
  return d;
}

std::vector<Detection> DetectCornersMany(const std::vector<cv::Mat>& images,
                                         const Checkerboard& board, const DetectOptions& options,
                                         const std::vector<std::string>& sources) {
  std::vector<Detection> detections(images.size());
  std::vector<std::string> errors(images.size());
  // One image after another, OpenCV on one thread. With the images on OpenCV's worker threads
  // (cv::parallel_for_) the corners came out bit-identical, yet the calibration that followed
  // differed in its last one or two digits from run to run with --threads 2; with the images in
  // turn but OpenCV's filters parallel, the result was reproducible for one thread count but
  // differed between 1 and 2. hdr3d-calibrate promises the same bytes for any --threads.
  struct OneThread {
    const int saved = cv::getNumThreads();
    OneThread() { cv::setNumThreads(1); }
    ~OneThread() { cv::setNumThreads(saved); }
  } one_thread;
  for (int i = 0; i < static_cast<int>(images.size()); ++i) {
    const std::string source = i < static_cast<int>(sources.size()) ? sources[i] : "image";
    try {
      detections[i] = DetectCorners(images[i], board, options, source);
    } catch (const InputError& e) {
      errors[i] = e.what();
      detections[i].reason = e.reason();
    }
  }
  for (size_t i = 0; i < images.size(); ++i) {
    if (!errors[i].empty()) {
      throw InputError(i < sources.size() ? sources[i] : "image", detections[i].reason);
    }
  }
  return detections;
}

}  // namespace hdr3d::calib

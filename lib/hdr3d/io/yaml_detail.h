#pragma once
// Internal to lib/hdr3d/io: typed access to OpenCV FileStorage nodes with errors that name the
// file and the field, and the blocks (camera model, pose) that several hdr3d YAML formats share.
// Not part of the public API.

#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "hdr3d/camera/camera_model.h"
#include "hdr3d/camera/pose.h"
#include "hdr3d/core/error.h"
#include "hdr3d/depth/depth_model.h"
#include "hdr3d/io/atomic_file.h"

namespace hdr3d::yaml_detail {

inline constexpr int kYamlVersion = 1;

constexpr size_t kMaxYamlBytes = size_t{64} << 20;  // a 16-bit response table is ~4 MB

// A byte below 0x20 or 0x7f (DEL): none of hdr3d's YAML strings holds one.
bool HasControlCharacter(const std::string& s);

// Typed access to FileStorage nodes with errors that name the file and the full field path.
class NodeReader {
 public:
  explicit NodeReader(std::string source) : source_(std::move(source)) {}
  const std::string& source() const { return source_; }

  // The child `key` of the mapping `node` (at field path `path`); throws InputError when `node`
  // is not a mapping or the child is missing.
  cv::FileNode Child(const cv::FileNode& node, const std::string& key,
                     const std::string& path) const;
  // A finite number.
  double Real(const cv::FileNode& node, const std::string& key, const std::string& path) const;
  // A finite number, or `fallback` when the key is absent.
  double OptionalReal(const cv::FileNode& node, const std::string& key, const std::string& path,
                      double fallback) const;
  int Int(const cv::FileNode& node, const std::string& key, const std::string& path) const;
  // A string without control characters.
  std::string String(const cv::FileNode& node, const std::string& key,
                     const std::string& path) const;

  // A matrix stored as !!opencv-matrix (or a plain sequence of rows*cols numbers).
  cv::Mat1d Matrix(const cv::FileNode& node, const std::string& key, const std::string& path,
                   int rows, int cols) const;

  // A vector stored as a 1xN or Nx1 !!opencv-matrix, or a plain sequence of numbers.
  std::vector<double> Numbers(const cv::FileNode& node, const std::string& key,
                              const std::string& path) const;

  static std::string Join(const std::string& path, const std::string& key) {
    return path.empty() ? key : path + "." + key;
  }

 private:
  // OpenCV's matrix reader allocates rows x cols before it reads the data, so a three-line
  // header declaring 100000 x 100000 would allocate 80 GB: check the declared size against the
  // numbers actually present first.
  void CheckDeclaredSize(const cv::FileNode& n, const std::string& field) const;

  std::string source_;
};

// OpenCV 4.6's YAML parser (cv::FileStorage) loops forever, or reads past its line buffer, when
// the top-level mapping ends before the text does (text after '---' on its line, an indented
// first key, a line at column 0 that is not a key), reads before its buffer on a key-less ':' at
// the start of a line, and recurses without limit into nested [ ] and { } (the first found by
// fuzzing, the others reported upstream; docs/robustness.md). Every hdr3d YAML file is one
// top-level mapping whose keys start at column 0, so that shape is required before OpenCV sees the
// text: an optional header ('%' directive lines, then a line '---'), then lines that are blank,
// comments, indented, or start a key at column 0, optionally closed by a last line '...'; no
// quotes, tags or comments inside [ ] and { }, at most 64 of them nested. Throws InputError naming
// `source` and the line.
void CheckYamlShape(const std::string& text, const std::string& source);

// CheckYamlShape, then OpenCV's reader over `text`; every failure an InputError naming `source`.
cv::FileStorage OpenForReading(const std::string& text, const std::string& source);

// `v` with 17 significant digits ("%.17g"): read back, the same double. For the other tools' files
// hdr3d writes as text (camera files, pose lists, Kalibr camchains).
std::string ExactNumber(double v);

// A YAML file without a %YAML header (ROS, Kalibr; one is prepended) through OpenForReading, or an
// XML file (the first non-blank byte '<') through OpenCV's XML reader.
cv::FileStorage OpenYamlOrXml(const std::string& text, const std::string& source);

// The root mapping, after checking its `format` (must be `expected_format`) and `version`.
cv::FileNode CheckHeader(const cv::FileStorage& fs, const NodeReader& r,
                         const std::string& expected_format);

template <typename T, typename Parse>
inline T ReadYamlFile(const std::string& path, Parse parse) {
  return parse(ReadFileBytes(path, kMaxYamlBytes), path);
}

// The formatted text of a FileStorage opened for writing (RuntimeError if OpenCV fails).
std::string Release(cv::FileStorage& fs);

// OpenCV's YAML writer turns a string starting with '[' or '{' into a structure, and a newline
// would break the line-oriented layout: refuse such strings rather than write an unreadable file.
// Control characters do not round-trip (see NodeReader::String).
const std::string& SafeString(const std::string& value, const std::string& field);

// An in-memory YAML writer with the `format` and `version` keys written.
cv::FileStorage OpenForWriting(const std::string& format);

// --- camera models and poses -----------------------------------------------------------------

void WriteCameraModel(cv::FileStorage& fs, const std::string& key, const CameraModel& model);
// Validated; 4 or 5 distortion coefficients.
CameraModel ReadCameraModel(const NodeReader& r, const cv::FileNode& parent, const std::string& key,
                            const std::string& path);

void WritePose(cv::FileStorage& fs, const std::string& key, const Pose& pose);
// The rotation must be orthonormal with determinant +1 (to 1e-6).
Pose ReadPose(const NodeReader& r, const cv::FileNode& parent, const std::string& key,
              const std::string& path);

// The fields of a depth model (the body of a hdr3d-depth-model file, or a nested map).
void WriteDepthModelFields(cv::FileStorage& fs, const DepthModel& m);
// Validated (DepthModel::Validate), errors naming the field under `path`.
DepthModel ReadDepthModelFields(const NodeReader& r, const cv::FileNode& node,
                                const std::string& path);

}  // namespace hdr3d::yaml_detail

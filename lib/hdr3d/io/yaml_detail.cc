#include "hdr3d/io/yaml_detail.h"

#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <new>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "hdr3d/core/error.h"

namespace hdr3d::yaml_detail {

bool HasControlCharacter(const std::string& s) {
  for (const char ch : s) {
    const unsigned char c = static_cast<unsigned char>(ch);
    if (c < 0x20 || c == 0x7f) return true;
  }
  return false;
}

cv::FileNode NodeReader::Child(const cv::FileNode& node, const std::string& key,
                               const std::string& path) const {
  if (!node.isMap()) throw InputError(source_, path, "expected a mapping");
  cv::FileNode child = node[key];
  if (child.empty() || child.isNone()) {
    throw InputError(source_, Join(path, key), "missing required field");
  }
  return child;
}

double NodeReader::Real(const cv::FileNode& node, const std::string& key,
                        const std::string& path) const {
  cv::FileNode n = Child(node, key, path);
  if (!n.isInt() && !n.isReal()) throw InputError(source_, Join(path, key), "expected a number");
  const double v = static_cast<double>(n);
  if (!std::isfinite(v)) throw InputError(source_, Join(path, key), "must be finite");
  return v;
}

double NodeReader::OptionalReal(const cv::FileNode& node, const std::string& key,
                                const std::string& path, double fallback) const {
  // FileNode::operator[] asserts (throws cv::Exception) on anything but a mapping.
  if (!node.isMap()) throw InputError(source_, path, "expected a mapping");
  cv::FileNode n = node[key];
  if (n.empty() || n.isNone()) return fallback;
  return Real(node, key, path);
}

int NodeReader::Int(const cv::FileNode& node, const std::string& key,
                    const std::string& path) const {
  cv::FileNode n = Child(node, key, path);
  if (!n.isInt()) throw InputError(source_, Join(path, key), "expected an integer");
  return static_cast<int>(n);
}

std::string NodeReader::String(const cv::FileNode& node, const std::string& key,
                               const std::string& path) const {
  cv::FileNode n = Child(node, key, path);
  if (!n.isString()) throw InputError(source_, Join(path, key), "expected a string");
  std::string value = static_cast<std::string>(n);
  // OpenCV writes a control character as \xNN and reads back as many hex digits as follow,
  // so "\x01" before "1" comes back as "\x11": no field of ours holds one.
  if (HasControlCharacter(value)) {
    throw InputError(source_, Join(path, key), "contains a control character");
  }
  return value;
}

cv::Mat1d NodeReader::Matrix(const cv::FileNode& node, const std::string& key,
                             const std::string& path, int rows, int cols) const {
  cv::FileNode n = Child(node, key, path);
  const std::string field = Join(path, key);
  cv::Mat m;
  if (n.isSeq()) {
    // In 64 bits: a declared row count can make rows * cols overflow an int (found by
    // fuzzing: an ONI frame log declaring count: 32147483648).
    const int64_t numbers = int64_t{rows} * cols;
    if (static_cast<int64_t>(n.size()) != numbers) {
      throw InputError(
          source_, field,
          "expected " + std::to_string(numbers) + " numbers, got " + std::to_string(n.size()));
    }
    m = cv::Mat1d(rows, cols);
    int i = 0;
    for (const cv::FileNode& e : n) {
      if (!e.isInt() && !e.isReal()) throw InputError(source_, field, "expected numbers");
      m.at<double>(i / cols, i % cols) = static_cast<double>(e);
      ++i;
    }
  } else if (n.isMap()) {
    CheckDeclaredSize(n, field);
    try {
      n >> m;
    } catch (const cv::Exception&) {
      throw InputError(source_, field, "malformed !!opencv-matrix");
    }
    if (m.empty() || m.channels() != 1) {
      throw InputError(source_, field, "malformed !!opencv-matrix");
    }
    if (m.rows != rows || m.cols != cols) {
      throw InputError(source_, field,
                       "expected a " + std::to_string(rows) + "x" + std::to_string(cols) +
                           " matrix, got " + std::to_string(m.rows) + "x" + std::to_string(m.cols));
    }
    m.convertTo(m, CV_64F);
  } else {
    throw InputError(source_, field, "expected a matrix");
  }
  if (!cv::checkRange(m)) throw InputError(source_, field, "contains NaN or Inf");
  return m;
}

std::vector<double> NodeReader::Numbers(const cv::FileNode& node, const std::string& key,
                                        const std::string& path) const {
  cv::FileNode n = Child(node, key, path);
  const std::string field = Join(path, key);
  std::vector<double> out;
  if (n.isSeq()) {
    for (const cv::FileNode& e : n) {
      if (!e.isInt() && !e.isReal()) throw InputError(source_, field, "expected numbers");
      out.push_back(static_cast<double>(e));
    }
  } else if (n.isMap()) {
    CheckDeclaredSize(n, field);
    cv::Mat m;
    try {
      n >> m;
    } catch (const cv::Exception&) {
      throw InputError(source_, field, "malformed !!opencv-matrix");
    }
    if (m.empty() || m.channels() != 1 || (m.rows != 1 && m.cols != 1)) {
      throw InputError(source_, field, "expected a 1xN or Nx1 matrix");
    }
    m.convertTo(m, CV_64F);
    out.assign(m.ptr<double>(), m.ptr<double>() + m.total());
  } else {
    throw InputError(source_, field, "expected a list of numbers");
  }
  for (double v : out) {
    if (!std::isfinite(v)) throw InputError(source_, field, "contains NaN or Inf");
  }
  return out;
}

void NodeReader::CheckDeclaredSize(const cv::FileNode& n, const std::string& field) const {
  const cv::FileNode rows = n["rows"], cols = n["cols"], data = n["data"];
  if (!rows.isInt() || !cols.isInt() || !data.isSeq()) {
    throw InputError(source_, field, "malformed !!opencv-matrix (needs rows, cols and data)");
  }
  const long long declared = static_cast<long long>(static_cast<int>(rows)) *
                             static_cast<long long>(static_cast<int>(cols));
  if (static_cast<int>(rows) < 0 || static_cast<int>(cols) < 0 ||
      declared != static_cast<long long>(data.size())) {
    throw InputError(source_, field,
                     "malformed !!opencv-matrix: rows x cols is not the number of data values");
  }
}

void CheckYamlShape(const std::string& text, const std::string& source) {
  constexpr size_t kMaxFlowDepth = 64;  // hdr3d files nest flow collections 1 or 2 deep
  constexpr size_t kMaxIndent = 1024;   // bounds block nesting (one level needs one column)
  if (text.find('\0') != std::string::npos) throw InputError(source, "contains a NUL byte");
  auto fail = [&](int line, const std::string& reason) {
    throw InputError(source, "line " + std::to_string(line) + ": " + reason);
  };
  bool in_header = true, seen_key = false, ended = false, in_key = false;
  std::vector<char> flow;  // the open [ and { (a stack)
  char previous = 0;       // the last character that is not a space
  size_t pos = 0;
  for (int number = 1; pos < text.size() || number == 1; ++number) {
    size_t end = text.find('\n', pos);
    if (end == std::string::npos) end = text.size();
    std::string line = text.substr(pos, end - pos);
    pos = end + 1;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const size_t first = line.find_first_not_of(' ');
    if (first == std::string::npos || line[first] == '#') continue;  // blank or comment
    if (ended) fail(number, "text after the document end '...'");
    if (in_header && first == 0 && line[0] == '%') continue;  // a directive (%YAML:1.0)
    if (in_header && line.compare(0, 3, "---") == 0) {
      if (line.find_first_not_of(' ', 3) != std::string::npos) {
        fail(number, "nothing may follow '---' on its line");
      }
      in_header = false;
      continue;
    }
    in_header = false;
    if (first == 0 && line.compare(0, 3, "...") == 0 && seen_key) {
      // OpenCV's parser loops forever on some text after '...' on its line (found by fuzzing:
      // "...-: 3").
      if (line.find_first_not_of(' ', 3) != std::string::npos) {
        fail(number, "nothing may follow '...' on its line");
      }
      ended = true;
      continue;
    }
    if (first > kMaxIndent) fail(number, "indented too deeply");
    if (first == 0) {
      if (!std::isalpha(static_cast<unsigned char>(line[0])) && line[0] != '_') {
        fail(number, "a line at column 0 must start a top-level key");
      }
      seen_key = true;
    } else if (!seen_key) {
      fail(number, "the first key must start at column 0");
    }
    if (line[first] == ':') fail(number, "a key is missing before ':'");
    // Flow collections ([ ] and { }), followed as OpenCV parses them, so that the nesting
    // counted here bounds OpenCV's recursion. Outside them, every [ and { counts (a bracket
    // inside a plain string too, which may overcount: safe) and a quoted string after a key's
    // ':' is skipped. Inside them, a bracket or a quote must start a value (after [ or , in a
    // list, after ':' in a mapping), keys must be plain, strings must end on their line with no
    // escapes but \" \\ \' \n \r \t, and tags and comments are refused: then no closing bracket can
    // hide in a string or a key, and no opening bracket can go uncounted.
    if (flow.empty()) previous = 0;
    for (size_t i = first; i < line.size(); ++i) {
      const char c = line[i];
      if (c == ' ') continue;
      if ((c == '\'' || c == '"') &&
          (flow.empty() ? previous == ':'
                        : !in_key && (flow.back() == '[' ? previous == '[' || previous == ','
                                                         : previous == ':'))) {
        size_t j = i + 1;
        for (; j < line.size(); ++j) {
          // OpenCV's \x and octal escapes consume a varying number of characters.
          if (!flow.empty() && c == '"' && line[j] == '\\' &&
              (j + 1 >= line.size() || std::strchr("\"\\'nrt", line[j + 1]) == nullptr)) {
            fail(number, "escape other than \\\" \\\\ \\' \\n \\r \\t inside [ ] or { }");
          }
          if (c == '"' && line[j] == '\\') {
            ++j;
          } else if (line[j] == c) {
            if (c == '\'' && j + 1 < line.size() && line[j + 1] == '\'') {
              ++j;
            } else {
              break;
            }
          }
        }
        if (j >= line.size() && !flow.empty()) fail(number, "unterminated string");
        i = j;
      } else if (flow.empty()) {
        if (c == '[' || c == '{') {
          flow.push_back(c);
          in_key = c == '{';
        }
      } else if (in_key) {  // a key of a flow mapping, up to its ':'
        if (c == ':') {
          in_key = false;
        } else if (c == '}' && previous == '{') {
          flow.pop_back();
          in_key = false;
        } else if (std::strchr("[]{}'\"#!", c) != nullptr) {
          fail(number, std::string("'") + c + "' in a key inside { }");
        }
      } else if (c == '[' || c == '{') {
        const bool value_start =
            flow.back() == '[' ? previous == '[' || previous == ',' : previous == ':';
        if (!value_start) fail(number, std::string("'") + c + "' inside a value");
        flow.push_back(c);
        in_key = c == '{';
      } else if (c == ']' || c == '}') {
        if ((c == ']') != (flow.back() == '[')) fail(number, "mismatched brackets");
        flow.pop_back();
        in_key = false;
      } else if (c == ',') {
        in_key = flow.back() == '{';
      } else if (c == '\'' || c == '"' || c == '#' || c == '!') {
        fail(number, std::string("'") + c + "' inside [ ] or { } is not supported here");
      }
      if (flow.size() > kMaxFlowDepth) fail(number, "[ ] and { } nested too deeply");
      previous = c;
    }
  }
}

namespace {

bool IsXml(const std::string& text) {
  const size_t first = text.find_first_not_of(" \t\r\n");
  return first != std::string::npos && text[first] == '<';
}

}  // namespace

std::string ExactNumber(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

cv::FileStorage OpenYamlOrXml(const std::string& text, const std::string& source) {
  if (!IsXml(text)) {
    // ROS's and Kalibr's YAML have no %YAML header, which OpenCV's reader needs.
    return OpenForReading(text.rfind("%YAML", 0) == 0 ? text : "%YAML:1.0\n---\n" + text, source);
  }
  try {
    cv::FileStorage fs(text, cv::FileStorage::READ | cv::FileStorage::MEMORY);
    if (!fs.isOpened()) throw InputError(source, "is not a readable XML file");
    return fs;
  } catch (const cv::Exception& e) {
    throw InputError(source, std::string("is not a readable XML file: ") + e.err);
  }
}

cv::FileStorage OpenForReading(const std::string& text, const std::string& source) {
  CheckYamlShape(text, source);
  cv::FileStorage fs;
  try {
    if (!fs.open(text,
                 cv::FileStorage::READ | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_YAML)) {
      throw InputError(source, "not a readable YAML file");
    }
  } catch (const cv::Exception& e) {
    if (e.code == cv::Error::StsNoMem) throw RuntimeError(source, "out of memory reading YAML");
    throw InputError(source, "malformed YAML (" + e.err + ")");
  } catch (const std::bad_alloc&) {
    throw RuntimeError(source, "out of memory reading YAML");
  } catch (const std::exception& e) {
    // OpenCV's parser lets std::length_error escape on some malformed input (found by fuzzing).
    throw InputError(source, std::string("malformed YAML (") + e.what() + ")");
  }
  return fs;
}

cv::FileNode CheckHeader(const cv::FileStorage& fs, const NodeReader& r,
                         const std::string& expected_format) {
  cv::FileNode root = fs.root();
  if (!root.isMap()) throw InputError(r.source(), "not a hdr3d YAML file (no top-level mapping)");
  cv::FileNode format = root["format"];
  if (format.empty() || !format.isString()) {
    throw InputError(r.source(), "format",
                     "missing; expected 'format: " + expected_format + "' (is this a hdr3d file?)");
  }
  if (static_cast<std::string>(format) != expected_format) {
    throw InputError(
        r.source(), "format",
        "is '" + static_cast<std::string>(format) + "', expected '" + expected_format + "'");
  }
  const int version = r.Int(root, "version", "");
  if (version != kYamlVersion) {
    throw InputError(r.source(), "version",
                     "unknown format version " + std::to_string(version) + " (this build reads " +
                         std::to_string(kYamlVersion) + ")");
  }
  return root;
}

std::string Release(cv::FileStorage& fs) {
  try {
    return fs.releaseAndGetString();
  } catch (const cv::Exception& e) {
    throw RuntimeError("", "cannot format YAML: " + e.err);
  }
}

const std::string& SafeString(const std::string& value, const std::string& field) {
  // (OpenCV's writer also takes a string starting with ']' or '}' as the end of a structure, and
  // writes one starting with a quote unquoted, which its reader then takes as an unterminated
  // quoted string.)
  const std::string starts = "[]{}'\" ";
  if (value.empty() || HasControlCharacter(value) ||
      starts.find(value.front()) != std::string::npos || value.back() == ' ') {
    throw InputError("", field,
                     "'" + value +
                         "' cannot be stored: empty, multi-line or with control characters, "
                         "padded, or starts with a bracket or a quote");
  }
  return value;
}

cv::FileStorage OpenForWriting(const std::string& format) {
  cv::FileStorage fs(
      ".yaml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_YAML);
  fs << "format" << format;
  fs << "version" << kYamlVersion;
  return fs;
}

// --- camera models and poses -----------------------------------------------------------------

void WriteCameraModel(cv::FileStorage& fs, const std::string& key, const CameraModel& model) {
  const Intrinsics& k = model.intrinsics();
  const Distortion& d = model.distortion();
  fs << key << "{";
  fs << "width" << k.width << "height" << k.height;
  cv::Mat1d a = (cv::Mat1d(3, 3) << k.fx, k.skew, k.cx, 0, k.fy, k.cy, 0, 0, 1);
  fs << "camera_matrix" << a;
  cv::Mat1d dist = (cv::Mat1d(1, 5) << d.k1, d.k2, d.p1, d.p2, d.k3);
  fs << "distortion_coefficients" << dist;
  fs << "}";
}

CameraModel ReadCameraModel(const NodeReader& r, const cv::FileNode& parent, const std::string& key,
                            const std::string& path) {
  const std::string field = NodeReader::Join(path, key);
  cv::FileNode node = r.Child(parent, key, path);
  Intrinsics k;
  k.width = r.Int(node, "width", field);
  k.height = r.Int(node, "height", field);
  cv::Mat1d a = r.Matrix(node, "camera_matrix", field, 3, 3);
  if (a(1, 0) != 0 || a(2, 0) != 0 || a(2, 1) != 0 || a(2, 2) != 1) {
    throw InputError(r.source(), field + ".camera_matrix",
                     "must have the form [fx skew cx; 0 fy cy; 0 0 1]");
  }
  k.fx = a(0, 0);
  k.skew = a(0, 1);
  k.cx = a(0, 2);
  k.fy = a(1, 1);
  k.cy = a(1, 2);
  Distortion d;
  // Accept 4 (k1 k2 p1 p2) or 5 coefficients as a row, a column or a plain list, as OpenCV does.
  const std::vector<double> dm = r.Numbers(node, "distortion_coefficients", field);
  const int n = static_cast<int>(dm.size());
  if (n != 4 && n != 5) {
    throw InputError(r.source(), field + ".distortion_coefficients",
                     "expected 4 or 5 coefficients (k1 k2 p1 p2 [k3]), got " + std::to_string(n));
  }
  d.k1 = dm[0];
  d.k2 = dm[1];
  d.p1 = dm[2];
  d.p2 = dm[3];
  d.k3 = n == 5 ? dm[4] : 0.0;
  CameraModel model(k, d);
  try {
    model.Validate("");
  } catch (const Error& e) {
    throw InputError(r.source(), field + "." + e.field(), e.reason());
  }
  return model;
}

void WritePose(cv::FileStorage& fs, const std::string& key, const Pose& pose) {
  fs << key << "{";
  cv::Mat1d rot(3, 3), t(3, 1);
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) rot(i, j) = pose.rotation(i, j);
    t(i) = pose.translation(i);
  }
  fs << "rotation" << rot << "translation_m" << t;
  fs << "}";
}

Pose ReadPose(const NodeReader& r, const cv::FileNode& parent, const std::string& key,
              const std::string& path) {
  const std::string field = NodeReader::Join(path, key);
  cv::FileNode node = r.Child(parent, key, path);
  cv::Mat1d rot = r.Matrix(node, "rotation", field, 3, 3);
  const std::vector<double> t = r.Numbers(node, "translation_m", field);
  if (t.size() != 3) {
    throw InputError(r.source(), field + ".translation_m", "expected 3 numbers (metres)");
  }
  Pose pose;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) pose.rotation(i, j) = rot(i, j);
    pose.translation(i) = t[i];
  }
  // Stored rotations carry ~1e-16 rounding; 1e-6 catches a wrong matrix, not rounding.
  if (!pose.HasValidRotation(1e-6)) {
    throw InputError(r.source(), field + ".rotation",
                     "is not a rotation (orthonormal, determinant +1)");
  }
  return pose;
}

void WriteDepthModelFields(cv::FileStorage& fs, const DepthModel& m) {
  fs << "encoding" << ToString(m.encoding);
  if (m.encoding == DepthModel::Encoding::kDisparity) {
    fs << "alpha" << m.alpha << "beta" << m.beta;
  } else {
    fs << "units_per_metre" << m.units_per_metre;
  }
  fs << "invalid_code" << static_cast<int>(m.invalid_code);
  fs << "r_min_m" << m.r_min_m << "r_max_m" << m.r_max_m;
  fs << "certainty" << ToString(m.certainty_model);
  if (m.certainty_model == DepthModel::CertaintyModel::kInverseVariance) {
    fs << "sigma_at_1m_m" << m.sigma_at_1m_m;
  }
}

DepthModel ReadDepthModelFields(const NodeReader& r, const cv::FileNode& node,
                                const std::string& path) {
  auto field = [&](const char* key) { return NodeReader::Join(path, key); };
  DepthModel m;
  const std::string encoding = r.String(node, "encoding", path);
  if (encoding == "disparity") {
    m.encoding = DepthModel::Encoding::kDisparity;
    m.alpha = r.Real(node, "alpha", path);
    m.beta = r.Real(node, "beta", path);
  } else if (encoding == "metric") {
    m.encoding = DepthModel::Encoding::kMetric;
    m.units_per_metre = r.Real(node, "units_per_metre", path);
  } else {
    throw InputError(r.source(), field("encoding"),
                     "must be 'disparity' or 'metric', got '" + encoding + "'");
  }
  const int invalid = r.Int(node, "invalid_code", path);
  if (invalid < 0 || invalid > 65535) {
    throw InputError(r.source(), field("invalid_code"), "must be 0..65535");
  }
  m.invalid_code = static_cast<uint32_t>(invalid);
  m.r_min_m = r.Real(node, "r_min_m", path);
  m.r_max_m = r.Real(node, "r_max_m", path);
  const std::string certainty = r.String(node, "certainty", path);
  if (certainty == "paper") {
    m.certainty_model = DepthModel::CertaintyModel::kPaper;
  } else if (certainty == "inverse_variance") {
    m.certainty_model = DepthModel::CertaintyModel::kInverseVariance;
    m.sigma_at_1m_m = r.Real(node, "sigma_at_1m_m", path);
  } else {
    throw InputError(r.source(), field("certainty"),
                     "must be 'paper' or 'inverse_variance', got '" + certainty + "'");
  }
  try {
    m.Validate("");
  } catch (const Error& e) {
    throw InputError(r.source(), NodeReader::Join(path, e.field()), e.reason());
  }
  return m;
}

}  // namespace hdr3d::yaml_detail

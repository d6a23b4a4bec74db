#include "hdr3d/io/camera_formats.h"

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <sstream>

#include "hdr3d/core/text_fields.h"
#include "hdr3d/io/atomic_file.h"
#include "hdr3d/io/yaml_detail.h"
#include "hdr3d/io/yaml_io.h"

namespace hdr3d {

using yaml_detail::NodeReader;

namespace {

// 17 significant digits: a double printed and read back is the same double.
std::string Num(double v) { return yaml_detail::ExactNumber(v); }

CameraModel Validated(const Intrinsics& k, const Distortion& d, const std::string& source) {
  CameraModel model(k, d);
  try {
    model.Validate("");
  } catch (const Error& e) {
    throw InputError(source, e.field(), e.reason());
  }
  return model;
}

void FromMatrix(const cv::Mat1d& a, const std::string& source, const std::string& field,
                Intrinsics* k) {
  if (a(1, 0) != 0 || a(2, 0) != 0 || a(2, 1) != 0 || a(2, 2) != 1) {
    throw InputError(source, field, "must have the form [fx skew cx; 0 fy cy; 0 0 1]");
  }
  k->fx = a(0, 0);
  k->skew = a(0, 1);
  k->cx = a(0, 2);
  k->fy = a(1, 1);
  k->cy = a(1, 2);
}

Distortion FromNumbers(const std::vector<double>& dm, const std::string& source,
                       const std::string& field) {
  const size_t n = dm.size();
  if (n != 0 && n != 4 && n != 5 && n != 8) {
    throw InputError(source, field,
                     "expected 4 or 5 coefficients (k1 k2 p1 p2 [k3]), got " + std::to_string(n));
  }
  if (n == 8) {
    for (size_t i = 5; i < 8; ++i) {
      if (dm[i] != 0) {
        throw InputError(source, field, "the rational model (k4..k6) is not supported");
      }
    }
  }
  Distortion d;
  if (n >= 4) d = {dm[0], dm[1], dm[2], dm[3], n >= 5 ? dm[4] : 0.0};
  return d;
}

CameraModel ParseOpen3d(const std::string& text, const std::string& source) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    throw InputError(source, std::string("is not JSON: ") + e.what());
  }
  auto number = [&](const nlohmann::json& v, const std::string& field) {
    if (!v.is_number()) throw InputError(source, field, "must be a number");
    const double x = v.get<double>();
    if (!std::isfinite(x)) throw InputError(source, field, "must be finite");
    return x;
  };
  if (!j.is_object() || !j.contains("intrinsic_matrix") || !j.contains("width") ||
      !j.contains("height")) {
    throw InputError(source,
                     "is not an Open3D PinholeCameraIntrinsic JSON (width, height, "
                     "intrinsic_matrix)");
  }
  const nlohmann::json& m = j["intrinsic_matrix"];
  if (!m.is_array() || m.size() != 9) {
    throw InputError(source, "intrinsic_matrix", "must be 9 numbers (column-major 3 x 3)");
  }
  cv::Mat1d a(3, 3);
  for (int i = 0; i < 9; ++i) a(i % 3, i / 3) = number(m[i], "intrinsic_matrix");  // column-major
  Intrinsics k;
  FromMatrix(a, source, "intrinsic_matrix", &k);
  const double w = number(j["width"], "width"), h = number(j["height"], "height");
  if (w != std::floor(w) || h != std::floor(h) || w < 1 || h < 1 || w > 1e6 || h > 1e6) {
    throw InputError(source, "width", "width and height must be whole numbers of pixels");
  }
  k.width = static_cast<int>(w);
  k.height = static_cast<int>(h);
  return Validated(k, {}, source);
}

// A matrix as ROS writes it ({rows, cols, data: [...]}, no dt), or as OpenCV does.
cv::Mat1d RosOrOpenCvMatrix(const NodeReader& r, const cv::FileNode& root, const std::string& key,
                            int rows, int cols) {
  const cv::FileNode node = r.Child(root, key, "");
  if (node.isMap() && node["dt"].empty()) {
    const std::vector<double> data = r.Numbers(node, "data", key);
    if (r.Int(node, "rows", key) != rows || r.Int(node, "cols", key) != cols ||
        data.size() != static_cast<size_t>(rows * cols)) {
      throw InputError(r.source(), key,
                       "expected " + std::to_string(rows) + " x " + std::to_string(cols));
    }
    cv::Mat1d m(rows, cols);
    for (int i = 0; i < rows * cols; ++i) m(i / cols, i % cols) = data[i];
    return m;
  }
  return r.Matrix(root, key, "", rows, cols);
}

std::vector<double> RosOrOpenCvNumbers(const NodeReader& r, const cv::FileNode& root,
                                       const std::string& key) {
  const cv::FileNode node = r.Child(root, key, "");
  if (node.isMap() && node["dt"].empty()) return r.Numbers(node, "data", key);
  return r.Numbers(root, key, "");
}

// COLMAP's camera models hdr3d's pinhole + Brown model holds, with their parameter counts.
struct ColmapModel {
  const char* name;
  size_t params;
};
constexpr ColmapModel kColmapModels[] = {{"SIMPLE_PINHOLE", 3}, {"PINHOLE", 4},
                                         {"SIMPLE_RADIAL", 4},  {"RADIAL", 5},
                                         {"OPENCV", 8},         {"FULL_OPENCV", 12}};

const ColmapModel* FindColmapModel(const std::string& name) {
  for (const ColmapModel& m : kColmapModels) {
    if (name == m.name) return &m;
  }
  return nullptr;
}

// The first camera of a COLMAP cameras.txt. COLMAP's pixel (0, 0) is the top-left pixel's
// corner, OpenCV's (and hdr3d's) its centre: c = c_colmap - 0.5.
CameraModel ParseColmap(const std::string& text, const std::string& source) {
  const std::vector<FieldLine> lines = SplitFieldLines(text);
  if (lines.empty()) throw InputError(source, "lists no camera");
  const FieldLine& l = lines.front();
  auto fail = [&](const std::string& what) {
    throw InputError(source, "line " + std::to_string(l.number) + ": " + what);
  };
  if (l.fields.size() < 4) fail("expected CAMERA_ID MODEL WIDTH HEIGHT PARAMS...");
  const ColmapModel* model = FindColmapModel(l.fields[1]);
  if (model == nullptr) {
    fail("camera model '" + l.fields[1] +
         "' is not one hdr3d holds (SIMPLE_PINHOLE, PINHOLE, SIMPLE_RADIAL, RADIAL, OPENCV, "
         "FULL_OPENCV with k4..k6 = 0)");
  }
  if (l.fields.size() != 4 + model->params) {
    fail(std::string(model->name) + " takes " + std::to_string(model->params) + " parameters");
  }
  std::vector<double> v;
  for (size_t i = 2; i < l.fields.size(); ++i) {
    char* end = nullptr;
    const double x = std::strtod(l.fields[i].c_str(), &end);
    if (end != l.fields[i].c_str() + l.fields[i].size() || !std::isfinite(x)) {
      fail("'" + l.fields[i] + "' is not a number");
    }
    v.push_back(x);
  }
  if (v[0] != std::floor(v[0]) || v[1] != std::floor(v[1]) || v[0] < 1 || v[1] < 1 || v[0] > 1e6 ||
      v[1] > 1e6) {
    fail("WIDTH and HEIGHT must be whole numbers of pixels");
  }
  Intrinsics k;
  k.width = static_cast<int>(v[0]);
  k.height = static_cast<int>(v[1]);
  const double* p = v.data() + 2;
  Distortion d;
  const std::string name = model->name;
  if (name == "SIMPLE_PINHOLE" || name == "SIMPLE_RADIAL" || name == "RADIAL") {
    k.fx = k.fy = p[0];
    k.cx = p[1] - 0.5;
    k.cy = p[2] - 0.5;
    if (name != "SIMPLE_PINHOLE") d.k1 = p[3];
    if (name == "RADIAL") d.k2 = p[4];
  } else {
    k.fx = p[0];
    k.fy = p[1];
    k.cx = p[2] - 0.5;
    k.cy = p[3] - 0.5;
    if (name != "PINHOLE") d = {p[4], p[5], p[6], p[7], 0};
    if (name == "FULL_OPENCV") {
      d.k3 = p[8];
      if (p[9] != 0 || p[10] != 0 || p[11] != 0) fail("the rational terms k4..k6 must be 0");
    }
  }
  return Validated(k, d, source);
}

CameraModel ParseRosOrOpenCv(const std::string& text, const std::string& source) {
  cv::FileStorage fs = yaml_detail::OpenYamlOrXml(text, source);
  const NodeReader r(source);
  const cv::FileNode root = fs.root();
  Intrinsics k;
  k.width = r.Int(root, "image_width", "");
  k.height = r.Int(root, "image_height", "");
  FromMatrix(RosOrOpenCvMatrix(r, root, "camera_matrix", 3, 3), source, "camera_matrix", &k);
  if (!root["distortion_model"].empty()) {
    const std::string model = r.String(root, "distortion_model", "");
    if (model != "plumb_bob" && model != "rational_polynomial") {
      throw InputError(source, "distortion_model",
                       "'" + model + "' is not supported (plumb_bob: k1 k2 p1 p2 k3)");
    }
  }
  std::vector<double> dm;
  if (!root["distortion_coefficients"].empty()) {
    dm = RosOrOpenCvNumbers(r, root, "distortion_coefficients");
  }
  return Validated(k, FromNumbers(dm, source, "distortion_coefficients"), source);
}

}  // namespace

CameraFormat ParseCameraFormat(const std::string& name, const std::string& option) {
  if (name == "open3d") return CameraFormat::kOpen3d;
  if (name == "ros") return CameraFormat::kRos;
  if (name == "opencv") return CameraFormat::kOpenCv;
  if (name == "colmap") return CameraFormat::kColmap;
  throw InputError(option,
                   "unknown camera format '" + name + "' (expected open3d, ros, opencv, colmap)");
}

std::string ToString(CameraFormat format) {
  switch (format) {
    case CameraFormat::kOpen3d:
      return "open3d";
    case CameraFormat::kRos:
      return "ros";
    case CameraFormat::kOpenCv:
      return "opencv";
    case CameraFormat::kColmap:
      return "colmap";
  }
  return "?";
}

CameraFormat SniffCameraFormat(const std::string& text, const std::string& source) {
  const size_t first = text.find_first_not_of(" \t\r\n");
  if (first != std::string::npos && text[first] == '{') {
    if (text.find("\"intrinsic_matrix\"") != std::string::npos) return CameraFormat::kOpen3d;
    throw InputError(source, "is a JSON file without intrinsic_matrix (not Open3D's camera JSON)");
  }
  const std::vector<FieldLine> lines = SplitFieldLines(text);
  if (!lines.empty() && lines.front().fields.size() >= 4 &&
      FindColmapModel(lines.front().fields[1]) != nullptr) {
    return CameraFormat::kColmap;
  }
  const std::string hdr3d = SniffYamlFormat(text);
  if (!hdr3d.empty()) {
    throw InputError(source, "is a hdr3d YAML file (format " + hdr3d + "), not a camera file");
  }
  if (text.find("camera_matrix") != std::string::npos) {
    if (text.find("distortion_model") != std::string::npos ||
        text.find("camera_name") != std::string::npos) {
      return CameraFormat::kRos;
    }
    return CameraFormat::kOpenCv;
  }
  throw InputError(source,
                   "is not a camera file hdr3d reads (Open3D JSON, ROS camera_info YAML, OpenCV "
                   "calibration YAML/XML with camera_matrix)");
}

CameraModel CameraModelFromMatrix(int width, int height, const double* k_row_major,
                                  const std::vector<double>& distortion,
                                  const std::string& source) {
  Intrinsics k;
  k.width = width;
  k.height = height;
  FromMatrix(cv::Mat1d(3, 3, const_cast<double*>(k_row_major)), source, "K", &k);
  return Validated(k, FromNumbers(distortion, source, "D"), source);
}

CameraModel ParseCameraModel(const std::string& text, const std::string& source,
                             CameraFormat format) {
  if (format == CameraFormat::kOpen3d) return ParseOpen3d(text, source);
  if (format == CameraFormat::kColmap) return ParseColmap(text, source);
  return ParseRosOrOpenCv(text, source);
}

std::string FormatCameraModel(const CameraModel& model, CameraFormat format,
                              const std::string& name) {
  const Intrinsics& k = model.intrinsics();
  const Distortion& d = model.distortion();
  model.Validate(name);
  if (format == CameraFormat::kOpen3d) {
    if (!d.IsZero() || k.skew != 0) {
      throw InputError(name,
                       "Open3D's pinhole camera has no distortion or skew: undistort the "
                       "images first, or export to ros or opencv");
    }
    std::ostringstream o;
    o << "{\n\t\"width\" : " << k.width << ",\n\t\"height\" : " << k.height
      << ",\n\t\"intrinsic_matrix\" :\n\t[\n";
    const double m[9] = {k.fx, 0, 0, k.skew, k.fy, 0, k.cx, k.cy, 1};  // column-major
    for (int i = 0; i < 9; ++i) o << "\t\t" << Num(m[i]) << (i < 8 ? ",\n" : "\n");
    o << "\t]\n}\n";
    return o.str();
  }
  if (format == CameraFormat::kColmap) {
    if (k.skew != 0) throw InputError(name, "COLMAP's camera models have no skew");
    std::string s =
        "# Camera list with one line of data per camera:\n"
        "#   CAMERA_ID, MODEL, WIDTH, HEIGHT, PARAMS[]\n# Number of cameras: 1\n1 ";
    const double cx = k.cx + 0.5, cy = k.cy + 0.5;  // COLMAP: (0, 0) the top-left pixel's corner
    std::vector<double> params = {k.fx, k.fy, cx, cy};
    if (d.IsZero()) {
      s += "PINHOLE";
    } else if (d.k3 == 0) {
      s += "OPENCV";
      params.insert(params.end(), {d.k1, d.k2, d.p1, d.p2});
    } else {
      s += "FULL_OPENCV";
      params.insert(params.end(), {d.k1, d.k2, d.p1, d.p2, d.k3, 0, 0, 0});
    }
    s += " " + std::to_string(k.width) + " " + std::to_string(k.height);
    for (double x : params) s += " " + Num(x);
    return s + "\n";
  }
  if (format == CameraFormat::kRos) {
    std::ostringstream o;
    auto list = [&](std::initializer_list<double> v) {
      std::string s = "[";
      for (double x : v) s += (s.size() > 1 ? ", " : "") + Num(x);
      return s + "]";
    };
    o << "image_width: " << k.width << "\nimage_height: " << k.height
      << "\ncamera_name: " << yaml_detail::SafeString(name, "camera_name")
      << "\ncamera_matrix:\n  rows: 3\n  cols: 3\n  data: "
      << list({k.fx, k.skew, k.cx, 0, k.fy, k.cy, 0, 0, 1})
      << "\ndistortion_model: plumb_bob\ndistortion_coefficients:\n  rows: 1\n  cols: 5\n  data: "
      << list({d.k1, d.k2, d.p1, d.p2, d.k3})
      << "\nrectification_matrix:\n  rows: 3\n  cols: 3\n  data: "
      << list({1, 0, 0, 0, 1, 0, 0, 0, 1}) << "\nprojection_matrix:\n  rows: 3\n  cols: 4\n  data: "
      << list({k.fx, k.skew, k.cx, 0, 0, k.fy, k.cy, 0, 0, 0, 1, 0}) << "\n";
    return o.str();
  }
  cv::FileStorage fs(".yaml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY);
  fs << "image_width" << k.width << "image_height" << k.height;
  cv::Mat1d a = (cv::Mat1d(3, 3) << k.fx, k.skew, k.cx, 0, k.fy, k.cy, 0, 0, 1);
  fs << "camera_matrix" << a;
  cv::Mat1d dist = (cv::Mat1d(5, 1) << d.k1, d.k2, d.p1, d.p2, d.k3);
  fs << "distortion_coefficients" << dist;
  return yaml_detail::Release(fs);
}

// --- pose lists ------------------------------------------------------------------------------

PoseListFormat ParsePoseListFormat(const std::string& name, const std::string& option) {
  if (name == "tum") return PoseListFormat::kTum;
  if (name == "redwood") return PoseListFormat::kRedwoodLog;
  if (name == "colmap") return PoseListFormat::kColmap;
  throw InputError(option,
                   "unknown pose list format '" + name + "' (expected tum, redwood, colmap)");
}

namespace {

double ToNumber(const std::string& token, const std::string& source, int line) {
  char* end = nullptr;
  const double v = std::strtod(token.c_str(), &end);
  if (end != token.c_str() + token.size() || !std::isfinite(v)) {
    throw InputError(source, "line " + std::to_string(line) + ": '" + token + "' is not a number");
  }
  return v;
}

Eigen::Matrix3d NearestRotation(const Eigen::Matrix3d& m, const std::string& source, int line) {
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(m, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d r = svd.matrixU() * svd.matrixV().transpose();
  if (r.determinant() < 0 || (r - m).cwiseAbs().maxCoeff() > 1e-4) {
    throw InputError(
        source, "line " + std::to_string(line) + ": the rotation is not a rotation (within 1e-4)");
  }
  return r;
}

}  // namespace

PoseListFormat SniffPoseListFormat(const std::string& text, const std::string& source) {
  const std::vector<FieldLine> lines = SplitFieldLines(text);
  if (lines.empty()) throw InputError(source, "lists no poses");
  if (lines[0].fields.size() == 8) return PoseListFormat::kTum;
  if (lines[0].fields.size() == 3) return PoseListFormat::kRedwoodLog;
  if (lines[0].fields.size() == 10) return PoseListFormat::kColmap;
  throw InputError(source, "line " + std::to_string(lines[0].number) +
                               ": neither a TUM trajectory line (8 fields), a Redwood .log "
                               "header (3 fields) nor a COLMAP images.txt line (10 fields)");
}

std::vector<LabelledPose> ParsePoseList(const std::string& text, const std::string& source,
                                        PoseListFormat format) {
  const std::vector<FieldLine> lines = SplitFieldLines(text);
  std::vector<LabelledPose> poses;
  if (format == PoseListFormat::kColmap) {
    // Raw lines: a points line may be empty, so every other non-comment line is an image's.
    std::istringstream in(text);
    std::string line;
    int number = 0;
    bool image_line = true;
    while (std::getline(in, line)) {
      ++number;
      if (!line.empty() && line[0] == '#') continue;
      if (!image_line) {  // POINTS2D: (X, Y, POINT3D_ID) triples, not read
        image_line = true;
        continue;
      }
      std::istringstream words(line);
      std::vector<std::string> t;
      for (std::string w; words >> w;) t.push_back(w);
      if (t.empty() && poses.empty()) continue;  // blank lines before the first image
      if (t.size() != 10) {
        throw InputError(source, "line " + std::to_string(number) +
                                     ": expected 'IMAGE_ID QW QX QY QZ TX TY TZ CAMERA_ID NAME'");
      }
      double v[8];
      for (int j = 0; j < 8; ++j) v[j] = ToNumber(t[j], source, number);
      Eigen::Quaterniond q(v[1], v[2], v[3], v[4]);
      if (!(std::abs(q.norm() - 1) < 1e-3)) {
        throw InputError(
            source, "line " + std::to_string(number) + ": the quaternion is not of unit length");
      }
      q.normalize();
      Pose camera_from_world;
      camera_from_world.rotation = q.toRotationMatrix();
      camera_from_world.translation = {v[5], v[6], v[7]};
      poses.push_back({t[9], camera_from_world.Inverse()});
      image_line = false;
    }
  } else if (format == PoseListFormat::kTum) {
    for (size_t i = 0; i < lines.size(); ++i) {
      const auto& t = lines[i].fields;
      if (t.size() != 8) {
        throw InputError(source, "line " + std::to_string(lines[i].number) +
                                     ": expected 'timestamp tx ty tz qx qy qz qw'");
      }
      double v[8];
      for (int j = 0; j < 8; ++j) v[j] = ToNumber(t[j], source, lines[i].number);
      Eigen::Quaterniond q(v[7], v[4], v[5], v[6]);
      const double norm = q.norm();
      if (!(std::abs(norm - 1) < 1e-3)) {
        throw InputError(source, "line " + std::to_string(lines[i].number) +
                                     ": the quaternion is not of unit length");
      }
      q.normalize();
      LabelledPose p;
      p.label = t[0];
      p.world_from_camera.rotation = q.toRotationMatrix();
      p.world_from_camera.translation = {v[1], v[2], v[3]};
      poses.push_back(p);
    }
  } else {
    if (lines.size() % 5 != 0) {
      throw InputError(source, "a Redwood .log holds 5 lines per pose (a header, then 4 rows); " +
                                   std::to_string(lines.size()) + " lines");
    }
    for (size_t i = 0; i < lines.size(); i += 5) {
      if (lines[i].fields.size() != 3) {
        throw InputError(source, "line " + std::to_string(lines[i].number) +
                                     ": expected the header 'id id id+1'");
      }
      Eigen::Matrix4d m;
      for (int r = 0; r < 4; ++r) {
        const auto& row = lines[i + 1 + r].fields;
        if (row.size() != 4) {
          throw InputError(source, "line " + std::to_string(lines[i + 1 + r].number) +
                                       ": expected 4 numbers of the 4 x 4 pose");
        }
        for (int c = 0; c < 4; ++c) m(r, c) = ToNumber(row[c], source, lines[i + 1 + r].number);
      }
      if ((m.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff() > 1e-9) {
        throw InputError(source, "line " + std::to_string(lines[i + 4].number) +
                                     ": the last row of a pose must be 0 0 0 1");
      }
      LabelledPose p;
      p.label = lines[i].fields[0];
      p.world_from_camera.rotation =
          NearestRotation(m.topLeftCorner<3, 3>(), source, lines[i + 1].number);
      p.world_from_camera.translation = m.topRightCorner<3, 1>();
      poses.push_back(p);
    }
  }
  if (poses.empty()) throw InputError(source, "lists no poses");
  return poses;
}

std::vector<LabelledPose> ReadPoseListFile(const std::string& path, const std::string& format,
                                           const std::string& format_option) {
  const std::string text = ReadFileBytes(path, size_t{256} << 20);
  return ParsePoseList(text, path,
                       format == "auto" ? SniffPoseListFormat(text, path)
                                        : ParsePoseListFormat(format, format_option));
}

std::string FormatPoseList(const std::vector<LabelledPose>& poses, PoseListFormat format) {
  std::ostringstream o;
  if (format == PoseListFormat::kColmap) {
    o << "# Image list with two lines of data per image:\n"
         "#   IMAGE_ID, QW, QX, QY, QZ, TX, TY, TZ, CAMERA_ID, NAME\n"
         "#   POINTS2D[] as (X, Y, POINT3D_ID)\n"
         "# Number of images: "
      << poses.size() << ", mean observations per image: 0\n";
  }
  for (size_t i = 0; i < poses.size(); ++i) {
    const Pose& p = poses[i].world_from_camera;
    if (format == PoseListFormat::kColmap) {
      const Pose c = p.Inverse();  // camera from world
      const Eigen::Quaterniond q(c.rotation);
      o << i + 1 << ' ' << Num(q.w()) << ' ' << Num(q.x()) << ' ' << Num(q.y()) << ' ' << Num(q.z())
        << ' ' << Num(c.translation.x()) << ' ' << Num(c.translation.y()) << ' '
        << Num(c.translation.z()) << " 1 " << poses[i].label << "\n\n";
    } else if (format == PoseListFormat::kTum) {
      const Eigen::Quaterniond q(p.rotation);
      o << poses[i].label << ' ' << Num(p.translation.x()) << ' ' << Num(p.translation.y()) << ' '
        << Num(p.translation.z()) << ' ' << Num(q.x()) << ' ' << Num(q.y()) << ' ' << Num(q.z())
        << ' ' << Num(q.w()) << '\n';
    } else {
      o << i << ' ' << i << ' ' << i + 1 << '\n';
      const Eigen::Matrix4d m = p.Matrix();
      for (int r = 0; r < 4; ++r) {
        o << Num(m(r, 0)) << ' ' << Num(m(r, 1)) << ' ' << Num(m(r, 2)) << ' ' << Num(m(r, 3))
          << '\n';
      }
    }
  }
  return o.str();
}

}  // namespace hdr3d

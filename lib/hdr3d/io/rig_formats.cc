#include "hdr3d/io/rig_formats.h"

#include <yaml-cpp/yaml.h>

#include <Eigen/SVD>
#include <cmath>
#include <sstream>

#include "hdr3d/core/error.h"
#include "hdr3d/io/camera_formats.h"
#include "hdr3d/io/yaml_detail.h"

namespace hdr3d {
namespace {

// 17 significant digits: a double printed and read back is the same double.
std::string Num(double v) { return yaml_detail::ExactNumber(v); }

// A rotation as given when it is one to 1e-9 (so a round trip keeps every bit), the nearest
// rotation when within 1e-4 (printed with few digits), else refused.
Eigen::Matrix3d CheckedRotation(const Eigen::Matrix3d& m, const std::string& source,
                                const std::string& field) {
  if ((m.transpose() * m - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() < 1e-9 &&
      m.determinant() > 0) {
    return m;
  }
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(m, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Matrix3d r = svd.matrixU() * svd.matrixV().transpose();
  if (!m.allFinite() || r.determinant() < 0 || (r - m).cwiseAbs().maxCoeff() > 1e-4) {
    throw InputError(source, field, "is not a rotation (within 1e-4)");
  }
  return r;
}

SensorPair Assemble(const CameraModel& first, const CameraModel& second,
                    const Pose& second_from_first, bool depth_first) {
  SensorPair p;
  p.depth = depth_first ? first : second;
  p.colour = depth_first ? second : first;
  p.colour_from_depth = depth_first ? second_from_first : second_from_first.Inverse();
  return p;
}

// --- Kalibr ------------------------------------------------------------------------------------

double KalibrNumber(const YAML::Node& n, const std::string& source, const std::string& field) {
  double v = 0;
  try {
    if (!n.IsScalar()) throw InputError(source, field, "must be a number");
    v = n.as<double>();
  } catch (const YAML::Exception&) {
    throw InputError(source, field, "must be a number");
  }
  if (!std::isfinite(v)) throw InputError(source, field, "must be finite");
  return v;
}

std::vector<double> KalibrNumbers(const YAML::Node& n, const std::string& source,
                                  const std::string& field, size_t count) {
  if (!n || !n.IsSequence() || n.size() != count) {
    throw InputError(source, field, "must be a list of " + std::to_string(count) + " numbers");
  }
  std::vector<double> v;
  for (size_t i = 0; i < count; ++i) v.push_back(KalibrNumber(n[i], source, field));
  return v;
}

std::string KalibrString(const YAML::Node& n, const std::string& source, const std::string& field) {
  if (!n || !n.IsScalar()) throw InputError(source, field, "missing (a string)");
  return n.Scalar();
}

CameraModel KalibrCamera(const YAML::Node& cam, const std::string& source,
                         const std::string& name) {
  if (!cam.IsMap()) throw InputError(source, name, "must be a mapping");
  const std::string model = KalibrString(cam["camera_model"], source, name + ".camera_model");
  if (model != "pinhole") {
    throw InputError(source, name + ".camera_model", "'" + model + "' is not supported (pinhole)");
  }
  const std::vector<double> k = KalibrNumbers(cam["intrinsics"], source, name + ".intrinsics", 4);
  const std::vector<double> size =
      KalibrNumbers(cam["resolution"], source, name + ".resolution", 2);
  std::vector<double> d;
  const std::string dm = cam["distortion_model"] ? KalibrString(cam["distortion_model"], source,
                                                                name + ".distortion_model")
                                                 : "none";
  if (dm == "radtan") {
    d = KalibrNumbers(cam["distortion_coeffs"], source, name + ".distortion_coeffs", 4);
  } else if (dm != "none") {
    throw InputError(source, name + ".distortion_model",
                     "'" + dm + "' is not supported (radtan: k1 k2 r1 r2, or none)");
  }
  for (double s : size) {
    if (s != std::floor(s) || s < 1 || s > 1e6) {
      throw InputError(source, name + ".resolution", "must be whole numbers of pixels");
    }
  }
  const double m[9] = {k[0], 0, k[2], 0, k[1], k[3], 0, 0, 1};
  return CameraModelFromMatrix(static_cast<int>(size[0]), static_cast<int>(size[1]), m, d,
                               source + ": " + name);
}

SensorPair ParseKalibr(const TextFile& file, bool depth_first) {
  const std::string& source = file.source;
  yaml_detail::CheckYamlShape(file.text, source);  // bounded nesting before yaml-cpp parses
  YAML::Node root;
  try {
    root = YAML::Load(file.text);
  } catch (const YAML::Exception& e) {
    throw InputError(source, "is not a readable YAML file (" + e.msg + ")");
  }
  if (!root.IsMap() || !root["cam0"]) {
    throw InputError(source, "is not a Kalibr camchain (no cam0)");
  }
  if (root["cam2"]) {
    throw InputError(source, "cam2",
                     "a camchain of more than two cameras (hdr3d reads one colour-depth pair)");
  }
  const CameraModel first = KalibrCamera(root["cam0"], source, "cam0");
  if (!root["cam1"]) return Assemble(first, first, Pose::Identity(), depth_first);
  const YAML::Node cam1 = root["cam1"];
  const CameraModel second = KalibrCamera(cam1, source, "cam1");
  const YAML::Node t = cam1.IsMap() ? cam1["T_cn_cnm1"] : YAML::Node();
  if (!t || !t.IsSequence() || t.size() != 4) {
    throw InputError(source, "cam1.T_cn_cnm1", "must be 4 rows of 4 numbers (cam1 from cam0)");
  }
  Eigen::Matrix4d m;
  for (int r = 0; r < 4; ++r) {
    const std::vector<double> row = KalibrNumbers(t[r], source, "cam1.T_cn_cnm1", 4);
    for (int c = 0; c < 4; ++c) m(r, c) = row[c];
  }
  if (m(3, 0) != 0 || m(3, 1) != 0 || m(3, 2) != 0 || m(3, 3) != 1) {
    throw InputError(source, "cam1.T_cn_cnm1", "its last row must be 0 0 0 1");
  }
  Pose pose;
  pose.rotation = CheckedRotation(m.topLeftCorner<3, 3>(), source, "cam1.T_cn_cnm1");
  pose.translation = m.topRightCorner<3, 1>();
  return Assemble(first, second, pose, depth_first);
}

std::string KalibrCameraText(const CameraModel& model, const std::string& name,
                             const std::string& topic) {
  const Intrinsics& k = model.intrinsics();
  const Distortion& d = model.distortion();
  if (k.skew != 0) throw InputError(name, "Kalibr's pinhole model has no skew");
  if (d.k3 != 0) {
    throw InputError(name, "Kalibr's radtan distortion has no k3 (export to opencv-stereo or ros)");
  }
  std::string s = "  camera_model: pinhole\n  intrinsics: [" + Num(k.fx) + ", " + Num(k.fy) + ", " +
                  Num(k.cx) + ", " + Num(k.cy) + "]\n";
  if (d.IsZero()) {
    s += "  distortion_model: none\n  distortion_coeffs: []\n";
  } else {
    s += "  distortion_model: radtan\n  distortion_coeffs: [" + Num(d.k1) + ", " + Num(d.k2) +
         ", " + Num(d.p1) + ", " + Num(d.p2) + "]\n";
  }
  s += "  resolution: [" + std::to_string(k.width) + ", " + std::to_string(k.height) + "]\n";
  s += "  rostopic: " + topic + "\n";
  return s;
}

// --- OpenCV stereo ------------------------------------------------------------------------------

SensorPair ParseOpenCvStereo(const std::vector<TextFile>& files, bool depth_first, int width,
                             int height) {
  std::vector<cv::FileStorage> storages;
  for (const TextFile& f : files) storages.push_back(yaml_detail::OpenYamlOrXml(f.text, f.source));
  std::string all_sources;
  for (const TextFile& f : files) all_sources += (all_sources.empty() ? "" : " + ") + f.source;
  // The first file holding `key`.
  auto find = [&](const char* key, size_t* which) {
    for (size_t i = 0; i < storages.size(); ++i) {
      if (!storages[i].root()[key].empty()) {
        *which = i;
        return true;
      }
    }
    return false;
  };
  auto need = [&](const char* key) {
    size_t i = 0;
    if (!find(key, &i)) {
      throw InputError(all_sources, key,
                       "missing (an OpenCV stereo calibration: M1 D1 M2 D2 R T, as "
                       "stereo_calib writes intrinsics.yml and extrinsics.yml)");
    }
    return i;
  };
  auto matrix = [&](const char* key, int rows, int cols) {
    const size_t i = need(key);
    return yaml_detail::NodeReader(files[i].source).Matrix(storages[i].root(), key, "", rows, cols);
  };
  auto numbers = [&](const char* key) {
    const size_t i = need(key);
    return yaml_detail::NodeReader(files[i].source).Numbers(storages[i].root(), key, "");
  };
  auto size_key = [&](const char* key, int given) {
    size_t i = 0;
    if (!find(key, &i)) {
      if (given > 0) return given;
      throw InputError(all_sources, key,
                       "missing: the files give no image size (stereo_calib writes none); give "
                       "--width and --height");
    }
    const int v = yaml_detail::NodeReader(files[i].source).Int(storages[i].root(), key, "");
    if (given > 0 && given != v) {
      throw InputError(files[i].source, key,
                       std::to_string(v) + ", but --width/--height give " + std::to_string(given));
    }
    return v;
  };
  const int w = size_key("image_width", width), h = size_key("image_height", height);
  auto camera = [&](const char* m_key, const char* d_key) {
    const cv::Mat1d m = matrix(m_key, 3, 3);
    const double k[9] = {m(0, 0), m(0, 1), m(0, 2), m(1, 0), m(1, 1),
                         m(1, 2), m(2, 0), m(2, 1), m(2, 2)};
    return CameraModelFromMatrix(w, h, k, numbers(d_key), files[need(m_key)].source + ": " + m_key);
  };
  const CameraModel first = camera("M1", "D1"), second = camera("M2", "D2");
  const cv::Mat1d r = matrix("R", 3, 3);
  const std::vector<double> t = numbers("T");
  if (t.size() != 3) throw InputError(files[need("T")].source, "T", "must be 3 numbers");
  Eigen::Matrix3d rot;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) rot(i, j) = r(i, j);
  Pose pose;
  pose.rotation = CheckedRotation(rot, files[need("R")].source, "R");
  pose.translation = Eigen::Vector3d(t[0], t[1], t[2]);
  return Assemble(first, second, pose, depth_first);
}

}  // namespace

PairFormat ParsePairFormat(const std::string& name, const std::string& option) {
  if (name == "kalibr") return PairFormat::kKalibr;
  if (name == "opencv-stereo") return PairFormat::kOpenCvStereo;
  throw InputError(option, "unknown format '" + name + "' (expected kalibr, opencv-stereo)");
}

std::string ToString(PairFormat format) {
  return format == PairFormat::kKalibr ? "kalibr" : "opencv-stereo";
}

std::optional<PairFormat> SniffPairFormat(const std::string& text) {
  auto has_key = [&](const std::string& key) {  // at the start of a line, YAML or XML
    for (size_t at = text.find(key); at != std::string::npos; at = text.find(key, at + 1)) {
      const bool line_start = at == 0 || text[at - 1] == '\n' || text[at - 1] == '<';
      const size_t after = at + key.size();
      if (line_start && after < text.size() &&
          (text[after] == ':' || text[after] == '>' || text[after] == ' ')) {
        return true;
      }
    }
    return false;
  };
  if (has_key("cam0") && text.find("intrinsics") != std::string::npos) return PairFormat::kKalibr;
  if (has_key("M1") || (has_key("R") && has_key("T"))) return PairFormat::kOpenCvStereo;
  return std::nullopt;
}

SensorPair ParseSensorPair(const std::vector<TextFile>& files, PairFormat format, bool depth_first,
                           int width, int height) {
  if (files.empty()) throw InputError("--import", "no file");
  if (format == PairFormat::kKalibr) {
    if (files.size() != 1) {
      throw InputError(files[1].source, "a Kalibr camchain is one file");
    }
    return ParseKalibr(files.front(), depth_first);
  }
  return ParseOpenCvStereo(files, depth_first, width, height);
}

SensorPair SensorPairFromCameras(const VirtualCamera& first, const VirtualCamera& second,
                                 bool depth_first) {
  const VirtualCamera& depth = depth_first ? first : second;
  const VirtualCamera& colour = depth_first ? second : first;
  SensorPair p;
  p.depth = depth.model;
  p.colour = colour.model;
  p.colour_from_depth = colour.ref_from_camera.Inverse() * depth.ref_from_camera;
  return p;
}

std::string FormatSensorPair(const SensorPair& pair, PairFormat format, bool depth_first,
                             const std::string& name) {
  const CameraModel& first = depth_first ? pair.depth : pair.colour;
  const CameraModel& second = depth_first ? pair.colour : pair.depth;
  const Pose second_from_first =
      depth_first ? pair.colour_from_depth : pair.colour_from_depth.Inverse();
  if (format == PairFormat::kKalibr) {
    const char* first_topic = depth_first ? "/depth/image_raw" : "/rgb/image_raw";
    const char* second_topic = depth_first ? "/rgb/image_raw" : "/depth/image_raw";
    const Intrinsics &a = pair.colour.intrinsics(), &b = pair.depth.intrinsics();
    const auto da = pair.colour.distortion().AsArray(), db = pair.depth.distortion().AsArray();
    const bool registered = a.fx == b.fx && a.fy == b.fy && a.cx == b.cx && a.cy == b.cy &&
                            a.skew == b.skew && a.width == b.width && a.height == b.height &&
                            da == db && pair.colour_from_depth.rotation.isIdentity(0) &&
                            pair.colour_from_depth.translation.isZero(0);
    std::string s = "cam0:\n" + KalibrCameraText(first, name, "/" + name + first_topic);
    if (registered) return s;
    s += "cam1:\n  T_cn_cnm1:\n";
    const Eigen::Matrix4d m = second_from_first.Matrix();
    for (int r = 0; r < 4; ++r) {
      s += "  - [";
      for (int c = 0; c < 4; ++c) s += (c ? ", " : "") + Num(m(r, c));
      s += "]\n";
    }
    s += "  cam_overlaps: [0]\n" + KalibrCameraText(second, name, "/" + name + second_topic);
    return s;
  }
  const Intrinsics &a = first.intrinsics(), &b = second.intrinsics();
  if (a.width != b.width || a.height != b.height) {
    throw InputError(name, "OpenCV's stereo files hold one image size; the sensors' differ (" +
                               std::to_string(a.width) + "x" + std::to_string(a.height) + ", " +
                               std::to_string(b.width) + "x" + std::to_string(b.height) + ")");
  }
  cv::FileStorage fs(".yaml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY);
  fs << "image_width" << a.width << "image_height" << a.height;
  auto write_camera = [&](const char* m_key, const char* d_key, const CameraModel& model) {
    const Intrinsics& k = model.intrinsics();
    const Distortion& d = model.distortion();
    fs << m_key << (cv::Mat1d(3, 3) << k.fx, k.skew, k.cx, 0, k.fy, k.cy, 0, 0, 1);
    fs << d_key << (cv::Mat1d(1, 5) << d.k1, d.k2, d.p1, d.p2, d.k3);
  };
  write_camera("M1", "D1", first);
  write_camera("M2", "D2", second);
  cv::Mat1d r(3, 3), t(3, 1);
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) r(i, j) = second_from_first.rotation(i, j);
    t(i, 0) = second_from_first.translation(i);
  }
  fs << "R" << r << "T" << t;
  return yaml_detail::Release(fs);
}

}  // namespace hdr3d

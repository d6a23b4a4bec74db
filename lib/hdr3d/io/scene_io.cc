#include "hdr3d/io/scene_io.h"

#include <Eigen/Geometry>
#include <map>

#include "hdr3d/io/yaml_detail.h"

namespace hdr3d {
using namespace yaml_detail;  // NOLINT: this file implements the format
using synth::Material;
using synth::Object;
using synth::Scene;

namespace {

constexpr double kDegree = 3.14159265358979323846 / 180.0;

bool Has(const cv::FileNode& node, const char* key) {
  if (!node.isMap()) return false;  // operator[] would throw cv::Exception (found by fuzzing)
  cv::FileNode n = node[key];
  return !n.empty() && !n.isNone();
}

Eigen::Vector3d Vec3(const NodeReader& r, const cv::FileNode& node, const char* key,
                     const std::string& path) {
  const std::vector<double> v = r.Numbers(node, key, path);
  if (v.size() != 3)
    throw InputError(r.source(), NodeReader::Join(path, key), "expected 3 numbers");
  return {v[0], v[1], v[2]};
}

Eigen::Vector3d OptionalVec3(const NodeReader& r, const cv::FileNode& node, const char* key,
                             const std::string& path, const Eigen::Vector3d& fallback) {
  return Has(node, key) ? Vec3(r, node, key, path) : fallback;
}

double Optional(const NodeReader& r, const cv::FileNode& node, const char* key,
                const std::string& path, double fallback) {
  return r.OptionalReal(node, key, path, fallback);
}

// R = Rz(rz) * Ry(ry) * Rx(rx): rotate about x, then y, then z (fixed axes), degrees.
Eigen::Matrix3d FromDegrees(const Eigen::Vector3d& deg) {
  return (Eigen::AngleAxisd(deg.z() * kDegree, Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(deg.y() * kDegree, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(deg.x() * kDegree, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

// A rotation whose z axis is `normal` (for planes and rectangles given by their normal).
Eigen::Matrix3d FromNormal(const Eigen::Vector3d& normal) {
  const Eigen::Vector3d z = normal.normalized();
  const Eigen::Vector3d helper =
      std::abs(z.y()) < 0.9 ? Eigen::Vector3d::UnitY() : Eigen::Vector3d::UnitX();
  const Eigen::Vector3d x = helper.cross(z).normalized();
  Eigen::Matrix3d r;
  r.col(0) = x;
  r.col(1) = z.cross(x);
  r.col(2) = z;
  return r;
}

void WriteVec(cv::FileStorage& fs, const char* key, const Eigen::Vector3d& v) {
  fs << key << "[:" << v.x() << v.y() << v.z() << "]";
}

const char* ShapeName(Object::Shape s) {
  switch (s) {
    case Object::Shape::kPlane:
      return "plane";
    case Object::Shape::kRectangle:
      return "rectangle";
    case Object::Shape::kBox:
      return "box";
    case Object::Shape::kSphere:
      return "sphere";
    case Object::Shape::kBoard:
      return "board";
  }
  return "?";
}

const char* TextureName(Material::Texture t) {
  switch (t) {
    case Material::Texture::kPlain:
      return "plain";
    case Material::Texture::kChecker:
      return "checker";
    case Material::Texture::kStripes:
      return "stripes";
  }
  return "?";
}

}  // namespace

Scene ParseSceneYaml(const std::string& text, const std::string& source) {
  cv::FileStorage fs = OpenForReading(text, source);
  NodeReader r(source);
  cv::FileNode root = CheckHeader(fs, r, "hdr3d-scene");
  Scene scene;
  scene.name = Has(root, "name") ? r.String(root, "name", "") : "";
  scene.ambient = OptionalVec3(r, root, "ambient", "", scene.ambient);
  scene.ambient_ir = Optional(r, root, "ambient_ir", "", scene.ambient_ir);

  std::map<std::string, int> material_index;
  cv::FileNode mats = r.Child(root, "materials", "");
  if (!mats.isSeq() || mats.size() == 0 || mats.size() > 1000) {
    throw InputError(source, "materials", "expected a list of 1..1000 materials");
  }
  int i = 0;
  for (const cv::FileNode& node : mats) {
    const std::string path = "materials[" + std::to_string(i++) + "]";
    Material m;
    m.name = r.String(node, "name", path);
    if (!material_index.emplace(m.name, static_cast<int>(scene.materials.size())).second) {
      throw InputError(source, path + ".name", "duplicate material name '" + m.name + "'");
    }
    m.albedo = OptionalVec3(r, node, "albedo", path, m.albedo);
    m.ir_albedo = Optional(r, node, "ir_albedo", path, m.albedo.mean());
    m.albedo2 = OptionalVec3(r, node, "albedo2", path, m.albedo2);
    m.ir_albedo2 = Optional(r, node, "ir_albedo2", path, m.albedo2.mean());
    const std::string texture = Has(node, "texture") ? r.String(node, "texture", path) : "plain";
    if (texture == "plain") {
      m.texture = Material::Texture::kPlain;
    } else if (texture == "checker") {
      m.texture = Material::Texture::kChecker;
    } else if (texture == "stripes") {
      m.texture = Material::Texture::kStripes;
    } else {
      throw InputError(source, path + ".texture",
                       "must be plain, checker or stripes, got '" + texture + "'");
    }
    m.texture_period_m = Optional(r, node, "texture_period_m", path, m.texture_period_m);
    m.emission = OptionalVec3(r, node, "emission", path, m.emission);
    m.ir_emission = Optional(r, node, "ir_emission", path, m.ir_emission);
    m.specular = Optional(r, node, "specular", path, m.specular);
    m.shininess = Optional(r, node, "shininess", path, m.shininess);
    scene.materials.push_back(m);
  }

  cv::FileNode objs = r.Child(root, "objects", "");
  if (!objs.isSeq() || objs.size() == 0 || objs.size() > 10000) {
    throw InputError(source, "objects", "expected a list of 1..10000 objects");
  }
  i = 0;
  for (const cv::FileNode& node : objs) {
    const std::string path = "objects[" + std::to_string(i++) + "]";
    Object o;
    const std::string shape = r.String(node, "shape", path);
    if (shape == "plane") {
      o.shape = Object::Shape::kPlane;
    } else if (shape == "rectangle") {
      o.shape = Object::Shape::kRectangle;
    } else if (shape == "box") {
      o.shape = Object::Shape::kBox;
    } else if (shape == "sphere") {
      o.shape = Object::Shape::kSphere;
    } else if (shape == "board") {
      o.shape = Object::Shape::kBoard;
    } else {
      throw InputError(source, path + ".shape",
                       "must be plane, rectangle, box, sphere or board, got '" + shape + "'");
    }
    const std::string material = r.String(node, "material", path);
    auto it = material_index.find(material);
    if (it == material_index.end()) {
      throw InputError(source, path + ".material", "no material named '" + material + "'");
    }
    o.material = it->second;
    o.centre = Vec3(r, node, "centre", path);
    if (Has(node, "normal")) {
      if (Has(node, "rotation_deg")) {
        throw InputError(source, path, "give either normal or rotation_deg, not both");
      }
      const Eigen::Vector3d n = Vec3(r, node, "normal", path);
      if (!(n.norm() > 0)) throw InputError(source, path + ".normal", "must not be zero");
      o.rotation = FromNormal(n);
    } else {
      o.rotation = FromDegrees(OptionalVec3(r, node, "rotation_deg", path, {0, 0, 0}));
    }
    if (o.shape == Object::Shape::kRectangle) {
      const std::vector<double> size = r.Numbers(node, "size_m", path);
      if (size.size() != 2) throw InputError(source, path + ".size_m", "expected [width, height]");
      o.half_size = {size[0] / 2, size[1] / 2, 1};
    } else if (o.shape == Object::Shape::kBox) {
      o.half_size = Vec3(r, node, "size_m", path) / 2;
    } else if (o.shape == Object::Shape::kSphere) {
      o.radius = r.Real(node, "radius_m", path);
    } else if (o.shape == Object::Shape::kBoard) {
      o.board.cols = r.Int(node, "cols", path);
      o.board.rows = r.Int(node, "rows", path);
      o.board.square_m = r.Real(node, "square_m", path);
    }
    scene.objects.push_back(o);
  }

  if (Has(root, "lights")) {
    cv::FileNode lights = root["lights"];
    if (!lights.isSeq()) throw InputError(source, "lights", "expected a list");
    i = 0;
    for (const cv::FileNode& node : lights) {
      const std::string path = "lights[" + std::to_string(i++) + "]";
      synth::PointLight l;
      l.position = Vec3(r, node, "position", path);
      l.intensity = Vec3(r, node, "intensity", path);
      l.ir_intensity = Optional(r, node, "ir_intensity", path, 0.0);
      scene.lights.push_back(l);
    }
  }

  if (Has(root, "sensor")) {
    cv::FileNode node = root["sensor"];
    const std::string path = "sensor";
    if (!node.isMap()) throw InputError(source, path, "expected a mapping");
    synth::SensorModel& s = scene.sensor;
    if (Has(node, "colour_bits")) s.colour_bits = r.Int(node, "colour_bits", path);
    synth::ColourCurve& curve = s.colour_curve;
    curve.gamma = OptionalVec3(r, node, "colour_gamma", path, curve.gamma);
    if (Has(node, "colour_response")) {
      const cv::FileNode cr = node["colour_response"];
      const std::string crp = "sensor.colour_response";
      if (!cr.isMap()) throw InputError(source, crp, "expected a mapping");
      curve.model =
          synth::ParseColourCurveModel(r.String(cr, "model", crp), source, crp + ".model");
      curve.gamma = OptionalVec3(r, cr, "gamma", crp, curve.gamma);
      curve.a = OptionalVec3(r, cr, "a", crp, curve.a);
      curve.b = OptionalVec3(r, cr, "b", crp, curve.b);
      curve.c = OptionalVec3(r, cr, "c", crp, curve.c);
      curve.h1 = OptionalVec3(r, cr, "h1", crp, curve.h1);
      curve.h2 = OptionalVec3(r, cr, "h2", crp, curve.h2);
      curve.h3 = OptionalVec3(r, cr, "h3", crp, curve.h3);
    }
    s.full_well_e = Optional(r, node, "full_well_e", path, s.full_well_e);
    s.read_noise_e = Optional(r, node, "read_noise_e", path, s.read_noise_e);
    s.ir_full_well_e = Optional(r, node, "ir_full_well_e", path, s.ir_full_well_e);
    s.ir_read_noise_e = Optional(r, node, "ir_read_noise_e", path, s.ir_read_noise_e);
    s.ir_dark_threshold = Optional(r, node, "ir_dark_threshold", path, s.ir_dark_threshold);
    s.ir_min_contrast = Optional(r, node, "ir_min_contrast", path, s.ir_min_contrast);
    s.ir_glare = Optional(r, node, "ir_glare", path, s.ir_glare);
    s.ir_glare_sigma_px = Optional(r, node, "ir_glare_sigma_px", path, s.ir_glare_sigma_px);
    s.grazing_limit_deg = Optional(r, node, "grazing_limit_deg", path, s.grazing_limit_deg);
    s.projector_power = Optional(r, node, "projector_power", path, s.projector_power);
    s.projector_offset_m = OptionalVec3(r, node, "projector_offset_m", path, s.projector_offset_m);
    s.disparity_noise = Optional(r, node, "disparity_noise", path, s.disparity_noise);
    s.metric_noise_at_1m_m =
        Optional(r, node, "metric_noise_at_1m_m", path, s.metric_noise_at_1m_m);
    if (Has(node, "depth")) s.depth_model = ReadDepthModelFields(r, node["depth"], "sensor.depth");
  }
  scene.Validate(source);
  return scene;
}

Scene ReadSceneYaml(const std::string& path) { return ReadYamlFile<Scene>(path, ParseSceneYaml); }

std::string FormatSceneYaml(const Scene& scene) {
  scene.Validate("scene");
  cv::FileStorage fs = OpenForWriting("hdr3d-scene");
  if (!scene.name.empty()) fs << "name" << SafeString(scene.name, "name");
  WriteVec(fs, "ambient", scene.ambient);
  fs << "ambient_ir" << scene.ambient_ir;
  fs << "materials"
     << "[";
  for (const Material& m : scene.materials) {
    fs << "{";
    fs << "name" << SafeString(m.name, "materials.name");
    WriteVec(fs, "albedo", m.albedo);
    fs << "ir_albedo" << m.ir_albedo;
    fs << "texture" << TextureName(m.texture);
    WriteVec(fs, "albedo2", m.albedo2);
    fs << "ir_albedo2" << m.ir_albedo2 << "texture_period_m" << m.texture_period_m;
    WriteVec(fs, "emission", m.emission);
    fs << "ir_emission" << m.ir_emission << "specular" << m.specular << "shininess" << m.shininess;
    fs << "}";
  }
  fs << "]";
  fs << "objects"
     << "[";
  for (const Object& o : scene.objects) {
    fs << "{";
    fs << "shape" << ShapeName(o.shape);
    fs << "material" << scene.materials[o.material].name;
    WriteVec(fs, "centre", o.centre);
    // Every rotation is written as degrees (R = Rz Ry Rx); it reads back to ~1e-15.
    const Eigen::Vector3d zyx = o.rotation.eulerAngles(2, 1, 0) / kDegree;
    WriteVec(fs, "rotation_deg", {zyx[2], zyx[1], zyx[0]});
    if (o.shape == Object::Shape::kRectangle) {
      fs << "size_m"
         << "[:" << 2 * o.half_size.x() << 2 * o.half_size.y() << "]";
    } else if (o.shape == Object::Shape::kBox) {
      WriteVec(fs, "size_m", 2 * o.half_size);
    } else if (o.shape == Object::Shape::kSphere) {
      fs << "radius_m" << o.radius;
    } else if (o.shape == Object::Shape::kBoard) {
      fs << "cols" << o.board.cols << "rows" << o.board.rows << "square_m" << o.board.square_m;
    }
    fs << "}";
  }
  fs << "]";
  fs << "lights"
     << "[";
  for (const synth::PointLight& l : scene.lights) {
    fs << "{";
    WriteVec(fs, "position", l.position);
    WriteVec(fs, "intensity", l.intensity);
    fs << "ir_intensity" << l.ir_intensity;
    fs << "}";
  }
  fs << "]";
  const synth::SensorModel& s = scene.sensor;
  fs << "sensor"
     << "{";
  fs << "colour_bits" << s.colour_bits;
  const synth::ColourCurve& curve = s.colour_curve;
  WriteVec(fs, "colour_gamma", curve.gamma);
  fs << "colour_response"
     << "{";
  fs << "model" << synth::ToString(curve.model);
  WriteVec(fs, "gamma", curve.gamma);
  WriteVec(fs, "a", curve.a);
  WriteVec(fs, "b", curve.b);
  WriteVec(fs, "c", curve.c);
  WriteVec(fs, "h1", curve.h1);
  WriteVec(fs, "h2", curve.h2);
  WriteVec(fs, "h3", curve.h3);
  fs << "}";
  fs << "full_well_e" << s.full_well_e << "read_noise_e" << s.read_noise_e;
  fs << "ir_full_well_e" << s.ir_full_well_e << "ir_read_noise_e" << s.ir_read_noise_e;
  fs << "ir_dark_threshold" << s.ir_dark_threshold << "ir_min_contrast" << s.ir_min_contrast;
  fs << "ir_glare" << s.ir_glare << "ir_glare_sigma_px" << s.ir_glare_sigma_px;
  fs << "grazing_limit_deg" << s.grazing_limit_deg << "projector_power" << s.projector_power;
  WriteVec(fs, "projector_offset_m", s.projector_offset_m);
  fs << "disparity_noise" << s.disparity_noise << "metric_noise_at_1m_m" << s.metric_noise_at_1m_m;
  fs << "depth"
     << "{";
  WriteDepthModelFields(fs, s.depth_model);
  fs << "}";
  fs << "}";
  return Release(fs);
}

void WriteSceneYaml(const std::string& path, const Scene& scene) {
  WriteFileAtomically(path, FormatSceneYaml(scene));
}

void WriteBoardsYaml(const std::string& path, const BoardViews& views) {
  cv::FileStorage fs = OpenForWriting("hdr3d-boards");
  fs << "board"
     << "{"
     << "cols" << views.board.cols << "rows" << views.board.rows << "square_m"
     << views.board.square_m << "}";
  fs << "views"
     << "[";
  for (const Pose& pose : views.ref_from_board) {
    fs << "{";
    WritePose(fs, "ref_from_board", pose);
    fs << "}";
  }
  fs << "]";
  WriteFileAtomically(path, Release(fs));
}

BoardViews ReadBoardsYaml(const std::string& path) {
  const std::string text = ReadFileBytes(path, size_t{64} << 20);
  cv::FileStorage fs = OpenForReading(text, path);
  NodeReader r(path);
  cv::FileNode root = CheckHeader(fs, r, "hdr3d-boards");
  BoardViews views;
  cv::FileNode b = r.Child(root, "board", "");
  views.board.cols = r.Int(b, "cols", "board");
  views.board.rows = r.Int(b, "rows", "board");
  views.board.square_m = r.Real(b, "square_m", "board");
  if (views.board.cols < 2 || views.board.rows < 2 || !(views.board.square_m > 0)) {
    throw InputError(path, "board", "needs >= 2x2 inner corners and square_m > 0");
  }
  cv::FileNode list = r.Child(root, "views", "");
  if (!list.isSeq()) throw InputError(path, "views", "expected a list");
  int i = 0;
  for (const cv::FileNode& node : list) {
    views.ref_from_board.push_back(
        ReadPose(r, node, "ref_from_board", "views[" + std::to_string(i++) + "]"));
  }
  return views;
}

}  // namespace hdr3d

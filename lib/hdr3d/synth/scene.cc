#include "hdr3d/synth/scene.h"

#include <Eigen/LU>
#include <cmath>
#include <limits>

#include "hdr3d/core/error.h"

namespace hdr3d::synth {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Extent of a board in its local x-y plane, margin included.
void BoardExtent(const Board& b, double* x0, double* x1, double* y0, double* y1) {
  *x0 = -2 * b.square_m;
  *x1 = (b.cols + 1) * b.square_m;
  *y0 = -2 * b.square_m;
  *y1 = (b.rows + 1) * b.square_m;
}

bool IntersectPlane(const Object& o, const Eigen::Vector3d& origin, const Eigen::Vector3d& dir,
                    Hit* hit) {
  const Eigen::Vector3d n = o.rotation.col(2);
  const double denom = n.dot(dir);
  if (std::abs(denom) < 1e-12) return false;
  const double t = n.dot(o.centre - origin) / denom;
  const Eigen::Vector3d p = origin + t * dir;
  const Eigen::Vector3d d = p - o.centre;
  hit->t = t;
  hit->point = p;
  hit->normal = denom > 0 ? Eigen::Vector3d(-n) : n;
  hit->local = {o.rotation.col(0).dot(d), o.rotation.col(1).dot(d)};
  return true;
}

bool IntersectBox(const Object& o, const Eigen::Vector3d& origin, const Eigen::Vector3d& dir,
                  Hit* hit) {
  const Eigen::Vector3d ol = o.rotation.transpose() * (origin - o.centre);
  const Eigen::Vector3d dl = o.rotation.transpose() * dir;
  double t_near = -std::numeric_limits<double>::infinity();
  double t_far = std::numeric_limits<double>::infinity();
  int axis_near = 0, axis_far = 0;
  for (int a = 0; a < 3; ++a) {
    if (std::abs(dl[a]) < 1e-15) {
      if (std::abs(ol[a]) > o.half_size[a]) return false;
      continue;
    }
    double t1 = (-o.half_size[a] - ol[a]) / dl[a];
    double t2 = (o.half_size[a] - ol[a]) / dl[a];
    if (t1 > t2) std::swap(t1, t2);
    if (t1 > t_near) {
      t_near = t1;
      axis_near = a;
    }
    if (t2 < t_far) {
      t_far = t2;
      axis_far = a;
    }
    if (t_near > t_far) return false;
  }
  // From outside the nearer face counts; from inside (a room) the farther one.
  const bool inside = t_near < 0;
  const double t = inside ? t_far : t_near;
  const int axis = inside ? axis_far : axis_near;
  const Eigen::Vector3d pl = ol + t * dl;
  Eigen::Vector3d nl = Eigen::Vector3d::Zero();
  nl[axis] = pl[axis] > 0 ? 1 : -1;
  if (inside) nl = -nl;
  hit->t = t;
  hit->point = origin + t * dir;
  hit->normal = o.rotation * nl;
  const int u = (axis + 1) % 3, v = (axis + 2) % 3;
  hit->local = {pl[u], pl[v]};
  return true;
}

bool IntersectSphere(const Object& o, const Eigen::Vector3d& origin, const Eigen::Vector3d& dir,
                     double t_min, Hit* hit) {
  const Eigen::Vector3d oc = origin - o.centre;
  const double b = oc.dot(dir);
  const double c = oc.squaredNorm() - o.radius * o.radius;
  const double disc = b * b - c;
  if (disc < 0) return false;
  const double s = std::sqrt(disc);
  double t = -b - s;
  if (t <= t_min) t = -b + s;
  hit->t = t;
  hit->point = origin + t * dir;
  Eigen::Vector3d n = (hit->point - o.centre) / o.radius;
  if (n.dot(dir) > 0) n = -n;
  hit->normal = n;
  const Eigen::Vector3d l = o.rotation.transpose() * (hit->point - o.centre);
  hit->local = {o.radius * std::atan2(l.y(), l.x()),
                o.radius * std::acos(std::clamp(l.z() / o.radius, -1.0, 1.0))};
  return true;
}

bool Parity(double a, double b) {
  return (static_cast<long long>(std::floor(a)) + static_cast<long long>(std::floor(b))) % 2 != 0;
}

}  // namespace

bool Scene::Intersect(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction, double t_min,
                      double t_max, Hit* hit) const {
  bool found = false;
  Hit h;
  for (size_t i = 0; i < objects.size(); ++i) {
    const Object& o = objects[i];
    bool ok = false;
    switch (o.shape) {
      case Object::Shape::kPlane:
        ok = IntersectPlane(o, origin, direction, &h);
        break;
      case Object::Shape::kRectangle:
        ok = IntersectPlane(o, origin, direction, &h) && std::abs(h.local.x()) <= o.half_size.x() &&
             std::abs(h.local.y()) <= o.half_size.y();
        break;
      case Object::Shape::kBoard: {
        double x0, x1, y0, y1;
        BoardExtent(o.board, &x0, &x1, &y0, &y1);
        ok = IntersectPlane(o, origin, direction, &h) && h.local.x() >= x0 && h.local.x() <= x1 &&
             h.local.y() >= y0 && h.local.y() <= y1;
        break;
      }
      case Object::Shape::kBox:
        ok = IntersectBox(o, origin, direction, &h);
        break;
      case Object::Shape::kSphere:
        ok = IntersectSphere(o, origin, direction, t_min, &h);
        break;
    }
    if (ok && h.t > t_min && h.t < t_max) {
      t_max = h.t;
      h.object = static_cast<int>(i);
      *hit = h;
      found = true;
    }
  }
  return found;
}

bool Scene::Occluded(const Eigen::Vector3d& from, const Eigen::Vector3d& to) const {
  const Eigen::Vector3d d = to - from;
  const double length = d.norm();
  if (length < 1e-9) return false;
  const Eigen::Vector3d dir = d / length;
  Hit h;
  // Every non-emissive object along the segment (end points excluded) casts a shadow; light
  // sources (bulbs, windows) do not.
  double t_min = 1e-6 * std::max(1.0, length), t_max = length - 1e-6 * std::max(1.0, length);
  while (Intersect(from, dir, t_min, t_max, &h)) {
    const Material& m = materials[objects[h.object].material];
    if (m.emission.maxCoeff() <= 0 && m.ir_emission <= 0) return true;
    t_min = h.t + 1e-9;
  }
  return false;
}

bool Scene::SecondAlbedo(const Hit& hit) const {
  const Object& o = objects[hit.object];
  const Material& m = materials[o.material];
  if (o.shape == Object::Shape::kBoard) {
    const Board& b = o.board;
    const double x = hit.local.x(), y = hit.local.y();
    const bool in_pattern = x >= -b.square_m && x <= b.cols * b.square_m && y >= -b.square_m &&
                            y <= b.rows * b.square_m;
    return in_pattern && !Parity(x / b.square_m, y / b.square_m);
  }
  switch (m.texture) {
    case Material::Texture::kPlain:
      return false;
    case Material::Texture::kChecker:
      return Parity(hit.local.x() / m.texture_period_m, hit.local.y() / m.texture_period_m);
    case Material::Texture::kStripes:
      return Parity(hit.local.x() / m.texture_period_m, 0);
  }
  return false;
}

Eigen::Vector3d Scene::Albedo(const Hit& hit) const {
  const Material& m = materials[objects[hit.object].material];
  return SecondAlbedo(hit) ? m.albedo2 : m.albedo;
}

double Scene::IrAlbedo(const Hit& hit) const {
  const Material& m = materials[objects[hit.object].material];
  return SecondAlbedo(hit) ? m.ir_albedo2 : m.ir_albedo;
}

Eigen::Vector3d Scene::Radiance(const Hit& hit, const Eigen::Vector3d& eye) const {
  const Material& m = materials[objects[hit.object].material];
  if (m.emission.maxCoeff() > 0) return m.emission;
  const Eigen::Vector3d albedo = Albedo(hit);
  Eigen::Vector3d irradiance = ambient;
  Eigen::Vector3d highlight = Eigen::Vector3d::Zero();
  const Eigen::Vector3d to_eye = (eye - hit.point).normalized();
  const Eigen::Vector3d lift = hit.point + 1e-7 * hit.normal;
  for (const PointLight& light : lights) {
    const Eigen::Vector3d d = light.position - hit.point;
    const double d2 = d.squaredNorm();
    const Eigen::Vector3d l = d / std::sqrt(d2);
    const double cos_theta = hit.normal.dot(l);
    if (cos_theta <= 0 || Occluded(lift, light.position)) continue;
    irradiance += light.intensity * (cos_theta / (kPi * d2));
    if (m.specular > 0) {
      const Eigen::Vector3d h = (l + to_eye).normalized();
      highlight += light.intensity *
                   (m.specular * std::pow(std::max(0.0, hit.normal.dot(h)), m.shininess) / d2);
    }
  }
  return albedo.cwiseProduct(irradiance) + highlight;
}

double Scene::AmbientIr(const Hit& hit) const {
  const Material& m = materials[objects[hit.object].material];
  if (m.ir_emission > 0 || m.emission.maxCoeff() > 0) return m.ir_emission;
  double irradiance = ambient_ir;
  const Eigen::Vector3d lift = hit.point + 1e-7 * hit.normal;
  for (const PointLight& light : lights) {
    if (light.ir_intensity <= 0) continue;
    const Eigen::Vector3d d = light.position - hit.point;
    const double d2 = d.squaredNorm();
    const double cos_theta = hit.normal.dot(d) / std::sqrt(d2);
    if (cos_theta <= 0 || Occluded(lift, light.position)) continue;
    irradiance += light.ir_intensity * cos_theta / (kPi * d2);
  }
  return IrAlbedo(hit) * irradiance;
}

double Scene::DistanceToSurface(const Eigen::Vector3d& p) const {
  double best = std::numeric_limits<double>::infinity();
  for (const Object& o : objects) {
    const Eigen::Vector3d l = o.rotation.transpose() * (p - o.centre);
    double d = 0;
    switch (o.shape) {
      case Object::Shape::kPlane:
        d = std::abs(l.z());
        break;
      case Object::Shape::kRectangle: {
        const double dx = std::max(0.0, std::abs(l.x()) - o.half_size.x());
        const double dy = std::max(0.0, std::abs(l.y()) - o.half_size.y());
        d = std::sqrt(dx * dx + dy * dy + l.z() * l.z());
        break;
      }
      case Object::Shape::kBoard: {
        double x0, x1, y0, y1;
        BoardExtent(o.board, &x0, &x1, &y0, &y1);
        const double dx = std::max({0.0, x0 - l.x(), l.x() - x1});
        const double dy = std::max({0.0, y0 - l.y(), l.y() - y1});
        d = std::sqrt(dx * dx + dy * dy + l.z() * l.z());
        break;
      }
      case Object::Shape::kBox: {
        const Eigen::Vector3d q = l.cwiseAbs() - o.half_size;
        const double outside = q.cwiseMax(0.0).norm();
        const double inside = std::min(q.maxCoeff(), 0.0);
        d = std::abs(outside + inside);
        break;
      }
      case Object::Shape::kSphere:
        d = std::abs(l.norm() - o.radius);
        break;
    }
    best = std::min(best, d);
  }
  return best;
}

void Scene::Validate(const std::string& source) const {
  if (objects.empty()) throw InputError(source, "objects", "a scene needs at least one object");
  if (materials.empty()) throw InputError(source, "materials", "a scene needs a material");
  for (size_t i = 0; i < materials.size(); ++i) {
    const Material& m = materials[i];
    const std::string f = "materials[" + std::to_string(i) + "]";
    if (!m.albedo.allFinite() || !m.albedo2.allFinite() || m.albedo.minCoeff() < 0 ||
        m.albedo2.minCoeff() < 0 || m.albedo.maxCoeff() > 1 || m.albedo2.maxCoeff() > 1) {
      throw InputError(source, f + ".albedo", "must be finite and in 0..1");
    }
    if (!(m.ir_albedo >= 0 && m.ir_albedo <= 1 && m.ir_albedo2 >= 0 && m.ir_albedo2 <= 1)) {
      throw InputError(source, f + ".ir_albedo", "must be in 0..1");
    }
    if (!m.emission.allFinite() || m.emission.minCoeff() < 0 || !(m.ir_emission >= 0) ||
        !std::isfinite(m.ir_emission)) {
      throw InputError(source, f + ".emission", "must be finite and >= 0");
    }
    if (!(m.texture_period_m > 0) || !std::isfinite(m.texture_period_m)) {
      throw InputError(source, f + ".texture_period_m", "must be > 0");
    }
    if (!(m.specular >= 0) || !(m.shininess > 0)) {
      throw InputError(source, f + ".specular", "specular must be >= 0 and shininess > 0");
    }
  }
  for (size_t i = 0; i < objects.size(); ++i) {
    const Object& o = objects[i];
    const std::string f = "objects[" + std::to_string(i) + "]";
    if (o.material < 0 || o.material >= static_cast<int>(materials.size())) {
      throw InputError(source, f + ".material", "names no material");
    }
    if (!o.centre.allFinite()) throw InputError(source, f + ".centre", "must be finite");
    const Eigen::Matrix3d rtr = o.rotation.transpose() * o.rotation;
    if (!o.rotation.allFinite() ||
        (rtr - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-6 ||
        std::abs(o.rotation.determinant() - 1) > 1e-6) {
      throw InputError(source, f + ".rotation", "is not a rotation");
    }
    if (!o.half_size.allFinite() || o.half_size.minCoeff() <= 0) {
      throw InputError(source, f + ".size", "must be > 0");
    }
    if (!(o.radius > 0) || !std::isfinite(o.radius)) {
      throw InputError(source, f + ".radius", "must be > 0");
    }
    if (o.shape == Object::Shape::kBoard &&
        (o.board.cols < 2 || o.board.rows < 2 || !(o.board.square_m > 0))) {
      throw InputError(source, f + ".board", "needs >= 2x2 inner corners and square_m > 0");
    }
  }
  for (size_t i = 0; i < lights.size(); ++i) {
    const PointLight& l = lights[i];
    if (!l.position.allFinite() || !l.intensity.allFinite() || l.intensity.minCoeff() < 0 ||
        !(l.ir_intensity >= 0)) {
      throw InputError(source, "lights[" + std::to_string(i) + "]",
                       "position must be finite and intensities >= 0");
    }
  }
  if (!ambient.allFinite() || ambient.minCoeff() < 0 || !(ambient_ir >= 0)) {
    throw InputError(source, "ambient", "must be finite and >= 0");
  }
  const SensorModel& s = sensor;
  if (s.colour_bits != 8 && s.colour_bits != 10 && s.colour_bits != 12 && s.colour_bits != 16) {
    throw InputError(source, "sensor.colour_bits", "must be 8, 10, 12 or 16");
  }
  s.colour_curve.Validate(source, "sensor.colour_response");
  if (!(s.full_well_e > 0) || !(s.read_noise_e >= 0) || !(s.ir_full_well_e > 0) ||
      !(s.ir_read_noise_e >= 0)) {
    throw InputError(source, "sensor.full_well_e", "full wells must be > 0, read noise >= 0");
  }
  if (!(s.ir_dark_threshold >= 0 && s.ir_dark_threshold < 1) ||
      !(s.ir_min_contrast >= 0 && s.ir_min_contrast < 1)) {
    throw InputError(source, "sensor.ir_dark_threshold",
                     "ir_dark_threshold and ir_min_contrast must be in [0, 1)");
  }
  if (!(s.grazing_limit_deg > 0 && s.grazing_limit_deg <= 90)) {
    throw InputError(source, "sensor.grazing_limit_deg", "must be in (0, 90]");
  }
  if (!(s.projector_power > 0) || !std::isfinite(s.projector_power) ||
      !s.projector_offset_m.allFinite()) {
    throw InputError(source, "sensor.projector_power", "must be > 0 (offset finite)");
  }
  if (!(s.ir_glare >= 0) || !(s.ir_glare_sigma_px > 0) || !std::isfinite(s.ir_glare)) {
    throw InputError(source, "sensor.ir_glare", "must be >= 0 (sigma > 0)");
  }
  if (!(s.disparity_noise >= 0) || !(s.metric_noise_at_1m_m >= 0)) {
    throw InputError(source, "sensor.disparity_noise", "noise must be >= 0");
  }
  try {
    s.depth_model.Validate("");
  } catch (const Error& e) {
    throw InputError(source, "sensor.depth." + e.field(), e.reason());
  }
}

}  // namespace hdr3d::synth

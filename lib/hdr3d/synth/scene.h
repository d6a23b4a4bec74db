#pragma once
// Analytic 3D scenes for ground-truth testing (hdr3d-synth): planes, rectangles, boxes, spheres
// and checkerboards with diffuse, textured, emissive and shiny materials, lit by point lights.
//
// Units: positions in metres in the rig's reference frame; radiance in relative units (a white
// diffuse wall lit by the default ambient light has radiance ~0.3); point light intensities in
// radiance * m^2 (a surface of albedo a at distance d, facing the light, gets a/pi * I / d^2).

#include <Eigen/Core>
#include <string>
#include <vector>

#include "hdr3d/depth/depth_model.h"
#include "hdr3d/synth/colour_curve.h"

namespace hdr3d::synth {

struct Material {
  std::string name;
  Eigen::Vector3d albedo{0.5, 0.5, 0.5};  // diffuse reflectance, linear R G B, 0..1
  double ir_albedo = 0.5;                 // reflectance at the IR projector's wavelength
  enum class Texture { kPlain, kChecker, kStripes };
  Texture texture = Texture::kPlain;
  Eigen::Vector3d albedo2{0.1, 0.1, 0.1};  // second colour of a checker or stripe texture
  double ir_albedo2 = 0.1;
  double texture_period_m = 0.2;      // size of one checker square / stripe
  Eigen::Vector3d emission{0, 0, 0};  // emitted radiance, R G B (a bulb, a sunlit window)
  double ir_emission = 0;             // emitted IR radiance (bulb filament, sunlight)
  double specular = 0;                // Blinn-Phong weight: > 0 makes the surface shiny
  double shininess = 60;              // Blinn-Phong exponent
};

// A checkerboard target: `cols` x `rows` inner corners, squares of `square_m`, drawn in the
// object's local x-y plane with the first inner corner at local (0, 0), x along the columns,
// y along the rows, and a white margin of one square around the pattern. The board's front
// faces local -z (towards a camera looking along +z).
struct Board {
  int cols = 9, rows = 6;
  double square_m = 0.025;
};

struct Object {
  enum class Shape { kPlane, kRectangle, kBox, kSphere, kBoard };
  Shape shape = Shape::kPlane;
  int material = 0;
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();  // a point on the plane; box/sphere centre;
                                                     // board: position of the first inner corner
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();  // local axes as columns; a plane or
                                                           // rectangle has normal = local z
  Eigen::Vector3d half_size = Eigen::Vector3d::Ones();     // rectangle: x, y; box: x, y, z
  double radius = 0.5;                                     // sphere
  Board board;
};

struct PointLight {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Vector3d intensity{1, 1, 1};  // R G B
  double ir_intensity = 0;             // IR part (incandescent bulbs and the sun have much)
};

// The sensors all cameras of the rig share.
struct SensorModel {
  int colour_bits = 8;
  ColourCurve colour_curve;   // the colour response f (colour_curve.h); a gamma of 2.2 by default
  double full_well_e = 6000;  // electrons at saturation (shot noise)
  double read_noise_e = 3;    // read noise, electrons RMS
  double ir_full_well_e = 4000;
  double ir_read_noise_e = 3;
  double ir_dark_threshold = 0.03;  // pattern signal below this (fraction of full scale): no depth
  double ir_min_contrast = 0.08;    // pattern / (pattern + ambient IR) below this: washed out
  double ir_glare = 0.1;            // fraction of each pixel's ambient IR scattered into a halo
  double ir_glare_sigma_px =
      20;  // (lens glare / blooming: why a bulb blinds the pattern around it)
  double grazing_limit_deg = 78;  // surfaces seen more obliquely than this give no depth
  double projector_power = 4.0;   // pattern irradiance at 1 m on a facing surface, full scale
  Eigen::Vector3d projector_offset_m{0.075, 0, 0};  // projector position in the depth frame
  DepthModel depth_model = DepthModel::KinectDisparity();
  double disparity_noise = 0.35;         // disparity codes RMS (disparity encoding)
  double metric_noise_at_1m_m = 0.0015;  // metres RMS at 1 m, grows with Z^2 (metric encoding)
};

struct Hit {
  double t = 0;                   // ray parameter (distance along a unit direction)
  Eigen::Vector3d point, normal;  // normal faces the ray origin
  Eigen::Vector2d local{0, 0};    // surface coordinates in metres (for textures)
  int object = -1;
};

class Scene {
 public:
  std::string name;
  std::vector<Material> materials;
  std::vector<Object> objects;
  std::vector<PointLight> lights;
  Eigen::Vector3d ambient{0.3, 0.3, 0.3};  // radiance of the diffuse ambient light, R G B
  double ambient_ir = 0.02;                // ambient IR irradiance, fraction of full scale
  SensorModel sensor;

  // Nearest intersection with t in (t_min, t_max) of the ray origin + t * direction (unit).
  bool Intersect(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction, double t_min,
                 double t_max, Hit* hit) const;
  // True when the segment from `from` to `to` is blocked by a non-emissive object.
  bool Occluded(const Eigen::Vector3d& from, const Eigen::Vector3d& to) const;

  // Radiance (R G B) leaving the hit point towards `eye` (ambient + lights with shadows +
  // emission + specular highlights).
  Eigen::Vector3d Radiance(const Hit& hit, const Eigen::Vector3d& eye) const;
  // IR reflectance at the hit, and the ambient IR radiance it sends towards a sensor (ambient IR,
  // IR of point lights with shadows, IR emission). Relative to the sensor's full scale at k = 1.
  double IrAlbedo(const Hit& hit) const;
  double AmbientIr(const Hit& hit) const;

  // Distance from `p` to the nearest surface (exact for every shape; used by tests and scoring).
  double DistanceToSurface(const Eigen::Vector3d& p) const;

  // Throws InputError naming `source`: no objects, a material index out of range, non-finite
  // values, non-positive sizes, non-rotations, negative albedo or emission.
  void Validate(const std::string& source) const;

 private:
  // True where the texture (or the board pattern) shows the material's second albedo.
  bool SecondAlbedo(const Hit& hit) const;
  Eigen::Vector3d Albedo(const Hit& hit) const;
};

}  // namespace hdr3d::synth

#include "hdr3d/capture/nominal_rig.h"

#include <cmath>

namespace hdr3d::capture {

CameraModel NominalCameraModel(int width, int height, float horizontal_fov_rad,
                               float vertical_fov_rad) {
  Intrinsics k;
  k.width = width;
  k.height = height;
  const double h = horizontal_fov_rad > 0.1f ? horizontal_fov_rad : 1.0226;
  const double v = vertical_fov_rad > 0.1f ? vertical_fov_rad : 0.7938;
  k.fx = width / (2 * std::tan(h / 2));
  k.fy = height / (2 * std::tan(v / 2));
  k.cx = (width - 1) / 2.0;
  k.cy = (height - 1) / 2.0;
  return CameraModel(k, Distortion());
}

DepthModel StreamDepthModel(double units_per_metre, int min_code, int max_code) {
  DepthModel model = DepthModel::MetricMillimetres();
  model.units_per_metre = units_per_metre;
  model.r_min_m = min_code > 0 ? min_code / model.units_per_metre : 0.0;
  model.r_max_m = max_code > min_code ? max_code / model.units_per_metre : 10.0;
  return model;
}

}  // namespace hdr3d::capture

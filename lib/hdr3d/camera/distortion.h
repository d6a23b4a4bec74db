#pragma once
// The Brown-Conrady lens distortion polynomial (OpenCV's model and coefficient order k1 k2 p1 p2
// k3; docs/formats.md), written once for every scalar type: double (CameraModel), float (the
// renderer's projection) and Ceres' automatic-differentiation jets (calibration).

namespace hdr3d {

// Distorts the ideal normalised coordinates (x, y) (X/Z, Y/Z in the sensor's frame) into (*xd,
// *yd). Optionally returns r^2 = x^2 + y^2 and the radial factor 1 + k1 r^2 + k2 r^4 + k3 r^6.
template <class T>
inline void BrownDistort(const T& x, const T& y, const T& k1, const T& k2, const T& p1, const T& p2,
                         const T& k3, T* xd, T* yd, T* r2_out = nullptr, T* radial_out = nullptr) {
  const T r2 = x * x + y * y;
  const T radial = T(1) + r2 * (k1 + r2 * (k2 + r2 * k3));
  *xd = x * radial + T(2) * p1 * x * y + p2 * (r2 + T(2) * x * x);
  *yd = y * radial + p1 * (r2 + T(2) * y * y) + T(2) * p2 * x * y;
  if (r2_out) *r2_out = r2;
  if (radial_out) *radial_out = radial;
}

// The same polynomial with the tangential terms grouped through 2 x y once (one multiplication
// fewer per point), as FastProjector evaluates it in float in both its scalar and its vector
// form (so those two agree bit for bit). In float it can differ from BrownDistort by an ulp.
inline void BrownDistortGrouped(float x, float y, float k1, float k2, float p1, float p2, float k3,
                                float* xd, float* yd) {
  const float r2 = x * x + y * y;
  const float radial = 1 + r2 * (k1 + r2 * (k2 + r2 * k3));
  const float xy2 = 2 * x * y;
  *xd = x * radial + p1 * xy2 + p2 * (r2 + 2 * x * x);
  *yd = y * radial + p1 * (r2 + 2 * y * y) + p2 * xy2;
}

}  // namespace hdr3d

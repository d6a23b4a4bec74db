#pragma once
// Depth maps become 7-D points (paper §II-D): back-projection through the full calibrated depth
// model (eq. 4) and colour registration into one or several colour cameras of the rig (eq. 5, 9).

#include <cstdint>
#include <vector>

#include "hdr3d/camera/camera_model.h"
#include "hdr3d/camera/pose.h"
#include "hdr3d/cloud/point_cloud7.h"
#include "hdr3d/depth/depth_map.h"
#include "hdr3d/photometric/radiance_image.h"

namespace hdr3d {

// The ray (x, y, 1) through the centre of every pixel of one sensor, so that the point seen at
// depth Z is Z * ray: eq. 4 with the full model (fx, fy, skew, distortion). Undistortion is
// iterative (CameraModel::Unproject, tens of milliseconds per VGA sensor), so build this once per
// sensor and reuse it for every frame. Pixels where undistortion does not converge hold NaN.
class PixelRays {
 public:
  PixelRays() = default;
  explicit PixelRays(const CameraModel& model);

  int width() const { return width_; }
  int height() const { return height_; }
  // Row-major, width * height entries each.
  const std::vector<float>& x() const { return x_; }
  const std::vector<float>& y() const { return y_; }

 private:
  int width_ = 0, height_ = 0;
  std::vector<float> x_, y_;
};

struct BackProjectOptions {
  // Eq. 4 keeps z_min < Z < z_max only. Depth maps already hold 0 outside the depth model's
  // range; these narrow it further (metres).
  double z_min_m = 0;
  double z_max_m = 1e30;
};

// Eq. 4: every depth pixel with depth in (z_min, z_max) becomes the point
// ref_from_depth * (Z * ray(u, v)), in row-major pixel order. Position certainty = the map's
// certainty; no light yet (light_certainty 0, light 0, exposure_k 1); camera_id = `camera_id`.
// When `pixel_of_point` is given it receives, per output point, its pixel index v * width + u.
// Equals reference::BackProject (cloud/reference.h, the plain per-pixel eq. 4) to float
// rounding: the same points in the same order (tested). Throws InputError when the map and the
// rays differ in size.
PointCloud7 BackProject(const DepthMap& depth, const PixelRays& rays, const Pose& ref_from_depth,
                        uint16_t camera_id, const BackProjectOptions& options = {},
                        std::vector<uint32_t>* pixel_of_point = nullptr);
// The same into `out`, whose memory is reused (the form for a live loop).
void BackProject(const DepthMap& depth, const PixelRays& rays, const Pose& ref_from_depth,
                 uint16_t camera_id, const BackProjectOptions& options, PointCloud7* out,
                 std::vector<uint32_t>* pixel_of_point = nullptr);

struct ColourOptions {
  // A point is occluded from the colour camera when its depth along the colour camera's axis
  // exceeds the depth buffer's by more than occlusion_rel * Z + occlusion_m. The defaults cover
  // the Kinect's disparity quantisation (2.8 cm at 3 m) and its noise.
  double occlusion_rel = 0.03;
  double occlusion_m = 0.01;
  // Each point writes its depth into a (splat_px + 1)^2 square of the colour camera's depth
  // buffer (the bilinear footprint for 1). Raise it when the colour camera samples the surface
  // more densely than the depth camera (e.g. 2 for a 1280-wide colour sensor beside a VGA depth
  // sensor), so that far surfaces do not show through the gaps between near points.
  int splat_px = 1;
  // More surfaces for the depth buffer (not coloured): e.g. the other cameras' clouds, which
  // hold surfaces that hide part of this cloud from the colour camera but that this cloud's own
  // depth sensor did not measure (saturated, too dark, out of its view). Not owned.
  const PointCloud7* extra_occluders = nullptr;
};

struct ColourStats {
  size_t coloured = 0;   // points that received a sample (certain or not)
  size_t off_image = 0;  // behind the camera or outside its image
  size_t occluded = 0;   // hidden from the colour camera by a nearer point of the same cloud
};

// The bilinear fraction between two pixel centres, with a point within 1e-3 pixel of a centre
// snapped onto it: that pixel alone gives its light (so a registered camera's points take their
// own pixel's light exactly, even where it is clipped and its neighbours' are certain).
inline float SnapFraction(float f) {
  constexpr float kSnap = 1e-3f;
  return f < kSnap ? 0.0f : f > 1 - kSnap ? 1.0f : f;
}

// A projected coordinate within 1e-3 pixel outside [0, max] (the outermost pixel centres) moved
// onto the border: a registered camera's edge pixels project back onto themselves, up to
// rounding, and keep their light.
inline float SnapToImage(float x, float max) {
  constexpr float kSnap = 1e-3f;
  return x < 0 && x > -kSnap ? 0.0f : x > max && x < max + kSnap ? max : x;
}

// Eq. 5 (one camera) and eq. 9 (another camera of the rig): projects every point into a colour
// sensor (`colour`, with `colour_from_ref` its pose), tests it against a depth buffer of the
// cloud's own points as that sensor sees them, and gives each visible point the light of
// `radiance` there by bilinear interpolation, each of the four taps weighted by its certainty:
// q = sum w c q / sum w c, certainty sum w c. `radiance` holds q = f^-1(p) / k (a single
// exposure through MergeRadiance, or an HDR merge), so samples of different exposures and
// cameras are comparable; `exposure_k` is recorded on the point.
//
// A point that already carries light (from an earlier call: another colour camera) fuses the new
// sample in by certainty: q = (c0 q0 + c q) / (c0 + c), k likewise, certainty c0 + c. Where no
// sample has certainty (clipped in every camera so far), the per-channel maximum of the samples
// is kept with certainty 0 (for clipped pixels the brighter bound is the tighter one).
// Off-image and occluded points are left unchanged: a point no colour camera sees keeps
// light_certainty 0. The result does not depend on thread count (it runs on one). Equals
// reference::RegisterColour (cloud/reference.h, per point and channel) bit for bit (tested).
// Throws InputError when `radiance` and `colour` differ in size.
ColourStats RegisterColour(const RadianceImage& radiance, double exposure_k,
                           const CameraModel& colour, const Pose& colour_from_ref,
                           const ColourOptions& options, PointCloud7* cloud);

// One colour sample source for the form below (not owned).
struct ColourSource {
  const RadianceImage* radiance = nullptr;
  double exposure_k = 1;
  const CameraModel* colour = nullptr;
  Pose colour_from_ref;
};
// Several colour cameras at once: the same result, bit for bit, as calling the form above once
// per source in order, with one pass over the cloud for the depth buffers and one for the light
// instead of two per source (the cloud is ~10 MB at VGA, so the passes are memory-bound).
// Returns the statistics per source.
std::vector<ColourStats> RegisterColour(const std::vector<ColourSource>& sources,
                                        const ColourOptions& options, PointCloud7* cloud);

// BackProject into `out` followed by RegisterColour(sources, options, out): the same cloud and
// statistics, bit for bit, in one pass that writes each point once instead of writing it,
// reading it back to project it and reading and writing it again to colour it (the form for a
// live loop; bench/cloud_bench.cc compares the two, BM_BackProjectColouredVga against
// BM_BackProjectAndColourVga). Throws InputError as the two would; then `out` and
// `pixel_of_point` are unchanged.
std::vector<ColourStats> BackProjectColoured(const DepthMap& depth, const PixelRays& rays,
                                             const Pose& ref_from_depth, uint16_t camera_id,
                                             const BackProjectOptions& bp_options,
                                             const std::vector<ColourSource>& sources,
                                             const ColourOptions& options, PointCloud7* out,
                                             std::vector<uint32_t>* pixel_of_point = nullptr);

}  // namespace hdr3d

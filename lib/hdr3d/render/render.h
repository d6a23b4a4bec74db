#pragma once
// Rendering a 7-D point cloud from a virtual camera (paper §IV-D: the scene as seen from the
// wearer's point of eye): a deterministic CPU soft z-buffer of square splats, sized from each
// point's sampling footprint, giving from one render an HDR radiance image, a depth map (Z along
// the virtual camera's optical axis) and a per-pixel count of the points that contributed.
//
// Algorithm (single-threaded, so the output never depends on a thread count):
//  1. Projection. Each point with certainty > 0 is moved into the virtual camera's frame and
//     projected with the camera's full model (CameraModel::Project's pinhole, skew and Brown
//     distortion) in float arithmetic: about 1e-4 pixels from the double-precision projection
//     at VGA (well inside the 1e-3 px the tests allow), at half its cost. Points with Z <= 0 are
//     "behind"; points whose splat covers no pixel centre are "outside".
//  2. Footprint. A point sampled by a depth sensor represents a patch of about Z_s / f_s metres,
//     Z_s being its depth in its source sensor's frame and f_s that sensor's fx. With a rig, the
//     source is the depth sensor of rig camera `camera_id`; without one, the patch is
//     `default_spacing_rad` times the point's distance from the rig origin. Projected, the
//     patch spans s = patch * f / Z pixels (fx and fy separately; times the local scale of the
//     distortion, radial + r^2 dradial/dr^2). The splat is the axis-aligned square of half-width
//     h = clamp(splat_scale * s / 2, min_splat_radius_px, max_splat_radius_px) around the
//     projected point, covering the pixels whose centres lie inside it. splat_scale = 1.5 keeps
//     a regular grid of points closed under any in-plane rotation (a square of side sqrt(2) s
//     covers its grid cell in every orientation). A silhouette grows by h - a, a in (0, s] being
//     the distance of the outermost point from the true outline: s / 4 on average, at most
//     0.75 s (sqrt(2) times that at the corner of a turned outline), so by at most a pixel while
//     the view magnifies the sampling by up to 1.33. min 0.5 px means a far point covers exactly
//     the pixel it falls in (no bloating); max 8 px bounds the cost of points seen from close.
//  3. Pass 1: the nearest Z over every splat gives each pixel's front surface Z_f.
//  4. Pass 2: every point whose splat covers a pixel and whose Z <= Z_f (1 + depth_tolerance)
//     joins that pixel, weighted by a tent w = (1 - |dx| / (hx + 0.5)) (1 - |dy| / (hy + 0.5))
//     (1 at the projected point; stored as 16-bit fixed point, steps of 1/65535): depth =
//     sum(w c Z) / sum(w c) with c the point's certainty, light = sum(w l q) / sum(w l) with l
//     its light certainty (points with l = 0 give depth but no light). The depth tolerance is
//     relative: 3% covers the Kinect's +-3 sigma disparity noise up to ~5 m and the slope of a
//     surface inside one splat, and still keeps apart any two surfaces more than 3% of their
//     depth apart.
//  5. Optional hole filling (off by default, `fill_holes_px` = N > 0): an empty pixel is filled
//     by a normalised convolution of the rendered pixels within N pixels (Gaussian applicability
//     of sigma N/2, each neighbour weighted by its certainty), but only when those neighbours lie
//     on one surface (their depths within the depth tolerance of the nearest) and enclose the
//     hole (rendered pixels within N on both sides of it along its row, its column or a
//     diagonal), so that it neither crosses a depth edge nor grows a silhouette. Filled pixels
//     keep count 0 and get the normalised-convolution output certainty (the applicability-
//     weighted mean of the window's certainties, 0 for empty pixels), lower than their
//     neighbours'. It reads only rendered pixels (one pass).
//
// Extreme finite input (certainties or light near the float limit, 3.4e38): pass 2 sums in
// float, so when the cloud's largest values could make a sum overflow, certainties, light
// certainties and light enter the sums scaled by powers of two, undone in the output (exact;
// ordinary clouds are never scaled); output certainties saturate at FLT_MAX, and a pixel whose
// mean is not finite and positive stays empty. No NaN reaches the output or an index.
//
// Same input, same output: pass 2 runs over bands of 16 image rows (so that their sums stay in
// cache), each band's points in cloud order, and the hot loops, compiled for AVX2 and for SSE2
// (the CPU picks at load time), perform the same IEEE operations, so every machine gives the
// same bytes. Speed: bench/render_bench.cc.

#include <opencv2/core/mat.hpp>
#include <string>
#include <vector>

#include "hdr3d/camera/rig.h"
#include "hdr3d/cloud/point_cloud7.h"
#include "hdr3d/depth/depth_map.h"
#include "hdr3d/photometric/radiance_image.h"

namespace hdr3d {

struct RenderOptions {
  // Without a rig: the sampling footprint of a point at distance d from the rig origin is
  // d * default_spacing_rad metres (the Kinect v1 depth sensor's 1/580 rad per pixel).
  double default_spacing_rad = 1.0 / 580;
  // Splat side in units of the projected footprint (see the header comment).
  double splat_scale = 1.5;
  // Clamp of the splat half-width, pixels (min >= 0.5 so that every point covers a pixel).
  double min_splat_radius_px = 0.5;
  double max_splat_radius_px = 8;
  // Soft z-buffer: points within this fraction of the front depth join a pixel.
  double depth_tolerance = 0.03;
  // Hole filling radius in pixels; 0 = holes stay empty.
  int fill_holes_px = 0;

  // Throws InputError naming the option when a value is out of range.
  void Validate() const;
};

struct RenderStats {
  size_t input_points = 0;
  size_t no_certainty = 0;    // certainty 0 (or not finite): not drawn
  size_t behind = 0;          // Z <= 0 in the virtual camera's frame (or not a number)
  size_t outside = 0;         // splat covers no pixel centre of the image (or Z >= 4.6e18 m)
  size_t drawn = 0;           // splatted (pass 1)
  size_t contributions = 0;   // (point, pixel) pairs that joined a pixel's mean (pass 2)
  size_t covered_pixels = 0;  // pixels with at least one point
  size_t filled_pixels = 0;   // pixels filled by the hole filter
};

struct RenderResult {
  RadianceImage radiance;  // light B G R (CV_32FC3); certainty = sum of w l; 0 where no light
  DepthMap depth;          // Z along the virtual optical axis, certainty = sum of w c; count =
                           // points per pixel, saturated at 255 (0 for filled pixels)
  cv::Mat1w coverage;      // points that joined each pixel, saturated at 65535
  RenderStats stats;
};

// Renders `cloud` (positions in the rig frame) from `camera`. `rig` (optional, may be null)
// gives each point's footprint through its camera_id; then every camera_id must name a camera of
// the rig (InputError otherwise). Throws InputError on an invalid camera or options.
// Points with a non-finite position or certainty are skipped; light must be finite (a cloud
// read by ReadPly is valid anyway). Equals reference::RenderCloud (render/reference.h, the plain
// form of passes 1-2) but for the float projection's rounding at a few pixels (tested).
RenderResult RenderCloud(const PointCloud7& cloud, const VirtualCamera& camera, const Rig* rig,
                         const RenderOptions& options);

// The same renderer keeping its scratch buffers between calls (repeated views of one cloud, the
// benchmark): Render() reuses `result`'s images when their size matches.
class CloudRenderer {
 public:
  explicit CloudRenderer(const RenderOptions& options);
  void Render(const PointCloud7& cloud, const VirtualCamera& camera, const Rig* rig,
              RenderResult* result);

 private:
  RenderOptions options_;
  // Per point (structure of arrays): first pixel and 2 x 2 shape, tent weights.
  std::vector<uint32_t> packed_;
  std::vector<uint16_t> splat_w_[4];
  std::vector<float> front_;  // pass 1: nearest Z, then the pass-2 threshold
  std::vector<float> sums_;   // pass 2: 8 sums per pixel of a band of rows
  // Pass 2's order (render.cc): runs of consecutive points whose small splats start in one band
  // of rows; by band, the runs (indices into runs_) and the large splats overlapping it.
  struct Run {
    uint32_t first, count, band;
  };
  std::vector<Run> runs_;
  std::vector<uint32_t> band_first_, band_runs_, band_large_first_, band_large_;
};

}  // namespace hdr3d

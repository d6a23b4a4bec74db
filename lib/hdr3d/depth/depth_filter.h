#pragma once
// Optional depth filters beyond the paper (its future work, §VI): edge-preserving hole filling in
// one map, and a temporal filter over a sequence of maps of a static or slowly changing scene.
// Neither is applied unless asked for; both keep the sensor's own measurements recognisable.
//
// Both use the depth model's noise model (DepthModel::DistanceSigmaM): one estimate's standard
// deviation is sigma(r) = s * r^2; equivalently, inverse depth 1/r has the constant standard
// deviation s.

#include <deque>

#include "hdr3d/depth/depth_map.h"
#include "hdr3d/depth/depth_model.h"

namespace hdr3d {

struct FillHolesOptions {
  // The window: neighbours within `radius_px` pixels in x and y, (2 radius_px + 1)^2 in all.
  int radius_px = 4;
  // A hole is filled only when every valid neighbour lies within this many standard deviations
  // of the fitted plane (otherwise the window holds two surfaces, or an outlier).
  double consistency_sigmas = 3.0;
  double disparity_sigma_codes = 0.5;  // as MergeDepthOptions (disparity models only)
  // At least this fraction of the window's pixels must be valid neighbours.
  double min_valid_fraction = 0.25;
  // Certainty of a filled pixel: this times the smallest certainty among its neighbours.
  double certainty_factor = 0.5;
};

// Fills holes (depth 0) that lie inside one planar surface, and only those:
//  - neighbours: the valid pixels of `map` in the window (filled pixels never feed other fills,
//    so the result does not depend on the scan order);
//  - they must cover at least 3 of the 4 quadrants around the hole (interpolation between
//    surrounding measurements, never extrapolation from one side of a hole, which is how a
//    foreground edge would leak into its shadow) and `min_valid_fraction` of the window;
//  - a plane in inverse depth, 1/r = a + b dx + c dy (exact for a planar surface seen through a
//    pinhole camera), is fitted by least squares weighted by certainty times a Gaussian of the
//    pixel distance (sigma = radius_px / 2): order-1 normalised convolution;
//  - every neighbour must lie within consistency_sigmas * s of the plane in inverse depth, and
//    the fill must lie within the neighbours' depth range; otherwise the hole stays a hole. A
//    window spanning a depth edge (a box in front of a wall) fails this test, so fills never
//    bridge two surfaces.
// A filled pixel gets depth 1/a, certainty certainty_factor times the smallest neighbour
// certainty (below every measurement around it) and count 0 (so it can be told from a
// measurement: measured pixels have count >= 1; a map without counts gets count 1 on them).
// Throws InputError for radius_px outside 1..32, non-positive sigmas or factors, or a
// min_valid_fraction outside (0, 1].
DepthMap FillHoles(const DepthMap& map, const DepthModel& model, const FillHolesOptions& options);

struct TemporalFilterOptions {
  int window_frames = 5;  // the last N maps (2..255) are averaged
  // An older estimate joins only within this many combined standard deviations of the newest.
  double consistency_sigmas = 3.0;
  double disparity_sigma_codes = 0.5;  // as MergeDepthOptions (disparity models only)
  // A pixel with no depth in the newest map: false (default) leaves it a hole; true gives it the
  // most recent surface seen there within the window (stale by up to window_frames - 1 maps).
  bool hold_missing = false;
};

// A per-pixel certainty-weighted running mean over the last `window_frames` maps of a sequence
// (merged maps of one camera, in time order), that resets where the scene changes:
// per pixel, the newest valid estimate is the anchor; going back in time, each older valid
// estimate joins the mean (eq. 8 over time) while it is within consistency_sigmas combined
// standard deviations of the anchor, and the first one that is not ends the walk (the pixel saw
// another surface then: a moving object, a step change; older values are never mixed in).
// Holes in older maps are skipped. The output's certainty is the sum of the joined certainties
// and its count the sum of their counts (1 per map without counts), capped at 255.
class TemporalDepthFilter {
 public:
  // Throws InputError for window_frames outside 2..255 or non-positive sigmas.
  TemporalDepthFilter(const DepthModel& model, const TemporalFilterOptions& options);

  // Adds the next map (same size as the first) and returns the filtered map at its time.
  DepthMap Add(const DepthMap& map);

  // Maps currently in the window (1..window_frames once one has been added).
  int frames() const { return static_cast<int>(window_.size()); }

 private:
  TemporalFilterOptions options_;
  double sigma_1m_;
  std::string model_;
  std::deque<DepthMap> window_;  // newest first
};

}  // namespace hdr3d

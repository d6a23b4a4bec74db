#pragma once
// Motion compensation for the HDR merges of a moving camera (issue 24): a depth map of one
// frame seen from another pose of the same sensor, so that eq. 8 combines the same surface
// points. No file I/O.

#include <cstddef>
#include <opencv2/core/mat.hpp>
#include <vector>

#include "hdr3d/camera/camera_model.h"
#include "hdr3d/camera/pose.h"
#include "hdr3d/camera/rig.h"
#include "hdr3d/cloud/backproject.h"
#include "hdr3d/depth/depth_map.h"
#include "hdr3d/depth/depth_model.h"

namespace hdr3d {

struct WarpStats {
  size_t warped = 0;   // target pixels that received a depth
  size_t hidden = 0;   // source points behind a nearer one at the same target pixel (z-buffer)
  size_t outside = 0;  // source points outside the target image or behind the camera
  size_t edge = 0;     // source points on a depth edge (no normal) or seen edge-on: not warped
};

// Forward warp with a z-buffer: every valid pixel of `source` becomes its point
// X = Z * ray(u, v) (the sensor's exact rays, distortion included), moved to the target frame,
// Y = target_from_source * X, and projected (distortion included) to its nearest target pixel;
// of several points at one pixel the nearest wins. Its depth is where the point's local plane
// (the normal from its 4 neighbours) crosses that pixel's ray, so that the half-pixel landing
// offset adds no depth error on slanted surfaces; points on a depth edge (a neighbour missing
// or 5% away) are not warped. A warped depth with a nearer one (3% + 5 cm) among its 3 x 3
// neighbours is dropped (a crack of the nearer surface). Its certainty is the model's certainty
// of the depth (DepthModel::Certainty, 0 outside the model's range).
// Pixels nothing lands on have no depth: small holes (a surface seen more obliquely) are not
// filled. `sensor` is the depth sensor of both frames. Deterministic. Throws InputError when
// the map's size is not the sensor's.
DepthMap WarpDepth(const DepthMap& source, const CameraModel& sensor,
                   const Pose& target_from_source, const DepthModel& model,
                   WarpStats* stats = nullptr);
// The same with the sensor's rays made beforehand (PixelRays(sensor), once per sensor).
DepthMap WarpDepth(const DepthMap& source, const CameraModel& sensor, const PixelRays& rays,
                   const Pose& target_from_source, const DepthModel& model,
                   WarpStats* stats = nullptr);

// WarpDepth into another sensor's grid: the points of `source` (seen by `source_sensor`) moved
// by target_from_source and resampled on `target_sensor`'s pixels, e.g. a depth map registered
// into the colour camera (target_from_source = colour_from_depth). The same method and rules.
DepthMap WarpDepth(const DepthMap& source, const CameraModel& source_sensor,
                   const CameraModel& target_sensor, const Pose& target_from_source,
                   const DepthModel& model, WarpStats* stats = nullptr);

struct ColourWarpStats {
  size_t warped = 0;    // target pixels that received the source's colour
  size_t occluded = 0;  // target pixels whose point the source saw behind a nearer surface
  size_t outside = 0;   // target pixels whose point the source did not see (outside its image)
  size_t no_depth = 0;  // target pixels without a depth to warp through
};

// The image of a source frame seen from the target frame's pose of the same colour camera
// (backward warp, "projection with occlusion"): each target pixel with a depth Z in
// `target_depth` (along the colour camera's axis, 0 = none) is the point Z * ray(u, v), moved by
// source_from_target = target_from_source^-1 and projected (distortion included) into the
// source image, whose codes are sampled there bilinearly (rounded to the nearest code). Where
// one of the four codes of a channel is the top code (levels - 1), that channel's sample is the
// top code, and else where one is 0, it is 0: a sample touching a clipped pixel is clipped,
// rather than a plausible code of neither surface. The sample is occluded, and not taken, when one
// of those four pixels has a depth in `source_depth` (the source frame's depth in its colour
// camera; 0 = unknown) nearer than the moved point by more than 3% + 1 cm: the source saw another
// surface there. *present (CV_8UC1, the target's size) is 255 where a sample was taken, 0 elsewhere
// (where the returned image holds 0). Images: 8- or 16-bit, 1 or 3 channels, the colour camera's
// size; depths the same size. Deterministic. Throws InputError on sizes that do not match.
cv::Mat WarpColour(const cv::Mat& source_image, const cv::Mat1f& source_depth,
                   const cv::Mat1f& target_depth, const CameraModel& colour,
                   const Pose& target_from_source, int levels, cv::Mat1b* present,
                   ColourWarpStats* stats = nullptr);

// One frame of a moving RGB-D camera, for the motion-compensated radiance merge.
struct ExposureFrame {
  cv::Mat image;          // colour codes, the rig camera's colour sensor size
  DepthMap depth;         // the frame's depth in its depth sensor (empty: none)
  Pose world_from_depth;  // the frame's pose: world from its depth sensor (e.g. hdr3d-odometry)
};

struct CompensatedExposures {
  // Frame i's image seen from frame 0's colour camera, and where it is present (frame 0: itself,
  // with an empty mask, every pixel present): the inputs of MergeRadianceMasked.
  std::vector<cv::Mat> images;
  std::vector<cv::Mat1b> present;
  std::vector<ColourWarpStats> stats;  // per frame (frame 0: zeros)
  // The depth the colours were warped through, along frame 0's colour camera axis (metres;
  // 0 = none): frame 0's depth registered into its colour camera; where it has none, the
  // nearest of the other frames' depths warped there; remaining holes inside one planar surface
  // filled (FillHoles, radius 8 px), so that a bright lamp whose IR saturated in every frame
  // still takes the colour of its surroundings' surface; every pixel left, the far end of the
  // depth model's range (r_max_m: least parallax; the merge's reference test,
  // MergeRadianceOptions::reference_consistency_sigmas, drops what this misplaces).
  cv::Mat1f target_depth;
  size_t depth_from_others = 0, depth_filled = 0, depth_far = 0;  // target pixels so given
};

// Motion compensation of the radiance merge (issue 24): every frame's colour warped into frame
// 0's colour camera (WarpColour), with occlusion from each frame's own depth registered into its
// colour camera. `camera` is the rig camera of every frame; `levels` the response's code count.
// Throws InputError on mismatched sizes.
CompensatedExposures WarpExposuresToFirst(const std::vector<ExposureFrame>& frames,
                                          const RigCamera& camera, const DepthModel& model,
                                          int levels);

// The rays of a rig camera's depth and colour sensors (PixelRays: every pixel undistorted, the
// costly part of a warp at VGA), made once per camera for repeated warps (a live loop, a
// sequence).
struct CameraRays {
  explicit CameraRays(const RigCamera& camera) : depth(camera.depth), colour(camera.colour) {}
  PixelRays depth, colour;
};
// The same with the camera's rays made beforehand (`rays` of `camera`); the same output.
CompensatedExposures WarpExposuresToFirst(const std::vector<ExposureFrame>& frames,
                                          const RigCamera& camera, const CameraRays& rays,
                                          const DepthModel& model, int levels);

}  // namespace hdr3d

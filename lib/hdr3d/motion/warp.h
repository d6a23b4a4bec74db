#pragma once
// Motion compensation for the HDR merges of a moving camera (issue 24): a depth map of one
// frame seen from another pose of the same sensor, so that eq. 8 combines the same surface
// points. No file I/O.

#include <cstddef>

#include "hdr3d/camera/camera_model.h"
#include "hdr3d/camera/pose.h"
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

}  // namespace hdr3d

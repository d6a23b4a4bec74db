#pragma once
// The renderer written plainly from render.h's description, independent of the fast renderer's
// blocks, bands and vector code: double-precision projection through CameraModel::Project, every
// splat's pixels by plain loops, the sums of pass 2 in double in cloud order. The readable
// definition of RenderCloud (and the tests' reference for it); slow, for reading and testing.
// It does not fill holes (fill_holes_px is ignored).

#include <cstddef>

#include "hdr3d/camera/rig.h"
#include "hdr3d/cloud/point_cloud7.h"
#include "hdr3d/render/render.h"

namespace hdr3d {
namespace reference {

// Passes 1 and 2 of render.h for `cloud` seen from `view`, footprints from `rig` (every
// camera_id must be a camera of it; not checked). `large_splats` (optional) receives how many
// splats cover more than 2 x 2 pixels. Matches hdr3d::RenderCloud but for the float projection's
// rounding (about 1e-4 px at VGA), which can move a splat edge or a weight's rounding at a few
// pixels (tested).
RenderResult RenderCloud(const PointCloud7& cloud, const VirtualCamera& view, const Rig& rig,
                         const RenderOptions& options, size_t* large_splats = nullptr);

}  // namespace reference
}  // namespace hdr3d

#pragma once
// Step 5 of render.h: the optional hole filling of a rendered view. Internal to render/
// (RenderCloud calls it; see render.h for the contract).

#include <cstddef>

#include "hdr3d/render/render.h"

namespace hdr3d {
namespace render_detail {

// Hole filling by a guarded normalised convolution within `radius` pixels, neighbours on one
// surface within the relative depth `tolerance` (render.h, step 5). Returns how many pixels it
// filled.
size_t FillRenderHoles(int radius, double tolerance, RenderResult* r);

}  // namespace render_detail
}  // namespace hdr3d

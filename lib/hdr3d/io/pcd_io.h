#pragma once
// PCL's PCD point clouds (read through PCL). Lives in the separate library hdr3d_pcl so that
// only the tools that read PCD pay PCL's link and start-up cost.

#include <string>

#include "hdr3d/cloud/point_cloud7.h"

namespace hdr3d {

// Reads x y z (float or double) and, when present, rgb/rgba (PCL's packed colour) as display
// colour and light (the colour with the sRGB curve undone, light_certainty 1); certainty 1,
// exposure 1, camera 0. Points with a non-finite position (PCL's NaN for "no point" in organised
// clouds) are dropped. Throws InputError naming the file on any problem; a declared size larger
// than the file is refused before PCL allocates for it.
PointCloud7 ReadPcd(const std::string& path);

}  // namespace hdr3d

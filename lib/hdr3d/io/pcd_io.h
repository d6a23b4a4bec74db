#pragma once
// PCL's PCD point clouds (read through PCL). Lives in the separate library hdr3d_pcl so that
// only the tools that read PCD pay PCL's link and start-up cost.

#include <string>
#include <vector>

#include "hdr3d/cloud/normals.h"
#include "hdr3d/cloud/point_cloud7.h"
#include "hdr3d/depth/depth_model.h"
#include "hdr3d/io/ply_io.h"

namespace hdr3d {

// Every field of a PCD (docs/formats.md, "PCD point clouds"):
//  - x y z (float or double), required; points with a non-finite position are dropped;
//  - rgb / rgba (packed 0x(AA)RRGGBB): display colour, and light = the colour with the sRGB curve
//    undone, light_certainty 1; else `intensity`: light r = g = b = intensity, light_certainty 1;
//  - hdr3d's own fields when present (light_r light_g light_b exposure certainty light_certainty
//    camera), overriding the above: a cloud written with hdr3d's fields reads back as written;
//  - normal_x normal_y normal_z: `normals` (empty when absent);
//  - every other field (curvature, label, ...; "_" padding excepted): `extras`, as float values,
//    a field of COUNT n > 1 as name_0 .. name_{n-1}.
// Certainty: the `certainty` field, else depth_model->Certainty(z) when a model is given (the
// points in that depth sensor's frame, as a grabber's organised cloud is), else 1.
struct PcdCloud {
  PointCloud7 cloud;
  std::vector<Normal> normals;
  std::vector<PlyExtraProperty> extras;
};
PcdCloud ReadPcdFields(const std::string& path, const DepthModel* depth_model = nullptr);

// Reads x y z (float or double) and, when present, rgb/rgba (PCL's packed colour) as display
// colour and light (the colour with the sRGB curve undone, light_certainty 1); certainty 1,
// exposure 1, camera 0. Points with a non-finite position (PCL's NaN for "no point" in organised
// clouds) are dropped. Throws InputError naming the file on any problem; a declared size larger
// than the file is refused before PCL allocates for it.
PointCloud7 ReadPcd(const std::string& path);  // ReadPcdFields(path).cloud

}  // namespace hdr3d

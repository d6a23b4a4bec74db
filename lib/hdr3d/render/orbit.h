#pragma once
// A turntable of a cloud (hdr3d-render --orbit): virtual cameras on a circle around the middle
// of what a starting view sees, for a one-command look at a cloud from every side.

#include <Eigen/Core>
#include <vector>

#include "hdr3d/camera/rig.h"
#include "hdr3d/cloud/point_cloud7.h"

namespace hdr3d {

// The point on `start`'s optical axis at the median depth (Z in start's frame) of the cloud's
// points in front of it that carry certainty: the middle of the scene it looks at. A start that
// sees no such point gives the point 1 m ahead. Non-finite points are skipped.
Eigen::Vector3d OrbitPivot(const PointCloud7& cloud, const VirtualCamera& start);

// `views` cameras (>= 1): the first is `start`; camera i is start turned by i * 360 / views
// degrees about the axis through `pivot` parallel to start's y axis (its image's vertical; a
// positive angle moves the camera to its right, round the pivot). Every view keeps the pivot at
// the same place in its frame, so a pivot on start's optical axis stays at the principal point.
// Names are start's with "-orbit<i>" appended. Throws InputError for views < 1 or > 3600.
std::vector<VirtualCamera> OrbitViews(const VirtualCamera& start, const Eigen::Vector3d& pivot,
                                      int views);

}  // namespace hdr3d

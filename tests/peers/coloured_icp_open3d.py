#!/usr/bin/python3
"""Runs Open3D's coloured ICP (Park et al. 2017) on two PLY clouds, for comparison with hdr3d's.

Usage: coloured_icp_open3d.py TARGET.ply SOURCE.ply MAX_DISTANCE_M
Prints the 4x4 target_from_source transform, one row per line. The clouds are downsampled to
5 mm voxels; normals from the 30 nearest points within 5 cm; lambda_geometric 0.968; at most
30 iterations. Exit 0 on success, 77 when Open3D is not installed.
"""
import sys

try:
    import numpy as np
    import open3d as o3d
except ImportError as e:  # pragma: no cover
    print(f"skip: {e}")
    sys.exit(77)

target = o3d.io.read_point_cloud(sys.argv[1]).voxel_down_sample(0.005)
source = o3d.io.read_point_cloud(sys.argv[2]).voxel_down_sample(0.005)
distance = float(sys.argv[3])
for cloud in (target, source):
    cloud.estimate_normals(o3d.geometry.KDTreeSearchParamHybrid(radius=0.05, max_nn=30))
result = o3d.pipelines.registration.registration_colored_icp(
    source, target, distance, np.identity(4),
    o3d.pipelines.registration.TransformationEstimationForColoredICP(lambda_geometric=0.968),
    o3d.pipelines.registration.ICPConvergenceCriteria(relative_fitness=1e-6, relative_rmse=1e-6,
                                                      max_iteration=30))
for row in np.asarray(result.transformation):
    print(" ".join(repr(float(v)) for v in row))

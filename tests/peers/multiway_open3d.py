#!/usr/bin/python3
"""Runs Open3D's multiway registration (its tutorial's pipeline: pairwise point-to-plane ICP,
coarse then fine, and a pose graph with Levenberg-Marquardt) on N PLY clouds in one frame, for
comparison with hdr3d's RegisterMultiview.

Usage: multiway_open3d.py VOXEL_M COARSE_M FINE_M CLOUD.ply...
Prints, per cloud, the 4x4 transform that brings it onto cloud 0, one row per line. Normals
from the 30 nearest points within 5 voxels. Exit 0 on success, 77 when Open3D is not installed.
"""
import sys

try:
    import numpy as np
    import open3d as o3d
except ImportError as e:  # pragma: no cover
    print(f"skip: {e}")
    sys.exit(77)

voxel, coarse, fine = (float(v) for v in sys.argv[1:4])
clouds = []
for path in sys.argv[4:]:
    c = o3d.io.read_point_cloud(path).voxel_down_sample(voxel)
    c.estimate_normals(o3d.geometry.KDTreeSearchParamHybrid(radius=5 * voxel, max_nn=30))
    clouds.append(c)

reg = o3d.pipelines.registration
plane = reg.TransformationEstimationPointToPlane()
graph = reg.PoseGraph()
odometry = np.identity(4)
graph.nodes.append(reg.PoseGraphNode(odometry))
for s in range(len(clouds)):
    for t in range(s + 1, len(clouds)):
        icp = reg.registration_icp(clouds[s], clouds[t], coarse, np.identity(4), plane)
        icp = reg.registration_icp(clouds[s], clouds[t], fine, icp.transformation, plane)
        info = reg.get_information_matrix_from_point_clouds(clouds[s], clouds[t], fine,
                                                            icp.transformation)
        if t == s + 1:
            odometry = icp.transformation @ odometry
            graph.nodes.append(reg.PoseGraphNode(np.linalg.inv(odometry)))
            graph.edges.append(reg.PoseGraphEdge(s, t, icp.transformation, info, uncertain=False))
        else:
            graph.edges.append(reg.PoseGraphEdge(s, t, icp.transformation, info, uncertain=True))
o3d.utility.set_verbosity_level(o3d.utility.VerbosityLevel.Error)
reg.global_optimization(graph, reg.GlobalOptimizationLevenbergMarquardt(),
                        reg.GlobalOptimizationConvergenceCriteria(),
                        reg.GlobalOptimizationOption(max_correspondence_distance=fine,
                                                     edge_prune_threshold=0.25,
                                                     reference_node=0))
for node in graph.nodes:
    for row in np.asarray(node.pose):
        print(" ".join(repr(float(v)) for v in row))

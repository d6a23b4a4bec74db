#pragma once
// Multi-view registration of clouds whose poses are approximate (a SLAM trajectory, a drifted
// rig): pairwise ICP over the overlapping pairs, then one pose-graph optimisation of all poses
// together (Ceres), instead of aligning every cloud to the first. The method of Open3D's
// multiway registration (Choi, Zhou & Koltun 2015), without its line process: edges whose ICP
// pairs too few points are left out.

#include <string>
#include <vector>

#include "hdr3d/camera/pose.h"
#include "hdr3d/cloud/icp.h"
#include "hdr3d/cloud/point_cloud7.h"

namespace hdr3d {

struct MultiviewOptions {
  // The pairwise refinement (coloured ICP, icp.h). Its max_distance_m is taken from
  // max_distance_m below, one value per round; converged when a step rotates by less than
  // 1e-5 rad and moves by less than 10 micrometres, within 60 steps.
  IcpOptions icp = [] {
    IcpOptions o;
    o.iterations = 60;
    o.converged_rad = 1e-5;
    o.converged_m = 1e-5;
    return o;
  }();
  // Rounds of pairwise ICP + pose graph, each from the poses the last one left; the i-th round's
  // correspondence limit (metres): coarse first, then fine.
  std::vector<double> max_distance_m = {0.08, 0.03, 0.015};
  // A pair is an edge of the graph when its ICP paired at least this fraction of the source's
  // samples and at least min_correspondences points.
  double min_fitness = 0.3;
  size_t min_correspondences = 500;
  // Only pairs (i, j) with |i - j| <= max_index_gap (0: every pair): for long sequences.
  int max_index_gap = 0;
  int fixed = 0;  // the cloud whose pose is held (the gauge)
  int max_graph_iterations = 100;
  // What the warnings and errors call the clouds (their files), one per cloud; when empty,
  // "cloud <index>".
  std::vector<std::string> cloud_names;

  void Validate() const;  // InputError naming the field
};

struct PairEdge {
  int target = 0, source = 0;  // cloud indices
  IcpResult icp;               // of the last round
  bool used = false;           // an edge of the last round's graph
};

struct MultiviewResult {
  // Per cloud: X <- correction * X brings it onto the others (the fixed cloud's is identity).
  std::vector<Pose> corrections;
  std::vector<PairEdge> pairs;  // every pair tried in the last round
  int rounds = 0;
  bool graph_converged = true;        // every round's Ceres solve reported convergence
  double final_cost = 0;              // of the last graph solve
  std::vector<std::string> warnings;  // pairs whose ICP stopped at its iteration cap, clouds
                                      // left without an edge
};

// Clouds in one common frame, at their approximate poses. Throws InputError for bad options,
// fewer than 2 clouds or a fixed index out of range.
MultiviewResult RegisterMultiview(const std::vector<const PointCloud7*>& clouds,
                                  const MultiviewOptions& options);

}  // namespace hdr3d

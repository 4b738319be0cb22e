// A pose graph of keyframes optimised with Ceres (the role TORO plays in Henry et al. 2010):
// nodes are keyframe poses T_W_K, edges relative poses T_a_b measured by odometry (consecutive
// keyframes) or by a verified loop closure. The first node is held fixed (it defines W). Every
// residual is the SE3 error of an edge, whitened by its standard deviations, under a Huber loss;
// after solving, a loop edge whose whitened error is still above a chi-square gate is
// inconsistent with the rest of the graph: it is removed and the graph solved again.
#pragma once

#include <cstddef>
#include <vector>

#include "core/pose.h"
#include "core/status.h"

namespace flatland::odometry {

struct PoseGraphEdge {
  size_t from = 0, to = 0;
  Pose T_from_to;
  double sigma_translation_m = 0.01;
  double sigma_rotation_rad = 0.01;
  bool loop = false;  // only loop edges can be rejected by the consistency check
};

struct PoseGraphOptions {
  double huber_scale = 1.0;       // in standard deviations
  double loop_gate_chi2 = 16.81;  // 6 degrees of freedom, 99 %
  int max_iterations = 50;
  int max_rejections = 4;  // solves after removing an inconsistent loop edge
};

struct PoseGraphSummary {
  int iterations = 0;
  double initial_cost = 0, final_cost = 0;
  double solve_ms = 0;
  std::vector<PoseGraphEdge> rejected_loops;  // removed as inconsistent
};

class PoseGraph {
 public:
  // Returns the node's index.
  size_t addNode(const Pose& T_W_K);
  // Refuses edges naming unknown nodes or with non-positive deviations.
  Status addEdge(const PoseGraphEdge& edge);

  // Solves in place; an error when Ceres reports no usable solution (the poses are unchanged).
  StatusOr<PoseGraphSummary> optimize(const PoseGraphOptions& options = {});

  size_t size() const { return poses_.size(); }
  const Pose& pose(size_t node) const { return poses_[node]; }
  const std::vector<PoseGraphEdge>& edges() const { return edges_; }
  // The squared whitened error of an edge at the current poses.
  double chi2(const PoseGraphEdge& edge) const;

 private:
  std::vector<Pose> poses_;
  std::vector<PoseGraphEdge> edges_;
};

}  // namespace flatland::odometry

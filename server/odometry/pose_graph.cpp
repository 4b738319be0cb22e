#include "odometry/pose_graph.h"

#include <ceres/ceres.h>

#include <algorithm>
#include <array>
#include <chrono>

namespace flatland::odometry {
namespace {

// The error of T_a_b measured against the poses of a and b: translation, then twice the
// vector part of the rotation error quaternion (the rotation angle for small errors), each
// divided by its standard deviation.
class EdgeError {
 public:
  explicit EdgeError(const PoseGraphEdge& edge)
      : q_ab_(edge.T_from_to.rotation()),
        p_ab_(edge.T_from_to.translation()),
        inv_sigma_t_(1.0 / edge.sigma_translation_m),
        inv_sigma_r_(1.0 / edge.sigma_rotation_rad) {}

  template <typename T>
  bool operator()(const T* q_a_raw, const T* p_a_raw, const T* q_b_raw, const T* p_b_raw,
                  T* residual) const {
    const Eigen::Map<const Eigen::Quaternion<T>> q_a(q_a_raw), q_b(q_b_raw);
    const Eigen::Map<const Eigen::Matrix<T, 3, 1>> p_a(p_a_raw), p_b(p_b_raw);
    const Eigen::Quaternion<T> q_a_inverse = q_a.conjugate();
    const Eigen::Matrix<T, 3, 1> p_ab = q_a_inverse * (p_b - p_a);
    const Eigen::Quaternion<T> q_error = q_ab_.template cast<T>().conjugate() * (q_a_inverse * q_b);
    const Eigen::Matrix<T, 3, 1> dp = (p_ab - p_ab_.template cast<T>()) * T(inv_sigma_t_);
    const Eigen::Matrix<T, 3, 1> dq = q_error.vec() * T(2.0 * inv_sigma_r_);
    for (int i = 0; i < 3; ++i) residual[i] = dp[i], residual[3 + i] = dq[i];
    return true;
  }

 private:
  Eigen::Quaterniond q_ab_;
  Eigen::Vector3d p_ab_;
  double inv_sigma_t_, inv_sigma_r_;
};

// Ceres' parameter blocks of one node: Eigen's quaternion storage (x, y, z, w) and translation.
struct NodeBlocks {
  std::array<double, 4> q;
  std::array<double, 3> p;
};

NodeBlocks blocksOf(const Pose& T) {
  const Eigen::Quaterniond& q = T.rotation();
  return {{q.x(), q.y(), q.z(), q.w()},
          {T.translation().x(), T.translation().y(), T.translation().z()}};
}

Pose poseOf(const NodeBlocks& b) {
  return Pose(Eigen::Quaterniond(b.q[3], b.q[0], b.q[1], b.q[2]),
              Eigen::Vector3d(b.p[0], b.p[1], b.p[2]));
}

}  // namespace

size_t PoseGraph::addNode(const Pose& T_W_K) {
  poses_.push_back(T_W_K);
  return poses_.size() - 1;
}

Status PoseGraph::addEdge(const PoseGraphEdge& edge) {
  if (edge.from >= poses_.size() || edge.to >= poses_.size() || edge.from == edge.to) {
    return invalidArgument("pose graph edge " + std::to_string(edge.from) + " -> " +
                           std::to_string(edge.to) + " does not join two of the " +
                           std::to_string(poses_.size()) + " nodes");
  }
  if (!(edge.sigma_translation_m > 0) || !(edge.sigma_rotation_rad > 0)) {
    return invalidArgument("pose graph edge deviations must be positive");
  }
  edges_.push_back(edge);
  return okStatus();
}

double PoseGraph::chi2(const PoseGraphEdge& edge) const {
  const NodeBlocks a = blocksOf(poses_[edge.from]), b = blocksOf(poses_[edge.to]);
  std::array<double, 6> r;
  const EdgeError error(edge);
  error(a.q.data(), a.p.data(), b.q.data(), b.p.data(), r.data());
  double sum = 0;
  for (double v : r) sum += v * v;
  return sum;
}

StatusOr<PoseGraphSummary> PoseGraph::optimize(const PoseGraphOptions& options) {
  PoseGraphSummary summary;
  const auto start = std::chrono::steady_clock::now();
  if (poses_.size() < 2 || edges_.empty()) return summary;
  const std::vector<Pose> initial = poses_;
  for (int solve = 0; solve <= options.max_rejections; ++solve) {
    std::vector<NodeBlocks> blocks;
    blocks.reserve(poses_.size());
    for (const Pose& T : poses_) blocks.push_back(blocksOf(T));
    ceres::Problem problem;
    for (const PoseGraphEdge& edge : edges_) {
      auto* cost = new ceres::AutoDiffCostFunction<EdgeError, 6, 4, 3, 4, 3>(new EdgeError(edge));
      NodeBlocks &a = blocks[edge.from], &b = blocks[edge.to];
      problem.AddResidualBlock(cost, new ceres::HuberLoss(options.huber_scale), a.q.data(),
                               a.p.data(), b.q.data(), b.p.data());
    }
    for (NodeBlocks& b : blocks) {
      if (problem.HasParameterBlock(b.q.data()))
        problem.SetManifold(b.q.data(), new ceres::EigenQuaternionManifold);
    }
    if (problem.HasParameterBlock(blocks[0].q.data())) {
      problem.SetParameterBlockConstant(blocks[0].q.data());
      problem.SetParameterBlockConstant(blocks[0].p.data());
    }
    ceres::Solver::Options solver;
    solver.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
    solver.max_num_iterations = options.max_iterations;
    solver.num_threads = 1;  // beside the mapper: never take its core
    ceres::Solver::Summary report;
    ceres::Solve(solver, &problem, &report);
    if (!report.IsSolutionUsable()) {
      return internalError("pose graph optimisation failed: " + report.message);
    }
    if (solve == 0) summary.initial_cost = report.initial_cost;
    summary.final_cost = report.final_cost;
    summary.iterations += static_cast<int>(report.iterations.size());
    for (size_t i = 0; i < poses_.size(); ++i) poses_[i] = poseOf(blocks[i]);

    // The consistency check: drop the worst loop edge the solution could not agree with.
    auto worst = edges_.end();
    double worst_chi2 = options.loop_gate_chi2;
    for (auto it = edges_.begin(); it != edges_.end(); ++it) {
      if (!it->loop) continue;
      if (const double c = chi2(*it); c > worst_chi2) worst = it, worst_chi2 = c;
    }
    if (worst == edges_.end()) break;
    summary.rejected_loops.push_back(*worst);
    edges_.erase(worst);
    poses_ = initial;  // solve again from the odometry, not from the pull of the bad edge
  }
  summary.solve_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  return summary;
}

}  // namespace flatland::odometry

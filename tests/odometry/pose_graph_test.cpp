#include "odometry/pose_graph.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace flatland::odometry {
namespace {

// Keyframes every metre around a 10 m x 10 m square, facing along the path.
std::vector<Pose> squarePath() {
  std::vector<Pose> poses;
  for (int side = 0; side < 4; ++side) {
    const double yaw = side * M_PI / 2;
    const Eigen::Quaterniond q(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()));
    const Eigen::Vector3d corner = side == 0   ? Eigen::Vector3d(0, 0, 0)
                                   : side == 1 ? Eigen::Vector3d(10, 0, 0)
                                   : side == 2 ? Eigen::Vector3d(10, 10, 0)
                                               : Eigen::Vector3d(0, 10, 0);
    for (int i = 0; i < 10; ++i) poses.emplace_back(q, corner + q * Eigen::Vector3d(i, 0, 0));
  }
  return poses;
}

double rmsError(const PoseGraph& graph, const std::vector<Pose>& truth) {
  double sum = 0;
  for (size_t i = 0; i < truth.size(); ++i)
    sum += (graph.pose(i).translation() - truth[i].translation()).squaredNorm();
  return std::sqrt(sum / truth.size());
}

// Odometry with a yaw bias of 0.01 rad per metre and noise, chained from the true start.
struct DriftedChain {
  PoseGraph graph;
  double odometry_rms_m = 0;
};

DriftedChain driftedChain(const std::vector<Pose>& truth) {
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0, 0.005);
  DriftedChain chain;
  Pose T_W_K = truth[0];
  chain.graph.addNode(T_W_K);
  for (size_t i = 1; i < truth.size(); ++i) {
    const Pose measured =
        truth[i - 1].inverse() * truth[i] *
        Pose(Eigen::Quaterniond(Eigen::AngleAxisd(0.01 + noise(rng), Eigen::Vector3d::UnitZ())),
             Eigen::Vector3d(noise(rng), noise(rng), noise(rng)));
    T_W_K = T_W_K * measured;
    chain.graph.addNode(T_W_K);
    EXPECT_TRUE(chain.graph.addEdge({i - 1, i, measured, 0.01, 0.01, false}).ok());
  }
  chain.odometry_rms_m = rmsError(chain.graph, truth);
  return chain;
}

TEST(PoseGraphTest, LoopEdgeRemovesMostOfTheDrift) {
  const std::vector<Pose> truth = squarePath();
  DriftedChain chain = driftedChain(truth);
  ASSERT_GT(chain.odometry_rms_m, 0.5);  // the drift is real
  const size_t last = truth.size() - 1;
  ASSERT_TRUE(
      chain.graph.addEdge({last, 0, truth[last].inverse() * truth[0], 0.02, 0.01, true}).ok());
  auto summary = chain.graph.optimize();
  ASSERT_TRUE(summary.ok()) << summary.status().message();
  EXPECT_TRUE(summary->rejected_loops.empty());
  EXPECT_LT(summary->final_cost, summary->initial_cost);
  const double corrected = rmsError(chain.graph, truth);
  EXPECT_LT(corrected, 0.3 * chain.odometry_rms_m)
      << "odometry " << chain.odometry_rms_m << " m, corrected " << corrected << " m";
  EXPECT_TRUE(chain.graph.pose(0).isApprox(truth[0]));  // the first node stays fixed
}

TEST(PoseGraphTest, InconsistentLoopEdgeIsRejectedAndTheTrueOneKept) {
  const std::vector<Pose> truth = squarePath();
  DriftedChain chain = driftedChain(truth);
  const size_t last = truth.size() - 1;
  // A false closure: keyframe 20 (far corner) "seen" 0.5 m from keyframe 5.
  ASSERT_TRUE(chain.graph
                  .addEdge({5, 20, Pose(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0.5, 0, 0)),
                            0.02, 0.01, true})
                  .ok());
  ASSERT_TRUE(
      chain.graph.addEdge({last, 0, truth[last].inverse() * truth[0], 0.02, 0.01, true}).ok());
  auto summary = chain.graph.optimize();
  ASSERT_TRUE(summary.ok()) << summary.status().message();
  ASSERT_EQ(summary->rejected_loops.size(), 1u);
  EXPECT_EQ(summary->rejected_loops[0].from, 5u);
  EXPECT_EQ(summary->rejected_loops[0].to, 20u);
  EXPECT_LT(rmsError(chain.graph, truth), 0.3 * chain.odometry_rms_m);
}

TEST(PoseGraphTest, AFalseLoopAloneLeavesTheOdometry) {
  const std::vector<Pose> truth = squarePath();
  DriftedChain chain = driftedChain(truth);
  std::vector<Pose> odometry;
  for (size_t i = 0; i < chain.graph.size(); ++i) odometry.push_back(chain.graph.pose(i));
  ASSERT_TRUE(chain.graph
                  .addEdge({5, 20, Pose(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0.5, 0, 0)),
                            0.02, 0.01, true})
                  .ok());
  auto summary = chain.graph.optimize();
  ASSERT_TRUE(summary.ok());
  EXPECT_EQ(summary->rejected_loops.size(), 1u);
  for (size_t i = 0; i < odometry.size(); ++i)
    EXPECT_LT((chain.graph.pose(i).translation() - odometry[i].translation()).norm(), 1e-3) << i;
}

TEST(PoseGraphTest, RefusesEdgesItCannotUse) {
  PoseGraph graph;
  graph.addNode(Pose());
  graph.addNode(Pose());
  EXPECT_EQ(graph.addEdge({0, 2, Pose(), 0.01, 0.01, false}).code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(graph.addEdge({1, 1, Pose(), 0.01, 0.01, false}).code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(graph.addEdge({0, 1, Pose(), 0, 0.01, false}).code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(graph.addEdge({0, 1, Pose(), 0.01, NAN, false}).code(), StatusCode::kInvalidArgument);
  EXPECT_TRUE(graph.addEdge({0, 1, Pose(), 0.01, 0.01, false}).ok());
}

}  // namespace
}  // namespace flatland::odometry

// The multi-region planner of JFR 2009 section 6.4 over the terrain decomposition. Each region
// is a mode with its primitive planner: OMPL SBL on flat ground and level floors, the stairs
// planner (heading along the fall line, stair gait, a 1D check along the line) on stairs, A* on
// anything else. Transitions between adjacent regions are sampled along their shared boundary
// (on the flat side, half a robot length back, facing across); the transition graph joins the
// start, the goal and the transitions that share a mode, with heuristic edge costs (execution
// plus planning time, from each primitive planner's learned cost model a_p d + b_p); Dijkstra
// picks the cheapest route and lazy refinement asks the primitive planners for its edges only
// (a solved edge gets its true cost, a failed one is removed) until a route is fully solved.
// Recursive least squares with forgetting keeps the cost models up to date, and each primitive
// planner's success rate discounts the edges it has yet to solve. A joystick
// direction, a goal off the regions or a graph without a route falls back to A* over the whole
// terrain, which returns the best partial plan for the operator's aggressiveness (section 7).
#pragma once

#include <array>
#include <span>
#include <vector>

#include "planning/astar_planner.h"
#include "planning/plan.h"
#include "planning/planning_config.h"
#include "planning/terrain.h"

namespace flatland::planning {

namespace internal {
class TransitionGraph;
}

enum class PrimitiveKind { kFlat = 0, kStairs = 1, kAStar = 2 };
inline constexpr int kPrimitiveKindCount = 3;

// cost ~ a d + b for a straight-line distance d, fitted by recursive least squares with
// forgetting factor lambda.
class RlsCostModel {
 public:
  RlsCostModel(double a0, double b0, double forgetting);
  double predict(double distance_m) const { return theta_.x() * distance_m + theta_.y(); }
  void update(double distance_m, double cost);
  double a() const { return theta_.x(); }
  double b() const { return theta_.y(); }

 private:
  Eigen::Vector2d theta_;
  Eigen::Matrix2d P_;
  double forgetting_;
};

struct MultiRegionStats {
  size_t transitions = 0, graph_edges = 0, refinements = 0, failed_edges = 0;
  bool fell_back_to_astar = false;
};

class MultiRegionPlanner {
 public:
  MultiRegionPlanner(RobotProfile robot, PlanningConfig config);

  // Decomposes new terrain (the map changed). The cost models are kept.
  void setTerrain(std::span<const TerrainPolygon> polygons);
  const Decomposition& terrain() const { return terrain_; }
  const RobotProfile& robot() const { return robot_; }

  // Plans for `request`; InvalidArgument for a malformed request, FailedPrecondition when
  // the start is off the terrain or a point goal far outside it. Not thread-safe: the cost models
  // learn from every plan.
  StatusOr<Plan> plan(const PlanRequest& request, MultiRegionStats* stats = nullptr);

  const RlsCostModel& costModel(PrimitiveKind kind) const { return cost_models_[int(kind)]; }
  PrimitiveKind kindOf(Label label) const;

 private:
  struct Transition;
  Status checkRequest(const PlanRequest& request) const;
  // The region of the surface the robot standing at `start_W` is on, or -1.
  int startRegion(const Eigen::Vector3d& start_W) const;
  Status checkGoalNearTerrain(const Eigen::Vector3d& goal_W) const;
  internal::TransitionGraph buildGraph(const PlanRequest& request, int start_region,
                                       int goal_region) const;
  // Solves the route's unsolved edges in order, up to the first that fails (removed from the
  // graph), adding the primitive planners' expansions to `expansions`; true when every edge
  // was already solved (the route is the plan).
  bool solveRoute(const std::vector<int>& route, internal::TransitionGraph& graph,
                  const PlanRequest& request, MultiRegionStats& stats, size_t& expansions);
  StatusOr<Plan> solveEdge(PrimitiveKind kind, const RobotState& from, const RobotState& to,
                           std::vector<int> allowed, const PlanRequest& request) const;
  std::vector<Transition> sampleTransitions() const;
  double expectedCost(PrimitiveKind kind, double distance_m) const;

  RobotProfile robot_;
  PlanningConfig config_;
  Decomposition terrain_;
  std::vector<Eigen::Vector2d> fall_line_;  // per region: uphill unit direction (zero if flat)
  std::vector<RlsCostModel> cost_models_, time_models_;
  std::array<int64_t, kPrimitiveKindCount> attempts_{}, successes_{};
};

}  // namespace flatland::planning

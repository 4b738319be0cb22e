// The primitive planner for unlabelled (or any) terrain, JFR 2009 section 6.3: A* over
// (x, y, heading) on the decomposition's grid, successors from the gait primitives (walk
// straight or on an arc, turn in place, climb), every pose checked against walls, ceilings and
// steps and costed with the seven execution-cost features; straight-line heuristic.
// Assisted teleoperation (section 7) enters through the query: when the goal cannot be reached
// within the search budget the best partial plan is returned, judged by cost plus the
// early-termination penalty p(q) = A * |t - x(q)|; aggressiveness sets A, the budget and how
// greedy the search is.
#pragma once

#include <algorithm>
#include <array>
#include <optional>
#include <utility>
#include <vector>

#include "planning/execution_cost.h"
#include "planning/plan.h"
#include "planning/planning_config.h"
#include "planning/primitive_planner.h"
#include "planning/terrain.h"

namespace flatland::planning {

// The penalty weight A of section 7 (cost units per metre short of the target) and the
// heuristic inflation for an aggressiveness in [0, 1].
double earlyTerminationWeight(double aggressiveness, double cheapest_cost_per_m);
double heuristicInflation(double aggressiveness);

class AStarPlanner : public PrimitivePlanner {
 public:
  AStarPlanner(const Decomposition& terrain, const RobotProfile& robot,
               const PlanningConfig& config);

  // A plan that reaches the goal (reached_goal), the best partial plan when it cannot be
  // reached, or InvalidArgument / FailedPrecondition naming what is wrong with the request
  // (a start off the terrain, or in a wall).
  StatusOr<Plan> plan(const PrimitiveQuery& query) const override;
  // Where a joystick query's search heads: its virtual goal along the line (section 7), or
  // the horizon point when the line has no ground to stand on.
  StatusOr<Eigen::Vector3d> lineGoal(const PrimitiveQuery& query) const;

 private:
  class Search;
  // Where the search heads: a point goal or a joystick's virtual goal (with its line).
  struct Target {
    Eigen::Vector3d point_W;
    Eigen::Vector2d line_direction;  // unit; zero for a point goal
    Eigen::Vector2d line_origin_W;   // a point of the line, x-y
  };
  // The start's grid cell and surface; InvalidArgument or FailedPrecondition when it is not
  // finite or not on terrain the robot can stand on.
  StatusOr<std::pair<GridCell, int>> startOf(const PlanRequest& request) const;
  StatusOr<Target> targetOf(const PrimitiveQuery& query) const;

  const Decomposition& terrain_;
  const RobotProfile& robot_;
  const PlanningConfig& config_;
  ExecutionCost cost_;
  // The gaits a move may use by the label it lands on, resolved from the profile's names
  // once (looking them up per move was a fifth of the search's time): turning in place, and
  // for a move the cheapest walking gait, then stair and obstacle climbing; null where the
  // robot has no such gait or the gait does not take the label.
  struct MoveGait {
    const GaitProfile* profile = nullptr;
    Gait gait{};
    bool climbing = false;
  };
  std::array<MoveGait, kLabelCount> turn_gaits_;
  std::array<std::array<MoveGait, 3>, kLabelCount> move_gaits_;
};

// Groups a state sequence into segments of one gait and terrain label; states[i] was reached
// with gaits[i] (gaits[0] ignored) at cost costs[i] with features features[i] x length.
std::vector<PlanSegment> segmentsFrom(const std::vector<RobotState>& states,
                                      const std::vector<Gait>& gaits,
                                      const std::vector<Label>& labels,
                                      const std::vector<double>& costs,
                                      const std::vector<CostFeatures>& features);

}  // namespace flatland::planning

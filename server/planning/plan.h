// What the planners return (JFR 2009 sections 6 and 7): a trajectory of gait segments over
// labelled terrain with its execution cost and how it was found. Frame W, z up; metres,
// radians. The same structure goes on the wire as flatland.v1.Plan.
#pragma once

#include <Eigen/Core>
#include <array>
#include <optional>
#include <string>
#include <vector>

#include "core/label.h"
#include "core/status.h"
#include "planning/robot_profile.h"

namespace flatland::planning {

// The robot on the terrain: position of its base centre (on the surface) and heading.
struct RobotState {
  Eigen::Vector3d position_W = Eigen::Vector3d::Zero();
  double theta_rad = 0;
};

// The robot's state as estimated from the sensor frame of source time `stamp_s`.
struct RobotEstimate {
  RobotState state;
  double stamp_s = 0;
};

inline constexpr int kCostFeatureCount = 7;
// The execution-cost features of section 6.3, in the paper's order (see execution_cost.h).
using CostFeatures = std::array<double, kCostFeatureCount>;

struct PlanSegment {
  Gait gait = Gait::kSlowWalk;
  Label terrain = Label::kUnknown;
  std::vector<RobotState> waypoints;  // the first is where the segment starts
  double cost = 0;
  CostFeatures features{};  // accumulated over the segment (feature x length)
  double length_m = 0;
};

struct Plan {
  std::vector<PlanSegment> segments;
  double cost = 0;
  bool reached_goal = false;  // false: the best partial plan (early termination, section 7)
  double planning_ms = 0;
  size_t expansions = 0;  // search effort (A* states, OMPL states, refinement queries)
  std::string planner;    // which planner produced it
};

// A goal for the robot: a point (reach it within tolerance_m) or a direction to follow
// (joystick: a line from the start, section 7).
struct PlanRequest {
  RobotState start;
  Eigen::Vector3d goal_W = Eigen::Vector3d::Zero();
  std::optional<Eigen::Vector2d> direction;  // line following instead of a point goal
  // A point of the line in W, x-y, where it is not the start: a held joystick keeps its line
  // where it was pushed, so that replanning from wherever the robot has got to does not move it.
  std::optional<Eigen::Vector2d> line_origin_W;
  double goal_tolerance_m = 0.15;
  double aggressiveness = 0.5;  // [0, 1]
};

}  // namespace flatland::planning

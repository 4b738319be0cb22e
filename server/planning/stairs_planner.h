// The stairs primitive planner of JFR 2009 section 6.3: turn in place towards the goal, then
// climb (or descend) the straight line to it in the stair gait, following the surface height
// column by column (a 1D check). It plans only along the fall line of the stairs it crosses
// (within kMaxStairHeadingDeg); otherwise, or where the line leaves the allowed regions or a
// footprint does not fit, it returns a plan with reached_goal false and no segments.
#pragma once

#include <Eigen/Core>
#include <span>

#include "planning/planning_config.h"
#include "planning/primitive_planner.h"
#include "planning/robot_profile.h"
#include "planning/terrain.h"

namespace flatland::planning {

inline constexpr double kMaxStairHeadingDeg = 20;     // stairs are climbed along their fall line
inline constexpr double kSteerWhileClimbingDeg = 10;  // a smaller turn needs no turn in place

class StairsPlanner : public PrimitivePlanner {
 public:
  // `fall_line_by_region`: each region's uphill unit direction in x-y (zero where it is flat).
  StairsPlanner(const Decomposition& terrain, const RobotProfile& robot,
                const PlanningConfig& config, std::span<const Eigen::Vector2d> fall_line_by_region);

  StatusOr<Plan> plan(const PrimitiveQuery& query) const override;

 private:
  const Decomposition& terrain_;
  const RobotProfile& robot_;
  const PlanningConfig& config_;
  std::span<const Eigen::Vector2d> fall_line_;
};

}  // namespace flatland::planning

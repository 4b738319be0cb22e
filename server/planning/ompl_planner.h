// The flat-ground primitive planner of JFR 2009 section 6.3: OMPL's SBL (or, as a benchmark
// peer, RRTConnect) over SE(2) with car-like Reeds-Shepp or Dubins curves of the robot's
// turning radius, valid where the whole footprint stands on the allowed flat regions with the
// fast gait. Open flat ground rarely needs sampling: unless planning.flat_ground_direct_first
// is off, the single curve from start to goal is checked first (OMPL's motion check) and is
// the plan when valid. OMPL stays behind this interface; its log goes to Flatland's.
#pragma once

#include "planning/astar_planner.h"

namespace flatland::planning {

enum class SamplingPlanner { kSbl, kRrtConnect };

class OmplPlanner : public PrimitivePlanner {
 public:
  OmplPlanner(const Decomposition& terrain, const RobotProfile& robot, const PlanningConfig& config,
              SamplingPlanner algorithm = SamplingPlanner::kSbl);

  // A plan reaching the goal (reached_goal), or one with reached_goal false and no segments
  // when none was found within max_planning_time_ms; InvalidArgument / FailedPrecondition for
  // a start or goal off the allowed terrain.
  StatusOr<Plan> plan(const PrimitiveQuery& query) const override;

 private:
  const Decomposition& terrain_;
  const RobotProfile& robot_;
  const PlanningConfig& config_;
  SamplingPlanner algorithm_;
  ExecutionCost cost_;
};

}  // namespace flatland::planning

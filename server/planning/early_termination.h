// Early termination (JFR 2009 section 7) of a plan that is already made: the prefix worth
// its cost. A joystick's route through several regions is planned to its virtual goal whole,
// then cut where going on costs more than the progress it makes is worth to the operator's
// aggressiveness, as the A* search judges its partial plans.
#pragma once

#include <Eigen/Core>

#include "planning/plan.h"

namespace flatland::planning {

// The prefix of `plan` (cut at a waypoint) that minimises its cost plus `penalty_per_m` times
// what is left to `target_W` (metres across plus metres up or down). A plan worth its cost to
// the end comes back whole; a cut one has reached_goal false and the cost of what is kept.
Plan cutWhereProgressStopsPaying(Plan plan, const Eigen::Vector3d& target_W, double penalty_per_m);

}  // namespace flatland::planning

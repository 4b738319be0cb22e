#include "planning/planning_config.h"

#include "core/config.h"

namespace flatland::planning {

using namespace config;  // NOLINT: the require* checks

Status PlanningConfig::validate() const {
  if (cost_weights.size() != 7) {
    return fieldError("cost_weights", "needs the 7 feature weights of JFR 2009 section 6.3, got " +
                                          std::to_string(cost_weights.size()));
  }
  for (double w : cost_weights) RETURN_IF_ERROR(requireNonNegative("cost_weights", w));
  return firstError(
      {requirePositive("grid_resolution_m", grid_resolution_m),
       requireInRange("astar_theta_bins", astar_theta_bins, 4, 255),
       requirePositive("astar_max_expansions", astar_max_expansions),
       requirePositive("line_horizon_m", line_horizon_m),
       requireNonNegative("max_goal_outside_map_m", max_goal_outside_map_m),
       requirePositive("sbl_range_m", sbl_range_m),
       requireOneOf("flat_ground_curves", flat_ground_curves, {"reeds_shepp", "dubins"}),
       requirePositive("max_planning_time_ms", max_planning_time_ms),
       requirePositive("transition_samples", transition_samples),
       requireNonNegative("planning_time_weight", planning_time_weight),
       requireInRange("rls_forgetting", rls_forgetting, 0.5, 1),
       requireInRange("default_aggressiveness", default_aggressiveness, 0, 1),
       requireNonNegative("line_following_weight", line_following_weight),
       requirePositive("carrot_lookahead_m", carrot_lookahead_m),
       requireNonNegative("held_replan_remaining_m", held_replan_remaining_m)});
}

}  // namespace flatland::planning

// Configuration of terrain decomposition, the primitive planners, the multi-region planner
// and assisted teleoperation (JFR 2009 sections 6 and 7).
#pragma once

#include <string>
#include <vector>

#include "core/status.h"

namespace flatland::planning {

struct PlanningConfig {
  std::string robot_profile = "config/robots/rhex.yaml";
  double grid_resolution_m = 0.05;    // x-y raster of the decomposition (section 6.2)
  int astar_theta_bins = 16;          // heading discretisation of the A* lattice
  int astar_max_expansions = 200000;  // search budget at aggressiveness 1 (a quarter at 0)
  double line_horizon_m = 3.0;        // joystick: the virtual goal at most this far along the line
  // A point goal farther than this (x-y) outside the mapped terrain is refused, not searched.
  double max_goal_outside_map_m = 5.0;
  // Weights of the seven execution-cost features of section 6.3, in the paper's order:
  // roll/tilt of the plane under the robot, mean squared deviation, max deviation, mean normal
  // pitch and roll, normal spread, projected-area ratio (missing data), gait constant.
  std::vector<double> cost_weights = {1.0, 4.0, 2.0, 1.0, 1.0, 2.0, 1.0};
  double sbl_range_m = 0.5;                        // OMPL SBL step for flat ground (section 6.3)
  std::string flat_ground_curves = "reeds_shepp";  // reeds_shepp | dubins
  bool flat_ground_direct_first = true;  // try the one curve from start to goal before SBL
  int64_t ompl_seed = 7;                 // OMPL's random seed (set once per process)
  double max_planning_time_ms = 200;
  int transition_samples = 10;          // per region pair, section 6.4
  double planning_time_weight = 0.01;   // cost units per ms of planning in edge costs
  double rls_forgetting = 0.98;         // cost model a_p d + b_p, section 6.4
  double default_aggressiveness = 0.5;  // section 7
  double line_following_weight = 5.0;   // section 7: joystick direction penalty
  // The robot link's carrot: the active plan's waypoints this far ahead of the robot.
  double carrot_lookahead_m = 1.0;
  // A held joystick's plan is kept until less than this of it is left, so the robot follows
  // one plan instead of the first steps of a new one from every command.
  double held_replan_remaining_m = 1.5;

  template <typename F>
  void fields(F& f) {
    f("robot_profile", robot_profile);
    f("grid_resolution_m", grid_resolution_m);
    f("astar_theta_bins", astar_theta_bins);
    f("astar_max_expansions", astar_max_expansions);
    f("line_horizon_m", line_horizon_m);
    f("max_goal_outside_map_m", max_goal_outside_map_m);
    f("cost_weights", cost_weights);
    f("sbl_range_m", sbl_range_m);
    f("flat_ground_curves", flat_ground_curves);
    f("flat_ground_direct_first", flat_ground_direct_first);
    f("ompl_seed", ompl_seed);
    f("max_planning_time_ms", max_planning_time_ms);
    f("transition_samples", transition_samples);
    f("planning_time_weight", planning_time_weight);
    f("rls_forgetting", rls_forgetting);
    f("default_aggressiveness", default_aggressiveness);
    f("line_following_weight", line_following_weight);
    f("carrot_lookahead_m", carrot_lookahead_m);
    f("held_replan_remaining_m", held_replan_remaining_m);
  }
  Status validate() const;
};

}  // namespace flatland::planning

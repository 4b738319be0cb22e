// The robot the planner plans for (JFR 2009 section 6): its footprint, the clearance it needs,
// the steps and slopes it can take and its gaits with their costs. Loaded from a YAML profile
// (config/robots/*.yaml). Lengths in metres, angles in degrees, costs per metre travelled.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "core/label.h"
#include "core/status.h"

namespace flatland::planning {

// The gait primitives of JFR 2009 section 6.3; numbers match flatland.v1.Gait on the wire.
enum class Gait : uint8_t {
  kFastWalk = 1,
  kSlowWalk = 2,
  kTurnInPlace = 3,
  kStairClimb = 4,
  kObstacleClimb = 5,
};
std::string_view gaitName(Gait gait);

struct GaitProfile {
  std::string name;  // fast_walk | slow_walk | turn_in_place | stair_climb | obstacle_climb
  double speed_m_s = 0;
  double turn_rate_rad_s = 1.0;  // how fast it turns (a simulated robot's kinematics)
  double cost_per_m = 1;         // the gait constant of the execution cost (section 6.3)
  double turn_cost_per_rad = 0;
  std::vector<std::string> labels;  // terrain labels it may be used on

  template <typename F>
  void fields(F& f) {
    f("name", name);
    f("speed_m_s", speed_m_s);
    f("turn_rate_rad_s", turn_rate_rad_s);
    f("cost_per_m", cost_per_m);
    f("turn_cost_per_rad", turn_cost_per_rad);
    f("labels", labels);
  }
  Status validate() const;
  Gait gait() const;  // valid after validate()
  bool allows(Label label) const;
};

struct RobotProfile {
  std::string name;
  double length_m = 0.55, width_m = 0.40, height_m = 0.30;
  // Kept clear around the footprint when planning: the plan must hold with the pose and the
  // map a few centimetres off, and with the start snapped to the grid.
  double footprint_margin_m = 0;
  double max_step_m = 0.08;
  double max_stair_rise_m = 0.22;
  double max_slope_deg = 25;
  double turning_radius_m = 0.3;  // of its car-like flat-ground paths
  std::vector<GaitProfile> gaits;

  template <typename F>
  void fields(F& f) {
    f("name", name);
    f("length_m", length_m);
    f("width_m", width_m);
    f("footprint_margin_m", footprint_margin_m);
    f("height_m", height_m);
    f("max_step_m", max_step_m);
    f("max_stair_rise_m", max_stair_rise_m);
    f("max_slope_deg", max_slope_deg);
    f("turning_radius_m", turning_radius_m);
    f("gaits", gaits);
  }
  Status validate() const;
  // The profile of `gait`, or nullptr when the robot does not have it.
  const GaitProfile* find(Gait gait) const;
  // The cheapest moving gait allowed on `label`, or nullptr.
  const GaitProfile* cheapestOn(Label label) const;
};

// Reads and validates a profile; errors name the file, line and key.
StatusOr<RobotProfile> loadRobotProfile(const std::string& path);

}  // namespace flatland::planning

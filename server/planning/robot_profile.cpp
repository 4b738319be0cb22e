#include "planning/robot_profile.h"

#include <algorithm>
#include <array>

#include "core/config.h"

namespace flatland::planning {
namespace {

constexpr std::array<Gait, 5> kGaits = {Gait::kFastWalk, Gait::kSlowWalk, Gait::kTurnInPlace,
                                        Gait::kStairClimb, Gait::kObstacleClimb};

}  // namespace

using namespace config;  // NOLINT: the require* checks

std::string_view gaitName(Gait gait) {
  switch (gait) {
    case Gait::kFastWalk:
      return "fast_walk";
    case Gait::kSlowWalk:
      return "slow_walk";
    case Gait::kTurnInPlace:
      return "turn_in_place";
    case Gait::kStairClimb:
      return "stair_climb";
    case Gait::kObstacleClimb:
      return "obstacle_climb";
  }
  return "unknown";
}

Gait GaitProfile::gait() const {
  for (Gait g : kGaits) {
    if (gaitName(g) == name) return g;
  }
  return Gait::kSlowWalk;
}

bool GaitProfile::allows(Label label) const {
  return std::find(labels.begin(), labels.end(), labelName(label)) != labels.end();
}

Status GaitProfile::validate() const {
  RETURN_IF_ERROR(requireOneOf(
      "name", name, {"fast_walk", "slow_walk", "turn_in_place", "stair_climb", "obstacle_climb"}));
  for (const auto& label : labels) {
    RETURN_IF_ERROR(requireOneOf("labels", label,
                                 {"ground", "level", "vertical", "stairs", "unknown", "ramp"}));
  }
  return firstError({requireNonNegative("speed_m_s", speed_m_s),
                     requirePositive("turn_rate_rad_s", turn_rate_rad_s),
                     requireNonNegative("cost_per_m", cost_per_m),
                     requireNonNegative("turn_cost_per_rad", turn_cost_per_rad)});
}

Status RobotProfile::validate() const {
  RETURN_IF_ERROR(firstError(
      {requirePositive("length_m", length_m), requirePositive("width_m", width_m),
       requireNonNegative("footprint_margin_m", footprint_margin_m),
       requirePositive("height_m", height_m), requireNonNegative("max_step_m", max_step_m),
       requireNonNegative("max_stair_rise_m", max_stair_rise_m),
       requireInRange("max_slope_deg", max_slope_deg, 0, 89),
       requirePositive("turning_radius_m", turning_radius_m)}));
  if (gaits.empty()) return fieldError("gaits", "a robot needs at least one gait");
  for (size_t i = 0; i < gaits.size(); ++i) {
    for (size_t j = 0; j < i; ++j) {
      if (gaits[i].name == gaits[j].name)
        return fieldError("gaits", "gait '" + gaits[i].name + "' is listed twice");
    }
  }
  return okStatus();
}

const GaitProfile* RobotProfile::find(Gait gait) const {
  for (const auto& g : gaits) {
    if (g.gait() == gait) return &g;
  }
  return nullptr;
}

const GaitProfile* RobotProfile::cheapestOn(Label label) const {
  const GaitProfile* best = nullptr;
  for (const auto& g : gaits) {
    if (g.gait() == Gait::kTurnInPlace || !g.allows(label)) continue;
    if (!best || g.cost_per_m < best->cost_per_m) best = &g;
  }
  return best;
}

StatusOr<RobotProfile> loadRobotProfile(const std::string& path) {
  RobotProfile profile;
  RETURN_IF_ERROR(loadConfig(path, {}, profile));
  return profile;
}

}  // namespace flatland::planning

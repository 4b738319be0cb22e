// JSON of the plan API (POST /api/v1/plan): the request a script sends and the plan it gets,
// with the same fields as flatland.v1.PlanRequest / Plan. Request:
//   {"goal": [x, y, z]} or {"direction": [dx, dy]}        (metres, frame W; one of the two)
//   "aggressiveness": a in [0, 1]                          (optional, planning default)
//   "start": {"x":..,"y":..,"z":..,"theta":..}             (optional: the robot's pose)
//   "goal_tolerance_m": t                                  (optional)
// Plan: the JSON of protocol/plan_json.h, which flatland-cli prints too.
#pragma once

#include <nlohmann/json.hpp>
#include <optional>

#include "core/status.h"
#include "planning/plan.h"

namespace flatland::service {

// InvalidArgument naming the field that is missing, of the wrong type, not finite or out of
// range, or unknown. `robot` is the start when the request gives none (FailedPrecondition
// when neither has one).
StatusOr<planning::PlanRequest> planRequestFromJson(
    const nlohmann::json& body, const std::optional<planning::RobotState>& robot,
    double default_aggressiveness);
nlohmann::json planToJson(const planning::Plan& plan);

}  // namespace flatland::service

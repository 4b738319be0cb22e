// The plan API over WebSocket: flatland.v1.PlanRequest / TeleopCommand in, flatland.v1.Plan
// out, with the same checks and fields as the JSON of plan_json.h.
#pragma once

#include <optional>

#include "core/status.h"
#include "flatland/v1/flatland.pb.h"
#include "planning/plan.h"

namespace flatland::service {

// InvalidArgument naming the bad field (non-finite goal, aggressiveness outside [0, 1]);
// FailedPrecondition when the robot has no pose yet.
StatusOr<planning::PlanRequest> planRequestFromProto(
    const v1::PlanRequest& request, const std::optional<planning::RobotState>& robot);
// A teleop intent as a plan request (JFR 2009 section 7): a joystick direction becomes a line
// to follow in W, a point target a goal. The line goes through `pushed_from` (where a held
// joystick was pushed), at the direction relative to its heading; without it, through the
// robot's pose. InvalidArgument for a stop command (it plans nothing), a missing intent or bad
// numbers.
StatusOr<planning::PlanRequest> planRequestFromTeleop(
    const v1::TeleopCommand& command, const std::optional<planning::RobotState>& robot,
    const std::optional<planning::RobotState>& pushed_from = std::nullopt);

v1::Plan planToProto(const planning::Plan& plan);
// What a client receives for a planning outcome: the plan; a failure about the request as a
// Plan with status INVALID_REQUEST (InvalidArgument) or NO_PATH (the rest); a failure of the
// service itself (Unavailable, ResourceExhausted, Internal) as that Status.
StatusOr<v1::Plan> planOutcomeToProto(const StatusOr<planning::Plan>& outcome);

}  // namespace flatland::service

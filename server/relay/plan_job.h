// Plan requests through a relay (proto/flatland/nats/v1/relay.proto, PlanJob / PlanReply):
// the relay sends planning's request to the robot's server on flatland.NAME.plan, and the
// server answers with the plan or why there is none.
#pragma once

#include <optional>

#include "core/status.h"
#include "flatland/nats/v1/relay.pb.h"
#include "planning/plan.h"

namespace flatland::relay {

nats::v1::PlanJob planJobOf(const planning::PlanRequest& request);
// The request a job asks for, from `start` (the server's own estimate) when given, else the
// job's. InvalidArgument naming a field that is not finite or out of range.
StatusOr<planning::PlanRequest> planRequestOf(const nats::v1::PlanJob& job,
                                              const std::optional<planning::RobotState>& start);

nats::v1::PlanReply planReplyOf(const StatusOr<planning::Plan>& outcome);
// The outcome a reply carries (a plan's failure as the Status the server had, in kind).
StatusOr<planning::Plan> planOutcomeOf(const nats::v1::PlanReply& reply);

}  // namespace flatland::relay

// Errors and plan failures as WebSocket clients receive them.
#pragma once

#include <memory>

#include "core/status.h"
#include "flatland/v1/flatland.pb.h"

namespace flatland::service::internal {

// The Error a status stands for, answering request `seq`.
v1::Error errorOf(const Status& status, uint64_t seq);

// An Error message with the status's code and message, answering request `seq`.
std::shared_ptr<v1::ServerMessage> errorMessage(const Status& status, uint64_t seq);

// A planning failure as clients receive it: a Plan with its status and message, or an Error
// when it is not about the request (the planner is busy or stopped).
std::shared_ptr<v1::ServerMessage> planFailureMessage(const Status& status, uint64_t seq);

}  // namespace flatland::service::internal

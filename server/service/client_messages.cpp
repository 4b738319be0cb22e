#include "service/internal/client_messages.h"

#include "service/plan_proto.h"

namespace flatland::service::internal {
namespace {

v1::Error::Code errorCode(StatusCode code) {
  switch (code) {
    case StatusCode::kInvalidArgument:
    case StatusCode::kOutOfRange:
      return v1::Error::CODE_INVALID_ARGUMENT;
    case StatusCode::kPermissionDenied:
      return v1::Error::CODE_PERMISSION_DENIED;
    case StatusCode::kResourceExhausted:
      return v1::Error::CODE_RESOURCE_EXHAUSTED;
    case StatusCode::kFailedPrecondition:
    case StatusCode::kNotFound:
      return v1::Error::CODE_FAILED_PRECONDITION;
    case StatusCode::kUnavailable:
      return v1::Error::CODE_UNAVAILABLE;
    default:
      return v1::Error::CODE_INTERNAL;
  }
}

}  // namespace

v1::Error errorOf(const Status& status, uint64_t seq) {
  v1::Error error;
  error.set_code(errorCode(status.code()));
  error.set_message(status.message());
  error.set_request_seq(seq);
  return error;
}

std::shared_ptr<v1::ServerMessage> errorMessage(const Status& status, uint64_t seq) {
  auto message = std::make_shared<v1::ServerMessage>();
  *message->mutable_error() = errorOf(status, seq);
  return message;
}

std::shared_ptr<v1::ServerMessage> planFailureMessage(const Status& status, uint64_t seq) {
  const StatusOr<v1::Plan> outcome = planOutcomeToProto(status);
  if (!outcome.ok()) return errorMessage(outcome.status(), seq);
  auto message = std::make_shared<v1::ServerMessage>();
  *message->mutable_plan() = *outcome;
  message->mutable_plan()->set_request_seq(seq);
  return message;
}

}  // namespace flatland::service::internal

#include "service/teleop_lease.h"

namespace flatland::service {

bool tokensEqual(const std::string& a, const std::string& b) {
  // Every byte of the longer string is visited whatever the contents.
  const size_t n = std::max(a.size(), b.size());
  unsigned char diff = a.size() == b.size() ? 0 : 1;
  for (size_t i = 0; i < n; ++i) {
    const unsigned char x = i < a.size() ? static_cast<unsigned char>(a[i]) : 0;
    const unsigned char y = i < b.size() ? static_cast<unsigned char>(b[i]) : 0;
    diff |= static_cast<unsigned char>(x ^ y);
  }
  return diff == 0;
}

TeleopLease::TeleopLease(std::string control_token, std::chrono::milliseconds deadman_timeout,
                         std::chrono::milliseconds lease_timeout)
    : token_(std::move(control_token)),
      deadman_timeout_(deadman_timeout),
      lease_timeout_(lease_timeout) {}

Status TeleopLease::command(uint64_t client, const std::string& token, Clock::time_point now) {
  if (token_.empty())
    return permissionDenied("teleop is disabled: the server has no control token configured");
  if (!tokensEqual(token, token_)) return permissionDenied("teleop: wrong control token");
  expire(now);
  if (holder_ && *holder_ != client)
    return failedPrecondition("teleop: another client holds the control lease");
  holder_ = client;
  last_command_ = now;
  stopped_ = false;
  stop_reason_.clear();
  return okStatus();
}

void TeleopLease::stop(uint64_t client, const std::string& reason) {
  if (holder_ != client) return;
  stopped_ = true;
  stop_reason_ = reason;
  stop_cause_ = StopCause::kOperator;
}

void TeleopLease::disconnect(uint64_t client) {
  if (holder_ != client) return;
  holder_.reset();
  if (!stopped_) {
    stopped_ = true;
    stop_reason_ = "controller disconnected";
    stop_cause_ = StopCause::kDisconnected;
  }
}

bool TeleopLease::expire(Clock::time_point now) {
  if (!holder_) return false;
  const auto silent = now - last_command_;
  bool stopped_now = false;
  if (!stopped_ && silent > deadman_timeout_) {
    stopped_ = true;
    stop_reason_ =
        "deadman: no teleop command for " + std::to_string(deadman_timeout_.count()) + " ms";
    stop_cause_ = StopCause::kDeadman;
    stopped_now = true;
  }
  if (silent > lease_timeout_) holder_.reset();
  return stopped_now;
}

}  // namespace flatland::service

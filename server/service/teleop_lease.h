// The control lease of assisted teleoperation (docs/design.md, "Protocol"): one holder at a time,
// who must present the control token and keep commanding. A holder silent for the deadman timeout
// stops the robot (JFR 2009 section 7: the robot must not run on a stale command); silent for
// the lease timeout, it loses the lease. Not thread-safe: the service calls it on one strand.
#pragma once

#include <chrono>
#include <cstdint>
#include <optional>
#include <string>

#include "core/status.h"

namespace flatland::service {

// Compares secrets in time independent of where they differ.
bool tokensEqual(const std::string& a, const std::string& b);

class TeleopLease {
 public:
  using Clock = std::chrono::steady_clock;
  // Why the robot is stopped.
  enum class StopCause { kNoController, kOperator, kDeadman, kDisconnected };

  // An empty `control_token` disables teleoperation.
  TeleopLease(std::string control_token, std::chrono::milliseconds deadman_timeout,
              std::chrono::milliseconds lease_timeout);

  // A command from client `client` with `token` at `now`: PermissionDenied (teleop disabled,
  // wrong token) or FailedPrecondition (another client holds the lease); on success the
  // client holds the lease and the robot is no longer stopped.
  Status command(uint64_t client, const std::string& token, Clock::time_point now);
  // The holder stops the robot itself (an operator stop).
  void stop(uint64_t client, const std::string& reason);
  // The client went away: it loses the lease, and the robot stops if it was driving.
  void disconnect(uint64_t client);
  // Applies the timeouts at `now`; true when this call stopped the robot (deadman).
  bool expire(Clock::time_point now);

  std::optional<uint64_t> holder() const { return holder_; }
  bool stopped() const { return stopped_; }
  const std::string& stopReason() const { return stop_reason_; }
  StopCause stopCause() const { return stop_cause_; }

 private:
  std::string token_;
  std::chrono::milliseconds deadman_timeout_, lease_timeout_;
  std::optional<uint64_t> holder_;
  Clock::time_point last_command_;
  bool stopped_ = true;
  std::string stop_reason_ = "no controller";
  StopCause stop_cause_ = StopCause::kNoController;
};

}  // namespace flatland::service

// The hub of a server's WebSocket sessions: broadcasts, the teleop lease, the deadman, plan
// requests under a rate limit and teleop plans coalesced to the newest.
#pragma once

#include <chrono>
#include <memory>
#include <mutex>
#include <optional>
#include <unordered_map>

#include "core/metrics.h"
#include "flatland/v1/flatland.pb.h"
#include "service/http_server.h"
#include "service/teleop_lease.h"

namespace flatland::service::internal {

class WsSession;

class Hub {
 public:
  Hub(const ServiceConfig& config, Backend& backend, metrics::Registry& registry);

  void join(uint64_t id, const std::shared_ptr<WsSession>& session);
  void leave(uint64_t id);
  // Posts `message` to every session's strand (a plan's request_seq only to `requester`).
  void broadcast(const std::shared_ptr<const v1::ServerMessage>& message, uint64_t requester = 0);

  // A teleop command from session `id` (request sequence `seq`): the lease decides, then its
  // intent is planned; teleop plans are coalesced (one in flight, the newest waits) and
  // broadcast. The returned error goes back to the sender only.
  Status teleop(uint64_t id, const v1::TeleopCommand& command, uint64_t seq);
  // A plan request from session `id`, rate-limited over all clients (ResourceExhausted
  // beyond the limit); the plan is broadcast, a failure goes back to the sender.
  Status plan(uint64_t id, const v1::PlanRequest& request, uint64_t seq);
  // Applies the deadman and lease timeouts; broadcasts the stop when the deadman fires.
  void expire(std::chrono::steady_clock::time_point now);

  v1::RobotState robotState() const;

 private:
  struct TeleopJob {
    uint64_t session;
    planning::PlanRequest request;
    uint64_t seq;
  };
  void submitTeleopPlan(uint64_t id, planning::PlanRequest request, uint64_t seq);
  void deliver(uint64_t id, uint64_t seq, StatusOr<planning::Plan> plan);
  std::shared_ptr<const v1::ServerMessage> robotStateMessage() const;  // with mutex_ held

  Backend& backend_;
  double plan_rate_limit_per_s_;
  mutable std::mutex mutex_;
  std::unordered_map<uint64_t, std::weak_ptr<WsSession>> sessions_;
  TeleopLease lease_;
  bool teleop_plan_in_flight_ = false;
  std::optional<TeleopJob> teleop_waiting_;
  uint64_t plans_sent_ = 0;
  double plan_tokens_ = 0;
  std::chrono::steady_clock::time_point plan_tokens_at_ = std::chrono::steady_clock::now();
  metrics::Counter& teleop_commands_;
  metrics::Counter& teleop_refused_;
  metrics::Counter& deadman_stops_;
  metrics::Counter& plans_broadcast_;
};

}  // namespace flatland::service::internal

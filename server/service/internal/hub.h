// The hub of a server's WebSocket sessions: broadcasts, the teleop lease, the deadman, plan
// requests under a rate limit, teleop plans coalesced to the newest, and the robot link's
// executor: the lease holder's latest plan, followed from the robot's pose into motion
// commands, until a stop (operator, deadman, lost lease, lost tracking, goal reached, the
// robot blocked).
#pragma once

#include <chrono>
#include <memory>
#include <mutex>
#include <optional>
#include <unordered_map>

#include "core/metrics.h"
#include "flatland/v1/flatland.pb.h"
#include "planning/plan_follower.h"
#include "service/http_server.h"
#include "service/teleop_lease.h"

namespace flatland::service::internal {

class WsSession;

class Hub {
 public:
  Hub(const ServiceConfig& config, Backend& backend, metrics::Registry& registry);

  void join(uint64_t id, const std::shared_ptr<WsSession>& session);
  // A client of another process (a relay's viewer), a session whose messages go to `post`.
  void joinRemote(uint64_t id, HttpServer::Post post);
  void leave(uint64_t id);
  // Posts `message` to every session's strand (a plan's request_seq only to `requester`),
  // and gives it to the broadcast listener; remote clients get only what is posted to them.
  void broadcast(const std::shared_ptr<const v1::ServerMessage>& message, uint64_t requester = 0);
  void setBroadcastListener(HttpServer::BroadcastListener listener);
  void postTo(uint64_t id, std::shared_ptr<const v1::ServerMessage> message);

  // A teleop command from session `id` (request sequence `seq`): the lease decides, then its
  // intent is planned; teleop plans are coalesced (one in flight, the newest waits) and
  // broadcast. The returned error goes back to the sender only. On a relay
  // (Backend::teleop_forward) it goes to the robot's server instead.
  Status teleop(uint64_t id, const v1::TeleopCommand& command, uint64_t seq);
  // A plan request from session `id`, rate-limited over all clients (ResourceExhausted
  // beyond the limit); the plan is broadcast, a failure goes back to the sender.
  Status plan(uint64_t id, const v1::PlanRequest& request, uint64_t seq);
  // Applies the deadman and lease timeouts; broadcasts the stop when the deadman fires.
  void expire(std::chrono::steady_clock::time_point now);

  v1::RobotState robotState() const;
  // The newest plan broadcast to the viewers (a ServerMessage with a plan), or null.
  std::shared_ptr<const v1::ServerMessage> latestPlan() const;

  // The robot link's command now (called at 10 Hz while a robot is connected).
  v1::MotionCommand motionCommand(std::chrono::steady_clock::time_point now);
  // The robot's report; blocked or e-stopped drops the active plan.
  void robotFeedback(const v1::RobotFeedback& feedback);
  // The robot link went down: its plan is dropped, so a robot that comes back stands still.
  void robotLinkDown();

 private:
  struct TeleopJob {
    uint64_t session;
    planning::PlanRequest request;
    uint64_t seq;
  };
  void submitTeleopPlan(uint64_t id, planning::PlanRequest request, uint64_t seq);
  // Sends the plan; the message sent, null for a failure.
  std::shared_ptr<const v1::ServerMessage> deliver(uint64_t id, uint64_t seq,
                                                   StatusOr<planning::Plan> plan);
  // The plan a held joystick's `request` keeps, or null: the plan the robot (online) follows,
  // for the same intent, with more than backend_.held_replan_remaining_m (or half of a shorter
  // plan) of it left.
  std::shared_ptr<const v1::ServerMessage> keptPlan(const planning::PlanRequest& request) const;
  // The lease holder's plan becomes the one the robot follows (with mutex_ held); false when
  // it does not.
  bool execute(uint64_t session, uint64_t plan_id, const planning::Plan& plan,
               double aggressiveness, double goal_tolerance_m);
  // A stop command for `reason`, dropping the active plan (with mutex_ held).
  v1::MotionCommand stopCommand(v1::StopReason reason);
  std::shared_ptr<const v1::ServerMessage> robotStateMessage() const;  // with mutex_ held

  Backend& backend_;
  double plan_rate_limit_per_s_;
  mutable std::mutex mutex_;
  std::unordered_map<uint64_t, std::weak_ptr<WsSession>> sessions_;
  std::unordered_map<uint64_t, HttpServer::Post> remote_;
  HttpServer::BroadcastListener broadcast_listener_;
  TeleopLease lease_;
  bool teleop_plan_in_flight_ = false;
  std::optional<TeleopJob> teleop_waiting_;
  std::optional<planning::RobotState> joystick_pushed_from_;  // while the joystick is held
  uint64_t plans_sent_ = 0;
  std::shared_ptr<const v1::ServerMessage> latest_plan_;
  double plan_tokens_ = 0;
  std::chrono::steady_clock::time_point plan_tokens_at_ = std::chrono::steady_clock::now();
  metrics::Counter& teleop_commands_;
  metrics::Counter& teleop_refused_;
  metrics::Counter& deadman_stops_;
  metrics::Counter& plans_broadcast_;
  // The executor's state.
  std::optional<planning::PlanFollower> follower_;
  uint64_t executed_plan_id_ = 0;
  std::shared_ptr<const v1::ServerMessage> executed_plan_;  // as it was sent
  std::optional<Eigen::Vector2d> executed_direction_;       // of the followed plan's request
  double executed_aggressiveness_ = 0;
  v1::StopReason held_stop_ = v1::STOP_REASON_NO_PLAN;  // why there is no plan to follow
  std::optional<v1::RobotFeedback> feedback_;
};

}  // namespace flatland::service::internal

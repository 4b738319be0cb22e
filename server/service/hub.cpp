#include "service/internal/hub.h"

#include <algorithm>

#include "core/log.h"
#include "service/internal/client_messages.h"
#include "service/internal/ws_session.h"
#include "service/plan_proto.h"

namespace flatland::service::internal {
using Clock = std::chrono::steady_clock;

Hub::Hub(const ServiceConfig& config, Backend& backend, metrics::Registry& registry)
    : backend_(backend),
      plan_rate_limit_per_s_(config.plan_rate_limit_per_s),
      lease_(config.control_token, std::chrono::milliseconds(config.deadman_timeout_ms),
             std::chrono::milliseconds(config.lease_timeout_ms)),
      plan_tokens_(config.plan_rate_limit_per_s),
      teleop_commands_(registry.counter("teleop_commands", "Teleop commands accepted")),
      teleop_refused_(registry.counter("teleop_refused", "Teleop commands refused (token, lease)")),
      deadman_stops_(registry.counter("deadman_stops", "Robot stops by the deadman timeout")),
      plans_broadcast_(registry.counter("plans_broadcast", "Plans sent to every viewer")) {}

void Hub::join(uint64_t id, const std::shared_ptr<WsSession>& session) {
  std::lock_guard lock(mutex_);
  sessions_[id] = session;
}

void Hub::joinRemote(uint64_t id, HttpServer::Post post) {
  std::lock_guard lock(mutex_);
  remote_[id] = std::move(post);
}

void Hub::setBroadcastListener(HttpServer::BroadcastListener listener) {
  std::lock_guard lock(mutex_);
  broadcast_listener_ = std::move(listener);
}

void Hub::leave(uint64_t id) {
  if (backend_.teleop_forward.left) backend_.teleop_forward.left(id);
  std::shared_ptr<const v1::ServerMessage> stopped;
  {
    std::lock_guard lock(mutex_);
    sessions_.erase(id);
    remote_.erase(id);
    const bool was_driving = lease_.holder() == id && !lease_.stopped();
    lease_.disconnect(id);
    if (was_driving) stopped = robotStateMessage();
  }
  if (stopped) broadcast(stopped);
}

void Hub::broadcast(const std::shared_ptr<const v1::ServerMessage>& message, uint64_t requester) {
  std::vector<std::shared_ptr<WsSession>> sessions;
  HttpServer::BroadcastListener listener;
  {
    std::lock_guard lock(mutex_);
    if (message->has_plan()) latest_plan_ = message;
    for (const auto& [id, weak] : sessions_)
      if (auto session = weak.lock()) sessions.push_back(std::move(session));
    listener = broadcast_listener_;
  }
  if (listener) listener(message, requester);
  // request_seq numbers the requester's messages: other viewers get the plan without it.
  std::shared_ptr<v1::ServerMessage> anonymous;
  if (message->has_plan() && message->plan().request_seq() != 0) {
    anonymous = std::make_shared<v1::ServerMessage>(*message);
    anonymous->mutable_plan()->set_request_seq(0);
  }
  for (const auto& session : sessions)
    session->post(anonymous && session->id() != requester ? anonymous : message);
}

std::shared_ptr<const v1::ServerMessage> Hub::latestPlan() const {
  std::lock_guard lock(mutex_);
  return latest_plan_;
}

v1::RobotState Hub::robotState() const {
  if (backend_.relayed_state)
    if (std::optional<v1::RobotState> relayed = backend_.relayed_state()) return *relayed;
  v1::RobotState state;
  if (const auto robot = estimatedRobotState(backend_)) {
    v1::PoseMsg* pose = state.mutable_t_w_b();
    pose->mutable_translation()->set_x(robot->position_W.x());
    pose->mutable_translation()->set_y(robot->position_W.y());
    pose->mutable_translation()->set_z(robot->position_W.z());
    pose->mutable_rotation()->set_w(std::cos(robot->theta_rad / 2));
    pose->mutable_rotation()->set_z(std::sin(robot->theta_rad / 2));
    state.set_tracking("ok");
  } else {
    state.set_tracking("unknown");
  }
  state.set_stamp_s(std::chrono::duration<double>(Clock::now().time_since_epoch()).count());
  state.set_stopped(lease_.stopped());
  state.set_stop_reason(lease_.stopReason());
  state.set_robot_link(backend_.robot_link ? backend_.robot_link->state() : v1::ROBOT_LINK_NONE);
  if (feedback_) *state.mutable_feedback() = *feedback_;
  return state;
}

std::shared_ptr<const v1::ServerMessage> Hub::robotStateMessage() const {
  auto message = std::make_shared<v1::ServerMessage>();
  *message->mutable_robot_state() = robotState();
  return message;
}

void Hub::expire(Clock::time_point now) {
  std::shared_ptr<const v1::ServerMessage> stopped;
  {
    std::lock_guard lock(mutex_);
    if (lease_.expire(now)) {
      deadman_stops_.increment();
      stopped = robotStateMessage();
    }
  }
  if (stopped) broadcast(stopped);
}

Status Hub::teleop(uint64_t id, const v1::TeleopCommand& command, uint64_t seq) {
  if (backend_.teleop_forward.command) return backend_.teleop_forward.command(id, command, seq);
  const std::optional<planning::RobotState> robot = estimatedRobotState(backend_);
  std::optional<planning::RobotState> pushed_from;
  bool held = false;
  {
    std::lock_guard lock(mutex_);
    const Clock::time_point now = Clock::now();
    if (lease_.expire(now)) deadman_stops_.increment();  // no tick came between the commands
    held = lease_.holder() == id && !lease_.stopped();
    // Still the push that set the joystick's heading: the holder's commands, the robot not
    // stopped, or stopped by the deadman only (its commands came late; a joystick let go sends
    // stops).
    const bool same_push =
        lease_.holder() == id &&
        (!lease_.stopped() || lease_.stopCause() == TeleopLease::StopCause::kDeadman);
    if (Status granted = lease_.command(id, command.control_token(), now); !granted.ok()) {
      teleop_refused_.increment();
      return granted;
    }
    teleop_commands_.increment();
    // A held joystick keeps the line of the pose the robot had when it was pushed: the line
    // stays put in W while the robot turns along the plan and drifts off it, instead of
    // turning and moving with it.
    if (!same_push || !command.has_direction_rad()) joystick_pushed_from_.reset();
    if (command.has_direction_rad() && !joystick_pushed_from_ && robot)
      joystick_pushed_from_ = robot;
    pushed_from = joystick_pushed_from_;
  }
  if (command.has_stop()) {
    std::shared_ptr<const v1::ServerMessage> stopped;
    {
      std::lock_guard lock(mutex_);
      lease_.stop(id, "operator stop");
      follower_.reset();
      held_stop_ = v1::STOP_REASON_OPERATOR;
      stopped = robotStateMessage();
    }
    broadcast(stopped);
    return okStatus();
  }
  if (!backend_.plan) return unavailable("planning is not available on this server");
  auto request = planRequestFromTeleop(command, robot, pushed_from);
  if (!request.ok()) return request.status();
  if (held) {
    if (auto kept = keptPlan(*request)) {
      // Answered by the plan the robot follows, so that every command has its plan.
      auto answer = std::make_shared<v1::ServerMessage>(*kept);
      answer->mutable_plan()->set_request_seq(seq);
      postTo(id, std::move(answer));
      return okStatus();
    }
  }
  submitTeleopPlan(id, std::move(*request), seq);
  return okStatus();
}

std::shared_ptr<const v1::ServerMessage> Hub::keptPlan(const planning::PlanRequest& request) const {
  std::lock_guard lock(mutex_);
  const bool robot_online =
      backend_.robot_link && backend_.robot_link->state() == v1::ROBOT_LINK_ONLINE;
  if (robot_online && follower_ && request.direction && executed_direction_ &&
      (*request.direction - *executed_direction_).norm() < 1e-9 &&
      request.aggressiveness == executed_aggressiveness_ &&
      // A plan shorter than that is kept until half of it is done: replanned on every
      // command, the robot would only ever run the first steps of each.
      follower_->remainingM() >
          std::min(backend_.held_replan_remaining_m, 0.5 * follower_->lengthM()))
    return executed_plan_;
  return nullptr;
}

// One teleop plan in flight; a newer command replaces the one waiting, so the planner always
// works on the operator's latest intent.
void Hub::submitTeleopPlan(uint64_t id, planning::PlanRequest request, uint64_t seq) {
  {
    std::lock_guard lock(mutex_);
    if (teleop_plan_in_flight_) {
      teleop_waiting_ = TeleopJob{id, std::move(request), seq};
      return;
    }
    teleop_plan_in_flight_ = true;
  }
  auto done = [this, id, seq, direction = request.direction,
               aggressiveness = request.aggressiveness,
               tolerance_m = request.goal_tolerance_m](StatusOr<planning::Plan> plan) {
    const std::shared_ptr<const v1::ServerMessage> sent = deliver(id, seq, plan);
    std::optional<TeleopJob> next;
    {
      std::lock_guard lock(mutex_);
      if (sent && execute(id, sent->plan().plan_id(), *plan, aggressiveness, tolerance_m)) {
        executed_plan_ = sent;
        executed_direction_ = direction;
        executed_aggressiveness_ = aggressiveness;
      }
      teleop_plan_in_flight_ = false;
      next.swap(teleop_waiting_);
    }
    if (next) submitTeleopPlan(next->session, std::move(next->request), next->seq);
  };
  if (Status queued = backend_.plan(request, done); !queued.ok()) {
    {
      std::lock_guard lock(mutex_);
      teleop_plan_in_flight_ = false;
    }
    deliver(id, seq, queued);
  }
}

// A plan goes to every viewer; a failure only to the client that asked.
std::shared_ptr<const v1::ServerMessage> Hub::deliver(uint64_t id, uint64_t seq,
                                                      StatusOr<planning::Plan> plan) {
  if (plan.ok()) {
    auto message = std::make_shared<v1::ServerMessage>();
    *message->mutable_plan() = planToProto(*plan);
    message->mutable_plan()->set_request_seq(seq);
    uint64_t plan_id = 0;
    {
      std::lock_guard lock(mutex_);
      plan_id = ++plans_sent_;
    }
    message->mutable_plan()->set_plan_id(plan_id);
    plans_broadcast_.increment();
    broadcast(message, id);
    return message;
  }
  postTo(id, planFailureMessage(plan.status(), seq));
  return nullptr;
}

void Hub::postTo(uint64_t id, std::shared_ptr<const v1::ServerMessage> message) {
  std::shared_ptr<WsSession> session;
  HttpServer::Post remote;
  {
    std::lock_guard lock(mutex_);
    if (const auto it = sessions_.find(id); it != sessions_.end()) session = it->second.lock();
    if (const auto it = remote_.find(id); it != remote_.end()) remote = it->second;
  }
  if (session) session->post(std::move(message));
  if (remote) remote(std::move(message));
}

bool Hub::execute(uint64_t session, uint64_t plan_id, const planning::Plan& plan,
                  double aggressiveness, double goal_tolerance_m) {
  // Only the lease holder drives, and not once it stopped or lost the lease.
  if (!backend_.robot_profile || lease_.holder() != session || lease_.stopped()) return false;
  if (plan.segments.empty() || plan.segments.front().waypoints.empty()) return false;
  follower_.emplace(plan, *backend_.robot_profile, aggressiveness, backend_.carrot_lookahead_m,
                    goal_tolerance_m);
  executed_plan_id_ = plan_id;
  return true;
}

v1::MotionCommand Hub::stopCommand(v1::StopReason reason) {
  follower_.reset();
  held_stop_ = reason;
  v1::MotionCommand command;
  command.set_plan_id(executed_plan_id_);
  command.set_stop(true);
  command.set_stop_reason(reason);
  return command;
}

v1::MotionCommand Hub::motionCommand(Clock::time_point now) {
  std::shared_ptr<const v1::ServerMessage> stopped;
  v1::MotionCommand command;
  {
    std::lock_guard lock(mutex_);
    // The deadman holds on the robot's own tick, with or without viewers ticking.
    if (lease_.expire(now)) {
      deadman_stops_.increment();
      stopped = robotStateMessage();
    }
    if (lease_.stopped()) {
      using Cause = TeleopLease::StopCause;
      switch (lease_.stopCause()) {
        case Cause::kOperator:
          command = stopCommand(v1::STOP_REASON_OPERATOR);
          break;
        case Cause::kDeadman:
          command = stopCommand(v1::STOP_REASON_DEADMAN);
          break;
        case Cause::kDisconnected:
          command = stopCommand(v1::STOP_REASON_LEASE_LOST);
          break;
        case Cause::kNoController:
          command = stopCommand(v1::STOP_REASON_NO_PLAN);
          break;
      }
    } else if (!follower_) {
      command = stopCommand(held_stop_);
    } else if (const auto estimate = backend_.robot ? backend_.robot() : std::nullopt; !estimate) {
      command = stopCommand(v1::STOP_REASON_TRACKING_LOST);
    } else {
      const planning::RobotState* robot = &estimate->state;
      const planning::FollowStep step = follower_->step(*robot);
      if (step.reached) {
        command = stopCommand(v1::STOP_REASON_GOAL_REACHED);
      } else {
        command.set_plan_id(executed_plan_id_);
        command.set_gait(static_cast<v1::Gait>(step.gait));
        command.set_speed_limit_m_s(step.speed_limit_m_s);
        command.set_stop_reason(v1::STOP_REASON_NONE);
        v1::Waypoint* estimated = command.mutable_estimated_pose();
        estimated->set_x(robot->position_W.x());
        estimated->set_y(robot->position_W.y());
        estimated->set_z(robot->position_W.z());
        estimated->set_theta(robot->theta_rad);
        command.set_estimated_pose_stamp_s(estimate->stamp_s);
        for (const planning::RobotState& w : step.carrot) {
          v1::Waypoint* waypoint = command.add_carrot();
          waypoint->set_x(w.position_W.x());
          waypoint->set_y(w.position_W.y());
          waypoint->set_z(w.position_W.z());
          waypoint->set_theta(w.theta_rad);
        }
      }
    }
  }
  if (stopped) broadcast(stopped);
  return command;
}

void Hub::robotFeedback(const v1::RobotFeedback& feedback) {
  std::lock_guard lock(mutex_);
  feedback_ = feedback;
  if (feedback.state() == v1::RobotFeedback::STATE_BLOCKED ||
      feedback.state() == v1::RobotFeedback::STATE_ESTOPPED) {
    follower_.reset();
    held_stop_ = v1::STOP_REASON_PLAN_BLOCKED;
  }
}

void Hub::robotLinkDown() {
  std::lock_guard lock(mutex_);
  follower_.reset();
  held_stop_ = v1::STOP_REASON_NO_PLAN;
  feedback_.reset();
}

Status Hub::plan(uint64_t id, const v1::PlanRequest& request, uint64_t seq) {
  {
    std::lock_guard lock(mutex_);
    const auto now = Clock::now();
    plan_tokens_ =
        std::min(plan_rate_limit_per_s_,
                 plan_tokens_ + plan_rate_limit_per_s_ *
                                    std::chrono::duration<double>(now - plan_tokens_at_).count());
    plan_tokens_at_ = now;
    if (plan_tokens_ < 1)
      return resourceExhausted("plan requests are limited to " +
                               std::to_string(plan_rate_limit_per_s_) + " per second");
    plan_tokens_ -= 1;
  }
  if (!backend_.plan) return unavailable("planning is not available on this server");
  auto converted = planRequestFromProto(request, estimatedRobotState(backend_));
  if (!converted.ok()) return converted.status();
  const Status queued = backend_.plan(*converted, [this, id, seq](StatusOr<planning::Plan> plan) {
    deliver(id, seq, std::move(plan));
  });
  return queued;
}

}  // namespace flatland::service::internal

#include "relay/plan_job.h"

#include <cmath>

#include "protocol/plan_json.h"
#include "service/plan_proto.h"

namespace flatland::relay {
namespace {

constexpr int kLastStatusCode = static_cast<int>(StatusCode::kInternal);

planning::RobotState stateOf(const v1::Waypoint& w) { return {{w.x(), w.y(), w.z()}, w.theta()}; }

// v1::Plan from planToProto back into planning's plan.
planning::Plan planOf(const v1::Plan& in) {
  planning::Plan plan;
  plan.reached_goal = in.status() == v1::PLAN_STATUS_SOLVED;
  plan.planner = in.planner();
  plan.expansions = static_cast<size_t>(in.expansions());
  plan.cost = in.total_cost();
  plan.planning_ms = in.planning_time_ms();
  for (const v1::PlanSegment& s : in.segments()) {
    planning::PlanSegment& segment = plan.segments.emplace_back();
    segment.gait = static_cast<planning::Gait>(s.gait());
    segment.terrain = static_cast<Label>(s.terrain());
    segment.cost = s.cost();
    segment.length_m = s.length_m();
    for (int k = 0; k < planning::kCostFeatureCount; ++k) {
      const auto it = s.cost_breakdown().find(protocol::kCostFeatureNames[k]);
      if (it != s.cost_breakdown().end()) segment.features[k] = it->second;
    }
    for (const v1::Waypoint& w : s.waypoints()) segment.waypoints.push_back(stateOf(w));
  }
  return plan;
}

}  // namespace

nats::v1::PlanJob planJobOf(const planning::PlanRequest& request) {
  nats::v1::PlanJob job;
  v1::Waypoint* start = job.mutable_start();
  start->set_x(request.start.position_W.x());
  start->set_y(request.start.position_W.y());
  start->set_z(request.start.position_W.z());
  start->set_theta(request.start.theta_rad);
  job.mutable_goal()->set_x(request.goal_W.x());
  job.mutable_goal()->set_y(request.goal_W.y());
  job.mutable_goal()->set_z(request.goal_W.z());
  if (request.direction) {
    job.set_follow_direction(true);
    job.set_direction_x(request.direction->x());
    job.set_direction_y(request.direction->y());
    if (request.line_origin_W) {
      job.mutable_line_origin()->set_x(request.line_origin_W->x());
      job.mutable_line_origin()->set_y(request.line_origin_W->y());
    }
  }
  job.set_goal_tolerance_m(request.goal_tolerance_m);
  job.set_aggressiveness(request.aggressiveness);
  return job;
}

StatusOr<planning::PlanRequest> planRequestOf(const nats::v1::PlanJob& job,
                                              const std::optional<planning::RobotState>& start) {
  planning::PlanRequest request;
  request.start = start.value_or(stateOf(job.start()));
  request.goal_W = {job.goal().x(), job.goal().y(), job.goal().z()};
  if (job.follow_direction()) {
    const Eigen::Vector2d direction(job.direction_x(), job.direction_y());
    if (!direction.allFinite() || direction.norm() < 1e-9)
      return invalidArgument("relayed plan request: direction must be a finite non-zero vector");
    request.direction = direction.normalized();
    if (job.has_line_origin()) {
      request.line_origin_W = Eigen::Vector2d(job.line_origin().x(), job.line_origin().y());
      if (!request.line_origin_W->allFinite())
        return invalidArgument("relayed plan request: line_origin is not finite");
    }
  }
  request.goal_tolerance_m = job.goal_tolerance_m();
  request.aggressiveness = job.aggressiveness();
  if (!request.start.position_W.allFinite() || !std::isfinite(request.start.theta_rad))
    return invalidArgument("relayed plan request: start is not finite");
  if (!request.goal_W.allFinite())
    return invalidArgument("relayed plan request: goal is not finite");
  if (!(request.goal_tolerance_m > 0) || !std::isfinite(request.goal_tolerance_m))
    return invalidArgument("relayed plan request: goal_tolerance_m must be > 0");
  if (!(request.aggressiveness >= 0 && request.aggressiveness <= 1))
    return invalidArgument("relayed plan request: aggressiveness must be within [0, 1]");
  return request;
}

nats::v1::PlanReply planReplyOf(const StatusOr<planning::Plan>& outcome) {
  nats::v1::PlanReply reply;
  if (outcome.ok()) {
    *reply.mutable_plan() = service::planToProto(*outcome);
  } else {
    reply.set_error_code(static_cast<int32_t>(outcome.status().code()));
    reply.set_error(outcome.status().message());
  }
  return reply;
}

StatusOr<planning::Plan> planOutcomeOf(const nats::v1::PlanReply& reply) {
  if (reply.error_code() == 0) return planOf(reply.plan());
  const int code = reply.error_code();
  if (code < 0 || code > kLastStatusCode)
    return internalError("relayed plan: the server answered with error code " +
                         std::to_string(code));
  return Status(static_cast<StatusCode>(code), reply.error());
}

}  // namespace flatland::relay

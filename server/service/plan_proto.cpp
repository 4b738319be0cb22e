#include "service/plan_proto.h"

#include <cmath>
#include <iterator>
#include <string>

#include "protocol/plan_json.h"

namespace flatland::service {
namespace {

Status checkAggressiveness(double a, const char* message) {
  if (!std::isfinite(a) || a < 0 || a > 1)
    return invalidArgument(std::string(message) + ": aggressiveness must be within [0, 1]");
  return okStatus();
}

StatusOr<Eigen::Vector3d> point(const v1::Vec3& v, const std::string& field) {
  const Eigen::Vector3d p(v.x(), v.y(), v.z());
  if (!p.allFinite()) return invalidArgument(field + " is not finite");
  return p;
}

StatusOr<planning::RobotState> start(const std::optional<planning::RobotState>& robot,
                                     const char* message) {
  if (!robot) return failedPrecondition(std::string(message) + ": the robot has no pose yet");
  return *robot;
}

}  // namespace

StatusOr<planning::PlanRequest> planRequestFromProto(
    const v1::PlanRequest& request, const std::optional<planning::RobotState>& robot) {
  planning::PlanRequest out;
  ASSIGN_OR_RETURN(out.start, start(robot, "plan request"));
  if (!request.has_goal()) return invalidArgument("plan request: goal is missing");
  ASSIGN_OR_RETURN(out.goal_W, point(request.goal(), "plan request: goal"));
  RETURN_IF_ERROR(checkAggressiveness(request.aggressiveness(), "plan request"));
  out.aggressiveness = request.aggressiveness();
  return out;
}

StatusOr<planning::PlanRequest> planRequestFromTeleop(
    const v1::TeleopCommand& command, const std::optional<planning::RobotState>& robot,
    const std::optional<planning::RobotState>& pushed_from) {
  RETURN_IF_ERROR(checkAggressiveness(command.aggressiveness(), "teleop"));
  planning::PlanRequest out;
  out.aggressiveness = command.aggressiveness();
  switch (command.intent_case()) {
    case v1::TeleopCommand::kDirectionRad: {
      if (!std::isfinite(command.direction_rad()))
        return invalidArgument("teleop: direction_rad is not finite");
      ASSIGN_OR_RETURN(out.start, start(robot, "teleop"));
      const double heading_W =
          (pushed_from ? pushed_from->theta_rad : out.start.theta_rad) + command.direction_rad();
      out.direction = Eigen::Vector2d(std::cos(heading_W), std::sin(heading_W));
      if (pushed_from) out.line_origin_W = pushed_from->position_W.head<2>();
      return out;
    }
    case v1::TeleopCommand::kPointTarget: {
      ASSIGN_OR_RETURN(out.start, start(robot, "teleop"));
      ASSIGN_OR_RETURN(out.goal_W, point(command.point_target(), "teleop: point_target"));
      return out;
    }
    case v1::TeleopCommand::kStop:
      return invalidArgument("teleop: a stop command plans nothing");
    case v1::TeleopCommand::INTENT_NOT_SET:
      break;
  }
  return invalidArgument("teleop: give one of direction_rad, point_target or stop");
}

StatusOr<v1::Plan> planOutcomeToProto(const StatusOr<planning::Plan>& outcome) {
  if (outcome.ok()) return planToProto(*outcome);
  const StatusCode code = outcome.status().code();
  if (code == StatusCode::kUnavailable || code == StatusCode::kResourceExhausted ||
      code == StatusCode::kInternal)
    return outcome.status();
  v1::Plan plan;
  plan.set_status(code == StatusCode::kInvalidArgument ? v1::PLAN_STATUS_INVALID_REQUEST
                                                       : v1::PLAN_STATUS_NO_PATH);
  plan.set_message(outcome.status().message());
  return plan;
}

v1::Plan planToProto(const planning::Plan& plan) {
  v1::Plan out;
  out.set_status(plan.reached_goal ? v1::PLAN_STATUS_SOLVED : v1::PLAN_STATUS_PARTIAL);
  out.set_message(plan.planner);
  out.set_planner(plan.planner);
  out.set_expansions(plan.expansions);
  out.set_total_cost(plan.cost);
  out.set_planning_time_ms(plan.planning_ms);
  for (const planning::PlanSegment& s : plan.segments) {
    v1::PlanSegment* segment = out.add_segments();
    segment->set_gait(static_cast<v1::Gait>(s.gait));
    segment->set_terrain(static_cast<v1::Label>(s.terrain));
    segment->set_cost(s.cost);
    segment->set_length_m(s.length_m);
    static_assert(std::size(protocol::kCostFeatureNames) == planning::kCostFeatureCount);
    for (int k = 0; k < planning::kCostFeatureCount; ++k)
      (*segment->mutable_cost_breakdown())[protocol::kCostFeatureNames[k]] = s.features[k];
    for (const planning::RobotState& w : s.waypoints) {
      v1::Waypoint* waypoint = segment->add_waypoints();
      waypoint->set_x(w.position_W.x());
      waypoint->set_y(w.position_W.y());
      waypoint->set_z(w.position_W.z());
      waypoint->set_theta(w.theta_rad);
    }
  }
  return out;
}

}  // namespace flatland::service

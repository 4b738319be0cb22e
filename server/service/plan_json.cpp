#include "service/plan_json.h"

#include <cmath>
#include <string>

#include "protocol/plan_json.h"
#include "service/plan_proto.h"

namespace flatland::service {
namespace {

StatusOr<double> number(const nlohmann::json& value, const std::string& field) {
  if (!value.is_number()) return invalidArgument("plan request: '" + field + "' must be a number");
  const double v = value.get<double>();
  if (!std::isfinite(v)) return invalidArgument("plan request: '" + field + "' is not finite");
  return v;
}

StatusOr<Eigen::VectorXd> vector(const nlohmann::json& value, const std::string& field,
                                 size_t size) {
  if (!value.is_array() || value.size() != size) {
    return invalidArgument("plan request: '" + field + "' must be an array of " +
                           std::to_string(size) + " numbers");
  }
  Eigen::VectorXd out(size);
  for (size_t i = 0; i < size; ++i) {
    ASSIGN_OR_RETURN(out[i], number(value[i], field + "[" + std::to_string(i) + "]"));
  }
  return out;
}

}  // namespace

StatusOr<planning::PlanRequest> planRequestFromJson(
    const nlohmann::json& body, const std::optional<planning::RobotState>& robot,
    double default_aggressiveness) {
  if (!body.is_object()) return invalidArgument("plan request: the body must be a JSON object");
  for (const auto& [key, value] : body.items()) {
    if (key != "goal" && key != "direction" && key != "aggressiveness" && key != "start" &&
        key != "goal_tolerance_m") {
      return invalidArgument("plan request: unknown field '" + key +
                             "' (known: goal, direction, aggressiveness, start, goal_tolerance_m)");
    }
  }
  planning::PlanRequest request;
  const bool has_goal = body.contains("goal"), has_direction = body.contains("direction");
  if (has_goal == has_direction)
    return invalidArgument("plan request: give exactly one of 'goal' and 'direction'");
  if (has_goal) {
    ASSIGN_OR_RETURN(const Eigen::VectorXd goal, vector(body["goal"], "goal", 3));
    request.goal_W = goal;
  } else {
    ASSIGN_OR_RETURN(const Eigen::VectorXd direction, vector(body["direction"], "direction", 2));
    if (!(direction.norm() > 0)) return invalidArgument("plan request: 'direction' is zero");
    request.direction = Eigen::Vector2d(direction);
  }
  request.aggressiveness = default_aggressiveness;
  if (body.contains("aggressiveness")) {
    ASSIGN_OR_RETURN(request.aggressiveness, number(body["aggressiveness"], "aggressiveness"));
    if (request.aggressiveness < 0 || request.aggressiveness > 1)
      return invalidArgument("plan request: 'aggressiveness' must be within [0, 1]");
  }
  if (body.contains("goal_tolerance_m")) {
    ASSIGN_OR_RETURN(request.goal_tolerance_m,
                     number(body["goal_tolerance_m"], "goal_tolerance_m"));
    if (!(request.goal_tolerance_m > 0))
      return invalidArgument("plan request: 'goal_tolerance_m' must be positive");
  }
  if (body.contains("start")) {
    const nlohmann::json& start = body["start"];
    if (!start.is_object())
      return invalidArgument("plan request: 'start' must be an object {x, y, z, theta}");
    for (const char* key : {"x", "y", "z", "theta"}) {
      if (!start.contains(key))
        return invalidArgument(std::string("plan request: 'start.") + key + "' is missing");
    }
    ASSIGN_OR_RETURN(request.start.position_W.x(), number(start["x"], "start.x"));
    ASSIGN_OR_RETURN(request.start.position_W.y(), number(start["y"], "start.y"));
    ASSIGN_OR_RETURN(request.start.position_W.z(), number(start["z"], "start.z"));
    ASSIGN_OR_RETURN(request.start.theta_rad, number(start["theta"], "start.theta"));
  } else if (robot) {
    request.start = *robot;
  } else {
    return failedPrecondition("plan request: no 'start' given and the robot has no pose yet");
  }
  return request;
}

nlohmann::json planToJson(const planning::Plan& plan) {
  return nlohmann::json::parse(protocol::planToJsonText(planToProto(plan)));
}

}  // namespace flatland::service

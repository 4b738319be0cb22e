#include "service/plan_json.h"

#include <gtest/gtest.h>

#include "protocol/plan_json.h"
#include "service/plan_proto.h"

namespace flatland::service {
namespace {

using nlohmann::json;

std::string errorOf(const json& body, bool with_robot = true) {
  const std::optional<planning::RobotState> robot =
      with_robot ? std::optional<planning::RobotState>(planning::RobotState{{1, 2, 0}, 0.5})
                 : std::nullopt;
  const auto request = planRequestFromJson(body, robot, 0.5);
  EXPECT_FALSE(request.ok()) << body.dump();
  return request.ok() ? "" : request.status().message();
}

TEST(PlanJsonTest, ReadsGoalsDirectionsAndStarts) {
  const planning::RobotState robot{{1, 2, 0}, 0.5};
  auto request = planRequestFromJson(json::parse(R"({"goal": [4, 5, 0.5]})"), robot, 0.4);
  ASSERT_TRUE(request.ok()) << request.status();
  EXPECT_EQ(request->goal_W, Eigen::Vector3d(4, 5, 0.5));
  EXPECT_EQ(request->start.position_W, robot.position_W);  // the robot's pose by default
  EXPECT_DOUBLE_EQ(request->aggressiveness, 0.4);
  request = planRequestFromJson(json::parse(R"({"direction": [0, 2], "aggressiveness": 0.9,
                      "start": {"x": 3, "y": 1, "z": 0.2, "theta": 1.5}, "goal_tolerance_m": 0.3})"),
                                std::nullopt, 0.4);
  ASSERT_TRUE(request.ok()) << request.status();
  ASSERT_TRUE(request->direction);
  EXPECT_EQ(*request->direction, Eigen::Vector2d(0, 2));
  EXPECT_DOUBLE_EQ(request->aggressiveness, 0.9);
  EXPECT_DOUBLE_EQ(request->start.theta_rad, 1.5);
  EXPECT_DOUBLE_EQ(request->goal_tolerance_m, 0.3);
}

TEST(PlanJsonTest, BadRequestsNameTheField) {
  EXPECT_NE(errorOf(json::array()).find("JSON object"), std::string::npos);
  EXPECT_NE(errorOf(json::object()).find("exactly one"), std::string::npos);
  EXPECT_NE(errorOf(json::parse(R"({"goal": [1, 2, 3], "direction": [1, 0]})")).find("exactly one"),
            std::string::npos);
  EXPECT_NE(errorOf(json::parse(R"({"goal": [1, "a", 3]})")).find("goal[1]"), std::string::npos);
  EXPECT_NE(errorOf(json::parse(R"({"goal": [1, 2]})")).find("'goal'"), std::string::npos);
  EXPECT_NE(errorOf(json::parse(R"({"direction": [0, 0]})")).find("zero"), std::string::npos);
  EXPECT_NE(
      errorOf(json::parse(R"({"goal": [1, 2, 3], "aggressiveness": -0.1})")).find("aggressiveness"),
      std::string::npos);
  EXPECT_NE(errorOf(json::parse(R"({"goal": [1, 2, 3], "start": {"x": 1, "y": 2, "z": 0}})"))
                .find("start.theta"),
            std::string::npos);
  EXPECT_NE(errorOf(json::parse(R"({"goal": [1, 2, 3], "gaol": 1})")).find("'gaol'"),
            std::string::npos);
  EXPECT_NE(errorOf(json::parse(R"({"goal": [1, 2, 3], "goal_tolerance_m": 0})"))
                .find("goal_tolerance_m"),
            std::string::npos);
  // No start and no robot pose yet.
  const auto none = planRequestFromJson(json::parse(R"({"goal": [1, 2, 3]})"), std::nullopt, 0.5);
  EXPECT_EQ(none.status().code(), StatusCode::kFailedPrecondition);
}

TEST(PlanJsonTest, PlansBecomeJson) {
  planning::Plan plan;
  plan.reached_goal = true;
  plan.cost = 3.5;
  plan.planner = "multi_region";
  planning::PlanSegment segment;
  segment.gait = planning::Gait::kStairClimb;
  segment.terrain = Label::kStairs;
  segment.cost = 3.5;
  segment.length_m = 1.2;
  segment.waypoints = {{{0, 0, 0}, 0}, {{1.2, 0, 0.5}, 0.1}};
  plan.segments.push_back(segment);
  segment.features[1] = 0.25;
  plan.segments.push_back(segment);
  plan.expansions = 42;
  const json out = planToJson(plan);
  EXPECT_EQ(out["status"], "solved");
  EXPECT_TRUE(out["reached_goal"].get<bool>());
  EXPECT_EQ(out["planner"], "multi_region");
  EXPECT_EQ(out["expansions"].get<int>(), 42);
  EXPECT_EQ(out["segments"][0]["gait"], "stair_climb");
  EXPECT_EQ(out["segments"][0]["terrain"], "stairs");
  EXPECT_EQ(out["segments"][0]["length_m"].get<double>(), 1.2);
  EXPECT_EQ(out["segments"][0]["waypoints"][1][2].get<double>(), 0.5);
  EXPECT_EQ(out["segments"][0]["features"].size(), 7u);
  EXPECT_EQ(out["segments"][1]["features"][1].get<double>(), 0.25) << "in kCostFeatureNames order";
  // The WebSocket's Plan, as flatland-cli prints it, is the same JSON.
  EXPECT_EQ(json::parse(protocol::planToJsonText(planToProto(plan))), out);
  // A refusal: its status and message, no segments.
  const auto refused = planOutcomeToProto(failedPrecondition("plan: the goal is far"));
  ASSERT_TRUE(refused.ok());
  const json no_path = json::parse(protocol::planToJsonText(*refused));
  EXPECT_EQ(no_path["status"], "no_path");
  EXPECT_FALSE(no_path["reached_goal"].get<bool>());
  EXPECT_EQ(no_path["message"], "plan: the goal is far");
}

}  // namespace
}  // namespace flatland::service

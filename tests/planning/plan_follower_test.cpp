#include "planning/plan_follower.h"

#include <gtest/gtest.h>

#include <cmath>

#include "test_data.h"

namespace flatland::planning {
namespace {

RobotProfile rhex() {
  return *loadRobotProfile(flatland::testing::sourcePath("config/robots/rhex.yaml"));
}

RobotState at(double x, double y = 0) { return {Eigen::Vector3d(x, y, 0), 0}; }

// 0..2 m fast walk, then 2..3 m stair climb, waypoints every 0.25 m.
Plan straightPlan() {
  Plan plan;
  PlanSegment walk;
  walk.gait = Gait::kFastWalk;
  walk.terrain = Label::kGround;
  for (int i = 0; i <= 8; ++i) walk.waypoints.push_back(at(0.25 * i));
  PlanSegment climb;
  climb.gait = Gait::kStairClimb;
  climb.terrain = Label::kStairs;
  for (int i = 8; i <= 12; ++i) climb.waypoints.push_back(at(0.25 * i));
  plan.segments = {walk, climb};
  plan.reached_goal = true;
  return plan;
}

TEST(PlanFollowerTest, TheCarrotLeadsByTheLookaheadInTheGaitOfTheSegment) {
  const RobotProfile robot = rhex();
  PlanFollower follower(straightPlan(), robot, /*aggressiveness=*/1.0, /*lookahead_m=*/1.0,
                        /*goal_tolerance_m=*/0.15);
  FollowStep step = follower.step(at(0.1, 0.05));
  EXPECT_EQ(step.gait, Gait::kFastWalk);
  EXPECT_DOUBLE_EQ(step.speed_limit_m_s, 0.5);  // the gait's speed at aggressiveness 1
  ASSERT_FALSE(step.carrot.empty());
  EXPECT_NEAR(step.carrot.front().position_W.x(), 0.25, 1e-9);
  EXPECT_NEAR(step.carrot.back().position_W.x(), 1.0, 1e-9);  // 1 m past the nearest point
  EXPECT_FALSE(step.reached);

  step = follower.step(at(2.4));
  EXPECT_EQ(step.gait, Gait::kStairClimb);
  EXPECT_DOUBLE_EQ(step.speed_limit_m_s, 0.15);
  EXPECT_NEAR(step.carrot.back().position_W.x(), 3.0, 1e-9);
  EXPECT_FALSE(step.reached);
  EXPECT_TRUE(follower.step(at(2.95)).reached);
}

TEST(PlanFollowerTest, ProgressOnlyMovesForwardAndAggressivenessScalesTheSpeed) {
  const RobotProfile robot = rhex();
  PlanFollower follower(straightPlan(), robot, /*aggressiveness=*/0.0, 1.0, 0.15);
  EXPECT_DOUBLE_EQ(follower.step(at(1.5)).speed_limit_m_s, 0.25);  // half the gait's speed
  // Back near the start: the follower does not lead it back over the path it has done.
  const FollowStep step = follower.step(at(0.2));
  ASSERT_FALSE(step.carrot.empty());
  EXPECT_GT(step.carrot.front().position_W.x(), 1.5);
}

TEST(PlanFollowerTest, ATurnInPlaceIsFollowedByHeadingThenHandsOnToTheWalk) {
  const RobotProfile robot = rhex();
  // Turn in place at the origin from heading 0 to pi/2, then walk 1 m along y.
  Plan plan;
  PlanSegment turn;
  turn.gait = Gait::kTurnInPlace;
  turn.terrain = Label::kGround;
  for (double theta : {0.0, M_PI / 4, M_PI / 2}) turn.waypoints.push_back({{0, 0, 0}, theta});
  PlanSegment walk;
  walk.gait = Gait::kFastWalk;
  walk.terrain = Label::kGround;
  for (int i = 0; i <= 4; ++i) walk.waypoints.push_back({{0, 0.25 * i, 0}, M_PI / 2});
  plan.segments = {turn, walk};
  PlanFollower follower(plan, robot, 1.0, 1.0, 0.15);

  FollowStep step = follower.step({{0, 0, 0}, 0});
  EXPECT_EQ(step.gait, Gait::kTurnInPlace);
  EXPECT_DOUBLE_EQ(step.speed_limit_m_s, 0);
  ASSERT_FALSE(step.carrot.empty());
  // The carrot stays in the turn: its end is the heading to turn to, not the walk ahead.
  EXPECT_NEAR(step.carrot.back().theta_rad, M_PI / 2, 1e-9);
  EXPECT_NEAR(step.carrot.back().position_W.norm(), 0, 1e-9);

  // Turned (the position unchanged): the walk.
  step = follower.step({{0, 0, 0}, M_PI / 2});
  EXPECT_EQ(step.gait, Gait::kFastWalk);
  EXPECT_NEAR(step.carrot.back().position_W.y(), 1.0, 1e-9);
}

TEST(PlanFollowerTest, OnAFlightTheRobotIsPlacedByItsPositionNotByItsBasesHeight) {
  const RobotProfile robot = rhex();
  // Up two 0.17 m rises 0.30 m apart, waypoints every 0.05 m at the height of the tread under
  // each, then a walk on along the upper tread.
  constexpr double kRiseM = 0.17, kRunM = 0.30, kSpacingM = 0.05;
  auto tread = [&](double x) { return kRiseM * std::floor(x / kRunM + 1e-9); };
  Plan plan;
  PlanSegment climb;
  climb.gait = Gait::kStairClimb;
  climb.terrain = Label::kStairs;
  for (int i = 0; i <= 12; ++i)
    climb.waypoints.push_back({{kSpacingM * i, 0, tread(kSpacingM * i)}, 0});
  PlanSegment walk;
  walk.gait = Gait::kSlowWalk;
  walk.terrain = Label::kLevel;
  for (int i = 12; i <= 20; ++i) walk.waypoints.push_back({{kSpacingM * i, 0, tread(0.6)}, 0});
  plan.segments = {climb, walk};
  PlanFollower follower(plan, robot, 1.0, 1.0, 0.15);

  // 1 cm short of the climb's end, the base 9 cm below the tread there (its rear feet are on the
  // tread below): the climb is done, the walk on is the carrot.
  const FollowStep step = follower.step({{0.59, 0, tread(0.6) - 0.09}, 0});
  EXPECT_EQ(step.gait, Gait::kSlowWalk);
  ASSERT_FALSE(step.carrot.empty());
  EXPECT_GT(step.carrot.back().position_W.x(), 0.9);
}

}  // namespace
}  // namespace flatland::planning

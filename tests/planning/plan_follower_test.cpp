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

// Along x with waypoints every `spacing_m`: waypoints 0..`first_end` in `first`, then on to
// `second_end` in `second`.
Plan twoSegments(Gait first, Label first_terrain, int first_end, Gait second, Label second_terrain,
                 int second_end, double spacing_m) {
  Plan plan;
  plan.segments.resize(2);
  plan.segments[0].gait = first;
  plan.segments[0].terrain = first_terrain;
  for (int i = 0; i <= first_end; ++i) plan.segments[0].waypoints.push_back(at(spacing_m * i));
  plan.segments[1].gait = second;
  plan.segments[1].terrain = second_terrain;
  for (int i = first_end; i <= second_end; ++i)
    plan.segments[1].waypoints.push_back(at(spacing_m * i));
  plan.reached_goal = true;
  return plan;
}

// 0..2 m fast walk, then 2..3 m stair climb, waypoints every 0.25 m.
Plan straightPlan() {
  return twoSegments(Gait::kFastWalk, Label::kGround, 8, Gait::kStairClimb, Label::kStairs, 12,
                     0.25);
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

// Waypoints 15 cm apart, as the A* spaces them: 7 cm short of the climb's end the robot is
// nearest to it, but still on the flight, so it climbs on to it; at the end it walks.
TEST(PlanFollowerTest, TheNextGaitStartsAtTheSegmentsEndNotHalfAWaypointEarly) {
  const RobotProfile robot = rhex();
  PlanFollower follower(
      twoSegments(Gait::kStairClimb, Label::kStairs, 4, Gait::kFastWalk, Label::kLevel, 10, 0.15),
      robot, 1.0, 1.0, 0.15);

  FollowStep step = follower.step(at(0.53, 0.02));
  EXPECT_EQ(step.gait, Gait::kStairClimb);
  ASSERT_EQ(step.carrot.size(), 1u);
  EXPECT_NEAR(step.carrot.front().position_W.x(), 0.6, 1e-9);  // the climb's end
  EXPECT_FALSE(step.reached);
  step = follower.step(at(0.58, 0.02));
  EXPECT_EQ(step.gait, Gait::kFastWalk);
  EXPECT_NEAR(step.carrot.back().position_W.x(), 1.5, 1e-9);
}

}  // namespace
}  // namespace flatland::planning

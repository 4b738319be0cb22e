#include "planning/multi_region_planner.h"

#include <gtest/gtest.h>

#include <cstdio>

#include "planning/ompl_planner.h"
#include "terrain_maps.h"

namespace flatland::planning {
namespace {

RobotProfile rhex() {
  return *loadRobotProfile(flatland::testing::sourcePath("config/robots/rhex.yaml"));
}

void print(const char* what, const Plan& plan, const MultiRegionStats& stats) {
  std::printf(
      "%s: %s reached %d cost %.2f, %.1f ms, %zu transitions, %zu edges, %zu refinements (%zu "
      "failed)%s\n",
      what, plan.planner.c_str(), plan.reached_goal, plan.cost, plan.planning_ms, stats.transitions,
      stats.graph_edges, stats.refinements, stats.failed_edges,
      stats.fell_back_to_astar ? ", fell back to A*" : "");
  testing::printSegments(plan);
}

// The flat-ground planner's plan for `query` over the mapped `flat` world, default settings.
StatusOr<Plan> flatGroundPlan(const PrimitiveQuery& query) {
  const RobotProfile robot = rhex();
  const PlanningConfig config;
  const Decomposition flat =
      decompose(testing::mappedWorld("flat"), robot, config.grid_resolution_m);
  return OmplPlanner(flat, robot, config).plan(query);
}

TEST(RlsCostModelTest, LearnsALine) {
  RlsCostModel model(1.0, 0.0, 0.98);
  for (int k = 0; k < 50; ++k)
    model.update(0.5 + 0.1 * (k % 20), 3.0 * (0.5 + 0.1 * (k % 20)) + 0.7);
  EXPECT_NEAR(model.a(), 3.0, 0.05);
  EXPECT_NEAR(model.b(), 0.7, 0.05);
  EXPECT_NEAR(model.predict(2.0), 6.7, 0.1);
}

TEST(OmplPlannerTest, FlatGroundWithSblAndRrtConnect) {
  const RobotProfile robot = rhex();
  PlanningConfig config;
  config.max_planning_time_ms = 2000;
  config.flat_ground_direct_first = false;  // sample even where the direct curve is free
  const Decomposition terrain =
      decompose(testing::mappedWorld("flat"), robot, config.grid_resolution_m);
  PrimitiveQuery query;
  query.request.start = {{1, 0, 0}, 0};
  query.request.goal_W = {6, 0, 0};
  for (SamplingPlanner algorithm : {SamplingPlanner::kSbl, SamplingPlanner::kRrtConnect}) {
    const auto plan = OmplPlanner(terrain, robot, config, algorithm).plan(query);
    ASSERT_TRUE(plan.ok()) << plan.status();
    std::printf("%s: reached %d cost %.2f, %.1f ms\n", plan->planner.c_str(), plan->reached_goal,
                plan->cost, plan->planning_ms);
    EXPECT_EQ(plan->planner, algorithm == SamplingPlanner::kSbl ? "ompl_sbl" : "ompl_rrtconnect");
    EXPECT_TRUE(plan->reached_goal);
    ASSERT_FALSE(plan->segments.empty());
    const Eigen::Vector3d end = plan->segments.back().waypoints.back().position_W;
    EXPECT_LT((end - query.request.goal_W).norm(), 0.2);
    double length = 0;
    for (const auto& s : plan->segments) {
      EXPECT_EQ(s.terrain, Label::kGround);
      length += s.length_m;
    }
    EXPECT_LT(length, 6.5);  // 5 m straight; car-like curves allow some slack
  }
  PrimitiveQuery off = query;
  off.request.goal_W = {100, 0, 0};
  EXPECT_EQ(OmplPlanner(terrain, robot, config).plan(off).status().code(),
            StatusCode::kFailedPrecondition);
}

// The direct curve is the plan where it is free (flat), and SBL takes over where it is not:
// the dumpster box (x 2.8 to 5.2 m, |y| < 0.8 m) stands on the straight line.
TEST(OmplPlannerTest, DirectCurveWhenItIsFreeSblWhenItIsBlocked) {
  const RobotProfile robot = rhex();
  PlanningConfig config;
  config.max_planning_time_ms = 2000;
  PrimitiveQuery query;
  query.request.start = {{1, 0, 0}, 0};
  query.request.goal_W = {6, 0, 0};
  const Decomposition flat =
      decompose(testing::mappedWorld("flat"), robot, config.grid_resolution_m);
  const auto direct = OmplPlanner(flat, robot, config).plan(query);
  ASSERT_TRUE(direct.ok()) << direct.status();
  EXPECT_EQ(direct->planner, "reeds_shepp_direct");
  EXPECT_TRUE(direct->reached_goal);
  double length = 0;
  for (const auto& s : direct->segments) length += s.length_m;
  EXPECT_NEAR(length, 5.0, 0.05);

  const Decomposition dumpster =
      decompose(testing::mappedWorld("dumpster"), robot, config.grid_resolution_m);
  query.request.start = {{1.0, 0.8, 0}, 0};
  query.request.goal_W = {7.5, 0, 0};
  const auto around = OmplPlanner(dumpster, robot, config).plan(query);
  ASSERT_TRUE(around.ok()) << around.status();
  EXPECT_EQ(around->planner, "ompl_sbl");
  EXPECT_TRUE(around->reached_goal);
  bool passed = false;
  for (const auto& segment : around->segments) {
    for (const RobotState& w : segment.waypoints) {
      if (w.position_W.x() > 2.8 - 0.1 && w.position_W.x() < 5.2 + 0.1) {
        EXPECT_GT(std::abs(w.position_W.y()), 0.8 + 0.2)
            << "in the box at " << w.position_W.transpose();
        passed = true;
      }
    }
  }
  EXPECT_TRUE(passed);
}

// Facing -x with the goal straight ahead along -x: both yaws are +pi (atan2 of a zero y),
// outside the [-pi, pi) OMPL's motion checks assert.
TEST(OmplPlannerTest, AStartAndGoalFacingMinusXArePlanned) {
  PrimitiveQuery query;
  query.request.start = {{6, 0, 0}, M_PI};
  query.request.goal_W = {2, 0, 0};
  const auto plan = flatGroundPlan(query);
  ASSERT_TRUE(plan.ok()) << plan.status();
  EXPECT_TRUE(plan->reached_goal);
  EXPECT_NEAR(plan->segments.back().waypoints.back().position_W.x(), 2, 0.15);
}

TEST(OmplPlannerTest, AGoalWithinToleranceIsReachedByTurningInPlace) {
  const RobotProfile robot = rhex();
  PrimitiveQuery query;
  query.request.start = {{1, 0, 0}, 0};
  query.request.goal_W = {1.02, 0.03, 0};  // 3.6 cm away, well inside the 0.15 m tolerance
  query.goal_theta_rad = 0.5;
  const auto plan = flatGroundPlan(query);
  ASSERT_TRUE(plan.ok()) << plan.status();
  EXPECT_TRUE(plan->reached_goal);
  ASSERT_EQ(plan->segments.size(), 1u) << "not one turn in place";
  EXPECT_EQ(plan->segments[0].gait, Gait::kTurnInPlace);
  EXPECT_NEAR(plan->segments[0].waypoints.back().theta_rad, 0.5, 1e-9);
  EXPECT_NEAR(plan->cost, 0.5 * robot.find(Gait::kTurnInPlace)->turn_cost_per_rad, 1e-9);
}

// JFR 2009's two-level problem: from the ground floor to the upper floor 1.02 m up, over the
// stairs with the stair gait, the floors with the fast walk.
TEST(MultiRegionPlannerTest, TwoLevelUpTheStairs) {
  MultiRegionPlanner planner(rhex(), PlanningConfig{});
  planner.setTerrain(testing::mappedWorld("two_level"));
  PlanRequest request;
  request.start = {{2.0, -1.0, 0}, 0};
  request.goal_W = {7.0, -0.8, 1.02};
  MultiRegionStats stats;
  const auto plan = planner.plan(request, &stats);
  ASSERT_TRUE(plan.ok()) << plan.status();
  print("two_level", *plan, stats);
  EXPECT_TRUE(plan->reached_goal);
  EXPECT_FALSE(stats.fell_back_to_astar);
  bool climbed = false;
  for (const auto& s : plan->segments) {
    if (s.terrain == Label::kStairs && s.length_m > 0) {
      EXPECT_EQ(s.gait, Gait::kStairClimb);
      climbed = true;
    }
    if (s.terrain == Label::kGround && s.length_m > 0.5) {
      EXPECT_EQ(s.gait, Gait::kFastWalk);
    }
  }
  EXPECT_TRUE(climbed);
  const Eigen::Vector3d end = plan->segments.back().waypoints.back().position_W;
  EXPECT_LT((end - request.goal_W).norm(), 0.25);
  // The planner learned from the edges it solved.
  EXPECT_GT(stats.refinements, 0u);
}

TEST(MultiRegionPlannerTest, AJoystickTowardsTheStairsClimbsOnlyWhenBold) {
  MultiRegionPlanner planner(rhex(), PlanningConfig{});
  planner.setTerrain(testing::mappedWorld("two_level"));
  PlanRequest request;
  request.start = {{3.0, -1.0, 0}, 0};
  request.direction = Eigen::Vector2d::UnitX();  // its line runs up the middle of the flight
  auto highest = [](const Plan& plan) {
    double z = -1;
    for (const auto& s : plan.segments)
      for (const auto& w : s.waypoints) z = std::max(z, w.position_W.z());
    return z;
  };
  // Bold: routed to the virtual goal on the upper floor, up the flight in the stair gait.
  request.aggressiveness = 1.0;
  MultiRegionStats stats;
  const auto bold = planner.plan(request, &stats);
  ASSERT_TRUE(bold.ok()) << bold.status();
  print("joystick, aggressiveness 1", *bold, stats);
  EXPECT_FALSE(stats.fell_back_to_astar);
  EXPECT_NEAR(highest(*bold), 1.02, 0.05) << "it does not reach the upper floor";
  bool climbed = false;
  for (const auto& s : bold->segments)
    climbed |= s.terrain == Label::kStairs && s.gait == Gait::kStairClimb && s.length_m > 1;
  EXPECT_TRUE(climbed);
  // Timid: the same route, cut at the flight's foot, where climbing stops paying.
  request.aggressiveness = 0.1;
  const auto timid = planner.plan(request, &stats);
  ASSERT_TRUE(timid.ok()) << timid.status();
  print("joystick, aggressiveness 0.1", *timid, stats);
  EXPECT_FALSE(timid->reached_goal);
  EXPECT_LT(highest(*timid), 0.1) << "a timid joystick climbed";
  ASSERT_FALSE(timid->segments.empty());
  EXPECT_GT(timid->segments.back().waypoints.back().position_W.x(), 3.5)
      << "it did not walk on towards the flight";
}

// Half the flight mapped, as a robot walking up to it sees it: the line's virtual goal lies on
// the last tread seen; whether routed through regions or planned by the A* search over the
// whole terrain, a timid joystick's plan is cut at the foot.
TEST(MultiRegionPlannerTest, ATimidJoystickStaysOffAFlightSeenInPart) {
  std::vector<TerrainPolygon> seen;
  for (const TerrainPolygon& p : testing::mappedWorld("two_level"))
    if (p.polygon.centroid().z() < 0.6) seen.push_back(p);
  MultiRegionPlanner planner(rhex(), PlanningConfig{});
  planner.setTerrain(seen);
  PlanRequest request;
  request.start = {{3.4, -0.9, 0}, 0};
  request.direction = Eigen::Vector2d(1, 0.2).normalized();
  request.aggressiveness = 0.1;
  MultiRegionStats stats;
  const auto timid = planner.plan(request, &stats);
  ASSERT_TRUE(timid.ok()) << timid.status();
  print("joystick, aggressiveness 0.1, half the flight seen", *timid, stats);
  for (const auto& s : timid->segments)
    for (const auto& w : s.waypoints)
      EXPECT_LT(w.position_W.z(), 0.1) << "a timid joystick climbed";
}

TEST(MultiRegionPlannerTest, AJoystickOnTheFlightClimbsOnAlongItsFallLine) {
  MultiRegionPlanner planner(rhex(), PlanningConfig{});
  planner.setTerrain(testing::mappedWorld("two_level"));
  PlanRequest request;
  // On the first tread, 5 degrees off the fall line: the body spans two treads, so it could
  // not turn in place; the climb steers as it goes.
  request.start = {{4.35, -1.0, 0.17}, 5 * M_PI / 180};
  request.direction = Eigen::Vector2d::UnitX();
  request.aggressiveness = 1.0;
  MultiRegionStats stats;
  const auto plan = planner.plan(request, &stats);
  ASSERT_TRUE(plan.ok()) << plan.status();
  print("joystick on the flight", *plan, stats);
  EXPECT_FALSE(stats.fell_back_to_astar);
  ASSERT_FALSE(plan->segments.empty());
  EXPECT_EQ(plan->segments.front().gait, Gait::kStairClimb);
  for (const auto& s : plan->segments)
    for (const auto& w : s.waypoints) EXPECT_NEAR(w.position_W.y(), -1.0, 0.1) << "off the line";
  EXPECT_GT(plan->segments.back().waypoints.back().position_W.z(), 0.8);
}

TEST(MultiRegionPlannerTest, FiveMetresOnFlatGround) {
  MultiRegionPlanner planner(rhex(), PlanningConfig{});
  planner.setTerrain(testing::mappedWorld("flat"));
  PlanRequest request;
  request.start = {{1, 0, 0}, 0};
  request.goal_W = {6, 0, 0};
  MultiRegionStats stats;
  const auto plan = planner.plan(request, &stats);
  ASSERT_TRUE(plan.ok()) << plan.status();
  print("flat", *plan, stats);
  EXPECT_TRUE(plan->reached_goal);
  EXPECT_EQ(plan->planner, "multi_region");
}

// The robot's own cameras never see the ground it stands on, nor the first half metre ahead
// (the flat world's camera: 0.6 m high, pitched 25 degrees down): planning from the start of
// the run needs the footprints of the poses it has stood on (here, its first metre).
TEST(MultiRegionPlannerTest, PlansFromTheUnseenGroundUnderTheRobot) {
  const RobotProfile robot = rhex();
  MultiRegionPlanner planner(robot, PlanningConfig{});
  std::vector<TerrainPolygon> terrain = testing::mappedWorld("flat");
  planner.setTerrain(terrain);
  PlanRequest request;
  request.start = {{0, 0, 0}, 0};  // where the flat world's trajectory starts
  request.goal_W = {5, 0, 0};
  EXPECT_EQ(planner.plan(request).status().code(), StatusCode::kFailedPrecondition);
  for (int k = 0; k <= 5; ++k) {
    terrain.push_back(footprintPolygon({0.2 * k, 0.012 * k, 0}, 0.12, robot, (1u << 30) + k));
    EXPECT_EQ(terrain.back().label, Label::kGround);
  }
  planner.setTerrain(terrain);
  const auto plan = planner.plan(request);
  ASSERT_TRUE(plan.ok()) << plan.status();
  EXPECT_TRUE(plan->reached_goal);
}

TEST(MultiRegionPlannerTest, BadRequests) {
  MultiRegionPlanner planner(rhex(), PlanningConfig{});
  planner.setTerrain(testing::mappedWorld("flat"));
  PlanRequest request;
  request.start = {{1, 0, 0}, 0};
  request.goal_W = {6, 0, 0};
  request.aggressiveness = 2;
  EXPECT_EQ(planner.plan(request).status().code(), StatusCode::kInvalidArgument);
  request.aggressiveness = 0.5;
  request.start.position_W = {50, 50, 0};
  EXPECT_EQ(planner.plan(request).status().code(), StatusCode::kFailedPrecondition);
  // A goal just off the map: the best partial plan towards it.
  request.start.position_W = {1, 0, 0};
  const double map_end_x = planner.terrain().grid.maxCorner().x();
  request.goal_W = {map_end_x + 2, 0, 0};
  MultiRegionStats stats;
  const auto partial = planner.plan(request, &stats);
  ASSERT_TRUE(partial.ok()) << partial.status();
  EXPECT_FALSE(partial->reached_goal);
  EXPECT_TRUE(stats.fell_back_to_astar);
  // Goals far outside the mapped terrain are refused at once, naming the goal.
  for (const Eigen::Vector3d& far : {Eigen::Vector3d(map_end_x + 6, 0, 0),
                                     Eigen::Vector3d(1e308, 0, 0), Eigen::Vector3d(1, -1e6, 0)}) {
    request.goal_W = far;
    stats = {};
    const auto refused = planner.plan(request, &stats);
    EXPECT_EQ(refused.status().code(), StatusCode::kFailedPrecondition) << far.transpose();
    EXPECT_NE(refused.status().message().find("outside the mapped terrain"), std::string::npos)
        << refused.status();
    EXPECT_FALSE(stats.fell_back_to_astar) << "refused before any search";
  }
}

// A tread polygon that reaches on under the next tread's nose (drift in the map): going up the
// flight the climb does not step back down onto it.
TEST(MultiRegionPlannerTest, ClimbingDoesNotStepDownOntoAGhostOfTheTreadBelow) {
  const std::vector<TerrainPolygon> flight = {
      testing::slab(1, Label::kGround, -2, -1, 0, 1, 0),
      testing::slab(2, Label::kStairs, 0, -1, 0.3, 1, 0.17),
      testing::slab(3, Label::kStairs, 0.3, -1, 0.5, 1, 0.34),
      testing::slab(4, Label::kStairs, 0.5, -1, 0.6, 1, 0.17),  // the ghost
      testing::slab(5, Label::kStairs, 0.6, -1, 0.9, 1, 0.51),
      testing::slab(6, Label::kLevel, 0.9, -1, 3, 1, 0.68)};
  MultiRegionPlanner planner(rhex(), PlanningConfig{});
  planner.setTerrain(flight);
  PlanRequest request;
  request.start = {{-1.0, 0, 0}, 0};
  request.goal_W = {2.0, 0, 0.68};
  MultiRegionStats stats;
  const auto plan = planner.plan(request, &stats);
  ASSERT_TRUE(plan.ok()) << plan.status();
  print("a ghost tread", *plan, stats);
  EXPECT_TRUE(plan->reached_goal);
  EXPECT_FALSE(stats.fell_back_to_astar);
}
}  // namespace
}  // namespace flatland::planning

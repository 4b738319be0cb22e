#include "planning/astar_planner.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <limits>

#include "terrain_maps.h"

namespace flatland::planning {
namespace {

struct PlanningSetup {
  RobotProfile robot;
  PlanningConfig config;
  Decomposition terrain;
};

// Terrain mapped from `world`; planning without a wall-clock limit so that the expansion
// budget alone bounds the search (deterministic results).
PlanningSetup setup(const std::string& world, double robot_height_m = 0) {
  PlanningSetup s;
  s.robot = *loadRobotProfile(flatland::testing::sourcePath("config/robots/rhex.yaml"));
  if (robot_height_m > 0) s.robot.height_m = robot_height_m;
  s.config.max_planning_time_ms = 1e9;
  s.terrain = decompose(testing::mappedWorld(world), s.robot, s.config.grid_resolution_m);
  return s;
}

StatusOr<Plan> planFor(const PlanningSetup& s, const Eigen::Vector3d& start, double theta,
                       const Eigen::Vector3d& goal, double aggressiveness = 0.5) {
  AStarPlanner planner(s.terrain, s.robot, s.config);
  PrimitiveQuery query;
  query.request.start = {start, theta};
  query.request.goal_W = goal;
  query.request.aggressiveness = aggressiveness;
  return planner.plan(query);
}

std::vector<RobotState> waypoints(const Plan& plan) {
  std::vector<RobotState> out;
  for (const auto& s : plan.segments) out.insert(out.end(), s.waypoints.begin(), s.waypoints.end());
  return out;
}

void print(const char* what, const Plan& plan) {
  std::printf("%s: reached %d cost %.2f expansions %zu, %.1f ms\n", what, plan.reached_goal,
              plan.cost, plan.expansions, plan.planning_ms);
  testing::printSegments(plan);
}

// The virtual goal of a joystick pushed along +x from `start` over `terrain` alone.
StatusOr<Eigen::Vector3d> lineGoalOver(const PlanningSetup& s,
                                       const std::vector<TerrainPolygon>& terrain,
                                       const Eigen::Vector3d& start) {
  const Decomposition decomposed = decompose(terrain, s.robot, s.config.grid_resolution_m);
  PrimitiveQuery query;
  query.request.start = {start, 0};
  query.request.direction = Eigen::Vector2d::UnitX();
  return AStarPlanner(decomposed, s.robot, s.config).lineGoal(query);
}

// Measured: 4.93 m of fast walk on ground, cost 5.5.
// A tread the map labelled level between two stairs treads (one patch too small to be seen as
// part of the flight): the joystick's virtual goal lies beyond it, where the stair gait fits.
TEST(AStarPlannerTest, AJoystickLineGoalPassesATreadMislabelledLevel) {
  const PlanningSetup s = setup("flat");
  const std::vector<TerrainPolygon> flight = {
      testing::slab(1, Label::kGround, -2, -1, 0, 1, 0),
      testing::slab(2, Label::kStairs, 0, -1, 0.3, 1, 0.17),
      testing::slab(3, Label::kLevel, 0.3, -1, 0.6, 1, 0.34),
      testing::slab(4, Label::kStairs, 0.6, -1, 0.9, 1, 0.51)};
  const auto goal = lineGoalOver(s, flight, {0.15, 0, 0.17});
  ASSERT_TRUE(goal.ok()) << goal.status();
  EXPECT_NEAR(goal->z(), 0.51, 0.02) << "the line stopped at " << goal->transpose();
}

// Treads mapped only in strips narrower than the robot's footprint (seen at a grazing angle
// from the flight's foot): the line climbs with them, so its virtual goal is on the first
// tread mapped whole, not back where the robot stands.
TEST(AStarPlannerTest, AJoystickLineGoalClimbsTreadsMappedNarrowerThanTheRobot) {
  const PlanningSetup s = setup("flat");
  const std::vector<TerrainPolygon> flight = {
      testing::slab(1, Label::kGround, -2, -1, 0, 1, 0),
      testing::slab(2, Label::kStairs, 0.2, -1, 0.3, 1, 0.17),
      testing::slab(3, Label::kStairs, 0.5, -1, 0.6, 1, 0.34),
      testing::slab(4, Label::kStairs, 0.6, -1, 0.9, 1, 0.51),
      testing::slab(5, Label::kStairs, 0.9, -1, 1.2, 1, 0.68)};
  const auto goal = lineGoalOver(s, flight, {-0.5, 0, 0});
  ASSERT_TRUE(goal.ok()) << goal.status();
  EXPECT_GE(goal->z(), 0.5) << "the line stopped at " << goal->transpose();
}

// The robot at the top of a flight, its centre 3 cm short of the landing's edge and its feet on
// the last treads (its base 0.14 m below the landing), where the map has the landing only: the
// start is on the landing, but the robot climbs off it, as a walk could not get it up there.
TEST(AStarPlannerTest, ARobotBelowTheSurfaceItStartsOnClimbsOffTheStart) {
  PlanningSetup s = setup("flat");
  const std::vector<TerrainPolygon> landing = {testing::slab(1, Label::kLevel, 0, -1, 3, 1, 1.02)};
  s.terrain = decompose(landing, s.robot, s.config.grid_resolution_m);
  const auto plan = planFor(s, {-0.03, 0, 0.884}, 0, {2, 0, 1.02}, 1.0);
  ASSERT_TRUE(plan.ok()) << plan.status();
  print("off the top tread", *plan);
  ASSERT_FALSE(plan->segments.empty());
  EXPECT_TRUE(climbs(*s.robot.find(plan->segments.front().gait)))
      << "the first segment walks: " << static_cast<int>(plan->segments.front().gait);
  EXPECT_FALSE(climbs(*s.robot.find(plan->segments.back().gait)));  // then it walks on

  // On the level, as it stands (its base at the surface's height): it walks from the start.
  const auto level = planFor(s, {0.1, 0, 1.02}, 0, {2, 0, 1.02}, 1.0);
  ASSERT_TRUE(level.ok()) << level.status();
  EXPECT_FALSE(climbs(*s.robot.find(level->segments.front().gait)));
}

TEST(AStarPlannerTest, FiveMetresOnFlatGround) {
  const PlanningSetup s = setup("flat");
  const auto plan = planFor(s, {1, 0, 0}, 0, {6, 0, 0});
  ASSERT_TRUE(plan.ok()) << plan.status();
  print("flat 5 m", *plan);
  EXPECT_TRUE(plan->reached_goal);
  double length = 0;
  for (const auto& segment : plan->segments) {
    EXPECT_EQ(segment.terrain, Label::kGround);
    if (segment.length_m > 0) {
      EXPECT_EQ(segment.gait, Gait::kFastWalk);
    }
    length += segment.length_m;
  }
  EXPECT_GT(length, 4.7);
  EXPECT_LT(length, 5.4);
  const RobotState end = waypoints(*plan).back();
  EXPECT_LT((end.position_W - Eigen::Vector3d(6, 0, 0)).norm(), 0.15 + 0.05);
}

// The box spans x 2.8-5.2, y -0.8-0.8: the robot (0.40 m wide) passes beside it.
TEST(AStarPlannerTest, DetoursAroundTheDumpster) {
  const PlanningSetup s = setup("dumpster");
  const auto plan = planFor(s, {1.0, 0.8, 0}, 0, {7.5, 0, 0});
  ASSERT_TRUE(plan.ok()) << plan.status();
  print("dumpster", *plan);
  EXPECT_TRUE(plan->reached_goal);
  bool passed = false;
  for (const RobotState& w : waypoints(*plan)) {
    const Eigen::Vector3d& p = w.position_W;
    if (p.x() > 2.8 - 0.1 && p.x() < 5.2 + 0.1) {
      EXPECT_GT(std::abs(p.y()), 0.8 + 0.2) << "waypoint in the box at " << p.transpose();
      passed = true;
    }
  }
  EXPECT_TRUE(passed);
}

// The overhang of two_level (x 0.5-2.5, y -4.5 to -2.5, underside 0.35 m): the 0.30 m robot
// goes under it, a 0.50 m one never does.
TEST(AStarPlannerTest, NoPathUnderAnOverhangLowerThanTheRobot) {
  auto under = [](const Plan& plan) {
    for (const RobotState& w : waypoints(plan)) {
      const Eigen::Vector3d& p = w.position_W;
      if (p.x() > 0.5 && p.x() < 2.5 && p.y() > -4.5 && p.y() < -2.5) return true;
    }
    return false;
  };
  const Eigen::Vector3d start(1.5, -1.2, 0), goal(1.5, -3.2, 0);
  const PlanningSetup low = setup("two_level"), tall = setup("two_level", 0.5);
  const auto fits = planFor(low, start, -M_PI / 2, goal);
  const auto blocked = planFor(tall, start, -M_PI / 2, goal);
  ASSERT_TRUE(fits.ok() && blocked.ok());
  print("overhang, 0.30 m robot", *fits);
  print("overhang, 0.50 m robot", *blocked);
  EXPECT_TRUE(under(*fits));
  EXPECT_FALSE(under(*blocked));
  EXPECT_FALSE(blocked->reached_goal);
}

// Up the two_level stairs: the stair segment is climbed with the stair gait.
TEST(AStarPlannerTest, ClimbsTheStairsWithTheStairGait) {
  const PlanningSetup s = setup("two_level");
  const auto plan = planFor(s, {3.0, -1.0, 0}, 0, {5.5, -1.0, 0.85}, 1.0);
  ASSERT_TRUE(plan.ok()) << plan.status();
  print("stairs", *plan);
  EXPECT_TRUE(plan->reached_goal);
  double stairs_m = 0;
  for (const auto& segment : plan->segments) {
    if (segment.terrain == Label::kStairs) {
      EXPECT_EQ(segment.gait, Gait::kStairClimb);
      stairs_m += segment.length_m;
    }
  }
  EXPECT_GT(stairs_m, 1.0);
  EXPECT_NEAR(waypoints(*plan).back().position_W.z(), 0.85, 0.03);
}

// The search evaluates the terrain under a pose once for both headings a half turn apart, with
// one footprint per heading made for a centre in the middle of a cell, and adds each gait's
// constant afterwards; on the two_level stairs (headings off the grid axes, where the samples
// fall on no cell boundary) these shortcuts give evaluate()'s figures.
TEST(AStarPlannerTest, AFootprintCostsTheSameFacingEitherWayAndForEveryGait) {
  const PlanningSetup s = setup("two_level");
  const ExecutionCost cost(s.terrain.grid, s.robot, s.config.cost_weights);
  const GaitProfile& climb = *s.robot.find(Gait::kStairClimb);
  const GaitProfile& walk = *s.robot.find(Gait::kSlowWalk);
  int valid = 0;
  for (double x = 3.5; x <= 5.0; x += 0.25) {
    const auto cell = s.terrain.grid.cellAt({x, -1.0});
    ASSERT_TRUE(cell);
    for (const ColumnSurface& surface : s.terrain.grid.column(cell->ix, cell->iy)) {
      for (int k : {1, 2, 3, 5, 6, 7}) {
        const double theta = k * M_PI / 8;
        for (const GaitProfile* gait : {&climb, &walk}) {
          const auto one_way = cost.evaluateTerrain({x, -1.0}, theta, surface.z_m, climbs(*gait));
          const auto other_way =
              cost.evaluateTerrain({x, -1.0}, theta + M_PI, surface.z_m, climbs(*gait));
          const auto whole = cost.evaluate({x, -1.0}, theta, surface.z_m, *gait);
          const auto centred =
              cost.evaluate(s.terrain.grid.centre(cell->ix, cell->iy), theta, surface.z_m, *gait);
          const auto in_cell = cost.evaluateTerrain(
              *cell, cost.footprint(theta, {0.5, 0.5}, climbs(*gait)), surface.z_m, climbs(*gait));
          ASSERT_EQ(one_way.has_value(), other_way.has_value()) << x << " " << k;
          ASSERT_EQ(one_way.has_value(), whole.has_value()) << x << " " << k;
          ASSERT_EQ(centred.has_value(), in_cell.has_value()) << x << " " << k;
          if (centred) {
            for (int f = 0; f < kCostFeatureCount - 1; ++f)
              EXPECT_NEAR(centred->features[f], in_cell->features[f], 1e-9) << f;
          }
          if (!one_way) continue;
          ++valid;
          for (int f = 0; f < kCostFeatureCount; ++f)
            EXPECT_NEAR(one_way->features[f], other_way->features[f], 1e-9) << f;
          EXPECT_EQ(cost.withGait(*one_way, *gait).weighted, whole->weighted);
          EXPECT_EQ(whole->features[6], gait->cost_per_m);
        }
      }
    }
  }
  EXPECT_GT(valid, 20);  // the stairs' poses, most of them climbable
}

// At the top of a flight a walking body's centre keeps 10 cm from the landing's edge: the
// pose and the map drifting apart would put it over the last tread, which a walk cannot step
// up from. Climbing, it may stand there.
TEST(AStarPlannerTest, AWalkingBodyKeepsItsCentreOffALedge) {
  PlanningSetup s = setup("flat");
  const std::vector<TerrainPolygon> top = {testing::slab(1, Label::kStairs, 5.1, -2, 5.4, 0, 0.68),
                                           testing::slab(2, Label::kStairs, 5.4, -2, 5.7, 0, 0.85),
                                           testing::slab(3, Label::kLevel, 5.7, -2, 8, 0, 1.02)};
  s.terrain = decompose(top, s.robot, s.config.grid_resolution_m);
  const ExecutionCost cost(s.terrain.grid, s.robot, s.config.cost_weights);
  const GaitProfile& walk = *s.robot.find(Gait::kFastWalk);
  const GaitProfile& climb = *s.robot.find(Gait::kStairClimb);
  EXPECT_FALSE(cost.evaluate({5.725, -1.0}, 0, 1.02, walk));  // 2.5 cm onto the landing
  EXPECT_TRUE(cost.evaluate({5.725, -1.0}, 0, 1.02, climb));
  EXPECT_TRUE(cost.evaluate({5.825, -1.0}, 0, 1.02, walk));  // 12.5 cm onto it
}

// The map often has no terrain along a riser's top edge (seen late or not at all): near a
// drop, such a gap counts as the ledge. Away from any drop a hole under the centre is only
// unmapped ground.
TEST(AStarPlannerTest, NearADropAnUnmappedStripCountsAsTheLedge) {
  PlanningSetup s = setup("flat");
  const std::vector<TerrainPolygon> top = {testing::slab(1, Label::kStairs, 5.1, -2, 5.6, 0, 0.85),
                                           testing::slab(2, Label::kLevel, 5.7, -2, 8, 0, 1.02),
                                           testing::slab(3, Label::kGround, 0, -2, 2.0, 0, 0),
                                           testing::slab(4, Label::kGround, 2.1, -2, 4, 0, 0)};
  s.terrain = decompose(top, s.robot, s.config.grid_resolution_m);
  const ExecutionCost cost(s.terrain.grid, s.robot, s.config.cost_weights);
  const GaitProfile& walk = *s.robot.find(Gait::kFastWalk);
  EXPECT_FALSE(cost.evaluate({5.775, -1.0}, 0, 1.02, walk));  // 7.5 cm onto the landing
  EXPECT_TRUE(cost.evaluate({5.875, -1.0}, 0, 1.02, walk));   // 17.5 cm onto it
  EXPECT_TRUE(cost.evaluate({2.05, -1.0}, 0, 0, walk));       // over a 10 cm hole in the ground
}

// A pose off the map, far off it or not finite (a sampler's or a client's) has no terrain
// under it: no cost, and no cell index computed from it.
TEST(AStarPlannerTest, APoseOffTheMapHasNoFootprintCost) {
  const PlanningSetup s = setup("two_level");
  const ExecutionCost cost(s.terrain.grid, s.robot, s.config.cost_weights);
  const GaitProfile& walk = *s.robot.find(Gait::kSlowWalk);
  ASSERT_TRUE(cost.evaluate({2.0, -1.0}, 0, 0, walk));  // the start of the two-level problem
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (const Eigen::Vector2d& xy : {Eigen::Vector2d(-50, -1), Eigen::Vector2d(1e12, -1),
                                    Eigen::Vector2d(nan, -1), Eigen::Vector2d(2, -1e300)})
    EXPECT_FALSE(cost.evaluate(xy, 0.3, 0, walk)) << xy.transpose();
}

// Section 7: a bold operator (aggressiveness 1) gets a costlier plan from a longer search
// that climbs towards the upper floor; a timid one (0.1) a cheap partial plan that stays on
// the ground floor.
TEST(AStarPlannerTest, AggressivenessTradesCostForProgress) {
  PlanningSetup s = setup("two_level");
  s.config.astar_max_expansions = 120000;
  const Eigen::Vector3d start(3.0, -1.0, 0), target(5.5, -1.0, 0.85);
  const auto bold = planFor(s, start, 0, target, 1.0);
  const auto timid = planFor(s, start, 0, target, 0.1);
  ASSERT_TRUE(bold.ok() && timid.ok());
  print("bold", *bold);
  print("timid", *timid);
  EXPECT_TRUE(bold->reached_goal);
  EXPECT_FALSE(timid->reached_goal);
  EXPECT_GT(bold->cost, timid->cost);
  EXPECT_GT(bold->expansions, timid->expansions);
  EXPECT_LT(waypoints(*timid).back().position_W.z(), 0.05);
}

// A joystick direction 22 degrees left of the heading: the plan follows the line from the
// start to the virtual goal (measured: at most 0.16 m off the line).
TEST(AStarPlannerTest, FollowsAJoystickDirection) {
  const PlanningSetup s = setup("flat");
  AStarPlanner planner(s.terrain, s.robot, s.config);
  PrimitiveQuery query;
  query.request.start = {{1, 0, 0}, 0};
  const Eigen::Vector2d direction = Eigen::Vector2d(1, 0.4).normalized();
  query.request.direction = direction;
  const auto plan = planner.plan(query);
  ASSERT_TRUE(plan.ok()) << plan.status();
  print("joystick", *plan);
  double progress = 0, worst_lateral = 0;
  for (const RobotState& w : waypoints(*plan)) {
    const Eigen::Vector2d offset = w.position_W.head<2>() - Eigen::Vector2d(1, 0);
    progress = std::max(progress, offset.dot(direction));
    worst_lateral =
        std::max(worst_lateral, std::abs(direction.x() * offset.y() - direction.y() * offset.x()));
  }
  std::printf("joystick: %.2f m along the line, at most %.2f m off it\n", progress, worst_lateral);
  EXPECT_GT(progress, s.config.line_horizon_m - 0.2);
  EXPECT_LT(worst_lateral, 0.25);  // the stated tolerance: a quarter of a metre
}

// A held joystick's line stays where it was pushed: a robot that has drifted 0.5 m off it is
// led back onto it, not along a parallel line through where it stands.
TEST(AStarPlannerTest, ARobotOffAnAnchoredLineIsLedBackOntoIt) {
  const PlanningSetup s = setup("flat");
  AStarPlanner planner(s.terrain, s.robot, s.config);
  PrimitiveQuery query;
  query.request.start = {{2, 0.5, 0}, 0};
  query.request.direction = Eigen::Vector2d::UnitX();
  query.request.line_origin_W = Eigen::Vector2d(0, 0);
  const auto plan = planner.plan(query);
  ASSERT_TRUE(plan.ok()) << plan.status();
  print("anchored line", *plan);
  const RobotState end = waypoints(*plan).back();
  EXPECT_GT(end.position_W.x(), 2 + s.config.line_horizon_m - 0.3);
  EXPECT_LT(std::abs(end.position_W.y()), 0.15) << "it kept to a line through its start";
  // Unanchored, the line goes through the start.
  query.request.line_origin_W.reset();
  const auto unanchored = planner.plan(query);
  ASSERT_TRUE(unanchored.ok()) << unanchored.status();
  EXPECT_NEAR(waypoints(*unanchored).back().position_W.y(), 0.5, 0.15);
}

StatusOr<Plan> joystickPlan(const PlanningSetup& s, const Eigen::Vector3d& start,
                            const Eigen::Vector2d& direction, double aggressiveness) {
  AStarPlanner planner(s.terrain, s.robot, s.config);
  PrimitiveQuery query;
  query.request.start = {start, std::atan2(direction.y(), direction.x())};
  query.request.direction = direction;
  query.request.aggressiveness = aggressiveness;
  return planner.plan(query);
}

// The virtual goal is the farthest ground along the line: a joystick pointed at the wall of
// `flat` (x = 8.9 to 9.1, nothing mapped behind it) gets a plan that reaches the floor in front
// of the wall, where a goal 3 m ahead, behind the wall, could never be reached.
TEST(AStarPlannerTest, AJoystickAtAWallDrivesUpToIt) {
  const PlanningSetup s = setup("flat");
  const auto plan = joystickPlan(s, {7.5, 0, 0}, {1, 0}, 0.5);
  ASSERT_TRUE(plan.ok()) << plan.status();
  print("joystick at the wall", *plan);
  EXPECT_TRUE(plan->reached_goal);
  const double end_x = waypoints(*plan).back().position_W.x();
  EXPECT_GT(end_x, 8.0);
  EXPECT_LT(end_x, 8.9);
}

// Up a flight of stairs the line climbs with the terrain: the virtual goal is on the upper
// floor of `two_level`, and the plan climbs to it with the stair gait.
TEST(AStarPlannerTest, AJoystickUpTheStairsReachesTheUpperFloor) {
  const PlanningSetup s = setup("two_level");
  const auto plan = joystickPlan(s, {3.6, -1.0, 0}, {1, 0}, 1.0);
  ASSERT_TRUE(plan.ok()) << plan.status();
  print("joystick up the stairs", *plan);
  EXPECT_TRUE(plan->reached_goal);
  EXPECT_NEAR(waypoints(*plan).back().position_W.z(), 1.02, 0.05);  // the upper floor
  bool climbed = false, walked_on_top = false;
  for (const auto& segment : plan->segments) {
    climbed |= segment.terrain == Label::kStairs && segment.gait == Gait::kStairClimb;
    // A walk starts with the body's centre 10 cm onto the landing (its top riser at x = 5.7),
    // where a walk may stand, not on the last cell the climb reached.
    const bool walks = segment.gait == Gait::kFastWalk || segment.gait == Gait::kSlowWalk;
    if (walks && segment.waypoints.front().position_W.z() > 1.0) {
      walked_on_top = true;
      EXPECT_GE(segment.waypoints.front().position_W.x(), 5.8 - 1e-9);
    }
  }
  EXPECT_TRUE(climbed);
  EXPECT_TRUE(walked_on_top) << "no walk on the upper floor to check";
}

// At a flight's foot the map has nothing, or only the riser's steep face, in the columns
// before the first tread: a robot whose moves land there steps across them onto the tread.
TEST(AStarPlannerTest, AtAFlightsFootAMoveStepsAcrossTheRisersColumns) {
  PlanningSetup s = setup("flat");
  const std::vector<Eigen::Vector3d> riser = {
      {4.15, -2, 0}, {4.20, -2, 0.17}, {4.20, 0, 0.17}, {4.15, 0, 0}};
  const Eigen::Vector3d riser_normal = Eigen::Vector3d(-0.34, 0, 0.05).normalized();
  const std::vector<TerrainPolygon> foot = {
      testing::slab(1, Label::kGround, 2, -2, 4.10, 0, 0),
      {2, Label::kStairs,
       *ConvexPolygon::fromPoints(Plane::throughPoint(riser_normal, riser[0]), riser)},
      testing::slab(3, Label::kStairs, 4.20, -2, 4.50, 0, 0.17),
      testing::slab(4, Label::kStairs, 4.50, -2, 4.80, 0, 0.34),
      testing::slab(5, Label::kStairs, 4.80, -2, 5.10, 0, 0.51)};
  s.terrain = decompose(foot, s.robot, s.config.grid_resolution_m);
  const auto plan = joystickPlan(s, {4.0, -1.0, 0}, {1, 0}, 1.0);
  ASSERT_TRUE(plan.ok()) << plan.status();
  print("at the flight's foot", *plan);
  ASSERT_FALSE(plan->segments.empty()) << "no move out of the start";
  EXPECT_GT(waypoints(*plan).back().position_W.z(), 0.3);
}

// A flight whose treads the map has only in strips (their edges behind the risers never
// seen): standing on one, more than half the climbing footprint has no tread under it, yet
// the robot climbs on off it (two_level, as the simulated robot mapped it).
TEST(AStarPlannerTest, ARobotOnTreadsMappedInStripsClimbsOn) {
  PlanningSetup s = setup("flat");
  const std::vector<TerrainPolygon> strips = {
      testing::slab(1, Label::kGround, 2, -2, 4.2, 0, 0),
      testing::slab(2, Label::kStairs, 4.40, -1.6, 4.50, -0.4, 0.17),
      testing::slab(3, Label::kStairs, 4.55, -1.6, 4.75, -0.4, 0.34),
      testing::slab(4, Label::kStairs, 4.85, -1.6, 5.05, -0.4, 0.50),
      testing::slab(5, Label::kStairs, 5.25, -1.6, 5.40, -0.4, 0.68),
      testing::slab(6, Label::kStairs, 5.55, -1.6, 5.70, -0.4, 0.85),
      testing::slab(7, Label::kLevel, 5.70, -2, 8, 0, 1.02)};
  s.terrain = decompose(strips, s.robot, s.config.grid_resolution_m);
  const Eigen::Vector3d start(4.82, -1.0, 0.42);  // its base: its feet on three treads
  const auto plan = joystickPlan(s, start, {1, 0}, 1.0);
  ASSERT_TRUE(plan.ok()) << plan.status();
  print("off a tread strip", *plan);
  ASSERT_FALSE(plan->segments.empty()) << "no move off the start";
  EXPECT_GT((waypoints(*plan).back().position_W - start).head<2>().norm(), 0.1);
}

TEST(AStarPlannerTest, BadRequestsAreNamed) {
  const PlanningSetup s = setup("flat");
  const auto off_map = planFor(s, {100, 100, 0}, 0, {6, 0, 0});
  EXPECT_EQ(off_map.status().code(), StatusCode::kFailedPrecondition);
  EXPECT_NE(off_map.status().message().find("start"), std::string::npos);
  const auto nan = planFor(s, {1, 0, 0}, NAN, {6, 0, 0});
  EXPECT_EQ(nan.status().code(), StatusCode::kInvalidArgument);
  const auto bad_goal = planFor(s, {1, 0, 0}, 0, {NAN, 0, 0});
  EXPECT_EQ(bad_goal.status().code(), StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace flatland::planning

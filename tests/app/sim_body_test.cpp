// The simulated robot's body on the two_level world's true surfaces: it stops at the stairs in
// a walking gait and climbs them in the stair gait, and walls stop it without it passing
// through.
#include "app/sim_body.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "test_data.h"

namespace flatland::app {
namespace {

struct TwoLevel {
  sensors::SyntheticWorld world =
      *sensors::SyntheticWorld::load(testing::sourcePath("config/worlds/two_level.yaml"));
  planning::RobotProfile robot =
      *planning::loadRobotProfile(testing::sourcePath("config/robots/rhex.yaml"));
};

Pose at(double x, double y, double theta = 0, double z = 0) {
  return Pose(Eigen::Quaterniond(Eigen::AngleAxisd(theta, Eigen::Vector3d::UnitZ())),
              Eigen::Vector3d(x, y, z));
}

SimCommand towards(planning::Gait gait, Eigen::Vector3d target, double speed_m_s) {
  SimCommand command;
  command.stop = false;
  command.gait = gait;
  command.carrot_W = {{target, 0}};
  command.speed_limit_m_s = speed_m_s;
  return command;
}

// Steps `body` for `seconds` of simulated time at 30 Hz.
void drive(SimBody& body, const SimCommand& command, double seconds) {
  for (int i = 0; i < static_cast<int>(seconds * 30); ++i) body.step(command, 1.0 / 30);
}

TEST(SimBodyTest, AWalkingGaitStopsAtTheFirstRiserAndTheStairGaitClimbsToTheUpperFloor) {
  TwoLevel w;
  SimBody walker(w.world, w.robot, at(3.4, -1));
  drive(walker, towards(planning::Gait::kFastWalk, {7, -1, 1.02}, 0.5), 10);
  EXPECT_LT(walker.state().position_W.x(), 4.2) << "walked into the stair flight";
  EXPECT_NEAR(walker.state().position_W.z(), 0, 1e-9);
  EXPECT_GE(walker.collisions(), 1);

  SimBody climber(w.world, w.robot, at(3.4, -1));
  drive(climber, towards(planning::Gait::kStairClimb, {7, -1, 1.02}, 0.15), 40);
  EXPECT_GT(climber.state().position_W.x(), 5.7);
  EXPECT_NEAR(climber.state().position_W.z(), 1.02, 1e-6) << "not on the upper floor";
  EXPECT_EQ(climber.collisions(), 0);
}

// The planner climbs a rise in either climbing gait (onto a platform's edge the map left
// unlabelled, it takes the obstacle gait): so does the body.
TEST(SimBodyTest, TheObstacleGaitClimbsARiseAsTheStairGaitDoes) {
  TwoLevel w;
  SimBody climber(w.world, w.robot, at(3.8, -1));
  drive(climber, towards(planning::Gait::kObstacleClimb, {4.35, -1, 0.17}, 0.1), 10);
  EXPECT_NEAR(climber.state().position_W.z(), 0.17, 1e-6) << "not on the first tread";
  EXPECT_EQ(climber.collisions(), 0);
}

// The camera rides on the carried base: up the flight it rises as on a ramp, never a tread
// at a time, pitched with the flight, and level again on the upper floor.
TEST(SimBodyTest, UpTheFlightTheCarriedBaseRisesSmoothlyAndPitchesWithIt) {
  TwoLevel w;
  SimBody climber(w.world, w.robot, at(3.4, -1));
  const SimCommand up = towards(planning::Gait::kStairClimb, {7, -1, 1.02}, 0.15);
  double z_m = climber.T_W_B().translation().z(), max_rise_m = 0, max_pitch_rad = 0;
  for (int i = 0; i < 40 * 30; ++i) {
    climber.step(up, 1.0 / 30);
    const Pose T_W_B = climber.T_W_B();
    max_rise_m = std::max(max_rise_m, std::abs(T_W_B.translation().z() - z_m));
    z_m = T_W_B.translation().z();
    const Eigen::Vector3d forward = T_W_B.rotation() * Eigen::Vector3d::UnitX();
    max_pitch_rad = std::max(max_pitch_rad, std::asin(forward.z()));
  }
  std::printf("largest rise in a frame %.4f m, steepest pitch %.1f degrees\n", max_rise_m,
              max_pitch_rad * 180 / M_PI);
  EXPECT_LE(max_rise_m, 0.15 / 30 + 1e-9) << "the stair gait's speed in a 30 Hz frame";
  EXPECT_GT(max_pitch_rad, 20 * M_PI / 180);  // the flight rises 0.17 m per 0.30 m tread
  EXPECT_NEAR(climber.T_W_B().translation().z(), 1.02, 1e-6);
  EXPECT_NEAR((climber.T_W_B().rotation() * Eigen::Vector3d::UnitX()).z(), 0, 1e-6);
}

TEST(SimBodyTest, ClimbingAcrossTheFlightItPitchesWithItButNotOverTwoRises) {
  TwoLevel w;
  // 15 degrees off the fall line: its front corner reaches two treads up, which a body that
  // pitches with the flight clears.
  SimBody climber(w.world, w.robot, at(3.6, -1.15));
  drive(climber, towards(planning::Gait::kStairClimb, {6.2, -0.45, 1.02}, 0.15), 40);
  EXPECT_NEAR(climber.state().position_W.z(), 1.02, 1e-6) << "not on the upper floor";
  EXPECT_EQ(climber.collisions(), 0);
  // Side on (90 degrees), its front and rear span more than two rises: it is stopped.
  SimBody sideways(w.world, w.robot, at(4.9, -2.4, M_PI / 2));
  drive(sideways, towards(planning::Gait::kStairClimb, {4.9, 0, 0.68}, 0.15), 20);
  EXPECT_GE(sideways.collisions(), 1);
}

// The legs bear only on what they reach: turned on a tread at the flight's side, the feet over
// the edge find the ground a flight below and carry nothing; on the top tread turned towards
// the upper floor, the front feet carry it there.
TEST(SimBodyTest, OnTheFlightOnlyTheFeetThatReachASurfaceCarryTheBase) {
  TwoLevel w;
  SimBody turned(w.world, w.robot, at(4.68, -0.43, M_PI / 2, 0.34));  // tread 2, y < -0.4
  drive(turned, SimCommand{}, 5);
  EXPECT_NEAR(turned.state().position_W.z(), 0.34, 1e-6);
  EXPECT_NEAR(turned.T_W_B().translation().z(), 0.34, 1e-6) << "sank towards the ground";

  SimBody top(w.world, w.robot, at(5.6, -1.2, 0.68, 0.85));  // tread 5, the upper floor ahead
  drive(top, SimCommand{}, 5);
  EXPECT_GT(top.T_W_B().translation().z(), 0.85) << "carried below the tread it stands on";
  EXPECT_LT(top.T_W_B().translation().z(), 1.02);
}

TEST(SimBodyTest, AWallStopsTheBodyBeforeItAndTurningComesFirst) {
  TwoLevel w;
  // Facing away from the wall at y = 5 (0.2 m thick): it turns before it walks.
  SimBody body(w.world, w.robot, at(0, 3, -M_PI / 2));
  body.step(towards(planning::Gait::kFastWalk, {0, 8, 0}, 0.5), 0.1);
  EXPECT_NEAR(body.state().position_W.y(), 3, 1e-9) << "walked before facing its carrot";
  drive(body, towards(planning::Gait::kFastWalk, {0, 8, 0}, 0.5), 15);
  EXPECT_LT(body.state().position_W.y() + w.robot.length_m / 2, 4.9 + 1e-6)
      << "its footprint entered the wall";
  EXPECT_GE(body.collisions(), 1);
}

TEST(SimBodyTest, ACarrotBehindThatFacesAwayIsWalkedToBackwards) {
  TwoLevel w;
  SimBody body(w.world, w.robot, at(0, 0));
  SimCommand back = towards(planning::Gait::kSlowWalk, {-0.5, 0, 0}, 0.2);
  back.carrot_W.front().theta_rad = 0;  // the cusp of a curve: still facing +x
  drive(body, back, 5);
  EXPECT_NEAR(body.state().position_W.x(), -0.5, 0.02);  // where it counts as there
  EXPECT_NEAR(body.state().theta_rad, 0, 1e-9) << "it turned round instead";
}

TEST(SimBodyTest, WithoutACommandItStandsStill) {
  TwoLevel w;
  SimBody body(w.world, w.robot, at(1, 0));
  drive(body, SimCommand{}, 5);
  EXPECT_EQ(body.state().position_W, Eigen::Vector3d(1, 0, 0));
  EXPECT_EQ(body.collisions(), 0);
}

}  // namespace
}  // namespace flatland::app

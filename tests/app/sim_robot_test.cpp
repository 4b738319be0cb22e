// The simulated robot on the real server (--source sim:WORLD): driven only through the robot
// link, it follows the operator's joystick, its frames grow the map, it stops when the
// operator lets go (the deadman), it walks round an obstacle to a point target, and a bold
// joystick takes it up a flight that a timid one keeps it off.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>

#include "flatland/client/client.h"
#include "server_process.h"
#include "teleop_commands.h"
#include "test_data.h"

namespace flatland {
namespace {

using Clock = std::chrono::steady_clock;

nlohmann::json status(const testing::ServerProcess& server) {
  return nlohmann::json::parse(server.get("/api/v1/status"));
}

Eigen::Vector3d simPosition(const nlohmann::json& s) {
  const auto& pose = s["sim_robot"]["pose"];
  return {pose[0].get<double>(), pose[1].get<double>(), pose[2].get<double>()};
}

// Sends `command` every 200 ms (a held joystick) until `done(status)` or `timeout`; the last
// status.
template <typename Done>
nlohmann::json holdJoystick(const testing::ServerProcess& server, client::Client& driver,
                            const v1::TeleopCommand& command, std::chrono::seconds timeout,
                            Done done) {
  nlohmann::json s = status(server);
  const auto deadline = Clock::now() + timeout;
  while (!done(s) && Clock::now() < deadline) {
    EXPECT_TRUE(driver.sendTeleop(command).ok());
    const auto until = Clock::now() + std::chrono::milliseconds(200);
    while (Clock::now() < until) (void)driver.poll(std::chrono::milliseconds(50));
    s = status(server);
  }
  return s;
}

// Waits until the simulated robot is online and its frames are mapped; the status.
nlohmann::json waitForMapping(const testing::ServerProcess& server) {
  nlohmann::json s = status(server);
  for (int i = 0;
       i < 600 && !(s["robot_link"]["state"] == "online" && s["map"]["polygons"].get<int>() > 0);
       ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    s = status(server);
  }
  return s;
}

std::vector<std::string> simArgs(const std::string& world) {
  return {"--set", "source.uri=sim:" + world,
          "--set", "service.control_token=driver",
          "--set", "planning.robot_profile=" + testing::sourcePath("config/robots/rhex.yaml")};
}

TEST(SimRobotTest, TheJoystickDrivesTheSimulatedRobotAndLettingGoStopsIt) {
  testing::ServerProcess server("flat", 0, simArgs("flat"));
  ASSERT_GT(server.port(), 0);
  // The simulated robot connects by itself and its frames are mapped.
  nlohmann::json s = waitForMapping(server);
  ASSERT_EQ(s["robot_link"]["state"], "online") << s.dump();
  ASSERT_GT(s["map"]["polygons"].get<int>(), 0);
  const Eigen::Vector3d start = simPosition(s);

  client::ConnectOptions options;
  options.url = server.wsUrl();
  auto driver = client::Client::connect(options);
  ASSERT_TRUE(driver.ok()) << driver.status().message();
  const v1::TeleopCommand forward = testing::joystick("driver", 0, 1.0);
  // Hold the joystick forward until the robot has walked 1 m.
  s = holdJoystick(
      server, **driver, forward, std::chrono::seconds(60),
      [&](const nlohmann::json& now) { return (simPosition(now) - start).norm() >= 1.0; });
  EXPECT_GE((simPosition(s) - start).norm(), 1.0)
      << "the simulated robot did not follow the joystick: " << s.dump();
  EXPECT_EQ(s["sim_robot"]["collisions"], 0);

  // Let go: the deadman stops it (viewers see why), and once it has had the stop command it
  // stays where it stopped, frame after frame.
  bool deadman = false;
  for (int i = 0; i < 100 && !deadman; ++i) {
    (void)(*driver)->poll(std::chrono::milliseconds(100));
    const auto& robot = (*driver)->robotState();
    deadman = robot && robot->stopped() && robot->stop_reason().starts_with("deadman");
  }
  ASSERT_TRUE(deadman);
  auto waitForSim = [&](const char* counter, int64_t more) {
    const int64_t from = status(server)["sim_robot"][counter].get<int64_t>();
    nlohmann::json now = status(server);
    for (int i = 0; i < 200 && now["sim_robot"][counter].get<int64_t>() < from + more; ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
      now = status(server);
    }
    return now;
  };
  const Eigen::Vector3d rest = simPosition(waitForSim("commands", 3));
  const nlohmann::json later = waitForSim("frames", 30);  // a second of the robot's camera
  EXPECT_LT((simPosition(later) - rest).norm(), 1e-9) << later.dump();
}

// Simulated seconds: the frames the robot's camera rendered, at its rate.
double simSeconds(const nlohmann::json& s) {
  return s["sim_robot"]["frames"].get<double>() / s["sim_robot"]["frame_rate_hz"].get<double>();
}

TEST(SimRobotTest, OnTwoLevelLettingGoStopsTheWalkingRobotWithinTheDeadmanTimeout) {
  testing::ServerProcess server("two_level", 0, simArgs("two_level"));
  ASSERT_GT(server.port(), 0);
  nlohmann::json s = waitForMapping(server);
  ASSERT_EQ(s["robot_link"]["state"], "online") << s.dump();
  const Eigen::Vector3d start = simPosition(s);

  client::ConnectOptions options;
  options.url = server.wsUrl();
  auto driver = client::Client::connect(options);
  ASSERT_TRUE(driver.ok()) << driver.status().message();
  // Straight ahead, towards the flight 5 m away, until it has walked 1.5 m.
  const v1::TeleopCommand ahead = testing::joystick("driver", 0, 0.5);
  s = holdJoystick(
      server, **driver, ahead, std::chrono::seconds(60),
      [&](const nlohmann::json& now) { return simPosition(now).x() - start.x() >= 1.5; });
  ASSERT_GE(simPosition(s).x() - start.x(), 1.5) << "it did not walk towards the flight";

  // Let go while it walks: the simulated pose stops changing within the deadman timeout
  // (500 ms) of the last command, plus the 100 ms motion-command tick and 100 ms for the
  // command to reach the body and for these status polls.
  ASSERT_TRUE((*driver)->sendTeleop(ahead).ok());
  const double released_s = simSeconds(status(server));
  Eigen::Vector3d last_pose = simPosition(status(server));
  double last_change_s = released_s;
  int changes = 0;
  for (nlohmann::json now = status(server); simSeconds(now) - last_change_s < 2.0;
       now = status(server)) {
    if ((simPosition(now) - last_pose).norm() > 1e-9) {
      last_pose = simPosition(now);
      last_change_s = simSeconds(now);
      ++changes;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  std::printf("released at %.2f s, last moved at %.2f s (simulated)\n", released_s, last_change_s);
  EXPECT_GT(changes, 0) << "it was not moving when released";
  EXPECT_LE(last_change_s - released_s, 0.5 + 0.1 + 0.1);
  EXPECT_EQ(status(server)["sim_robot"]["collisions"], 0);
}

// Where the point `p_sim` of the simulated world is in the map's frame W, from where the robot
// stands now in both (the map's frame starts at the robot's first pose, floor-aligned).
Eigen::Vector3d inMapFrame(const Eigen::Vector3d& p_sim, const nlohmann::json& sim_status,
                           const v1::RobotState& robot) {
  const auto& pose = sim_status["sim_robot"]["pose"];
  const Eigen::Vector2d robot_sim(pose[0].get<double>(), pose[1].get<double>());
  const double yaw_sim = pose[3].get<double>();
  const auto& q = robot.t_w_b().rotation();
  const Eigen::Quaterniond rotation(q.w(), q.x(), q.y(), q.z());
  const Eigen::Vector3d forward_W = rotation * Eigen::Vector3d::UnitX();
  const double yaw_W = std::atan2(forward_W.y(), forward_W.x());
  const Eigen::Vector2d robot_W(robot.t_w_b().translation().x(), robot.t_w_b().translation().y());
  const Eigen::Vector2d p_W =
      robot_W + Eigen::Rotation2Dd(yaw_W - yaw_sim) * (p_sim.head<2>() - robot_sim);
  return {p_W.x(), p_W.y(), 0};
}

TEST(SimRobotTest, APointTargetBeyondTheDumpsterIsReachedAroundItWithoutCollision) {
  testing::ServerProcess server("dumpster", 0, simArgs("dumpster"));
  ASSERT_GT(server.port(), 0);
  nlohmann::json s = waitForMapping(server);
  ASSERT_EQ(s["robot_link"]["state"], "online") << s.dump();
  client::ConnectOptions options;
  options.url = server.wsUrl();
  auto driver = client::Client::connect(options);
  ASSERT_TRUE(driver.ok()) << driver.status().message();
  for (int i = 0; i < 100 && !(*driver)->robotState(); ++i)
    (void)(*driver)->poll(std::chrono::milliseconds(100));
  ASSERT_TRUE((*driver)->robotState().has_value());

  // The box spans x 2.8..5.2, y -0.8..0.8 of the world; the target is 1.3 m behind it, out of
  // the camera's sight until the robot is round it.
  const Eigen::Vector3d target_sim(6.5, 0, 0);
  const Eigen::Vector3d target_W = inMapFrame(target_sim, status(server), *(*driver)->robotState());
  v1::TeleopCommand command;
  command.set_control_token("driver");
  command.set_aggressiveness(0.5);
  command.mutable_point_target()->set_x(target_W.x());
  command.mutable_point_target()->set_y(target_W.y());
  command.mutable_point_target()->set_z(target_W.z());
  const auto distance = [&](const nlohmann::json& now) {
    return (simPosition(now) - target_sim).head<2>().norm();
  };
  // Until the server says the goal is reached (by its estimate) and the robot has stopped.
  const auto reached = [&](const nlohmann::json&) {
    const auto& robot = (*driver)->robotState();
    return robot && robot->feedback().state() == v1::RobotFeedback::STATE_REACHED;
  };
  s = holdJoystick(server, **driver, command, std::chrono::seconds(180), reached);
  std::printf("%s %.2f m from the target after %.1f s (simulated), %d collisions\n",
              reached(s) ? "reached," : "not reached,", distance(s), simSeconds(s),
              s["sim_robot"]["collisions"].get<int>());
  EXPECT_TRUE(reached(s));
  // The goal's tolerance (0.15 m) on the server's estimate, and the odometry's drift over the
  // 9 m walk round the box (0.06 to 0.41 m measured, more on a loaded machine).
  EXPECT_LT(distance(s), 0.5) << s.dump();
  EXPECT_EQ(s["sim_robot"]["collisions"], 0);
}

// Holds the joystick towards the middle of `two_level`'s flight, 5 m ahead of the robot, as
// the operator sees it, at `aggressiveness`, for up to `limit_s` simulated seconds or until
// the robot is up 1 m; the last status and its start.
std::pair<nlohmann::json, nlohmann::json> holdTowardsTheFlight(double aggressiveness,
                                                               double limit_s) {
  testing::ServerProcess server("two_level", 0, simArgs("two_level"));
  EXPECT_GT(server.port(), 0);
  const nlohmann::json start = waitForMapping(server);
  EXPECT_EQ(start["robot_link"]["state"], "online") << start.dump();
  client::ConnectOptions options;
  options.url = server.wsUrl();
  auto driver = client::Client::connect(options);
  EXPECT_TRUE(driver.ok()) << driver.status().message();
  if (!driver.ok()) return {start, start};
  for (int i = 0; i < 100 && !(*driver)->robotState(); ++i)
    (void)(*driver)->poll(std::chrono::milliseconds(50));
  EXPECT_TRUE((*driver)->robotState().has_value());
  if (!(*driver)->robotState()) return {start, start};
  const v1::PoseMsg& T_W_B = (*driver)->robotState()->t_w_b();
  const v1::Quaternion& q = T_W_B.rotation();
  const double heading_rad =
      std::atan2(2 * (q.w() * q.z() + q.x() * q.y()), 1 - 2 * (q.y() * q.y() + q.z() * q.z()));
  const double direction_rad =
      std::atan2(-1 - T_W_B.translation().y(), 4.2 - T_W_B.translation().x()) - heading_rad;
  const double start_z = simPosition(start).z(), start_s = simSeconds(start);
  const nlohmann::json end = holdJoystick(
      server, **driver, testing::joystick("driver", direction_rad, aggressiveness),
      std::chrono::seconds(static_cast<int>(3 * limit_s)), [&](const nlohmann::json& now) {
        return simPosition(now).z() >= start_z + 1.0 || simSeconds(now) - start_s > limit_s;
      });
  std::printf("aggressiveness %.1f: at (%.2f, %.2f, %.2f) after %.1f s (simulated)\n",
              aggressiveness, simPosition(end).x(), simPosition(end).y(), simPosition(end).z(),
              simSeconds(end) - start_s);
  // Where the server thinks the robot is, and the last plan it made, for a robot that stalls.
  const v1::PoseMsg& estimate = (*driver)->robotState()->t_w_b();
  std::printf("estimated at (%.2f, %.2f, %.2f) in the map frame\n", estimate.translation().x(),
              estimate.translation().y(), estimate.translation().z());
  if (const auto& plan = (*driver)->lastPlan()) {
    const v1::PlanSegment* last = plan->segments_size() ? &*plan->segments().rbegin() : nullptr;
    const v1::Waypoint* end_W =
        last && last->waypoints_size() ? &*last->waypoints().rbegin() : nullptr;
    std::printf(
        "last plan %lu (%s, status %d '%s', map version %lu): %d segments to (%.2f, "
        "%.2f, %.2f)\n",
        static_cast<unsigned long>(plan->plan_id()), plan->planner().c_str(),
        static_cast<int>(plan->status()), plan->message().c_str(),
        static_cast<unsigned long>(plan->map_version()), plan->segments_size(),
        end_W ? end_W->x() : 0.0, end_W ? end_W->y() : 0.0, end_W ? end_W->z() : 0.0);
  }
  // The planner's and the teleop hub's counters: whether plans were asked for, made, refused.
  std::istringstream metrics(server.get("/metrics"));
  for (std::string line; std::getline(metrics, line);)
    if (!line.starts_with("#") &&
        (line.find("plan") != std::string::npos || line.find("teleop") != std::string::npos ||
         line.find("deadman") != std::string::npos))
      std::printf("%s\n", line.c_str());
  return {start, end};
}

TEST(SimRobotTest, HeldTowardsTheStairsABoldJoystickClimbsToTheUpperFloor) {
  const auto [start, end] = holdTowardsTheFlight(1.0, 120);
  EXPECT_GE(simPosition(end).z(), simPosition(start).z() + 1.0) << end.dump();
  EXPECT_LE(simSeconds(end) - simSeconds(start), 120);
  EXPECT_EQ(end["sim_robot"]["collisions"], 0);
}

TEST(SimRobotTest, HeldTowardsTheStairsATimidJoystickStaysOnTheGroundFloor) {
  const auto [start, end] = holdTowardsTheFlight(0.1, 40);
  EXPECT_LT(simPosition(end).z(), simPosition(start).z() + 0.05) << end.dump();
  EXPECT_GT(simPosition(end).x() - simPosition(start).x(), 3.0) << "it did not walk to the foot";
  EXPECT_EQ(end["sim_robot"]["collisions"], 0);
}

}  // namespace
}  // namespace flatland

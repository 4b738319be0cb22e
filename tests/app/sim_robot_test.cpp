// The simulated robot on the real server (--source sim:WORLD): driven only through the robot
// link, it follows the operator's joystick, its frames grow the map, and it stops when the
// operator lets go (the deadman).
#include <gtest/gtest.h>

#include <chrono>
#include <nlohmann/json.hpp>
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

TEST(SimRobotTest, TheJoystickDrivesTheSimulatedRobotAndLettingGoStopsIt) {
  testing::ServerProcess server(
      "flat", 0,
      {"--set", "source.uri=sim:flat", "--set", "service.control_token=driver", "--set",
       "planning.robot_profile=" + testing::sourcePath("config/robots/rhex.yaml")});
  ASSERT_GT(server.port(), 0);
  // The simulated robot connects by itself and its frames are mapped.
  nlohmann::json s = status(server);
  for (int i = 0;
       i < 600 && !(s["robot_link"]["state"] == "online" && s["map"]["polygons"].get<int>() > 0);
       ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    s = status(server);
  }
  ASSERT_EQ(s["robot_link"]["state"], "online") << s.dump();
  ASSERT_GT(s["map"]["polygons"].get<int>(), 0);
  const Eigen::Vector3d start = simPosition(s);

  client::ConnectOptions options;
  options.url = server.wsUrl();
  auto driver = client::Client::connect(options);
  ASSERT_TRUE(driver.ok()) << driver.status().message();
  const v1::TeleopCommand forward = testing::joystick("driver", 0, 1.0);
  // Hold the joystick forward (a command every 200 ms) until the robot has walked 1 m.
  double walked_m = 0;
  const auto deadline = Clock::now() + std::chrono::seconds(60);
  while (walked_m < 1.0 && Clock::now() < deadline) {
    ASSERT_TRUE((*driver)->sendTeleop(forward).ok());
    const auto until = Clock::now() + std::chrono::milliseconds(200);
    while (Clock::now() < until) (void)(*driver)->poll(std::chrono::milliseconds(50));
    s = status(server);
    walked_m = (simPosition(s) - start).norm();
  }
  EXPECT_GE(walked_m, 1.0) << "the simulated robot did not follow the joystick: " << s.dump();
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

}  // namespace
}  // namespace flatland

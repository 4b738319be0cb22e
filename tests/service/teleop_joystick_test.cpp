// The joystick's line through the server's hub (HttpServer's session API, as a relay's viewers
// use it): the heading it is pushed from, kept while it is held.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <mutex>
#include <thread>
#include <vector>

#include "service/http_server.h"

namespace flatland::service {
namespace {

constexpr int kDeadmanMs = 100;

v1::TeleopCommand joystick(double direction_rad) {
  v1::TeleopCommand command;
  command.set_control_token("driver");
  command.set_aggressiveness(0.5);
  command.set_direction_rad(direction_rad);
  return command;
}

// A held joystick's line stays put in W while the robot turns, and through a deadman stop (its
// commands came late); after the operator's stop, the next push is from the robot's heading
// then.
TEST(TeleopJoystickTest, AHeldJoystickKeepsItsLineThroughADeadmanStop) {
  ServiceConfig config;
  config.port = 0;
  config.control_token = "driver";
  config.deadman_timeout_ms = kDeadmanMs;
  std::mutex mutex;
  double heading_rad = 0;
  std::vector<double> planned_rad;  // the world direction of each plan asked for
  Backend backend;
  backend.robot = [&]() -> std::optional<planning::RobotEstimate> {
    std::lock_guard lock(mutex);
    planning::RobotEstimate estimate;
    estimate.state.theta_rad = heading_rad;
    return estimate;
  };
  backend.plan = [&](const planning::PlanRequest& request, Backend::PlanDone done) {
    {
      std::lock_guard lock(mutex);
      planned_rad.push_back(std::atan2(request.direction->y(), request.direction->x()));
    }
    done(failedPrecondition("this test plans nothing"));
    return okStatus();
  };
  metrics::Registry registry;
  HttpServer server(config, registry, std::move(backend));
  const uint64_t driver = server.joinRemote([](std::shared_ptr<const v1::ServerMessage>) {});
  const auto turnTo = [&](double rad) {
    std::lock_guard lock(mutex);
    heading_rad = rad;
  };
  const auto lastPlanned = [&] {
    std::lock_guard lock(mutex);
    return planned_rad.back();
  };

  uint64_t seq = 0;
  server.teleop(driver, joystick(0.2), ++seq);
  EXPECT_NEAR(lastPlanned(), 0.2, 1e-9);
  turnTo(0.5);  // the robot turns along its plan, the joystick held
  server.teleop(driver, joystick(0.2), ++seq);
  EXPECT_NEAR(lastPlanned(), 0.2, 1e-9);
  // A command later than the deadman: the robot stopped, the joystick still held.
  const auto late = std::chrono::steady_clock::now() + std::chrono::milliseconds(2 * kDeadmanMs);
  std::this_thread::sleep_until(late);
  server.teleop(driver, joystick(0.2), ++seq);
  EXPECT_NEAR(lastPlanned(), 0.2, 1e-9);
  EXPECT_NE(registry.renderPrometheus().find("flatland_deadman_stops_total 1"), std::string::npos)
      << "the deadman did not stop the robot";
  // Let go (a stop), pushed again: from the heading the robot has now.
  v1::TeleopCommand stop;
  stop.set_control_token("driver");
  stop.set_stop(true);
  server.teleop(driver, stop, ++seq);
  server.teleop(driver, joystick(0.2), ++seq);
  EXPECT_NEAR(lastPlanned(), 0.7, 1e-9);
  server.leaveRemote(driver);
}

}  // namespace
}  // namespace flatland::service

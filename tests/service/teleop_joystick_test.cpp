// The joystick's line through the server's hub (HttpServer's session API, as a relay's viewers
// use it): the pose it is pushed from, kept while it is held.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <mutex>
#include <optional>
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

// A held joystick's line stays put in W while the robot turns and moves off it, and through a
// deadman stop (its commands came late); after the operator's stop, the next push is from the
// robot's pose then.
TEST(TeleopJoystickTest, AHeldJoystickKeepsItsLineThroughADeadmanStop) {
  ServiceConfig config;
  config.port = 0;
  config.control_token = "driver";
  config.deadman_timeout_ms = kDeadmanMs;
  std::mutex mutex;
  planning::RobotState robot;
  struct Line {
    double direction_rad;  // in W
    std::optional<Eigen::Vector2d> origin_W;
  };
  std::vector<Line> planned;  // the line of each plan asked for
  Backend backend;
  backend.robot = [&]() -> std::optional<planning::RobotEstimate> {
    std::lock_guard lock(mutex);
    planning::RobotEstimate estimate;
    estimate.state = robot;
    return estimate;
  };
  backend.plan = [&](const planning::PlanRequest& request, Backend::PlanDone done) {
    {
      std::lock_guard lock(mutex);
      planned.push_back(
          {std::atan2(request.direction->y(), request.direction->x()), request.line_origin_W});
    }
    done(failedPrecondition("this test plans nothing"));
    return okStatus();
  };
  metrics::Registry registry;
  HttpServer server(config, registry, std::move(backend));
  const uint64_t driver = server.joinRemote([](std::shared_ptr<const v1::ServerMessage>) {});
  const auto moveTo = [&](double x_m, double y_m, double theta_rad) {
    std::lock_guard lock(mutex);
    robot = {{x_m, y_m, 0}, theta_rad};
  };
  const auto lastPlanned = [&] {
    std::lock_guard lock(mutex);
    return planned.back();
  };
  const auto expectLine = [&](double direction_rad, const Eigen::Vector2d& origin_W) {
    const Line line = lastPlanned();
    EXPECT_NEAR(line.direction_rad, direction_rad, 1e-9);
    ASSERT_TRUE(line.origin_W);
    EXPECT_EQ(*line.origin_W, origin_W);
  };

  uint64_t seq = 0;
  server.teleop(driver, joystick(0.2), ++seq);
  expectLine(0.2, {0, 0});
  moveTo(1, 0.4, 0.5);  // the robot turns along its plan and drifts, the joystick held
  server.teleop(driver, joystick(0.2), ++seq);
  expectLine(0.2, {0, 0});
  // A command later than the deadman: the robot stopped, the joystick still held.
  const auto late = std::chrono::steady_clock::now() + std::chrono::milliseconds(2 * kDeadmanMs);
  std::this_thread::sleep_until(late);
  server.teleop(driver, joystick(0.2), ++seq);
  expectLine(0.2, {0, 0});
  EXPECT_NE(registry.renderPrometheus().find("flatland_deadman_stops_total 1"), std::string::npos)
      << "the deadman did not stop the robot";
  // Let go (a stop), pushed again: from the heading the robot has now.
  v1::TeleopCommand stop;
  stop.set_control_token("driver");
  stop.set_stop(true);
  server.teleop(driver, stop, ++seq);
  server.teleop(driver, joystick(0.2), ++seq);
  expectLine(0.7, {1, 0.4});
  server.leaveRemote(driver);
}

}  // namespace
}  // namespace flatland::service

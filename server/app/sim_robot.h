// `--source sim:WORLD`: a simulated robot in a synthetic world, driven only by the motion
// commands it gets over the server's robot link (docs/design.md, "The simulated robot"). Its
// own thread connects to /robot over loopback like any robot, declares the world's camera,
// and at the world's camera rate (or as fast as it can render, if slower) moves its SimBody
// under the latest command, renders what the camera sees from the true pose (with the
// configured noise) and its IMU's samples of the motion, and pushes the frame, then reports its
// feedback. With no command it stands still; it runs until stopped, reconnecting when the link
// drops.
#pragma once

#include <atomic>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>

#include "planning/robot_profile.h"
#include "sensors/sensors_config.h"

namespace flatland::app {

class SimRobot {
 public:
  // Loads the world; errors name the file. `robot` gives the gaits' speeds and turn rates.
  static StatusOr<std::unique_ptr<SimRobot>> open(const std::string& world_file,
                                                  const sensors::SyntheticNoiseConfig& noise,
                                                  planning::RobotProfile robot);
  ~SimRobot();

  // Connects to the server's /robot at `url` with `token` (trusting `ca_file` for wss://)
  // and runs until stop().
  void start(std::string url, std::string token, std::string ca_file);
  void stop();  // idempotent
  // {pose: [x, y, z, theta], collisions, frames, frame_rate_hz, commands}
  nlohmann::json statusJson() const;

 private:
  struct World;
  SimRobot(planning::RobotProfile robot, std::unique_ptr<World> world);
  void run(const std::string& url, const std::string& token, const std::string& ca_file);

  planning::RobotProfile robot_;
  std::unique_ptr<World> world_;
  std::thread thread_;
  std::atomic<bool> stopping_{false};
  mutable std::mutex mutex_;  // the figures statusJson() reports
  nlohmann::json status_;
};

}  // namespace flatland::app

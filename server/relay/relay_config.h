// Configuration of the relay tier (docs/design.md, "Relay tier"): the NATS server a
// flatland-server publishes its map to, and the name its map goes under.
#pragma once

#include <string>

#include "core/status.h"

namespace flatland::relay {

struct RelayConfig {
  std::string nats_url;            // nats://HOST:PORT; empty: no relay tier
  std::string robot_id = "robot";  // [A-Za-z0-9_-], at most 64 characters
  // The map goes out at most this often: the blocks a burst of map versions changed go once,
  // at the newest of them.
  int publish_interval_ms = 500;
  double state_rate_hz = 10;  // the robot's state on flatland.NAME.state
  double status_rate_hz = 1;  // the status JSON on flatland.NAME.status
  double camera_rate_hz = 2;  // the camera's newest view on flatland.NAME.camera (0: none)

  template <typename F>
  void fields(F& f) {
    f("nats_url", nats_url);
    f("robot_id", robot_id);
    f("publish_interval_ms", publish_interval_ms);
    f("state_rate_hz", state_rate_hz);
    f("status_rate_hz", status_rate_hz);
    f("camera_rate_hz", camera_rate_hz);
  }
  Status validate() const;
};

// InvalidArgument unless `id` is a robot name NATS keys and subjects can carry.
Status checkRobotId(const std::string& id);

// Where a robot's map and state live in NATS (proto/flatland/nats/v1/relay.proto).
inline constexpr const char* kMapBucket = "flatland_map";
std::string headKey(const std::string& robot_id);
std::string blockKey(const std::string& robot_id, int view_mode, int x, int y, int z);
std::string robotKeys(const std::string& robot_id);  // the pattern of every key of the robot
std::string stateSubject(const std::string& robot_id);
std::string statusSubject(const std::string& robot_id);
std::string planSubject(const std::string& robot_id);  // request-reply: PlanJob, PlanReply
std::string cameraSubject(const std::string& robot_id);
std::string teleopSubject(const std::string& robot_id);     // TeleopForward
std::string broadcastSubject(const std::string& robot_id);  // RelayedMessage, for every viewer
// RelayedMessage for one relay's viewers.
std::string relaySubject(const std::string& robot_id, const std::string& relay_id);

}  // namespace flatland::relay

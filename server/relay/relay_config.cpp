#include "relay/relay_config.h"

#include <algorithm>

#include "core/config.h"

namespace flatland::relay {

using namespace config;  // NOLINT: the require* checks

Status checkRobotId(const std::string& id) {
  const bool allowed = std::all_of(id.begin(), id.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' ||
           c == '-';
  });
  if (id.empty() || id.size() > 64 || !allowed)
    return invalidArgument("robot id '" + id +
                           "': 1 to 64 of the characters A-Z a-z 0-9 _ - (it names NATS keys)");
  return okStatus();
}

Status RelayConfig::validate() const {
  if (!nats_url.empty() && !nats_url.starts_with("nats://") && !nats_url.starts_with("tls://"))
    return fieldError("nats_url", "must be nats://HOST:PORT or tls://HOST:PORT, not " + nats_url);
  if (Status id = checkRobotId(robot_id); !id.ok()) return fieldError("robot_id", id.message());
  return firstError({requireInRange("publish_interval_ms", publish_interval_ms, 0, 60000),
                     requirePositive("state_rate_hz", state_rate_hz),
                     requirePositive("status_rate_hz", status_rate_hz),
                     requireInRange("camera_rate_hz", camera_rate_hz, 0.0, 30.0)});
}

std::string headKey(const std::string& robot_id) { return robot_id + ".head"; }

std::string blockKey(const std::string& robot_id, int view_mode, int x, int y, int z) {
  static constexpr const char* kModeNames[] = {"unspecified", "schematic", "actual", "hybrid"};
  const char* mode = view_mode >= 0 && view_mode <= 3 ? kModeNames[view_mode] : "unspecified";
  return robot_id + "." + mode + "." + std::to_string(x) + "." + std::to_string(y) + "." +
         std::to_string(z);
}

std::string robotKeys(const std::string& robot_id) { return robot_id + ".>"; }
std::string stateSubject(const std::string& robot_id) { return "flatland." + robot_id + ".state"; }
std::string statusSubject(const std::string& robot_id) {
  return "flatland." + robot_id + ".status";
}
std::string planSubject(const std::string& robot_id) { return "flatland." + robot_id + ".plan"; }
std::string cameraSubject(const std::string& robot_id) {
  return "flatland." + robot_id + ".camera";
}
std::string teleopSubject(const std::string& robot_id) {
  return "flatland." + robot_id + ".teleop";
}
std::string broadcastSubject(const std::string& robot_id) {
  return "flatland." + robot_id + ".broadcast";
}
std::string relaySubject(const std::string& robot_id, const std::string& relay_id) {
  return "flatland." + robot_id + ".relay." + relay_id;
}

}  // namespace flatland::relay

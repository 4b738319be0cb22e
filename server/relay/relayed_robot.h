// What a relay knows of one robot from NATS: its map (a ReplicatedMap of the bucket's keys),
// its latest state, camera view and server status, and how long ago the state came.
#pragma once

#include <atomic>
#include <chrono>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "flatland/v1/flatland.pb.h"
#include "relay/replicated_map.h"

namespace flatland::relay {

class NatsClient;

class RelayedRobot {
 public:
  RelayedRobot(std::string robot_id, streaming::StreamingConfig config);

  // Watches the robot's keys and subscribes to its state and status, for `nats`'s life.
  Status follow(NatsClient& nats);

  ReplicatedMap& map() { return map_; }
  const std::string& id() const { return robot_id_; }
  // The newest state the robot's server published, if any.
  std::optional<v1::RobotState> state() const;
  // The newest camera view its server published, or null.
  std::shared_ptr<const v1::CameraImage> camera() const;
  // robot_id, map_version, blocks, bad_records, state_age_s, and the server's status.
  nlohmann::json statusJson() const;

 private:
  using Clock = std::chrono::steady_clock;
  std::string robot_id_;
  ReplicatedMap map_;
  mutable std::mutex mutex_;
  std::optional<v1::RobotState> state_;
  Clock::time_point state_at_;
  nlohmann::json server_status_;
  std::shared_ptr<const v1::CameraImage> camera_;
  std::atomic<int64_t> bad_records_{0};
};

}  // namespace flatland::relay

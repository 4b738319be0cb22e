#include "relay/relayed_robot.h"

#include "core/log.h"
#include "relay/nats_client.h"
#include "relay/relay_config.h"

namespace flatland::relay {

RelayedRobot::RelayedRobot(std::string robot_id, streaming::StreamingConfig config)
    : robot_id_(std::move(robot_id)), map_(std::move(config)) {}

Status RelayedRobot::follow(NatsClient& nats) {
  RETURN_IF_ERROR(nats.subscribe(stateSubject(robot_id_), [this](std::string_view data) {
    v1::RobotState state;
    if (!state.ParseFromArray(data.data(), static_cast<int>(data.size()))) {
      ++bad_records_;
      return;
    }
    std::lock_guard lock(mutex_);
    state_ = std::move(state);
    state_at_ = Clock::now();
  }));
  RETURN_IF_ERROR(nats.subscribe(cameraSubject(robot_id_), [this](std::string_view data) {
    auto image = std::make_shared<v1::CameraImage>();
    if (!image->ParseFromArray(data.data(), static_cast<int>(data.size()))) {
      ++bad_records_;
      return;
    }
    std::lock_guard lock(mutex_);
    camera_ = std::move(image);
  }));
  RETURN_IF_ERROR(nats.subscribe(statusSubject(robot_id_), [this](std::string_view data) {
    auto status = nlohmann::json::parse(data, nullptr, /*allow_exceptions=*/false);
    if (status.is_discarded()) {
      ++bad_records_;
      return;
    }
    std::lock_guard lock(mutex_);
    server_status_ = std::move(status);
  }));
  return nats.watch(robotKeys(robot_id_), [this](std::string_view key, std::string_view value) {
    if (Status applied = map_.apply(key, value); !applied.ok()) {
      if (bad_records_++ == 0)
        log::warn("{} (key {}; more are counted, not logged)", applied.message(), key);
    }
  });
}

std::optional<v1::RobotState> RelayedRobot::state() const {
  std::lock_guard lock(mutex_);
  return state_;
}

std::shared_ptr<const v1::CameraImage> RelayedRobot::camera() const {
  std::lock_guard lock(mutex_);
  return camera_;
}

nlohmann::json RelayedRobot::statusJson() const {
  nlohmann::json status = {{"robot_id", robot_id_},
                           {"map_version", map_.version()},
                           {"blocks", map_.blockCount()},
                           {"bad_records", bad_records_.load()}};
  std::lock_guard lock(mutex_);
  status["state_age_s"] =
      state_ ? nlohmann::json(std::chrono::duration<double>(Clock::now() - state_at_).count())
             : nlohmann::json();
  status["server"] = server_status_;
  return status;
}

}  // namespace flatland::relay

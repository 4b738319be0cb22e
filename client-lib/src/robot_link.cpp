#include "flatland/client/robot_link.h"

#include <utility>

#include "protocol/header.h"
#include "ws_connection.h"

namespace flatland::client {

RobotLink::RobotLink(ConnectOptions options, v1::SensorInfo sensors)
    : options_(std::move(options)), sensors_(std::move(sensors)) {}

RobotLink::~RobotLink() { close(); }

StatusOr<std::unique_ptr<RobotLink>> RobotLink::connect(const ConnectOptions& options,
                                                        v1::SensorInfo sensors) {
  std::unique_ptr<RobotLink> link(new RobotLink(options, std::move(sensors)));
  RETURN_IF_ERROR(link->reconnect());
  return link;
}

Status RobotLink::reconnect() {
  close();
  ASSIGN_OR_RETURN(connection_, internal::WsConnection::open(options_, "flatland.robot.v1"));
  v1::RobotMessage declare;
  *declare.mutable_sensor_info() = sensors_;
  RETURN_IF_ERROR(send(std::move(declare)));
  // The server answers the declaration with its first command, or refuses it with an Error.
  const auto deadline = std::chrono::steady_clock::now() + options_.timeout;
  const size_t errors_before = errors_.size();
  while (true) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
        deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0) return unavailable("the server did not accept the robot in time");
    ASSIGN_OR_RETURN(const std::optional<std::string> bytes, connection_->receive(left));
    if (!bytes) continue;
    const uint64_t commands_before = commands_received_;
    RETURN_IF_ERROR(handle(*bytes));
    if (errors_.size() > errors_before) {
      Status refused = errors_.back();
      errors_.pop_back();
      close();
      return refused;
    }
    if (commands_received_ > commands_before) return okStatus();
  }
}

Status RobotLink::send(v1::RobotMessage message) {
  if (!connection_) return unavailable("not connected");
  protocol::stampHeader(*message.mutable_header(), ++seq_);
  const std::string bytes = message.SerializeAsString();
  RETURN_IF_ERROR(connection_->send(bytes));
  bytes_sent_ += bytes.size();
  return okStatus();
}

Status RobotLink::push(const v1::SensorFrame& frame) {
  v1::RobotMessage message;
  *message.mutable_sensor_frame() = frame;
  return send(std::move(message));
}

Status RobotLink::sendFeedback(const v1::RobotFeedback& feedback) {
  v1::RobotMessage message;
  *message.mutable_feedback() = feedback;
  return send(std::move(message));
}

Status RobotLink::handle(const std::string& bytes) {
  v1::RobotServerMessage message;
  if (!message.ParseFromString(bytes)) return dataLoss("the server sent a malformed message");
  if (message.has_command()) {
    command_ = message.command();
    ++commands_received_;
  } else if (message.has_error()) {
    errors_.push_back(statusOf(message.error()));
  }
  return okStatus();
}

StatusOr<int> RobotLink::poll(std::chrono::milliseconds timeout) {
  if (!connection_) return unavailable("not connected");
  int handled = 0;
  for (auto wait = timeout;; wait = std::chrono::milliseconds(0), ++handled) {
    ASSIGN_OR_RETURN(const std::optional<std::string> bytes, connection_->receive(wait));
    if (!bytes) return handled;
    RETURN_IF_ERROR(handle(*bytes));
  }
}

std::vector<Status> RobotLink::takeErrors() { return std::exchange(errors_, {}); }

void RobotLink::close() {
  if (connection_) connection_->close();
  connection_.reset();
}

}  // namespace flatland::client

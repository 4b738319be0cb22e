// flatland::client::RobotLink: a robot's side of flatland-server's robot link (/robot,
// subprotocol flatland.robot.v1, docs/protocol.md "Robot link"). It declares the robot's
// sensors, pushes its frames, reads the server's motion commands and errors, and sends
// feedback. Synchronous and single-threaded, like Client.
//
//   auto link = flatland::client::RobotLink::connect(
//       {.url = "ws://127.0.0.1:8080/robot", .token = "T"}, sensor_info);
//   if (!link.ok()) return link.status();
//   RETURN_IF_ERROR((*link)->push(frame));      // a v1::SensorFrame
//   (*link)->poll(std::chrono::milliseconds(0));  // commands and errors so far
//   if ((*link)->command() && (*link)->command()->stop()) { /* stand still */ }
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include "core/status.h"
#include "flatland/client/client.h"
#include "flatland/v1/flatland.pb.h"

namespace flatland::client {

class RobotLink {
 public:
  // Connects, declares `sensors` and waits for the server's first command (its acceptance).
  // Unavailable when the server cannot be reached; PermissionDenied, InvalidArgument or
  // FailedPrecondition with the server's reason when it refuses the robot (wrong token, a robot
  // already connected, sensors it cannot use).
  static StatusOr<std::unique_ptr<RobotLink>> connect(const ConnectOptions& options,
                                                      v1::SensorInfo sensors);
  ~RobotLink();
  RobotLink(const RobotLink&) = delete;
  RobotLink& operator=(const RobotLink&) = delete;

  // Connects again (after the link dropped) and declares the same sensors.
  Status reconnect();
  // Sends one frame. Unavailable when the link is gone.
  Status push(const v1::SensorFrame& frame);
  Status sendFeedback(const v1::RobotFeedback& feedback);
  // Handles what the server sent, waiting up to `timeout` for the first message; returns
  // how many arrived. Unavailable when the link is gone.
  StatusOr<int> poll(std::chrono::milliseconds timeout);

  // The latest motion command; the errors the server reported (a refused frame names its
  // field), oldest first, until takeErrors().
  const std::optional<v1::MotionCommand>& command() const { return command_; }
  std::vector<Status> takeErrors();
  uint64_t commandsReceived() const { return commands_received_; }
  uint64_t bytesSent() const { return bytes_sent_; }
  void close();

 private:
  RobotLink(ConnectOptions options, v1::SensorInfo sensors);
  Status send(v1::RobotMessage message);
  // Handles one received message.
  Status handle(const std::string& bytes);

  ConnectOptions options_;
  v1::SensorInfo sensors_;
  std::unique_ptr<internal::WsConnection> connection_;
  std::optional<v1::MotionCommand> command_;
  std::vector<Status> errors_;
  uint64_t seq_ = 0, commands_received_ = 0, bytes_sent_ = 0;
};

}  // namespace flatland::client

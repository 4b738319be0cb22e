// The robot link (docs/protocol.md, "Robot link"): what the /robot endpoint needs from the
// server's robot source. The service checks the envelope (token, one robot at a time, size,
// silence); the link checks and maps the content.
#pragma once

#include <functional>
#include <string>

#include "core/status.h"
#include "flatland/v1/flatland.pb.h"

namespace flatland::service {

class RobotLink {
 public:
  virtual ~RobotLink() = default;
  // A robot connected and declared its sensors; an error refuses it. `report` gets errors
  // found later about frames push() accepted (an image that does not decode), from any thread.
  virtual Status connect(const v1::SensorInfo& info, std::function<void(const Status&)> report) = 0;
  // One frame (taken over: images are large), whose message was `message_bytes` long. An
  // error names the bad field; the frame is dropped and the link goes on.
  virtual Status push(v1::SensorFrame frame, size_t message_bytes) = 0;
  // False while a lossless source's queue is full: the link then reads no further frames
  // (holding the robot back through TCP) until it is true again.
  virtual bool hasRoom() const = 0;
  virtual void feedback(const v1::RobotFeedback& feedback) = 0;
  // The robot left, or went silent and was cut off: the source waits for it to come back.
  virtual void disconnect(const std::string& reason) = 0;
  virtual v1::RobotLinkState state() const = 0;
};

}  // namespace flatland::service

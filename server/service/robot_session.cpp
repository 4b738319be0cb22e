#include "service/internal/robot_session.h"

#include "core/log.h"
#include "protocol/header.h"
#include "service/internal/client_messages.h"
#include "service/internal/ws_accept.h"

namespace flatland::service::internal {
namespace beast = boost::beast;
namespace websocket = beast::websocket;
namespace net = boost::asio;
using Clock = std::chrono::steady_clock;

namespace {
constexpr auto kTick = std::chrono::milliseconds(100);
constexpr auto kRoomPoll = std::chrono::milliseconds(2);
}  // namespace

RobotSession::RobotSession(PlainStream&& stream, ServerState& state)
    : RobotSession(std::variant<PlainWs, TlsWs>(std::in_place_type<PlainWs>, std::move(stream)),
                   state) {}

RobotSession::RobotSession(TlsStream&& stream, ServerState& state)
    : RobotSession(std::variant<PlainWs, TlsWs>(std::in_place_type<TlsWs>, std::move(stream)),
                   state) {}

RobotSession::RobotSession(std::variant<PlainWs, TlsWs> ws, ServerState& state)
    : ws_(std::move(ws)),
      state_(state),
      timer_(withWs([](auto& ws) { return ws.get_executor(); })),
      room_timer_(timer_.get_executor()) {}

RobotSession::~RobotSession() { shutdown("the connection ended"); }

void RobotSession::run(UpgradeRequest request) {
  open_ = true;
  withWs([&](auto& ws) {
    acceptWebSocket(ws, std::move(request), "flatland.robot.v1",
                    static_cast<size_t>(state_.config.max_robot_message_bytes),
                    [self = shared_from_this()](beast::error_code ec) { self->onAccept(ec); });
  });
}

void RobotSession::onAccept(beast::error_code ec) {
  if (ec) {
    log::warn("robot link: WebSocket handshake failed: {}", ec.message());
    return shutdown("the handshake failed");
  }
  log::info("robot link: a robot connected; waiting for its SensorInfo");
  last_message_ = Clock::now();
  read();
  tick();
}

void RobotSession::read() {
  withWs([&](auto& ws) {
    ws.async_read(buffer_, [self = shared_from_this()](beast::error_code ec, size_t bytes) {
      self->onRead(ec, bytes);
    });
  });
}

void RobotSession::onRead(beast::error_code ec, size_t bytes) {
  if (ec) {
    if (ec == websocket::error::message_too_big) {
      state_.robot_bad_messages.increment();
      return shutdown("a message over service.max_robot_message_bytes (" +
                      std::to_string(state_.config.max_robot_message_bytes) + " bytes)");
    }
    return shutdown(ec == websocket::error::closed ? "the robot closed the link"
                                                   : "the link failed: " + ec.message());
  }
  last_message_ = Clock::now();
  state_.robot_bytes_in.increment(static_cast<int64_t>(bytes));
  v1::RobotMessage message;
  if (!withWs([](auto& ws) { return ws.got_binary(); })) {
    state_.robot_bad_messages.increment();
    sendError(invalidArgument("flatland.robot.v1 frames are binary protobuf RobotMessages"), 0);
  } else if (!message.ParseFromArray(buffer_.data().data(), static_cast<int>(bytes))) {
    state_.robot_bad_messages.increment();
    sendError(invalidArgument("malformed RobotMessage (not protobuf)"), 0);
  } else {
    handle(message, bytes);
  }
  buffer_.consume(buffer_.size());
  readWhenRoom();
}

void RobotSession::readWhenRoom() {
  if (!open_) return;
  if (!declared_ || state_.local().backend.robot_link->hasRoom()) return read();
  last_message_ = Clock::now();  // held back by the server, not silent
  room_timer_.expires_after(kRoomPoll);
  room_timer_.async_wait([self = shared_from_this()](beast::error_code ec) {
    if (!ec) self->readWhenRoom();
  });
}

void RobotSession::handle(v1::RobotMessage& message, size_t bytes) {
  RobotLink& link = *state_.local().backend.robot_link;
  const uint64_t seq = message.header().seq();
  Status status;
  switch (message.body_case()) {
    case v1::RobotMessage::kSensorInfo: {
      if (declared_) {
        status = failedPrecondition("sensor_info: sent twice on one connection");
        break;
      }
      // Errors about frames already accepted come back from the source's thread.
      std::weak_ptr<RobotSession> weak = weak_from_this();
      status = link.connect(message.sensor_info(), [weak](const Status& error) {
        if (auto self = weak.lock()) {
          self->state_.robot_bad_messages.increment();
          v1::RobotServerMessage reply;
          *reply.mutable_error() = errorOf(error, 0);
          self->post(std::move(reply));
        }
      });
      if (!status.ok()) {
        sendError(status, seq);
        return close(websocket::close_code::policy_error, status.message().substr(0, 120));
      }
      declared_ = true;
      log::info("robot link: robot '{}' declared its sensors", message.sensor_info().robot_name());
      return sendCommand();  // the first command also tells the robot it was accepted
    }
    case v1::RobotMessage::kSensorFrame:
      status = declared_ ? link.push(std::move(*message.mutable_sensor_frame()), bytes)
                         : failedPrecondition(
                               "sensor_frame before sensor_info: declare the "
                               "robot's sensors first");
      break;
    case v1::RobotMessage::kFeedback:
      if (declared_) {
        link.feedback(message.feedback());
        state_.local().hub.robotFeedback(message.feedback());
      }
      break;
    case v1::RobotMessage::BODY_NOT_SET:
      status = invalidArgument("RobotMessage has no body this server knows");
      break;
  }
  if (!status.ok()) {
    state_.robot_bad_messages.increment();
    sendError(status, seq);
  }
}

void RobotSession::sendError(const Status& status, uint64_t request_seq) {
  v1::RobotServerMessage message;
  *message.mutable_error() = errorOf(status, request_seq);
  send(std::move(message));
}

void RobotSession::post(v1::RobotServerMessage message) {
  net::post(timer_.get_executor(),
            [self = shared_from_this(), message = std::move(message)] { self->send(message); });
}

void RobotSession::send(v1::RobotServerMessage message) {
  if (!open_) return;
  protocol::stampHeader(*message.mutable_header(), ++seq_);
  queue_.push_back(message.SerializeAsString());
  write();
}

void RobotSession::write() {
  if (writing_ || queue_.empty()) return;
  writing_ = true;
  withWs([&](auto& ws) {
    ws.async_write(net::buffer(queue_.front()),
                   [self = shared_from_this()](beast::error_code ec, size_t) {
                     self->writing_ = false;
                     if (ec) return;  // the read side sees the failure and cleans up
                     self->queue_.pop_front();
                     self->write();
                   });
  });
}

void RobotSession::tick() {
  if (!open_) return;
  const auto silent = Clock::now() - last_message_;
  if (silent > std::chrono::milliseconds(state_.config.robot_timeout_ms)) {
    state_.robot_timeouts.increment();
    return close(websocket::close_code::going_away,
                 "silent for over " + std::to_string(state_.config.robot_timeout_ms) + " ms");
  }
  if (declared_) sendCommand();
  timer_.expires_after(kTick);
  timer_.async_wait([self = shared_from_this()](beast::error_code ec) {
    if (!ec) self->tick();
  });
}

void RobotSession::sendCommand() {
  v1::RobotServerMessage message;
  *message.mutable_command() = state_.local().hub.motionCommand(Clock::now());
  send(std::move(message));
}

void RobotSession::close(websocket::close_code code, const std::string& reason) {
  if (!open_) return;
  shutdown(reason);
  withWs([&](auto& ws) {
    ws.async_close({code, reason}, [self = shared_from_this()](beast::error_code) {});
  });
}

void RobotSession::shutdown(const std::string& reason) {
  if (!open_) return;
  open_ = false;
  timer_.cancel();
  room_timer_.cancel();
  if (declared_) {
    state_.local().backend.robot_link->disconnect(reason);
    state_.local().hub.robotLinkDown();
  }
  log::info("robot link: offline ({})", reason);
  state_.releaseRobot();
}

}  // namespace flatland::service::internal

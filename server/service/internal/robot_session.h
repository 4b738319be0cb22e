// The robot's WebSocket at /robot (flatland.robot.v1): it expects SensorInfo first, then
// SensorFrames and RobotFeedback, and hands them to the backend's RobotLink; a bad message
// gets an Error naming what was wrong and the link goes on. A robot silent for
// service.robot_timeout_ms is cut off. Once the robot is accepted it gets a MotionCommand at
// 10 Hz. Runs on the connection's strand, one write in flight.
#pragma once

// clang-format off
#include <utility>  // before Boost.Asio: its awaitable.hpp uses std::exchange without it
// clang-format on
#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <boost/beast/websocket/ssl.hpp>
#include <chrono>
#include <deque>
#include <memory>
#include <string>
#include <variant>

#include "service/internal/server_state.h"
#include "service/internal/ws_accept.h"

namespace flatland::service::internal {

class RobotSession : public std::enable_shared_from_this<RobotSession> {
 public:
  // Takes over an HTTP connection's stream; the server's robot slot is already claimed for it.
  RobotSession(PlainStream&& stream, ServerState& state);
  RobotSession(TlsStream&& stream, ServerState& state);
  ~RobotSession();

  // Completes the upgrade `request` (already checked: path, subprotocol, token).
  void run(UpgradeRequest request);

 private:
  using PlainWs = boost::beast::websocket::stream<PlainStream>;
  using TlsWs = boost::beast::websocket::stream<TlsStream>;
  RobotSession(std::variant<PlainWs, TlsWs> ws, ServerState& state);

  void onAccept(boost::beast::error_code ec);
  void read();
  // Reads on once the link has room for a frame.
  void readWhenRoom();
  void onRead(boost::beast::error_code ec, size_t bytes);
  void handle(v1::RobotMessage& message, size_t bytes);
  void sendError(const Status& status, uint64_t request_seq);
  // Queues `message` from any thread.
  void post(v1::RobotServerMessage message);
  void send(v1::RobotServerMessage message);
  void write();
  void tick();  // every 100 ms: the robot's silence, and its motion command
  void sendCommand();
  void close(boost::beast::websocket::close_code code, const std::string& reason);
  // Tells the link the robot is gone and frees the robot slot, once.
  void shutdown(const std::string& reason);
  template <typename F>
  decltype(auto) withWs(F&& f) {
    return std::visit(std::forward<F>(f), ws_);
  }

  std::variant<PlainWs, TlsWs> ws_;
  ServerState& state_;
  boost::beast::flat_buffer buffer_;
  boost::asio::steady_timer timer_;
  boost::asio::steady_timer room_timer_;  // while the link has no room
  std::deque<std::string> queue_;
  bool writing_ = false, open_ = false, declared_ = false;
  uint64_t seq_ = 0;
  std::chrono::steady_clock::time_point last_message_;
};

}  // namespace flatland::service::internal

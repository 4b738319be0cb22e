// One WebSocket client of /ws (flatland.v1): after the upgrade it sends Hello, then serves
// the client's messages and, on a 50 ms tick, its map stream under the byte budget, the robot
// state at streaming.pose_rate_hz, stats at stats_rate_hz and, when it asked, the robot
// camera's view at its camera_rate_hz. Everything runs on the
// connection's strand; one write is in flight, robot states and stats waiting to be written
// are coalesced. A budgeted client's budget covers every message: poses, stats, camera images
// and other clients' plans wait (the newest of each kind) while it is spent, and the map gets what
// is left. A client whose queue outgrows max_send_queue_bytes, or whose write stalls for
// max_write_stall_ms, is dropped.
#pragma once

// clang-format off
#include <utility>  // before Boost.Asio: its awaitable.hpp uses std::exchange without it
// clang-format on
#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <boost/beast/websocket/ssl.hpp>
#include <deque>
#include <map>
#include <memory>
#include <optional>
#include <variant>

#include "service/internal/server_state.h"
#include "service/internal/ws_accept.h"
#include "streaming/map_streamer.h"

namespace flatland::service::internal {

class WsSession : public std::enable_shared_from_this<WsSession> {
 public:
  // Takes over an HTTP connection's stream (its timeout off: the WebSocket keeps its own), for
  // a viewer of `site`'s robot.
  WsSession(PlainStream&& stream, ServerState& state, RobotSite& site);
  WsSession(TlsStream&& stream, ServerState& state, RobotSite& site);
  ~WsSession();

  // Completes the upgrade `request` (already checked: path, subprotocol, token, origin).
  void run(UpgradeRequest request);
  // Queues `message` from any thread.
  void post(std::shared_ptr<const v1::ServerMessage> message);
  uint64_t id() const { return id_; }

 private:
  void onAccept(boost::beast::error_code ec);
  void read();
  void onRead(boost::beast::error_code ec, size_t bytes);
  void handle(const v1::ClientMessage& message);
  void subscribe(const v1::Subscribe& subscribe, uint64_t seq);
  void sendError(v1::Error::Code code, const std::string& text, uint64_t request_seq);
  void tick();
  void pumpMap();
  void sendCamera(streaming::Clock::time_point now);
  void sendHeld();  // the messages an overdrawn budget held back, while the budget allows
  void send(const v1::ServerMessage& message);
  void write();
  void close(boost::beast::websocket::close_code code, const std::string& reason);
  void shutdown();  // leaves the hub once
  // Calls `f` with the WebSocket stream, whichever transport it runs on.
  template <typename F>
  decltype(auto) withWs(F&& f) {
    return std::visit(std::forward<F>(f), ws_);
  }

  using PlainWs = boost::beast::websocket::stream<PlainStream>;
  using TlsWs = boost::beast::websocket::stream<TlsStream>;
  WsSession(std::variant<PlainWs, TlsWs> ws, ServerState& state, RobotSite& site);

  std::variant<PlainWs, TlsWs> ws_;
  ServerState& state_;
  RobotSite& site_;
  const uint64_t id_;
  boost::beast::flat_buffer buffer_;
  boost::asio::steady_timer timer_;
  uint64_t seq_ = 0;
  struct Outgoing {
    std::shared_ptr<const std::string> bytes;
    v1::ServerMessage::BodyCase body;
  };
  std::deque<Outgoing> queue_;
  std::map<v1::ServerMessage::BodyCase, v1::ServerMessage> held_;  // newest of each kind
  size_t queued_bytes_ = 0;
  bool writing_ = false, open_ = false;
  streaming::Clock::time_point write_started_;  // of the write in flight
  std::optional<streaming::ClientStream> stream_;
  std::vector<Eigen::Vector3d> focus_W_;  // the robot and the latest plan's waypoints
  streaming::Clock::time_point next_pose_, next_stats_, next_camera_;
  double camera_rate_hz_ = 0;  // 0: this client wants no camera images
  int64_t camera_frame_sent_ = -1;
  uint64_t bytes_sent_ = 0;
  int64_t frames_at_stats_ = 0;  // frames processed at the last Stats message
  streaming::Clock::time_point stats_at_ = streaming::Clock::now();
};

}  // namespace flatland::service::internal

// One client of the Foxglove endpoint (foxglove.websocket.v1, service.foxglove_port): after the
// upgrade it sends serverInfo and advertises the channels; the client subscribes with JSON
// messages and gets each subscribed channel's messages as binary MESSAGE_DATA frames, protobuf
// encoded with the schemas advertised (docs/protocol.md, "Foxglove"). On a 50 ms tick: the map's
// changed blocks (a SceneUpdate, nearest the robot first, only when nothing else waits), the
// surfels at most once a second, the robot's transform at streaming.pose_rate_hz, a new plan, a
// new camera view; after each write, more of the map while the queue is empty. Everything runs on
// the connection's strand with one write in flight; a client whose queue outgrows
// max_send_queue_bytes, or whose write stalls for max_write_stall_ms, is dropped. It only views:
// the endpoint has no client publishing, so it never drives.
#pragma once

// clang-format off
#include <utility>  // before Boost.Asio: its awaitable.hpp uses std::exchange without it
// clang-format on
#include <google/protobuf/message.h>

#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/websocket.hpp>
#include <boost/beast/websocket/ssl.hpp>
#include <deque>
#include <nlohmann/json.hpp>
#include <optional>
#include <unordered_map>
#include <unordered_set>
#include <variant>

#include "core/cell_key.h"
#include "service/internal/server_state.h"
#include "service/internal/ws_accept.h"

namespace flatland::service::internal {

class FoxgloveSession : public std::enable_shared_from_this<FoxgloveSession> {
 public:
  static constexpr char kSubprotocol[] = "foxglove.websocket.v1";

  // Takes over an HTTP connection's stream (its timeout off: the WebSocket keeps its own).
  FoxgloveSession(PlainStream&& stream, ServerState& state);
  FoxgloveSession(TlsStream&& stream, ServerState& state);
  ~FoxgloveSession();

  // Completes the upgrade `request` (already checked: subprotocol, token, origin).
  void run(UpgradeRequest request);

 private:
  enum Channel : uint32_t { kMap = 1, kSurfels = 2, kTransforms = 3, kPlan = 4, kCamera = 5 };

  bool subscribed(Channel channel) const { return subscription_of_channel_.contains(channel); }
  void onAccept(boost::beast::error_code ec);
  nlohmann::json advertisement() const;
  void read();
  void onRead(boost::beast::error_code ec, size_t bytes);
  void handle(const std::string& text);
  void subscribe(const nlohmann::json& subscriptions);
  void unsubscribe(const nlohmann::json& ids);
  void tick();
  void pumpMap();  // the map and surfels, when nothing else waits
  void sendMapBlocks();
  void sendSurfels(std::chrono::steady_clock::time_point now);
  void sendPlan();
  void sendStatus(int level, const std::string& text);
  void sendText(const nlohmann::json& message);
  void sendMessage(Channel channel, const google::protobuf::Message& message);
  void enqueue(std::string bytes, bool text);
  void write();
  void close(boost::beast::websocket::close_code code, const std::string& reason);
  void shutdown();  // stops the tick once
  template <typename F>
  decltype(auto) withWs(F&& f) {
    return std::visit(std::forward<F>(f), ws_);
  }

  using PlainWs = boost::beast::websocket::stream<PlainStream>;
  using TlsWs = boost::beast::websocket::stream<TlsStream>;
  FoxgloveSession(std::variant<PlainWs, TlsWs> ws, ServerState& state);

  std::variant<PlainWs, TlsWs> ws_;
  ServerState& state_;
  boost::beast::flat_buffer buffer_;
  boost::asio::steady_timer timer_;
  bool open_ = false;
  struct Outgoing {
    std::string bytes;
    bool text = false;
  };
  std::deque<Outgoing> queue_;
  size_t queued_bytes_ = 0;
  bool writing_ = false;
  std::chrono::steady_clock::time_point write_started_;
  std::unordered_map<uint32_t, uint32_t> subscription_of_channel_;  // channel -> subscription
  // The map channel: the blocks changed since `map_since_` not sent yet.
  uint64_t map_since_ = 0;
  std::unordered_set<CellKey, CellKeyHash> pending_blocks_;
  std::optional<uint64_t> surfels_version_;  // the map version of the last surfels sent
  std::chrono::steady_clock::time_point surfels_sent_at_;
  // The plan last sent (null: none), unset before the first.
  std::optional<std::shared_ptr<const v1::ServerMessage>> plan_sent_;
  std::chrono::steady_clock::time_point transform_sent_at_;
  double camera_stamp_s_ = -1;  // of the last view sent
};

}  // namespace flatland::service::internal

// Teleop through relays, on the robot's server (docs/design.md, "Relay tier"): each relay
// viewer that sends a TeleopForward on flatland.NAME.teleop becomes a remote session of the
// server, under the same control lease and token as its own viewers. What the server says to
// that viewer alone goes back to its relay (flatland.NAME.relay.RELAY_ID); every broadcast
// (plans, stops) goes once to all relays (flatland.NAME.broadcast), whatever their viewers.
#pragma once

#include <chrono>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <unordered_map>
#include <utility>

#include "core/status.h"
#include "service/http_server.h"

namespace flatland::relay {

class NatsClient;

class RemoteSessions {
 public:
  using Clock = std::chrono::steady_clock;

  RemoteSessions(std::string robot_id, service::HttpServer& server);
  ~RemoteSessions();
  RemoteSessions(const RemoteSessions&) = delete;
  RemoteSessions& operator=(const RemoteSessions&) = delete;

  // Takes relays' commands and passes the server's messages on, through `nats` (which must
  // outlive stop()).
  Status start(NatsClient& nats);
  // Every remote session leaves (a driving one stops the robot); no more messages go out.
  void stop();
  // Sessions silent for longer than `idle` leave: their relay went away without saying so.
  void expire(Clock::time_point now, Clock::duration idle);
  size_t size() const;

 private:
  using Key = std::pair<std::string, uint64_t>;  // relay id, session on that relay
  struct Remote {
    uint64_t id;
    Clock::time_point heard;
  };
  void handle(std::string_view forward);
  void publishTo(const Key& key, const std::shared_ptr<const v1::ServerMessage>& message);
  void publishBroadcast(const std::shared_ptr<const v1::ServerMessage>& message,
                        uint64_t requester);

  std::string robot_id_;
  service::HttpServer& server_;
  NatsClient* nats_ = nullptr;
  mutable std::mutex mutex_;
  std::map<Key, Remote> sessions_;
  std::unordered_map<uint64_t, Key> keys_;  // by the server's session id
};

}  // namespace flatland::relay

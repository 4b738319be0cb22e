// Teleop through a relay, on the relay (docs/design.md, "Relay tier"): its viewers' teleop
// commands go to the robot's server as TeleopForward (flatland.NAME.teleop), where the control
// lease decides; the server's answers come back for one viewer (flatland.NAME.relay.RELAY_ID)
// or for all (flatland.NAME.broadcast) and go to the relay's sessions.
#pragma once

#include <memory>
#include <mutex>
#include <string>
#include <unordered_set>

#include "core/status.h"
#include "service/http_server.h"

namespace flatland::relay {

class NatsClient;

class TeleopForwarder {
 public:
  // `relay_id`: this relay's name to the server, unique among the robot's relays while it runs.
  TeleopForwarder(NatsClient& nats, std::string robot_id, std::string relay_id);

  // What the relay's service calls (Backend::teleop_forward); valid while this lives.
  service::Backend::TeleopForward hooks();
  // The server's messages for this relay's viewers go to `server`'s sessions, for `nats`'s
  // life.
  Status deliverTo(service::HttpServer& server);

 private:
  Status command(uint64_t session, const v1::TeleopCommand& command, uint64_t seq);
  void left(uint64_t session);

  NatsClient& nats_;
  std::string robot_id_, relay_id_;
  std::mutex mutex_;
  std::unordered_set<uint64_t> senders_;  // sessions that sent a command (the server knows them)
};

}  // namespace flatland::relay

#include "relay/teleop_forwarder.h"

#include "core/log.h"
#include "flatland/nats/v1/relay.pb.h"
#include "relay/nats_client.h"
#include "relay/relay_config.h"

namespace flatland::relay {
namespace {

// The RelayedMessage in `bytes`, or nullopt (logged) when it is none.
std::optional<nats::v1::RelayedMessage> relayedMessage(std::string_view bytes,
                                                       const std::string& subject) {
  nats::v1::RelayedMessage relayed;
  if (!relayed.ParseFromArray(bytes.data(), static_cast<int>(bytes.size()))) {
    log::warn("relay: a message on {} is not a RelayedMessage; ignored", subject);
    return std::nullopt;
  }
  return relayed;
}

}  // namespace

TeleopForwarder::TeleopForwarder(NatsClient& nats, std::string robot_id, std::string relay_id)
    : nats_(nats), robot_id_(std::move(robot_id)), relay_id_(std::move(relay_id)) {}

service::Backend::TeleopForward TeleopForwarder::hooks() {
  return {
      .command = [this](uint64_t session, const v1::TeleopCommand& teleop,
                        uint64_t seq) { return command(session, teleop, seq); },
      .left = [this](uint64_t session) { left(session); },
  };
}

Status TeleopForwarder::command(uint64_t session, const v1::TeleopCommand& command, uint64_t seq) {
  nats::v1::TeleopForward forward;
  forward.set_relay_id(relay_id_);
  forward.set_session_id(session);
  *forward.mutable_command() = command;
  forward.set_seq(seq);
  if (Status sent = nats_.publish(teleopSubject(robot_id_), forward.SerializeAsString());
      !sent.ok())
    return unavailable("teleop: the robot's server cannot be reached from this relay (" +
                       sent.message() + ")");
  std::lock_guard lock(mutex_);
  senders_.insert(session);
  return okStatus();
}

void TeleopForwarder::left(uint64_t session) {
  {
    std::lock_guard lock(mutex_);
    if (senders_.erase(session) == 0) return;
  }
  nats::v1::TeleopForward forward;
  forward.set_relay_id(relay_id_);
  forward.set_session_id(session);
  forward.set_left(true);
  // Lost with NATS down: the server's deadman has stopped the robot, and the lease lapses.
  (void)nats_.publish(teleopSubject(robot_id_), forward.SerializeAsString());
}

Status TeleopForwarder::deliverTo(service::HttpServer& server) {
  const std::string mine = relaySubject(robot_id_, relay_id_);
  RETURN_IF_ERROR(nats_.subscribe(mine, [&server, mine](std::string_view bytes) {
    if (auto relayed = relayedMessage(bytes, mine))
      server.post(relayed->session_id(), std::make_shared<const v1::ServerMessage>(
                                             std::move(*relayed->mutable_message())));
  }));
  const std::string all = broadcastSubject(robot_id_);
  return nats_.subscribe(all, [this, &server, all](std::string_view bytes) {
    auto relayed = relayedMessage(bytes, all);
    if (!relayed) return;
    const uint64_t requester = relayed->relay_id() == relay_id_ ? relayed->session_id() : 0;
    const Status served = server.broadcast(
        robot_id_,
        std::make_shared<const v1::ServerMessage>(std::move(*relayed->mutable_message())),
        requester);
    if (!served.ok()) log::warn("{}: {}", all, served.message());
  });
}

}  // namespace flatland::relay

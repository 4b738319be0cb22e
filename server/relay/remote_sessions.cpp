#include "relay/remote_sessions.h"

#include <vector>

#include "core/log.h"
#include "flatland/nats/v1/relay.pb.h"
#include "relay/nats_client.h"
#include "relay/relay_config.h"

namespace flatland::relay {

RemoteSessions::RemoteSessions(std::string robot_id, service::HttpServer& server)
    : robot_id_(std::move(robot_id)), server_(server) {}

RemoteSessions::~RemoteSessions() { stop(); }

Status RemoteSessions::start(NatsClient& nats) {
  {
    std::lock_guard lock(mutex_);
    nats_ = &nats;
  }
  server_.setBroadcastListener(
      [this](const std::shared_ptr<const v1::ServerMessage>& message, uint64_t requester) {
        publishBroadcast(message, requester);
      });
  return nats.subscribe(teleopSubject(robot_id_),
                        [this](std::string_view forward) { handle(forward); });
}

void RemoteSessions::stop() {
  server_.setBroadcastListener({});
  std::vector<uint64_t> ids;
  {
    std::lock_guard lock(mutex_);
    nats_ = nullptr;
    for (const auto& [key, remote] : sessions_) ids.push_back(remote.id);
    sessions_.clear();
    keys_.clear();
  }
  for (uint64_t id : ids) server_.leaveRemote(id);
}

void RemoteSessions::expire(Clock::time_point now, Clock::duration idle) {
  std::vector<uint64_t> gone;
  {
    std::lock_guard lock(mutex_);
    for (auto it = sessions_.begin(); it != sessions_.end();) {
      if (now - it->second.heard <= idle) {
        ++it;
        continue;
      }
      gone.push_back(it->second.id);
      keys_.erase(it->second.id);
      it = sessions_.erase(it);
    }
  }
  for (uint64_t id : gone) server_.leaveRemote(id);
}

size_t RemoteSessions::size() const {
  std::lock_guard lock(mutex_);
  return sessions_.size();
}

void RemoteSessions::handle(std::string_view bytes) {
  nats::v1::TeleopForward forward;
  if (!forward.ParseFromArray(bytes.data(), static_cast<int>(bytes.size()))) {
    log::warn("relay: a message on {} is not a TeleopForward; ignored", teleopSubject(robot_id_));
    return;
  }
  // The relay's name goes into a subject: only names NATS subjects can carry.
  if (Status id = checkRobotId(forward.relay_id()); !id.ok()) {
    log::warn("relay: a TeleopForward with a bad relay_id ({}); ignored", id.message());
    return;
  }
  const Key key{forward.relay_id(), forward.session_id()};
  std::optional<uint64_t> id;
  {
    std::lock_guard lock(mutex_);
    if (!nats_) return;
    if (const auto it = sessions_.find(key); it != sessions_.end()) {
      it->second.heard = Clock::now();
      id = it->second.id;
    }
    if (forward.left() && id) {
      sessions_.erase(key);
      keys_.erase(*id);
    }
  }
  if (forward.left()) {
    if (id) server_.leaveRemote(*id);
    return;
  }
  if (!id) {
    id = server_.joinRemote(
        [this, key](std::shared_ptr<const v1::ServerMessage> message) { publishTo(key, message); });
    std::lock_guard lock(mutex_);
    sessions_[key] = {*id, Clock::now()};
    keys_[*id] = key;
  }
  server_.teleop(*id, forward.command(), forward.seq());
}

void RemoteSessions::publishTo(const Key& key,
                               const std::shared_ptr<const v1::ServerMessage>& message) {
  NatsClient* nats = nullptr;
  {
    std::lock_guard lock(mutex_);
    nats = nats_;
  }
  if (!nats) return;
  nats::v1::RelayedMessage relayed;
  relayed.set_relay_id(key.first);
  relayed.set_session_id(key.second);
  *relayed.mutable_message() = *message;
  // A lost message is a lost answer, which the operator's next command asks for again.
  (void)nats->publish(relaySubject(robot_id_, key.first), relayed.SerializeAsString());
}

void RemoteSessions::publishBroadcast(const std::shared_ptr<const v1::ServerMessage>& message,
                                      uint64_t requester) {
  nats::v1::RelayedMessage relayed;
  NatsClient* nats = nullptr;
  {
    std::lock_guard lock(mutex_);
    nats = nats_;
    if (const auto it = keys_.find(requester); it != keys_.end()) {
      relayed.set_relay_id(it->second.first);
      relayed.set_session_id(it->second.second);
    }
  }
  if (!nats) return;
  *relayed.mutable_message() = *message;
  (void)nats->publish(broadcastSubject(robot_id_), relayed.SerializeAsString());
}

}  // namespace flatland::relay

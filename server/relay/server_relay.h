// The server's side of the relay tier (docs/design.md, "Relay tier"): it puts every block the
// map changed into NATS once per map version, in each view mode, then the head of that version
// (proto/flatland/nats/v1/relay.proto), whatever the number of viewers; it publishes the
// robot's state and the server's status, answers the plan requests relays pass on and takes
// their viewers' teleop commands (RemoteSessions). While NATS
// is away the server maps and serves as before, and the publisher catches the bucket up when NATS
// is back; a bucket that lost its keys (a NATS server that restarted empty) gets the whole map
// again.
#pragma once

#include <condition_variable>
#include <functional>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>

#include "core/metrics.h"
#include "flatland/v1/flatland.pb.h"
#include "planning/plan.h"
#include "relay/relay_config.h"
#include "relay/remote_sessions.h"
#include "streaming/map_streamer.h"

namespace flatland::relay {

class NatsClient;

class ServerRelay {
 public:
  struct Sources {
    std::string server_version;
    std::function<v1::RobotState()> robot_state;  // the state viewers of the server see
    std::function<nlohmann::json()> status;       // the body of /api/v1/status
    // Queues a plan, as service::Backend::plan does; the robot's estimated state, if any.
    std::function<Status(const planning::PlanRequest&,
                         std::function<void(StatusOr<planning::Plan>)>)>
        plan;
    std::function<std::optional<planning::RobotState>()> robot;
    // The robot camera's newest view, or null (none yet); empty: the server has no camera.
    std::function<std::shared_ptr<const v1::CameraImage>()> camera;
    // Relay viewers' teleop commands go to its sessions, under its lease (null: relays
    // offer no teleop).
    service::HttpServer* teleop_server = nullptr;
  };
  ServerRelay(RelayConfig config, streaming::MapStreamer& streamer, Sources sources,
              metrics::Registry& registry);
  ~ServerRelay();
  ServerRelay(const ServerRelay&) = delete;
  ServerRelay& operator=(const ServerRelay&) = delete;

  // Connects and starts publishing; a NATS server that is down is no error (the publisher
  // waits for it). InvalidArgument for a bad relay.nats_url.
  Status start();
  void stop();  // idempotent
  // Wakes the publisher: the streamer has a new version (any thread).
  void mapChanged();
  // For /api/v1/status: connected, the map version the bucket holds, bytes put.
  nlohmann::json statusJson() const;

 private:
  void run();
  // A relayed PlanJob: planned from the robot's own estimate, answered with a PlanReply.
  void answerPlan(std::string_view job, std::function<void(std::string_view)> respond);
  // Puts the blocks changed after published_version_ and their head; false on a NATS error.
  bool publishMap();

  RelayConfig config_;
  streaming::MapStreamer& streamer_;
  Sources sources_;
  std::unique_ptr<NatsClient> nats_;
  std::unique_ptr<RemoteSessions> remote_sessions_;  // with Sources::teleop_server
  std::thread thread_;
  mutable std::mutex mutex_;
  std::condition_variable wake_;
  bool stopping_ = false, changed_ = false;
  bool check_bucket_ = true;        // after a reconnection: does the bucket still hold the map?
  uint64_t published_version_ = 0;  // the bucket holds this version in full
  std::string last_error_;
  metrics::Counter& bytes_put_;
  metrics::Counter& blocks_put_;
  metrics::Counter& errors_;
};

}  // namespace flatland::relay

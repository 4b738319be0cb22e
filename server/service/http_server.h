// The network front end of flatland-server (Boost.Beast, docs/design.md, "Protocol"): HTTP
// (GET /api/v1/status, POST /api/v1/plan, GET /api/v1/map?format=flmap|ply|glb, GET /metrics,
// the built web UI from `static_dir`)
// and the WebSocket at /ws (subprotocol flatland.v1: Hello, Subscribe, budgeted map deltas,
// robot state, plans, stats, teleop under the control lease); with service.foxglove_enabled,
// the Foxglove WebSocket endpoint (foxglove.websocket.v1) on its own port. It runs its own
// io_context thread, one strand per connection, one write in flight; handlers never block on the
// pipeline: plans are computed elsewhere and answered when they are done.
#pragma once

#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "core/metrics.h"
#include "core/status.h"
#include "flatland/v1/flatland.pb.h"
#include "planning/plan.h"
#include "planning/robot_profile.h"
#include "service/robot_link.h"
#include "service/service_config.h"
#include "streaming/map_streamer.h"

namespace flatland::service {

// What the service needs from the rest of the server (the app provides it). Every function
// may be empty: the matching API then answers "not available".
struct Backend {
  std::string server_version;
  // Fills the body of GET /api/v1/status; called on the server thread.
  std::function<nlohmann::json()> status;
  // Queues a plan; `done` is called exactly once, from any thread. Unavailable or
  // ResourceExhausted when it cannot be queued.
  using PlanDone = std::function<void(StatusOr<planning::Plan>)>;
  std::function<Status(const planning::PlanRequest&, PlanDone)> plan;
  // The robot's latest estimated state on the terrain, if known.
  std::function<std::optional<planning::RobotEstimate>()> robot;
  double default_aggressiveness = 0.5;
  // The map streams to WebSocket clients from here (null: /ws answers 503).
  streaming::BlockSource* streamer = nullptr;
  // The map's cells, which the Foxglove endpoint shows (null: it cannot be enabled).
  const streaming::MapStreamer* scene = nullptr;
  // The current map as a file of `format` (flmap, ply, glb) for GET /api/v1/map; runs on a
  // worker thread, never on the network thread.
  std::function<StatusOr<std::string>(const std::string& format)> export_map;
  // The robot source (--source robot) that /robot feeds; null: /robot answers 404.
  RobotLink* robot_link = nullptr;
  // The robot the link's motion commands drive (gait speeds), and how far ahead along the
  // active plan its carrot reaches. Without a profile the robot is only told to stop.
  const planning::RobotProfile* robot_profile = nullptr;
  double carrot_lookahead_m = 1.0;
  double held_replan_remaining_m = 1.5;  // a held joystick keeps its plan until this is left
  // The robot camera's newest live view, or null (none yet); called on the server thread.
  // Empty: the server has no camera view.
  std::function<std::shared_ptr<const v1::CameraImage>()> camera;
  // The robot this server serves, which a client may name with ?robot=NAME on /ws (a relay's;
  // empty: any name is this server's robot).
  std::string robot_id;
  // A relay's: the robot's state as its own server reports it, which viewers get as it is
  // (empty, or nullopt: the state from `robot`, the lease and the robot link here).
  std::function<std::optional<v1::RobotState>()> relayed_state;
  // A relay's: teleop commands go to the robot's server, whose lease decides, instead of to a
  // lease here. `command` fails when it cannot be passed on; `left` says that session `id`
  // has gone (called for every session that leaves).
  struct TeleopForward {
    std::function<Status(uint64_t session, const v1::TeleopCommand&, uint64_t seq)> command;
    std::function<void(uint64_t session)> left;
  } teleop_forward;
};

// The robot's latest estimated state from `backend`, if it has one.
std::optional<planning::RobotState> estimatedRobotState(const Backend& backend);

class HttpServer {
 public:
  HttpServer(ServiceConfig config, metrics::Registry& registry, Backend backend = {});
  // A relay's: several robots, by their distinct robot_ids; a viewer picks one with
  // ?robot=NAME on /ws and the REST endpoints (none: the first).
  HttpServer(ServiceConfig config, metrics::Registry& registry, std::vector<Backend> robots);
  ~HttpServer();
  HttpServer(const HttpServer&) = delete;
  HttpServer& operator=(const HttpServer&) = delete;

  // Binds and starts serving. Fails with Unavailable when the address cannot be bound.
  Status start();
  // Stops accepting, closes connections and joins the thread. Idempotent.
  void stop();
  // The bound port (useful with port 0, which picks a free one).
  int port() const;
  // The Foxglove endpoint's bound port; -1 without service.foxglove_enabled.
  int foxglovePort() const;
  // The robot's state as viewers see it now (what a relay passes on).
  v1::RobotState robotState() const;

  // Viewers of other processes (a relay's), which the server takes as its own sessions:
  // their teleop commands hold the same lease, and the messages meant for them alone
  // (refusals, plan failures, a held joystick's kept plan) go to their `post`, from any
  // thread. Broadcasts (plans, stops) go to the broadcast listener instead, once for all.
  using Post = std::function<void(std::shared_ptr<const v1::ServerMessage>)>;
  using BroadcastListener =
      std::function<void(const std::shared_ptr<const v1::ServerMessage>&, uint64_t requester)>;
  uint64_t joinRemote(Post post);  // the remote session's id
  void leaveRemote(uint64_t id);   // it loses the lease (the robot stops if it was driving)
  // Remote session `id`'s teleop command, as a /ws session's (a refusal goes to its post).
  void teleop(uint64_t id, const v1::TeleopCommand& command, uint64_t seq);
  // Every broadcast also goes to `listener` (any thread), with the id of the session that
  // asked for it (0: none).
  void setBroadcastListener(BroadcastListener listener);
  // A relay's: messages of a robot's server for session `id`, or for every session of robot
  // `robot_id` (a plan keeping its request_seq only for `requester`; NotFound for a robot not
  // served).
  void post(uint64_t id, std::shared_ptr<const v1::ServerMessage> message);
  Status broadcast(const std::string& robot_id, std::shared_ptr<const v1::ServerMessage> message,
                   uint64_t requester);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Maps a request target to a file under `root`, or NotFound/InvalidArgument when the target
// escapes the root ("..", absolute paths, NUL) or names nothing. "/" maps to index.html.
StatusOr<std::string> resolveStaticPath(const std::string& root, std::string_view target);

}  // namespace flatland::service

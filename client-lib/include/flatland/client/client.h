// flatland::client: a C++ client of flatland-server's WebSocket API (flatland.v1) for scripts,
// tools and remote viewers. It keeps a local copy of the map that applies the server's deltas
// (protocol::MapReplica), the latest robot state, stats and plan, and asks for plans and
// drives the robot. Synchronous and single-threaded: every call reads and handles the
// messages that arrive meanwhile.
//
//   auto client = flatland::client::Client::connect({.url = "ws://127.0.0.1:8080/ws"});
//   if (!client.ok()) return client.status();
//   RETURN_IF_ERROR((*client)->subscribe(0, flatland::v1::VIEW_MODE_HYBRID));
//   RETURN_IF_ERROR((*client)->syncMap((*client)->hello().map_version(),
//   std::chrono::seconds(10))); auto plan = (*client)->requestPlan({3, 0, 0}, 0.5,
//   std::chrono::seconds(5)); if (!plan.ok()) return plan.status();
#pragma once

#include <Eigen/Core>
#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "core/status.h"
#include "flatland/v1/flatland.pb.h"
#include "protocol/map_replica.h"
#include "protocol/map_service.h"

namespace flatland::client {
namespace internal {
class WsConnection;
}

struct ConnectOptions {
  std::string url = "ws://127.0.0.1:8080/ws";  // or wss:// (TLS)
  std::string token;                           // the view token, when the server needs one
  std::chrono::milliseconds timeout{5000};
  // wss://: the PEM certificates to trust (empty: the system's). The server's certificate
  // must also name the URL's host.
  std::string ca_file;
};

// The parts of a ws://, wss://, http:// or https:// URL (port 80 or 443 unless given).
struct Url {
  std::string scheme, host, port, target;  // target: path and query
  bool secure() const { return scheme == "wss" || scheme == "https"; }
};
// InvalidArgument naming what is wrong (scheme, host, port).
StatusOr<Url> parseUrl(const std::string& url);

class Client : public protocol::MapService {
 public:
  // Connects and reads Hello. Unavailable when the server cannot be reached or times out,
  // PermissionDenied / InvalidArgument with the server's reason when it refuses the upgrade.
  static StatusOr<std::unique_ptr<Client>> connect(const ConnectOptions& options);
  ~Client() override;
  Client(const Client&) = delete;
  Client& operator=(const Client&) = delete;

  const v1::Hello& hello() const { return hello_; }
  // Connects again (after the server restarted or the link dropped), keeping the local map:
  // subscribe() then resumes from the version it is complete at.
  Status reconnect();

  // Asks for the map at `budget_bytes_per_s` (0: unlimited) in `mode`, from `have_version`
  // (default: the version the local map is complete at, so a reconnect resumes), and for
  // `camera_rate_hz` images of the robot's camera a second (within the same budget).
  Status subscribe(uint64_t budget_bytes_per_s, v1::ViewMode mode,
                   std::optional<uint64_t> have_version = std::nullopt, double camera_rate_hz = 0);
  // Reads one message and handles it (map deltas are applied to map()). Unavailable when
  // none arrives within `timeout` or the connection is gone; DataLoss for a bad delta.
  StatusOr<v1::ServerMessage> poll(std::chrono::milliseconds timeout);
  // Polls until the local map is complete at `version` or later.
  Status syncMap(uint64_t version, std::chrono::milliseconds timeout);
  // MapService: subscribes in `mode` (unlimited budget; resubscribes from scratch when the
  // mode changes) and polls until the local map holds the newest version the server has
  // announced (Hello, then Stats every second).
  Status syncMap(v1::ViewMode mode, std::chrono::milliseconds timeout) override;

  // A plan to `goal_W` from the robot's pose; the server's refusal as a Status (its Error),
  // a plan that found no path as a Plan with that status.
  StatusOr<v1::Plan> requestPlan(const Eigen::Vector3d& goal_W, double aggressiveness,
                                 std::chrono::milliseconds timeout) override;
  // GET /api/v1/status of the server this client is connected to.
  StatusOr<std::string> status() override;
  // Sends a teleop command and waits for the plan answering it (or the refusal). A stop
  // command is answered by no plan: it returns once sent.
  StatusOr<std::optional<v1::Plan>> teleop(v1::TeleopCommand command,
                                           std::chrono::milliseconds timeout);
  // Sends a teleop command without waiting (a joystick's stream of commands, which also keeps
  // the lease and the deadman alive). Plans and refusals arrive through poll().
  Status sendTeleop(v1::TeleopCommand command);

  const protocol::MapReplica& map() const override { return map_; }
  const std::optional<v1::RobotState>& robotState() const { return robot_state_; }
  const std::optional<v1::Stats>& stats() const { return stats_; }
  const std::optional<v1::Plan>& lastPlan() const { return last_plan_; }
  // The newest view of the robot's camera (when subscribed with a camera rate).
  const std::optional<v1::CameraImage>& cameraImage() const { return camera_image_; }
  uint64_t bytesReceived() const { return bytes_received_; }

  void close();

 private:
  explicit Client(ConnectOptions options);
  Status send(v1::ClientMessage message, uint64_t* seq = nullptr);
  // Polls until a message answering `seq` (Plan or Error) arrives.
  StatusOr<v1::ServerMessage> awaitAnswer(uint64_t seq, std::chrono::milliseconds timeout);

  ConnectOptions options_;
  std::unique_ptr<internal::WsConnection> connection_;
  v1::Hello hello_;
  protocol::MapReplica map_;
  std::optional<v1::RobotState> robot_state_;
  std::optional<v1::Stats> stats_;
  std::optional<v1::Plan> last_plan_;
  std::optional<v1::CameraImage> camera_image_;
  uint64_t seq_ = 0;
  uint64_t announced_version_ = 0;  // the newest map version Hello or Stats named
  std::optional<v1::ViewMode> subscribed_mode_;
  uint64_t bytes_received_ = 0;
};

// The Status a server Error stands for (same codes as the server's Status).
Status statusOf(const v1::Error& error);

// HTTP GET of `url` (http:// or https://host:port/path, trusting `ca_file` as ConnectOptions
// does): the body of a 200 answer, else the server's error as a Status.
StatusOr<std::string> httpGet(const std::string& url, std::chrono::milliseconds timeout,
                              const std::string& ca_file = "");

}  // namespace flatland::client

#include "service/internal/server_state.h"

#include <set>

#include "core/check.h"

namespace flatland::service::internal {

ServerState::ServerState(ServiceConfig config_in, metrics::Registry& registry_in,
                         std::vector<Backend> robots)
    : config(std::move(config_in)),
      registry(registry_in),
      requests(registry.counter("http_requests", "HTTP requests received")),
      errors(registry.counter("http_errors", "HTTP requests answered with an error")),
      ws_messages_in(registry.counter("ws_messages_received", "WebSocket messages received")),
      ws_bad_messages(
          registry.counter("ws_bad_messages", "WebSocket messages refused as malformed")),
      ws_bytes_out(registry.counter("ws_bytes_sent", "WebSocket bytes sent")),
      ws_slow_clients_dropped(
          registry.counter("ws_slow_clients_dropped", "WebSocket clients dropped as too slow")),
      ws_clients(registry.gauge("ws_clients", "Connected WebSocket clients")),
      foxglove_clients(registry.gauge("foxglove_clients", "Connected Foxglove clients")),
      tls_handshake_failures(
          registry.counter("tls_handshake_failures", "Connections refused in the TLS handshake")),
      request_timeouts(registry.counter("http_request_timeouts",
                                        "Connections closed with a request begun but unfinished "
                                        "after service.request_timeout_ms")),
      robot_bytes_in(registry.counter("robot_bytes_received", "Bytes received on the robot link")),
      robot_bad_messages(registry.counter(
          "robot_bad_messages", "Robot link messages refused (malformed, bad field, too big)")),
      robot_timeouts(registry.counter("robot_link_timeouts",
                                      "Robot links cut off after service.robot_timeout_ms silent")),
      robot_refused(registry.counter("robot_links_refused",
                                     "Robot connections refused (token, a robot already there)")) {
  FLATLAND_CHECK(!robots.empty(), "a server serves a robot");
  std::set<std::string> names;
  for (Backend& robot : robots) {
    FLATLAND_CHECK(robots.size() == 1 || names.insert(robot.robot_id).second,
                   "the robots of one server have distinct names");
    sites.push_back(std::make_unique<RobotSite>(config, std::move(robot), registry));
  }
}

StatusOr<RobotSite*> ServerState::site(const std::string& name) {
  if (name.empty() || (sites.size() == 1 && sites.front()->backend.robot_id.empty()))
    return sites.front().get();
  std::string served;
  for (const auto& site : sites) {
    if (site->backend.robot_id == name) return site.get();
    served += (served.empty() ? "'" : ", '") + site->backend.robot_id + "'";
  }
  return notFound("this server serves robot " + served + ", not '" + name + "'");
}

bool ServerState::claimRobot() {
  std::lock_guard lock(robot_mutex_);
  if (robot_connected_) return false;
  robot_connected_ = true;
  return true;
}

void ServerState::releaseRobot() {
  std::lock_guard lock(robot_mutex_);
  robot_connected_ = false;
}

}  // namespace flatland::service::internal

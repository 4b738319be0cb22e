// Configuration of the HTTP / WebSocket server: address, tokens, limits, teleop lease.
#pragma once

#include <string>
#include <vector>

#include "core/status.h"

namespace flatland::service {

struct ServiceConfig {
  std::string bind_address = "127.0.0.1";
  int port = 8080;
  std::string static_dir = "web/dist";
  // Tokens may also come from FLATLAND_VIEW_TOKEN / FLATLAND_CONTROL_TOKEN; empty view token
  // = viewing needs no token. Control always needs a token: empty disables teleop.
  std::string view_token;
  std::string control_token;
  // The robot's own process connects to /robot with this token (or FLATLAND_ROBOT_TOKEN);
  // empty: /robot is closed.
  std::string robot_token;
  std::vector<std::string> allowed_origins;  // empty: same host only
  // PEM files: with both set every connection speaks TLS (https://, wss://), none plain.
  std::string tls_cert_file;  // the certificate chain, the server's own first
  std::string tls_key_file;
  int max_message_bytes = 1 << 20;
  int max_http_body_bytes = 1 << 16;
  int64_t max_send_queue_bytes = 8 << 20;  // per client, before coalescing and dropping
  int max_write_stall_ms = 10000;          // a client whose write stalls longer is dropped
  // A connection whose TLS handshake or next request (headers and body) takes longer closes.
  int request_timeout_ms = 10000;
  // Kernel send buffer per connection (0: the kernel's, megabytes on Linux): small, so a weak
  // link's backlog waits in the server's coalescing, nearest-first queue, not the kernel's.
  int socket_send_buffer_bytes = 131072;
  int deadman_timeout_ms = 500;  // JFR 2009 section 7: stop without commands
  int lease_timeout_ms = 2000;   // control lease expires without heartbeat
  double plan_rate_limit_per_s = 10;
  int max_robot_message_bytes = 16 << 20;  // a SensorFrame with its images
  int robot_timeout_ms = 1000;             // a robot silent for longer is cut off
  // The Foxglove WebSocket endpoint (foxglove.websocket.v1, view only) on its own port, with
  // the same address, TLS, view token and origins as the main port.
  bool foxglove_enabled = false;
  int foxglove_port = 8765;  // Foxglove's default

  template <typename F>
  void fields(F& f) {
    f("bind_address", bind_address);
    f("port", port);
    f("static_dir", static_dir);
    f("view_token", view_token);
    f("control_token", control_token);
    f("robot_token", robot_token);
    f("allowed_origins", allowed_origins);
    f("tls_cert_file", tls_cert_file);
    f("tls_key_file", tls_key_file);
    f("max_message_bytes", max_message_bytes);
    f("max_http_body_bytes", max_http_body_bytes);
    f("max_send_queue_bytes", max_send_queue_bytes);
    f("max_write_stall_ms", max_write_stall_ms);
    f("request_timeout_ms", request_timeout_ms);
    f("socket_send_buffer_bytes", socket_send_buffer_bytes);
    f("deadman_timeout_ms", deadman_timeout_ms);
    f("lease_timeout_ms", lease_timeout_ms);
    f("plan_rate_limit_per_s", plan_rate_limit_per_s);
    f("max_robot_message_bytes", max_robot_message_bytes);
    f("robot_timeout_ms", robot_timeout_ms);
    f("foxglove_enabled", foxglove_enabled);
    f("foxglove_port", foxglove_port);
  }
  Status validate() const;
};

}  // namespace flatland::service

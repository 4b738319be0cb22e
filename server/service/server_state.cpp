#include "service/internal/server_state.h"

namespace flatland::service::internal {

ServerState::ServerState(ServiceConfig config_in, metrics::Registry& registry_in,
                         Backend backend_in)
    : config(std::move(config_in)),
      registry(registry_in),
      backend(std::move(backend_in)),
      requests(registry.counter("http_requests", "HTTP requests received")),
      errors(registry.counter("http_errors", "HTTP requests answered with an error")),
      ws_messages_in(registry.counter("ws_messages_received", "WebSocket messages received")),
      ws_bad_messages(
          registry.counter("ws_bad_messages", "WebSocket messages refused as malformed")),
      ws_bytes_out(registry.counter("ws_bytes_sent", "WebSocket bytes sent")),
      ws_slow_clients_dropped(
          registry.counter("ws_slow_clients_dropped", "WebSocket clients dropped as too slow")),
      ws_clients(registry.gauge("ws_clients", "Connected WebSocket clients")),
      tls_handshake_failures(
          registry.counter("tls_handshake_failures", "Connections refused in the TLS handshake")),
      request_timeouts(registry.counter("http_request_timeouts",
                                        "Connections closed with a request begun but unfinished "
                                        "after service.request_timeout_ms")),
      hub(config, backend, registry) {}

}  // namespace flatland::service::internal

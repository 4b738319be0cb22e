// State shared by every connection of the HttpServer: configuration, the backend, metrics,
// and the hub of WebSocket sessions (broadcasts, the teleop lease, plan coalescing).
#pragma once

// clang-format off
#include <utility>  // before Boost.Asio: its awaitable.hpp uses std::exchange without it
// clang-format on
#include <boost/asio/ssl.hpp>
#include <boost/asio/thread_pool.hpp>
#include <boost/beast/core/tcp_stream.hpp>
#include <boost/beast/ssl/ssl_stream.hpp>
#include <chrono>
#include <memory>
#include <mutex>
#include <optional>
#include <unordered_map>

#include "core/metrics.h"
#include "flatland/v1/flatland.pb.h"
#include "service/http_server.h"
#include "service/teleop_lease.h"

namespace flatland::service::internal {

class WsSession;

// A connection's byte stream: TCP, or TLS over TCP when the server has a certificate.
using PlainStream = boost::beast::tcp_stream;
using TlsStream = boost::beast::ssl_stream<boost::beast::tcp_stream>;

class Hub {
 public:
  Hub(const ServiceConfig& config, Backend& backend, metrics::Registry& registry);

  void join(uint64_t id, const std::shared_ptr<WsSession>& session);
  void leave(uint64_t id);
  // Posts `message` to every session's strand (a plan's request_seq only to `requester`).
  void broadcast(const std::shared_ptr<const v1::ServerMessage>& message, uint64_t requester = 0);

  // A teleop command from session `id` (request sequence `seq`): the lease decides, then its
  // intent is planned; teleop plans are coalesced (one in flight, the newest waits) and
  // broadcast. The returned error goes back to the sender only.
  Status teleop(uint64_t id, const v1::TeleopCommand& command, uint64_t seq);
  // A plan request from session `id`, rate-limited over all clients (ResourceExhausted
  // beyond the limit); the plan is broadcast, a failure goes back to the sender.
  Status plan(uint64_t id, const v1::PlanRequest& request, uint64_t seq);
  // Applies the deadman and lease timeouts; broadcasts the stop when the deadman fires.
  void expire(std::chrono::steady_clock::time_point now);

  v1::RobotState robotState() const;

 private:
  struct TeleopJob {
    uint64_t session;
    planning::PlanRequest request;
    uint64_t seq;
  };
  void submitTeleopPlan(uint64_t id, planning::PlanRequest request, uint64_t seq);
  void deliver(uint64_t id, uint64_t seq, StatusOr<planning::Plan> plan);
  std::shared_ptr<const v1::ServerMessage> robotStateMessage() const;  // with mutex_ held

  Backend& backend_;
  double plan_rate_limit_per_s_;
  mutable std::mutex mutex_;
  std::unordered_map<uint64_t, std::weak_ptr<WsSession>> sessions_;
  TeleopLease lease_;
  bool teleop_plan_in_flight_ = false;
  std::optional<TeleopJob> teleop_waiting_;
  uint64_t plans_sent_ = 0;
  double plan_tokens_ = 0;
  std::chrono::steady_clock::time_point plan_tokens_at_ = std::chrono::steady_clock::now();
  metrics::Counter& teleop_commands_;
  metrics::Counter& teleop_refused_;
  metrics::Counter& deadman_stops_;
  metrics::Counter& plans_broadcast_;
};

struct ServerState {
  ServerState(ServiceConfig config, metrics::Registry& registry, Backend backend);

  ServiceConfig config;
  metrics::Registry& registry;
  Backend backend;
  metrics::Counter& requests;
  metrics::Counter& errors;
  metrics::Counter& ws_messages_in;
  metrics::Counter& ws_bad_messages;
  metrics::Counter& ws_bytes_out;
  metrics::Counter& ws_slow_clients_dropped;
  metrics::Gauge& ws_clients;
  metrics::Counter& tls_handshake_failures;
  Hub hub;
  // With service.tls_cert_file: every connection speaks TLS (HTTPS, WSS). Set by start().
  std::optional<boost::asio::ssl::context> tls;
  boost::asio::thread_pool workers{1};  // slow jobs (map exports) off the network thread
  std::chrono::steady_clock::time_point started = std::chrono::steady_clock::now();
  std::atomic<uint64_t> next_session_id{1};
};

// A planning failure as clients receive it: a Plan with its status and message, or an Error
// when it is not about the request (the planner is busy or stopped).
std::shared_ptr<v1::ServerMessage> planFailureMessage(const Status& status, uint64_t seq);

}  // namespace flatland::service::internal

// State shared by every connection of the HttpServer: configuration, metrics, and the robots it
// serves, each with its backend and the hub of its WebSocket sessions (broadcasts, the teleop
// lease, plan coalescing).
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
#include <vector>

#include "core/metrics.h"
#include "flatland/v1/flatland.pb.h"
#include "service/http_server.h"
#include "service/internal/robot_site.h"

namespace flatland::service::internal {

// A connection's byte stream: TCP, or TLS over TCP when the server has a certificate.
using PlainStream = boost::beast::tcp_stream;
using TlsStream = boost::beast::ssl_stream<boost::beast::tcp_stream>;

class ServerState {
 public:
  // `robots`: one, or several with distinct robot_ids.
  ServerState(ServiceConfig config, metrics::Registry& registry, std::vector<Backend> robots);

  // The robot ?robot=`name` picks (empty: the first), or NotFound naming the robots served.
  StatusOr<RobotSite*> site(const std::string& name);
  // The first robot: a robot's own server's, which its robot link, Foxglove endpoint and
  // remote sessions serve.
  RobotSite& local() { return *sites.front(); }

  ServiceConfig config;
  metrics::Registry& registry;
  std::vector<std::unique_ptr<RobotSite>> sites;
  metrics::Counter& requests;
  metrics::Counter& errors;
  metrics::Counter& ws_messages_in;
  metrics::Counter& ws_bad_messages;
  metrics::Counter& ws_bytes_out;
  metrics::Counter& ws_slow_clients_dropped;
  metrics::Gauge& ws_clients;
  metrics::Gauge& foxglove_clients;
  metrics::Counter& tls_handshake_failures;
  metrics::Counter& request_timeouts;
  metrics::Counter& robot_bytes_in;
  metrics::Counter& robot_bad_messages;
  metrics::Counter& robot_timeouts;
  metrics::Counter& robot_refused;
  // With service.tls_cert_file: every connection speaks TLS (HTTPS, WSS). Set by start().
  std::optional<boost::asio::ssl::context> tls;
  boost::asio::thread_pool workers{1};  // slow jobs (map exports) off the network thread
  std::chrono::steady_clock::time_point started = std::chrono::steady_clock::now();
  std::atomic<uint64_t> next_session_id{1};

  // One robot at a time on /robot: false when one is connected already.
  bool claimRobot();
  void releaseRobot();

 private:
  std::mutex robot_mutex_;
  bool robot_connected_ = false;
};

}  // namespace flatland::service::internal

#include "service/http_server.h"

#include <algorithm>
#include <array>
#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <variant>

#include "core/log.h"
#include "core/threads.h"
#include "service/internal/client_messages.h"
#include "service/internal/foxglove_session.h"
#include "service/internal/robot_session.h"
#include "service/internal/server_state.h"
#include "service/internal/ws_session.h"
#include "service/plan_json.h"

namespace flatland::service {
namespace beast = boost::beast;
namespace http = beast::http;
namespace net = boost::asio;
using tcp = net::ip::tcp;

namespace {

// After an error answer the client may still be sending (a body over the limit): read and drop
// that much for that long before closing, or closing with unread input resets the connection
// and the client loses the answer.
constexpr auto kLingerTimeout = std::chrono::seconds(1);
constexpr size_t kLingerMaxBytes = size_t{8} << 20;

beast::string_view mimeType(const std::string& path) {
  const std::string ext = std::filesystem::path(path).extension().string();
  if (ext == ".html") return "text/html; charset=utf-8";
  if (ext == ".js" || ext == ".mjs") return "text/javascript";
  if (ext == ".css") return "text/css";
  if (ext == ".json") return "application/json";
  if (ext == ".wasm") return "application/wasm";
  if (ext == ".png") return "image/png";
  if (ext == ".svg") return "image/svg+xml";
  return "application/octet-stream";
}

using internal::ServerState;

http::response<http::string_body> textResponse(const http::request<http::string_body>& request,
                                               http::status status, std::string body,
                                               beast::string_view content_type) {
  http::response<http::string_body> response{status, request.version()};
  response.set(http::field::server, "flatland");
  response.set(http::field::content_type, content_type);
  response.keep_alive(request.keep_alive());
  response.body() = std::move(body);
  response.prepare_payload();
  return response;
}

http::response<http::string_body> errorResponse(const http::request<http::string_body>& request,
                                                http::status status, const std::string& message) {
  return textResponse(request, status, nlohmann::json{{"error", message}}.dump() + "\n",
                      "application/json");
}

http::response<http::string_body> route(ServerState& shared, const Backend& robot,
                                        const http::request<http::string_body>& request) {
  const std::string target(request.target());
  const std::string path = target.substr(0, target.find('?'));
  if (request.method() != http::verb::get && request.method() != http::verb::head) {
    return errorResponse(
        request, http::status::method_not_allowed,
        "method " + std::string(request.method_string()) + " not allowed on " + path);
  }
  if (path == "/api/v1/plan") {
    return errorResponse(request, http::status::method_not_allowed,
                         "POST a JSON plan request to /api/v1/plan");
  }
  if (path == "/api/v1/status") {
    nlohmann::json body = robot.status ? robot.status() : nlohmann::json::object();
    if (shared.sites.size() > 1) {
      body["robots"] = nlohmann::json::array();
      for (const auto& site : shared.sites) body["robots"].push_back(site->backend.robot_id);
    }
    body["uptime_s"] =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - shared.started).count();
    return textResponse(request, http::status::ok, body.dump(2) + "\n", "application/json");
  }
  if (path == "/metrics") {
    return textResponse(request, http::status::ok, shared.registry.renderPrometheus(),
                        "text/plain; version=0.0.4");
  }
  const auto file = resolveStaticPath(shared.config.static_dir, path);
  if (!file.ok()) {
    const bool bad = file.status().code() == StatusCode::kInvalidArgument;
    return errorResponse(request, bad ? http::status::bad_request : http::status::not_found,
                         file.status().message());
  }
  std::ifstream in(*file, std::ios::binary);
  std::ostringstream content;
  content << in.rdbuf();
  return textResponse(request, http::status::ok, content.str(), mimeType(*file));
}

bool offersSubprotocol(beast::string_view header, std::string_view wanted) {
  std::stringstream list{std::string(header)};
  for (std::string item; std::getline(list, item, ',');) {
    const auto first = item.find_first_not_of(' ');
    const auto last = item.find_last_not_of(' ');
    if (first != std::string::npos && item.substr(first, last - first + 1) == wanted) return true;
  }
  return false;
}

// The value of `name` in the target's query string, or empty.
std::string queryParam(const std::string& target, const std::string& name) {
  const auto query = target.find('?');
  if (query == std::string::npos) return {};
  std::stringstream params{target.substr(query + 1)};
  for (std::string param; std::getline(params, param, '&');)
    if (param.starts_with(name + "=")) return param.substr(name.size() + 1);
  return {};
}

// The token of `?token=T` or of `Authorization: Bearer T`.
std::string requestToken(const http::request<http::string_body>& request) {
  const beast::string_view authorization = request[http::field::authorization];
  if (authorization.starts_with("Bearer ")) return std::string(authorization.substr(7));
  return queryParam(std::string(request.target()), "token");
}

// Browsers send Origin; other clients need not. With no allow-list only the server's own
// host (the page it served) may connect.
bool originAllowed(const http::request<http::string_body>& request,
                   const std::vector<std::string>& allowed) {
  const std::string origin(request[http::field::origin]);
  if (origin.empty()) return true;
  if (!allowed.empty()) return std::find(allowed.begin(), allowed.end(), origin) != allowed.end();
  const auto scheme = origin.find("://");
  const std::string host = scheme == std::string::npos ? origin : origin.substr(scheme + 3);
  return host == request[http::field::host];
}

using internal::PlainStream;
using internal::TlsStream;

// One HTTP connection, over TCP or TLS (with a certificate configured, every connection).
class Session : public std::enable_shared_from_this<Session> {
 public:
  // `foxglove`: a connection to the Foxglove port, which only upgrades to
  // foxglove.websocket.v1.
  Session(tcp::socket&& socket, ServerState& shared, bool foxglove)
      : stream_(shared.tls ? std::variant<PlainStream, TlsStream>(std::in_place_type<TlsStream>,
                                                                  std::move(socket), *shared.tls)
                           : std::variant<PlainStream, TlsStream>(std::in_place_type<PlainStream>,
                                                                  std::move(socket))),
        shared_(shared),
        foxglove_(foxglove) {}
  void run() {
    net::dispatch(lowest().get_executor(), [self = shared_from_this()] { self->handshake(); });
  }

 private:
  beast::tcp_stream& lowest() {
    return std::visit([](auto& s) -> beast::tcp_stream& { return beast::get_lowest_layer(s); },
                      stream_);
  }

  void handshake() {
    auto* tls = std::get_if<TlsStream>(&stream_);
    if (!tls) return read();
    lowest().expires_after(std::chrono::milliseconds(shared_.config.request_timeout_ms));
    tls->async_handshake(net::ssl::stream_base::server,
                         [self = shared_from_this()](beast::error_code ec) {
                           if (!ec) return self->read();
                           // A plain-HTTP client, an untrusted certificate, a port scan.
                           self->shared_.tls_handshake_failures.increment();
                           log::info("TLS handshake failed: {}", ec.message());
                         });
  }

  void read() {
    parser_.emplace();
    parser_->body_limit(shared_.config.max_http_body_bytes);
    lowest().expires_after(std::chrono::milliseconds(shared_.config.request_timeout_ms));
    std::visit(
        [&](auto& s) {
          http::async_read(
              s, buffer_, *parser_,
              [self = shared_from_this()](beast::error_code ec, size_t) { self->onRead(ec); });
        },
        stream_);
  }

  void onRead(beast::error_code ec) {
    // A client that goes between requests: plain EOF, or over TLS without close_notify.
    if (ec == beast::error::timeout && parser_->got_some()) {
      // Headers or a body trickling in (a slow-loris client), not an idle keep-alive.
      shared_.request_timeouts.increment();
      log::debug("closed a connection whose request was unfinished after {} ms",
                 shared_.config.request_timeout_ms);
    }
    if (ec == http::error::end_of_stream || ec == net::ssl::error::stream_truncated ||
        ec == beast::error::timeout || ec == net::error::operation_aborted) {
      return close();
    }
    shared_.requests.increment();
    if (ec) {
      http::request<http::string_body> empty;
      const bool too_big = ec == http::error::body_limit || ec == http::error::header_limit;
      response_ = errorResponse(
          empty, too_big ? http::status::payload_too_large : http::status::bad_request,
          "malformed HTTP request: " + ec.message());
      response_.keep_alive(false);
    } else {
      const auto& request = parser_->get();
      const std::string target(request.target());
      const std::string path = target.substr(0, target.find('?'));
      const std::string& view_token = shared_.config.view_token;
      const bool needs_token = path.starts_with("/api/") || path == "/metrics";
      if (beast::websocket::is_upgrade(request)) return upgrade();
      if (foxglove_) {
        response_ = errorResponse(request, http::status::not_found,
                                  "this is the Foxglove port: connect a Foxglove client "
                                  "(WebSocket, foxglove.websocket.v1); HTTP is on service.port");
      } else if (needs_token && !view_token.empty() &&
                 !tokensEqual(requestToken(request), view_token)) {
        response_ = errorResponse(request, http::status::unauthorized,
                                  "a view token is required: ?token=T or Authorization: Bearer T");
      } else if (const auto site = shared_.site(queryParam(target, "robot")); !site.ok()) {
        response_ = errorResponse(request, http::status::not_found, site.status().message());
      } else if (path == "/api/v1/plan" && request.method() == http::verb::post) {
        return plan(request, (*site)->backend);
      } else if (path == "/api/v1/map" && request.method() == http::verb::get) {
        return exportMap(request, (*site)->backend);
      } else {
        response_ = route(shared_, (*site)->backend, request);
      }
    }
    write();
  }

  // Answered asynchronously: the planner runs on its own thread and replies onto our strand.
  void plan(const http::request<http::string_body>& request, const Backend& backend) {
    const nlohmann::json body = nlohmann::json::parse(request.body(), nullptr, false);
    if (body.is_discarded()) {
      response_ = errorResponse(request, http::status::bad_request,
                                "plan request: the body is not valid JSON");
      return write();
    }
    if (!backend.plan) {
      response_ = errorResponse(request, http::status::service_unavailable,
                                "planning is not available on this server");
      return write();
    }
    auto plan_request =
        planRequestFromJson(body, estimatedRobotState(backend), backend.default_aggressiveness);
    if (!plan_request.ok())
      return answer(request.version(), request.keep_alive(), plan_request.status());
    const unsigned version = request.version();
    const bool keep_alive = request.keep_alive();
    const Status queued = backend.plan(*plan_request, [self = shared_from_this(), version,
                                                       keep_alive](StatusOr<planning::Plan> plan) {
      StatusOr<nlohmann::json> result =
          plan.ok() ? StatusOr<nlohmann::json>(planToJson(*plan)) : plan.status();
      net::post(self->lowest().get_executor(),
                [self, version, keep_alive, result = std::move(result)]() mutable {
                  self->answer(version, keep_alive, std::move(result));
                });
    });
    if (!queued.ok()) answer(version, keep_alive, queued);
  }

  // Exports take a while on a large map: they run on the worker pool.
  void exportMap(const http::request<http::string_body>& request, const Backend& backend) {
    const std::string format = queryParam(std::string(request.target()), "format");
    if (format != "flmap" && format != "ply" && format != "glb") {
      response_ = errorResponse(request, http::status::bad_request,
                                "map export: give ?format=flmap, ply or glb");
      return write();
    }
    if (!backend.export_map) {
      response_ = errorResponse(request, http::status::service_unavailable,
                                "map export is not available on this server");
      return write();
    }
    const unsigned version = request.version();
    const bool keep_alive = request.keep_alive();
    net::post(shared_.workers, [self = shared_from_this(), &backend, format, version, keep_alive] {
      StatusOr<std::string> bytes = backend.export_map(format);
      net::post(self->lowest().get_executor(),
                [self, format, version, keep_alive, bytes = std::move(bytes)]() mutable {
                  if (!bytes.ok()) return self->answer(version, keep_alive, bytes.status());
                  self->response_ = textResponse(
                      originalRequest(version, keep_alive), http::status::ok, std::move(*bytes),
                      format == "glb" ? "model/gltf-binary" : "application/octet-stream");
                  self->response_.set(http::field::content_disposition,
                                      "attachment; filename=\"map." + format + "\"");
                  self->write();
                });
    });
  }

  // What an asynchronous answer needs of the request it answers (which is gone by then).
  static http::request<http::string_body> originalRequest(unsigned version, bool keep_alive) {
    http::request<http::string_body> original;
    original.version(version);
    original.keep_alive(keep_alive);
    return original;
  }

  void answer(unsigned version, bool keep_alive, StatusOr<nlohmann::json> result) {
    const auto original = originalRequest(version, keep_alive);
    if (result.ok()) {
      response_ =
          textResponse(original, http::status::ok, result->dump() + "\n", "application/json");
    } else {
      const StatusCode code = result.status().code();
      const http::status status =
          code == StatusCode::kInvalidArgument      ? http::status::bad_request
          : code == StatusCode::kFailedPrecondition ? http::status::unprocessable_entity
          : code == StatusCode::kUnavailable || code == StatusCode::kResourceExhausted
              ? http::status::service_unavailable
              : http::status::internal_server_error;
      response_ = errorResponse(original, status, result.status().message());
    }
    write();
  }

  // A WebSocket upgrade: /ws and /robot on the main port, any path on the Foxglove port; the
  // checks passed, the connection goes to that endpoint's session.
  void upgrade() {
    http::request<http::string_body> request = parser_->release();
    const std::string target(request.target());
    const std::string path = target.substr(0, target.find('?'));
    auto refuse = [&](http::status status, const std::string& message) {
      response_ = errorResponse(request, status, message);
      response_.keep_alive(false);
      write();
    };
    if (foxglove_) {
      if (!shared_.local().backend.scene)
        return refuse(http::status::service_unavailable,
                      "this server has no map scene for Foxglove");
      if (!viewerAllowed(request, refuse, internal::FoxgloveSession::kSubprotocol)) return;
      return startSession<internal::FoxgloveSession>(std::move(request));
    }
    if (path == "/robot") return upgradeRobot(std::move(request), refuse);
    if (path != "/ws")
      return refuse(http::status::not_found, "WebSocket endpoints are /ws and /robot");
    if (!viewerAllowed(request, refuse, "flatland.v1")) return;
    const auto site = shared_.site(queryParam(target, "robot"));
    if (!site.ok()) return refuse(http::status::not_found, site.status().message());
    if (!(*site)->backend.streamer)
      return refuse(http::status::service_unavailable, "this server streams no map");
    startSession<internal::WsSession>(std::move(request), **site);
  }

  // A viewer's checks (/ws, or the Foxglove port): the subprotocol, the view token and the
  // origin; false when `refuse` was called.
  template <typename Refuse>
  bool viewerAllowed(const http::request<http::string_body>& request, Refuse& refuse,
                     const std::string& subprotocol) {
    if (!offersSubprotocol(request[http::field::sec_websocket_protocol], subprotocol)) {
      refuse(http::status::bad_request,
             "WebSocket subprotocol must be " + subprotocol + " (Sec-WebSocket-Protocol)");
      return false;
    }
    const ServiceConfig& config = shared_.config;
    if (!config.view_token.empty() && !tokensEqual(requestToken(request), config.view_token)) {
      refuse(http::status::unauthorized,
             "a view token is required: ?token=T or Authorization: Bearer T");
      return false;
    }
    if (!originAllowed(request, config.allowed_origins)) {
      refuse(http::status::forbidden,
             "origin " + std::string(request[http::field::origin]) + " is not allowed");
      return false;
    }
    return true;
  }

  // The connection becomes an endpoint's session, made of its stream, the shared state and
  // `args`.
  template <typename EndpointSession, typename... Args>
  void startSession(http::request<http::string_body> request, Args&... args) {
    lowest().expires_never();
    std::visit(
        [&](auto& s) {
          std::make_shared<EndpointSession>(std::move(s), shared_, args...)
              ->run(std::move(request));
        },
        stream_);
  }

  // /robot: the robot token, the subprotocol, one robot at a time.
  template <typename Refuse>
  void upgradeRobot(http::request<http::string_body> request, Refuse& refuse) {
    if (!shared_.local().backend.robot_link)
      return refuse(http::status::not_found,
                    "this server maps no robot (start it with --source robot)");
    if (!offersSubprotocol(request[http::field::sec_websocket_protocol], "flatland.robot.v1"))
      return refuse(http::status::bad_request,
                    "robot subprotocol must be flatland.robot.v1 (Sec-WebSocket-Protocol)");
    const std::string& token = shared_.config.robot_token;
    if (token.empty()) {
      shared_.robot_refused.increment();
      return refuse(http::status::forbidden,
                    "the robot link is closed: set service.robot_token or FLATLAND_ROBOT_TOKEN");
    }
    if (!tokensEqual(requestToken(request), token)) {
      shared_.robot_refused.increment();
      return refuse(http::status::unauthorized,
                    "a robot token is required: ?token=T or Authorization: Bearer T");
    }
    if (!shared_.claimRobot()) {
      shared_.robot_refused.increment();
      return refuse(http::status::conflict, "a robot is already connected; one robot at a time");
    }
    startSession<internal::RobotSession>(std::move(request));
  }

  void write() {
    if (response_.result_int() >= 400) shared_.errors.increment();
    std::visit(
        [&](auto& s) {
          http::async_write(s, response_,
                            [self = shared_from_this()](beast::error_code write_ec, size_t) {
                              if (write_ec || !self->response_.keep_alive()) return self->close();
                              self->read();
                            });
        },
        stream_);
  }

  void close() {
    lowest().expires_after(kLingerTimeout);
    if (auto* tls = std::get_if<TlsStream>(&stream_)) {
      // close_notify, then the peer's (or the timeout): a TLS client can tell the end of the
      // answer from a cut connection.
      tls->async_shutdown([self = shared_from_this()](beast::error_code) {});
      return;
    }
    beast::error_code ignored;
    lowest().socket().shutdown(tcp::socket::shutdown_send, ignored);
    linger();
  }

  // Drops what the client still sends until it closes, the timeout or the byte cap.
  void linger() {
    lowest().async_read_some(net::buffer(linger_buffer_),
                             [self = shared_from_this()](beast::error_code ec, size_t n) {
                               self->lingered_bytes_ += n;
                               if (!ec && self->lingered_bytes_ < kLingerMaxBytes) self->linger();
                             });
  }

  std::variant<PlainStream, TlsStream> stream_;
  beast::flat_buffer buffer_;
  std::array<char, 16384> linger_buffer_;
  size_t lingered_bytes_ = 0;
  ServerState& shared_;
  const bool foxglove_;
  std::optional<http::request_parser<http::string_body>> parser_;
  http::response<http::string_body> response_;
};

// TLS 1.2 or later with the configured certificate chain and its private key.
StatusOr<net::ssl::context> tlsContext(const ServiceConfig& config) {
  net::ssl::context tls(net::ssl::context::tls_server);
  tls.set_options(net::ssl::context::default_workarounds | net::ssl::context::no_sslv2 |
                  net::ssl::context::no_sslv3 | net::ssl::context::no_tlsv1 |
                  net::ssl::context::no_tlsv1_1 | net::ssl::context::single_dh_use);
  beast::error_code ec;
  tls.use_certificate_chain_file(config.tls_cert_file, ec);
  if (ec)
    return invalidArgument("service.tls_cert_file '" + config.tls_cert_file + "': " + ec.message() +
                           " (a PEM certificate chain)");
  tls.use_private_key_file(config.tls_key_file, net::ssl::context::pem, ec);
  if (ec)
    return invalidArgument("service.tls_key_file '" + config.tls_key_file + "': " + ec.message() +
                           " (the PEM private key of service.tls_cert_file)");
  return tls;
}

}  // namespace

struct HttpServer::Impl {
  Impl(ServiceConfig config, metrics::Registry& registry, std::vector<Backend> robots)
      : shared(std::move(config), registry, std::move(robots)),
        acceptor(io),
        foxglove_acceptor(io) {}

  void accept(tcp::acceptor& from, bool foxglove) {
    from.async_accept(net::make_strand(io),
                      [this, &from, foxglove](beast::error_code ec, tcp::socket socket) {
                        if (ec) {
                          if (ec != net::error::operation_aborted)
                            log::warn("accept failed: {}", ec.message());
                          if (!from.is_open()) return;
                        } else {
                          if (const int bytes = shared.config.socket_send_buffer_bytes; bytes > 0) {
                            beast::error_code ignored;  // the kernel's default then
                            socket.set_option(net::socket_base::send_buffer_size(bytes), ignored);
                          }
                          std::make_shared<Session>(std::move(socket), shared, foxglove)->run();
                        }
                        accept(from, foxglove);
                      });
  }

  ServerState shared;
  net::io_context io;
  tcp::acceptor acceptor;
  tcp::acceptor foxglove_acceptor;  // open with service.foxglove_enabled
  std::thread thread;
};

std::optional<planning::RobotState> estimatedRobotState(const Backend& backend) {
  if (!backend.robot) return std::nullopt;
  const std::optional<planning::RobotEstimate> estimate = backend.robot();
  if (!estimate) return std::nullopt;
  return estimate->state;
}

HttpServer::HttpServer(ServiceConfig config, metrics::Registry& registry, Backend backend)
    : HttpServer(std::move(config), registry, [&] {
        std::vector<Backend> robots;
        robots.push_back(std::move(backend));
        return robots;
      }()) {}

HttpServer::HttpServer(ServiceConfig config, metrics::Registry& registry,
                       std::vector<Backend> robots)
    : impl_(std::make_unique<Impl>(std::move(config), registry, std::move(robots))) {}

HttpServer::~HttpServer() { stop(); }

Status HttpServer::start() {
  const auto& config = impl_->shared.config;
  beast::error_code ec;
  const auto address = net::ip::make_address(config.bind_address, ec);
  if (ec)
    return invalidArgument("service.bind_address '" + config.bind_address + "': " + ec.message());
  const auto listen = [&](tcp::acceptor& acceptor, int port) -> Status {
    const tcp::endpoint endpoint(address, static_cast<uint16_t>(port));
    acceptor.open(endpoint.protocol(), ec);
    if (!ec) acceptor.set_option(net::socket_base::reuse_address(true), ec);
    if (!ec) acceptor.bind(endpoint, ec);
    if (!ec) acceptor.listen(net::socket_base::max_listen_connections, ec);
    if (ec) {
      return unavailable("cannot listen on " + config.bind_address + ":" + std::to_string(port) +
                         ": " + ec.message());
    }
    return okStatus();
  };
  RETURN_IF_ERROR(listen(impl_->acceptor, config.port));
  if (config.foxglove_enabled) {
    if (Status listening = listen(impl_->foxglove_acceptor, config.foxglove_port);
        !listening.ok()) {
      impl_->acceptor.close(ec);
      return listening;
    }
  }
  if (!config.tls_cert_file.empty()) {
    ASSIGN_OR_RETURN(net::ssl::context tls, tlsContext(config));
    impl_->shared.tls.emplace(std::move(tls));
  }
  impl_->accept(impl_->acceptor, false);
  if (config.foxglove_enabled) impl_->accept(impl_->foxglove_acceptor, true);
  net::post(impl_->shared.workers, [] { nameThisThread("fl-exports"); });
  impl_->thread = std::thread([this] {
    nameThisThread("fl-network");
    impl_->io.run();
  });
  return okStatus();
}

void HttpServer::stop() {
  if (!impl_->thread.joinable()) return;
  impl_->shared.workers.join();
  net::post(impl_->io, [this] {
    beast::error_code ignored;
    impl_->acceptor.close(ignored);
    impl_->foxglove_acceptor.close(ignored);
    impl_->io.stop();
  });
  impl_->thread.join();
}

int HttpServer::port() const {
  beast::error_code ec;
  const auto endpoint = impl_->acceptor.local_endpoint(ec);
  return ec ? -1 : endpoint.port();
}

v1::RobotState HttpServer::robotState() const { return impl_->shared.local().hub.robotState(); }

uint64_t HttpServer::joinRemote(Post post) {
  const uint64_t id = impl_->shared.next_session_id++;
  impl_->shared.local().hub.joinRemote(id, std::move(post));
  return id;
}

void HttpServer::leaveRemote(uint64_t id) { impl_->shared.local().hub.leave(id); }

void HttpServer::teleop(uint64_t id, const v1::TeleopCommand& command, uint64_t seq) {
  if (Status status = impl_->shared.local().hub.teleop(id, command, seq); !status.ok()) {
    impl_->shared.ws_bad_messages.increment();
    impl_->shared.local().hub.postTo(id, internal::errorMessage(status, seq));
  }
}

void HttpServer::setBroadcastListener(BroadcastListener listener) {
  impl_->shared.local().hub.setBroadcastListener(std::move(listener));
}

void HttpServer::post(uint64_t id, std::shared_ptr<const v1::ServerMessage> message) {
  for (const auto& site : impl_->shared.sites) site->hub.postTo(id, message);
}

Status HttpServer::broadcast(const std::string& robot_id,
                             std::shared_ptr<const v1::ServerMessage> message, uint64_t requester) {
  ASSIGN_OR_RETURN(internal::RobotSite * site, impl_->shared.site(robot_id));
  site->hub.broadcast(message, requester);
  return okStatus();
}

int HttpServer::foxglovePort() const {
  beast::error_code ec;
  const auto endpoint = impl_->foxglove_acceptor.local_endpoint(ec);
  return ec ? -1 : endpoint.port();
}

StatusOr<std::string> resolveStaticPath(const std::string& root, std::string_view target) {
  if (target.empty() || target.front() != '/') {
    return invalidArgument("request target must start with '/'");
  }
  if (target.find('\0') != std::string_view::npos || target.find('\\') != std::string_view::npos) {
    return invalidArgument("request target contains a forbidden character");
  }
  std::filesystem::path relative;
  std::stringstream segments{std::string(target.substr(1))};
  for (std::string segment; std::getline(segments, segment, '/');) {
    if (segment == "..") return invalidArgument("request target may not contain '..'");
    if (segment.empty() || segment == ".") continue;
    relative /= segment;
  }
  std::filesystem::path file = std::filesystem::path(root) / relative;
  std::error_code ec;
  if (std::filesystem::is_directory(file, ec)) file /= "index.html";
  if (!std::filesystem::is_regular_file(file, ec)) {
    return notFound("no such file: " + std::string(target) +
                    (relative.empty() ? " (the web UI is not built: run ./flatland build)" : ""));
  }
  return file.string();
}

}  // namespace flatland::service

#include "flatland/client/client.h"

// clang-format off
#include <utility>  // before Boost.Asio: its awaitable.hpp uses std::exchange without it
// clang-format on
#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/ssl.hpp>
#include <boost/beast/websocket.hpp>
#include <boost/beast/websocket/ssl.hpp>
#include <deque>
#include <limits>
#include <nlohmann/json.hpp>
#include <variant>

namespace flatland::client {
namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
namespace net = boost::asio;
using tcp = net::ip::tcp;
using TlsStream = beast::ssl_stream<beast::tcp_stream>;

StatusOr<Url> parseUrl(const std::string& url) {
  Url parts;
  const auto scheme_end = url.find("://");
  if (scheme_end == std::string::npos)
    return invalidArgument("URL '" + url + "' has no scheme (ws://host:port/path)");
  parts.scheme = url.substr(0, scheme_end);
  if (parts.scheme != "ws" && parts.scheme != "wss" && parts.scheme != "http" &&
      parts.scheme != "https")
    return invalidArgument("URL '" + url + "': scheme must be ws, wss, http or https");
  const std::string rest = url.substr(scheme_end + 3);
  const auto path_start = rest.find_first_of("/?");
  const std::string authority = rest.substr(0, path_start);
  parts.target = path_start == std::string::npos ? "/" : rest.substr(path_start);
  if (parts.target.front() == '?') parts.target = "/" + parts.target;
  const auto colon = authority.rfind(':');
  parts.host = authority.substr(0, colon);
  parts.port =
      colon == std::string::npos ? (parts.secure() ? "443" : "80") : authority.substr(colon + 1);
  if (parts.host.empty()) return invalidArgument("URL '" + url + "' has no host");
  if (parts.port.empty() || parts.port.find_first_not_of("0123456789") != std::string::npos)
    return invalidArgument("URL '" + url + "' has a bad port '" + parts.port + "'");
  return parts;
}

Status statusOf(const v1::Error& error) {
  const std::string& m = error.message();
  switch (error.code()) {
    case v1::Error::CODE_INVALID_ARGUMENT:
      return invalidArgument(m);
    case v1::Error::CODE_PERMISSION_DENIED:
      return permissionDenied(m);
    case v1::Error::CODE_RESOURCE_EXHAUSTED:
      return resourceExhausted(m);
    case v1::Error::CODE_FAILED_PRECONDITION:
      return failedPrecondition(m);
    case v1::Error::CODE_UNAVAILABLE:
      return unavailable(m);
    default:
      return internalError(m);
  }
}

namespace {

// The message of the server's JSON error body, or the HTTP reason.
std::string reasonOf(const http::response<http::string_body>& response) {
  const auto body = nlohmann::json::parse(response.body(), nullptr, false);
  if (body.is_object() && body.contains("error") && body["error"].is_string())
    return body["error"].get<std::string>();
  return std::to_string(response.result_int()) + " " + std::string(response.reason());
}

Status refusal(const http::response<http::string_body>& response) {
  const std::string reason = "server refused: " + reasonOf(response);
  switch (response.result()) {
    case http::status::unauthorized:
    case http::status::forbidden:
      return permissionDenied(reason);
    case http::status::bad_request:
    case http::status::not_found:
      return invalidArgument(reason);
    default:
      return unavailable(reason);
  }
}

// A TLS client context that trusts `ca_file` (PEM; empty: the system's certificates).
StatusOr<net::ssl::context> tlsContext(const std::string& ca_file) {
  net::ssl::context tls(net::ssl::context::tls_client);
  tls.set_options(net::ssl::context::default_workarounds | net::ssl::context::no_sslv2 |
                  net::ssl::context::no_sslv3 | net::ssl::context::no_tlsv1 |
                  net::ssl::context::no_tlsv1_1);
  beast::error_code ec;
  if (ca_file.empty())
    tls.set_default_verify_paths(ec);
  else
    tls.load_verify_file(ca_file, ec);
  if (ec)
    return invalidArgument("CA file '" + (ca_file.empty() ? "(system)" : ca_file) +
                           "': " + ec.message());
  tls.set_verify_mode(net::ssl::verify_peer);
  return tls;
}

// Names `host` for SNI (a host name, not an address) and has the handshake check that the
// server's certificate is for it.
Status prepareTls(TlsStream& stream, const std::string& host) {
  SSL* ssl = stream.native_handle();
  X509_VERIFY_PARAM* param = SSL_get0_param(ssl);
  beast::error_code not_an_address;
  net::ip::make_address(host, not_an_address);
  const bool ok = not_an_address ? SSL_set_tlsext_host_name(ssl, host.c_str()) == 1 &&
                                       X509_VERIFY_PARAM_set1_host(param, host.c_str(), 0) == 1
                                 : X509_VERIFY_PARAM_set1_ip_asc(param, host.c_str()) == 1;
  if (!ok) return invalidArgument("TLS: cannot check certificates for host '" + host + "'");
  return okStatus();
}

// The message of a failed TLS handshake, with the certificate check's reason when that failed.
std::string tlsFailure(TlsStream& stream, const beast::error_code& ec) {
  const long verify = SSL_get_verify_result(stream.native_handle());
  if (verify != X509_V_OK) return ec.message() + ": " + X509_verify_cert_error_string(verify);
  return ec.message();
}

// Runs `io` until `done()` or the deadline; false on timeout.
template <typename Done>
bool runUntil(net::io_context& io, Done done, std::chrono::steady_clock::time_point deadline) {
  while (!done()) {
    io.restart();
    if (std::chrono::steady_clock::now() >= deadline) return false;
    io.run_one_until(deadline);
  }
  return true;
}

}  // namespace

struct Client::Connection {
  net::io_context io;
  std::optional<net::ssl::context> tls;  // wss://
  std::variant<websocket::stream<beast::tcp_stream>, websocket::stream<TlsStream>> ws;
  beast::flat_buffer buffer;
  std::deque<std::string> inbox;
  bool reading = false;
  beast::error_code error;

  explicit Connection(std::optional<net::ssl::context> tls_context)
      : tls(std::move(tls_context)),
        ws(tls ? decltype(ws)(std::in_place_index<1>, io, *tls)
               : decltype(ws)(std::in_place_index<0>, io)) {}

  template <typename F>
  decltype(auto) withWs(F&& f) {
    return std::visit(std::forward<F>(f), ws);
  }

  // Keeps one read outstanding across polls; received frames queue in `inbox`.
  void read() {
    if (reading || error) return;
    reading = true;
    withWs([&](auto& stream) {
      stream.async_read(buffer, [this](beast::error_code ec, size_t) {
        reading = false;
        if (ec) {
          error = ec;
          return;
        }
        inbox.push_back(beast::buffers_to_string(buffer.data()));
        buffer.consume(buffer.size());
        read();
      });
    });
  }
};

Client::Client(ConnectOptions options) : options_(std::move(options)) {}

Client::~Client() { close(); }

StatusOr<std::unique_ptr<Client>> Client::connect(const ConnectOptions& options) {
  std::unique_ptr<Client> client(new Client(options));
  RETURN_IF_ERROR(client->reconnect());
  return client;
}

Status Client::reconnect() {
  close();
  ASSIGN_OR_RETURN(Url url, parseUrl(options_.url));
  if (url.scheme != "ws" && url.scheme != "wss")
    return invalidArgument("WebSocket URL must start with ws:// or wss://");
  if (!options_.token.empty())
    url.target +=
        (url.target.find('?') == std::string::npos ? "?token=" : "&token=") + options_.token;
  std::optional<net::ssl::context> tls;
  if (url.secure()) {
    ASSIGN_OR_RETURN(net::ssl::context context, tlsContext(options_.ca_file));
    tls.emplace(std::move(context));
  }
  auto connection = std::make_unique<Connection>(std::move(tls));
  const auto deadline = std::chrono::steady_clock::now() + options_.timeout;
  beast::error_code ec;
  tcp::resolver resolver(connection->io);
  const auto endpoints = resolver.resolve(url.host, url.port, ec);
  if (ec) return unavailable("cannot resolve " + url.host + ": " + ec.message());
  auto& socket = connection->withWs(
      [](auto& ws) -> beast::tcp_stream& { return beast::get_lowest_layer(ws); });
  bool done = false;
  auto finish = [&](beast::error_code e) {
    ec = e;
    done = true;
  };
  socket.expires_at(deadline);
  socket.async_connect(endpoints, [&](beast::error_code e, const tcp::endpoint&) { finish(e); });
  if (!runUntil(
          connection->io, [&] { return done; }, deadline) ||
      ec)
    return unavailable("cannot connect to " + url.host + ":" + url.port + ": " +
                       (ec ? ec.message() : "timed out"));
  if (auto* secure = std::get_if<1>(&connection->ws)) {
    TlsStream& stream = secure->next_layer();
    RETURN_IF_ERROR(prepareTls(stream, url.host));
    done = false;
    stream.async_handshake(net::ssl::stream_base::client, finish);
    if (!runUntil(
            connection->io, [&] { return done; }, deadline))
      return unavailable("TLS handshake with " + options_.url + " timed out");
    if (ec)
      return unavailable("TLS handshake with " + options_.url + ": " + tlsFailure(stream, ec));
  }
  websocket::response_type response;
  done = false;
  connection->withWs([&](auto& ws) {
    ws.set_option(websocket::stream_base::decorator([](websocket::request_type& request) {
      request.set(http::field::sec_websocket_protocol, "flatland.v1");
    }));
    ws.async_handshake(response, url.host + ":" + url.port, url.target, finish);
  });
  if (!runUntil(
          connection->io, [&] { return done; }, deadline))
    return unavailable("WebSocket handshake with " + options_.url + " timed out");
  if (ec == websocket::error::upgrade_declined) return refusal(response);
  if (ec) {
    // A TLS server closes on a plain request before answering anything.
    const bool closed = ec == http::error::end_of_stream || ec == net::error::connection_reset;
    return unavailable("WebSocket handshake with " + options_.url + ": " + ec.message() +
                       (closed && !url.secure() ? " (does the server speak TLS? try wss://)" : ""));
  }
  socket.expires_never();
  connection->withWs([](auto& ws) { ws.binary(true); });
  connection_ = std::move(connection);
  auto hello = poll(options_.timeout);
  if (!hello.ok()) return hello.status();
  if (!hello->has_hello()) return dataLoss("the server's first message is not Hello");
  if (hello_.protocol() != "flatland.v1")
    return failedPrecondition("server speaks '" + hello_.protocol() + "', not flatland.v1");
  return okStatus();
}

Status Client::send(v1::ClientMessage message, uint64_t* seq) {
  if (!connection_) return unavailable("not connected");
  Connection& c = *connection_;
  if (c.error) return unavailable("connection lost: " + c.error.message());
  message.mutable_header()->set_seq(++seq_);
  message.mutable_header()->set_sent_unix_us(
      std::chrono::duration_cast<std::chrono::microseconds>(
          std::chrono::system_clock::now().time_since_epoch())
          .count());
  if (seq) *seq = seq_;
  const std::string bytes = message.SerializeAsString();
  bool done = false;
  beast::error_code ec;
  c.withWs([&](auto& ws) {
    ws.async_write(net::buffer(bytes), [&](beast::error_code e, size_t) {
      ec = e;
      done = true;
    });
  });
  runUntil(
      c.io, [&] { return done; }, std::chrono::steady_clock::time_point::max());
  if (ec) return unavailable("sending to the server failed: " + ec.message());
  return okStatus();
}

StatusOr<v1::ServerMessage> Client::poll(std::chrono::milliseconds timeout) {
  if (!connection_) return unavailable("not connected");
  Connection& c = *connection_;
  c.read();
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  if (!runUntil(
          c.io, [&] { return !c.inbox.empty() || c.error; }, deadline))
    return unavailable("no message from the server within " + std::to_string(timeout.count()) +
                       " ms");
  if (c.inbox.empty()) return unavailable("connection lost: " + c.error.message());
  const std::string bytes = std::move(c.inbox.front());
  c.inbox.pop_front();
  bytes_received_ += bytes.size();
  v1::ServerMessage message;
  if (!message.ParseFromString(bytes)) return dataLoss("the server sent a malformed message");
  switch (message.body_case()) {
    case v1::ServerMessage::kHello:
      hello_ = message.hello();
      announced_version_ = std::max(announced_version_, hello_.map_version());
      break;
    case v1::ServerMessage::kMapDelta:
      RETURN_IF_ERROR(map_.apply(message.map_delta()));
      break;
    case v1::ServerMessage::kRobotState:
      robot_state_ = message.robot_state();
      break;
    case v1::ServerMessage::kStats:
      stats_ = message.stats();
      announced_version_ = std::max(announced_version_, stats_->map_version());
      break;
    case v1::ServerMessage::kPlan:
      if (!message.plan().segments().empty()) last_plan_ = message.plan();
      break;
    default:
      break;
  }
  return message;
}

Status Client::subscribe(uint64_t budget_bytes_per_s, v1::ViewMode mode,
                         std::optional<uint64_t> have_version) {
  v1::ClientMessage message;
  v1::Subscribe* subscribe = message.mutable_subscribe();
  subscribe->set_budget_bytes_per_s(budget_bytes_per_s);
  subscribe->set_view_mode(mode);
  subscribe->set_have_version(have_version.value_or(map_.complete() ? map_.version() : 0));
  return send(std::move(message));
}

Status Client::syncMap(uint64_t version, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (!(map_.complete() && map_.version() >= version)) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
        deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0)
      return unavailable("map not at version " + std::to_string(version) + " within " +
                         std::to_string(timeout.count()) + " ms (at " +
                         std::to_string(map_.version()) + ")");
    auto message = poll(left);
    if (!message.ok()) return message.status();
    if (message->has_error()) return statusOf(message->error());
  }
  return okStatus();
}

Status Client::syncMap(v1::ViewMode mode, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  if (subscribed_mode_ != mode) {
    // Another mode shows other content: start from a full snapshot, and wait for it.
    map_ = protocol::MapReplica();
    RETURN_IF_ERROR(subscribe(0, mode, 0));
    subscribed_mode_ = mode;
    for (bool snapshot = false; !snapshot;) {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
          deadline - std::chrono::steady_clock::now());
      if (left.count() <= 0)
        return unavailable("no map snapshot within " + std::to_string(timeout.count()) + " ms");
      ASSIGN_OR_RETURN(const v1::ServerMessage message, poll(left));
      if (message.has_error()) return statusOf(message.error());
      snapshot = message.has_map_delta() && message.map_delta().full_snapshot();
    }
  }
  return syncMap(announced_version_, std::chrono::duration_cast<std::chrono::milliseconds>(
                                         deadline - std::chrono::steady_clock::now()));
}

StatusOr<std::string> Client::status() {
  ASSIGN_OR_RETURN(const Url url, parseUrl(options_.url));
  return httpGet(std::string(url.secure() ? "https://" : "http://") + url.host + ":" + url.port +
                     "/api/v1/status" + (options_.token.empty() ? "" : "?token=" + options_.token),
                 options_.timeout, options_.ca_file);
}

StatusOr<v1::ServerMessage> Client::awaitAnswer(uint64_t seq, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
        deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0)
      return unavailable("no answer to request " + std::to_string(seq) + " within " +
                         std::to_string(timeout.count()) + " ms");
    ASSIGN_OR_RETURN(v1::ServerMessage message, poll(left));
    if (message.has_error() && message.error().request_seq() == seq)
      return statusOf(message.error());
    if (message.has_plan() && message.plan().request_seq() == seq) return message;
  }
}

StatusOr<v1::Plan> Client::requestPlan(const Eigen::Vector3d& goal_W, double aggressiveness,
                                       std::chrono::milliseconds timeout) {
  v1::ClientMessage message;
  v1::PlanRequest* request = message.mutable_plan_request();
  request->mutable_goal()->set_x(goal_W.x());
  request->mutable_goal()->set_y(goal_W.y());
  request->mutable_goal()->set_z(goal_W.z());
  request->set_aggressiveness(aggressiveness);
  uint64_t seq = 0;
  RETURN_IF_ERROR(send(std::move(message), &seq));
  ASSIGN_OR_RETURN(v1::ServerMessage answer, awaitAnswer(seq, timeout));
  return answer.plan();
}

StatusOr<std::optional<v1::Plan>> Client::teleop(v1::TeleopCommand command,
                                                 std::chrono::milliseconds timeout) {
  const bool stop = command.has_stop();
  v1::ClientMessage message;
  *message.mutable_teleop() = std::move(command);
  uint64_t seq = 0;
  RETURN_IF_ERROR(send(std::move(message), &seq));
  if (stop) return std::optional<v1::Plan>();
  ASSIGN_OR_RETURN(v1::ServerMessage answer, awaitAnswer(seq, timeout));
  return std::optional<v1::Plan>(answer.plan());
}

Status Client::sendTeleop(v1::TeleopCommand command) {
  v1::ClientMessage message;
  *message.mutable_teleop() = std::move(command);
  return send(std::move(message));
}

void Client::close() {
  if (!connection_) return;
  Connection& c = *connection_;
  if (!c.error && c.withWs([](auto& ws) { return ws.is_open(); })) {
    bool done = false;
    c.withWs([&](auto& ws) {
      ws.async_close(websocket::close_code::normal, [&](beast::error_code) { done = true; });
    });
    runUntil(
        c.io, [&] { return done; }, std::chrono::steady_clock::now() + std::chrono::seconds(1));
  }
  connection_.reset();
}

StatusOr<std::string> httpGet(const std::string& url_text, std::chrono::milliseconds timeout,
                              const std::string& ca_file) {
  ASSIGN_OR_RETURN(const Url url, parseUrl(url_text));
  if (url.scheme != "http" && url.scheme != "https")
    return invalidArgument("HTTP URL must start with http:// or https://");
  net::io_context io;
  std::optional<net::ssl::context> tls;
  if (url.secure()) {
    ASSIGN_OR_RETURN(net::ssl::context context, tlsContext(ca_file));
    tls.emplace(std::move(context));
  }
  using Stream = std::variant<beast::tcp_stream, TlsStream>;
  Stream stream =
      tls ? Stream(std::in_place_index<1>, io, *tls) : Stream(std::in_place_index<0>, io);
  beast::tcp_stream& tcp =
      std::visit([](auto& s) -> beast::tcp_stream& { return beast::get_lowest_layer(s); }, stream);
  if (auto* secure = std::get_if<1>(&stream)) RETURN_IF_ERROR(prepareTls(*secure, url.host));
  beast::error_code ec;
  tcp::resolver resolver(io);
  const auto endpoints = resolver.resolve(url.host, url.port, ec);
  if (ec) return unavailable("cannot resolve " + url.host + ": " + ec.message());
  tcp.expires_after(timeout);
  http::request<http::string_body> request{http::verb::get, url.target, 11};
  request.set(http::field::host, url.host + ":" + url.port);
  http::response_parser<http::string_body> parser;
  parser.body_limit(std::numeric_limits<uint64_t>::max());  // map exports can be large
  beast::flat_buffer buffer;
  bool handshake_failed = false;
  tcp.async_connect(endpoints, [&](beast::error_code e, const tcp::endpoint&) {
    if ((ec = e)) return;
    std::visit(
        [&](auto& s) {
          auto exchange = [&] {
            http::async_write(s, request, [&](beast::error_code e2, size_t) {
              if ((ec = e2)) return;
              http::async_read(s, buffer, parser, [&](beast::error_code e3, size_t) { ec = e3; });
            });
          };
          if constexpr (std::is_same_v<std::decay_t<decltype(s)>, TlsStream>) {
            s.async_handshake(net::ssl::stream_base::client, [&, exchange](beast::error_code e2) {
              handshake_failed = static_cast<bool>(ec = e2);
              if (!ec) exchange();
            });
          } else {
            exchange();
          }
        },
        stream);
  });
  io.run();
  if (ec)
    return unavailable("GET " + url_text + ": " +
                       (handshake_failed ? "TLS handshake: " + tlsFailure(std::get<1>(stream), ec)
                                         : ec.message()));
  http::response<http::string_body> response = parser.release();
  if (response.result() != http::status::ok) return refusal(response);
  return std::move(response.body());
}

}  // namespace flatland::client

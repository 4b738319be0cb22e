#include "flatland/client/client.h"

// clang-format off
#include <utility>  // before Boost.Asio: its awaitable.hpp uses std::exchange without it
// clang-format on
#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/ssl.hpp>
#include <limits>
#include <nlohmann/json.hpp>
#include <variant>

#include "protocol/header.h"
#include "transport.h"
#include "ws_connection.h"

namespace flatland::client {
using internal::prepareTls;
using internal::refusal;
using internal::tlsContext;
using internal::tlsFailure;
using internal::TlsStream;
namespace beast = boost::beast;
namespace http = beast::http;
namespace net = boost::asio;
using tcp = net::ip::tcp;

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

Client::Client(ConnectOptions options) : options_(std::move(options)) {}

Client::~Client() { close(); }

StatusOr<std::unique_ptr<Client>> Client::connect(const ConnectOptions& options) {
  std::unique_ptr<Client> client(new Client(options));
  RETURN_IF_ERROR(client->reconnect());
  return client;
}

Status Client::reconnect() {
  close();
  ASSIGN_OR_RETURN(connection_, internal::WsConnection::open(options_, "flatland.v1"));
  auto hello = poll(options_.timeout);
  if (!hello.ok()) return hello.status();
  if (!hello->has_hello()) return dataLoss("the server's first message is not Hello");
  if (hello_.protocol() != "flatland.v1")
    return failedPrecondition("server speaks '" + hello_.protocol() + "', not flatland.v1");
  return okStatus();
}

Status Client::send(v1::ClientMessage message, uint64_t* seq) {
  if (!connection_) return unavailable("not connected");
  protocol::stampHeader(*message.mutable_header(), ++seq_);
  if (seq) *seq = seq_;
  return connection_->send(message.SerializeAsString());
}

StatusOr<v1::ServerMessage> Client::poll(std::chrono::milliseconds timeout) {
  if (!connection_) return unavailable("not connected");
  ASSIGN_OR_RETURN(const std::optional<std::string> received, connection_->receive(timeout));
  if (!received)
    return unavailable("no message from the server within " + std::to_string(timeout.count()) +
                       " ms");
  const std::string& bytes = *received;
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
    case v1::ServerMessage::kCameraImage:
      camera_image_ = message.camera_image();
      break;
    default:
      break;
  }
  return message;
}

Status Client::subscribe(uint64_t budget_bytes_per_s, v1::ViewMode mode,
                         std::optional<uint64_t> have_version, double camera_rate_hz) {
  v1::ClientMessage message;
  v1::Subscribe* subscribe = message.mutable_subscribe();
  subscribe->set_budget_bytes_per_s(budget_bytes_per_s);
  subscribe->set_view_mode(mode);
  subscribe->set_have_version(have_version.value_or(map_.complete() ? map_.version() : 0));
  subscribe->set_camera_rate_hz(camera_rate_hz);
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
  if (connection_) connection_->close();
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

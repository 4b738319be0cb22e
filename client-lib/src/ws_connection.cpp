#include "ws_connection.h"

#include <boost/beast/websocket.hpp>
#include <boost/beast/websocket/ssl.hpp>
#include <deque>
#include <optional>
#include <variant>

#include "transport.h"

namespace flatland::client::internal {
namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
namespace net = boost::asio;
using tcp = net::ip::tcp;

struct WsConnection::Impl {
  net::io_context io;
  std::optional<net::ssl::context> tls;  // wss://
  std::variant<websocket::stream<beast::tcp_stream>, websocket::stream<TlsStream>> ws;
  beast::flat_buffer buffer;
  std::deque<std::string> inbox;
  bool reading = false;
  beast::error_code error;

  explicit Impl(std::optional<net::ssl::context> tls_context)
      : tls(std::move(tls_context)),
        ws(tls ? decltype(ws)(std::in_place_index<1>, io, *tls)
               : decltype(ws)(std::in_place_index<0>, io)) {}

  template <typename F>
  decltype(auto) withWs(F&& f) {
    return std::visit(std::forward<F>(f), ws);
  }

  // Keeps one read outstanding; received frames queue in `inbox`.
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

WsConnection::WsConnection(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

WsConnection::~WsConnection() { close(); }

StatusOr<std::unique_ptr<WsConnection>> WsConnection::open(const ConnectOptions& options,
                                                           const std::string& subprotocol) {
  ASSIGN_OR_RETURN(Url url, parseUrl(options.url));
  if (url.scheme != "ws" && url.scheme != "wss")
    return invalidArgument("WebSocket URL must start with ws:// or wss://");
  if (!options.token.empty())
    url.target +=
        (url.target.find('?') == std::string::npos ? "?token=" : "&token=") + options.token;
  std::optional<net::ssl::context> tls;
  if (url.secure()) {
    ASSIGN_OR_RETURN(net::ssl::context context, tlsContext(options.ca_file));
    tls.emplace(std::move(context));
  }
  auto impl = std::make_unique<Impl>(std::move(tls));
  const auto deadline = std::chrono::steady_clock::now() + options.timeout;
  beast::error_code ec;
  tcp::resolver resolver(impl->io);
  const auto endpoints = resolver.resolve(url.host, url.port, ec);
  if (ec) return unavailable("cannot resolve " + url.host + ": " + ec.message());
  auto& socket =
      impl->withWs([](auto& ws) -> beast::tcp_stream& { return beast::get_lowest_layer(ws); });
  bool done = false;
  auto finish = [&](beast::error_code e) {
    ec = e;
    done = true;
  };
  socket.expires_at(deadline);
  socket.async_connect(endpoints, [&](beast::error_code e, const tcp::endpoint&) { finish(e); });
  if (!runUntil(
          impl->io, [&] { return done; }, deadline) ||
      ec)
    return unavailable("cannot connect to " + url.host + ":" + url.port + ": " +
                       (ec ? ec.message() : "timed out"));
  if (auto* secure = std::get_if<1>(&impl->ws)) {
    TlsStream& stream = secure->next_layer();
    RETURN_IF_ERROR(prepareTls(stream, url.host));
    done = false;
    stream.async_handshake(net::ssl::stream_base::client, finish);
    if (!runUntil(
            impl->io, [&] { return done; }, deadline))
      return unavailable("TLS handshake with " + options.url + " timed out");
    if (ec) return unavailable("TLS handshake with " + options.url + ": " + tlsFailure(stream, ec));
  }
  websocket::response_type response;
  done = false;
  impl->withWs([&](auto& ws) {
    ws.set_option(
        websocket::stream_base::decorator([subprotocol](websocket::request_type& request) {
          request.set(http::field::sec_websocket_protocol, subprotocol);
        }));
    ws.async_handshake(response, url.host + ":" + url.port, url.target, finish);
  });
  if (!runUntil(
          impl->io, [&] { return done; }, deadline))
    return unavailable("WebSocket handshake with " + options.url + " timed out");
  if (ec == websocket::error::upgrade_declined) return refusal(response);
  if (ec) {
    // A TLS server closes on a plain request before answering anything.
    const bool closed = ec == http::error::end_of_stream || ec == net::error::connection_reset;
    return unavailable("WebSocket handshake with " + options.url + ": " + ec.message() +
                       (closed && !url.secure() ? " (does the server speak TLS? try wss://)" : ""));
  }
  socket.expires_never();
  impl->withWs([](auto& ws) { ws.binary(true); });
  return std::unique_ptr<WsConnection>(new WsConnection(std::move(impl)));
}

Status WsConnection::send(const std::string& bytes) {
  Impl& c = *impl_;
  if (c.error) return unavailable("connection lost: " + c.error.message());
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

StatusOr<std::optional<std::string>> WsConnection::receive(std::chrono::milliseconds timeout) {
  Impl& c = *impl_;
  c.read();
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  runUntil(
      c.io, [&] { return !c.inbox.empty() || c.error; }, deadline);
  if (c.inbox.empty()) {
    if (c.error) return unavailable("connection lost: " + c.error.message());
    c.io.restart();
    c.io.poll();  // a zero timeout still handles what has arrived
    if (c.inbox.empty()) return std::optional<std::string>();
  }
  std::string bytes = std::move(c.inbox.front());
  c.inbox.pop_front();
  return std::optional<std::string>(std::move(bytes));
}

void WsConnection::close() {
  if (!impl_) return;
  Impl& c = *impl_;
  if (!c.error && c.withWs([](auto& ws) { return ws.is_open(); })) {
    bool done = false;
    c.withWs([&](auto& ws) {
      ws.async_close(websocket::close_code::normal, [&](beast::error_code) { done = true; });
    });
    runUntil(
        c.io, [&] { return done; }, std::chrono::steady_clock::now() + std::chrono::seconds(1));
  }
  impl_.reset();
}

}  // namespace flatland::client::internal

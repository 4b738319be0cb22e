// What the client library's connections share: TLS set-up and checks, the server's refusals
// as Status, and running an io_context until a condition or a deadline.
#pragma once

// clang-format off
#include <utility>  // before Boost.Asio: its awaitable.hpp uses std::exchange without it
// clang-format on
#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/ssl.hpp>
#include <chrono>
#include <string>

#include "core/status.h"

namespace flatland::client::internal {

using TlsStream = boost::beast::ssl_stream<boost::beast::tcp_stream>;

// A TLS client context that trusts `ca_file` (PEM; empty: the system's certificates).
StatusOr<boost::asio::ssl::context> tlsContext(const std::string& ca_file);
// Names `host` for SNI (a host name, not an address) and has the handshake check that the
// server's certificate is for it.
Status prepareTls(TlsStream& stream, const std::string& host);
// The message of a failed TLS handshake, with the certificate check's reason when that failed.
std::string tlsFailure(TlsStream& stream, const boost::beast::error_code& ec);
// A refused request or upgrade: the server's JSON error message (or the HTTP reason) as
// PermissionDenied, InvalidArgument or Unavailable.
Status refusal(const boost::beast::http::response<boost::beast::http::string_body>& response);

// Runs `io` until `done()` or the deadline; false on timeout.
template <typename Done>
bool runUntil(boost::asio::io_context& io, Done done,
              std::chrono::steady_clock::time_point deadline) {
  while (!done()) {
    io.restart();
    if (std::chrono::steady_clock::now() >= deadline) return false;
    io.run_one_until(deadline);
  }
  return true;
}

}  // namespace flatland::client::internal

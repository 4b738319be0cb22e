#include "transport.h"

#include <nlohmann/json.hpp>

namespace flatland::client::internal {
namespace beast = boost::beast;
namespace http = beast::http;
namespace net = boost::asio;

namespace {

// The message of the server's JSON error body, or the HTTP reason.
std::string reasonOf(const http::response<http::string_body>& response) {
  const auto body = nlohmann::json::parse(response.body(), nullptr, false);
  if (body.is_object() && body.contains("error") && body["error"].is_string())
    return body["error"].get<std::string>();
  return std::to_string(response.result_int()) + " " + std::string(response.reason());
}

}  // namespace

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

std::string tlsFailure(TlsStream& stream, const beast::error_code& ec) {
  const long verify = SSL_get_verify_result(stream.native_handle());
  if (verify != X509_V_OK) return ec.message() + ": " + X509_verify_cert_error_string(verify);
  return ec.message();
}

}  // namespace flatland::client::internal

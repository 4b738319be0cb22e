// A blocking HTTP/1.1 client for tests that talk to a real server over loopback.
#pragma once

#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <string>

namespace flatland::testing {

inline boost::beast::http::response<boost::beast::http::string_body> httpRequest(
    int port, boost::beast::http::verb verb, const std::string& target,
    const std::string& body = "") {
  namespace http = boost::beast::http;
  boost::asio::io_context io;
  boost::beast::tcp_stream stream(io);
  stream.connect({boost::asio::ip::make_address("127.0.0.1"), static_cast<uint16_t>(port)});
  http::request<http::string_body> req{verb, target, 11};
  req.set(http::field::host, "127.0.0.1");
  if (!body.empty()) req.set(http::field::content_type, "application/json");
  req.body() = body;
  req.prepare_payload();
  // A server refusing the request (a body over its limit) may answer and stop reading before
  // the whole request is written: the answer is still there to read.
  boost::beast::error_code write_error;
  http::write(stream, req, write_error);
  boost::beast::flat_buffer buffer;
  http::response<http::string_body> res;
  http::read(stream, buffer, res);
  return res;
}

}  // namespace flatland::testing

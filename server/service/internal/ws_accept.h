// The server side of a WebSocket upgrade as both endpoints (/ws, /robot) do it: Beast's
// suggested timeouts, the subprotocol in the answer, a message size limit, binary frames.
#pragma once

#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <memory>

namespace flatland::service::internal {

using UpgradeRequest = boost::beast::http::request<boost::beast::http::string_body>;

// Accepts `request` on `ws`; `done(error_code)` is called when the handshake ends.
template <typename Ws, typename Done>
void acceptWebSocket(Ws& ws, UpgradeRequest request, const char* subprotocol,
                     size_t max_message_bytes, Done done) {
  namespace websocket = boost::beast::websocket;
  auto shared_request = std::make_shared<UpgradeRequest>(std::move(request));
  ws.set_option(websocket::stream_base::timeout::suggested(boost::beast::role_type::server));
  ws.set_option(
      websocket::stream_base::decorator([subprotocol](websocket::response_type& response) {
        response.set(boost::beast::http::field::server, "flatland");
        response.set(boost::beast::http::field::sec_websocket_protocol, subprotocol);
      }));
  ws.read_message_max(max_message_bytes);
  ws.binary(true);
  ws.async_accept(*shared_request, [shared_request, done = std::move(done)](
                                       boost::beast::error_code ec) { done(ec); });
}

}  // namespace flatland::service::internal

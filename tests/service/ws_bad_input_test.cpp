// Hostile and malformed input on /ws, against a real HttpServer over loopback with a raw
// Beast WebSocket client: each gets a clear answer, and the server keeps serving.
#include <gtest/gtest.h>

// clang-format off
#include <utility>  // before Boost.Asio: its awaitable.hpp uses std::exchange without it
// clang-format on
#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/websocket.hpp>

#include "http_test_client.h"
#include "service/http_server.h"

namespace flatland::service {
namespace {

namespace beast = boost::beast;
namespace websocket = beast::websocket;
namespace net = boost::asio;

class WsBadInputTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ServiceConfig config;
    config.port = 0;
    config.max_message_bytes = 4096;
    Backend backend;
    backend.streamer = &streamer_;
    server_ = std::make_unique<HttpServer>(config, registry_, std::move(backend));
    ASSERT_TRUE(server_->start().ok());
  }

  // Opens /ws with `subprotocol`; the handshake's error (empty when it succeeded).
  std::string open(websocket::stream<beast::tcp_stream>& ws, const std::string& subprotocol,
                   websocket::response_type* response = nullptr) {
    beast::get_lowest_layer(ws).connect(
        {net::ip::make_address("127.0.0.1"), static_cast<uint16_t>(server_->port())});
    ws.set_option(websocket::stream_base::decorator([subprotocol](websocket::request_type& r) {
      if (!subprotocol.empty()) r.set(beast::http::field::sec_websocket_protocol, subprotocol);
    }));
    websocket::response_type local;
    beast::error_code ec;
    ws.async_handshake(response ? *response : local, "127.0.0.1", "/ws",
                       [&ec](beast::error_code e) { ec = e; });
    io_.restart();
    io_.run();
    return ec ? ec.message() : "";
  }

  // Reads until a message of body `wanted` arrives (Hello, robot states and stats come too).
  v1::ServerMessage readUntil(websocket::stream<beast::tcp_stream>& ws,
                              v1::ServerMessage::BodyCase wanted) {
    for (int i = 0; i < 50; ++i) {
      beast::flat_buffer buffer;
      ws.read(buffer);
      v1::ServerMessage message;
      EXPECT_TRUE(message.ParseFromString(beast::buffers_to_string(buffer.data())));
      if (message.body_case() == wanted) return message;
    }
    ADD_FAILURE() << "no message of the wanted kind";
    return {};
  }

  void sendBinary(websocket::stream<beast::tcp_stream>& ws, const std::string& bytes) {
    ws.binary(true);
    ws.write(net::buffer(bytes));
  }

  net::io_context io_;
  metrics::Registry registry_;
  streaming::MapStreamer streamer_{streaming::StreamingConfig{}, 0.1, {}};
  std::unique_ptr<HttpServer> server_;
};

TEST_F(WsBadInputTest, WrongOrMissingSubprotocolIsRefusedWithTheReason) {
  for (const std::string protocol : {"", "flatland.v0", "chat"}) {
    websocket::stream<beast::tcp_stream> ws(io_);
    websocket::response_type response;
    EXPECT_FALSE(open(ws, protocol, &response).empty()) << protocol;
    EXPECT_EQ(response.result_int(), 400);
    EXPECT_NE(response.body().find("subprotocol must be flatland.v1"), std::string::npos);
  }
}

TEST_F(WsBadInputTest, MalformedMessagesGetAnErrorAndTheSessionGoesOn) {
  websocket::stream<beast::tcp_stream> ws(io_);
  ASSERT_EQ(open(ws, "flatland.v1"), "");
  readUntil(ws, v1::ServerMessage::kHello);

  sendBinary(ws, std::string("\xff\xff\xff\xff garbage", 13));
  auto error = readUntil(ws, v1::ServerMessage::kError);
  EXPECT_EQ(error.error().code(), v1::Error::CODE_INVALID_ARGUMENT);
  EXPECT_NE(error.error().message().find("malformed ClientMessage"), std::string::npos);

  ws.text(true);
  ws.write(net::buffer(std::string("{\"subscribe\": {}}")));
  error = readUntil(ws, v1::ServerMessage::kError);
  EXPECT_NE(error.error().message().find("binary"), std::string::npos);

  v1::ClientMessage empty;  // no body
  empty.mutable_header()->set_seq(3);
  sendBinary(ws, empty.SerializeAsString());
  error = readUntil(ws, v1::ServerMessage::kError);
  EXPECT_NE(error.error().message().find("no body"), std::string::npos);
  EXPECT_EQ(error.error().request_seq(), 3u);

  v1::ClientMessage subscribe;  // an enum value this server does not know
  subscribe.mutable_header()->set_seq(4);
  subscribe.mutable_subscribe()->set_view_mode(static_cast<v1::ViewMode>(42));
  sendBinary(ws, subscribe.SerializeAsString());
  error = readUntil(ws, v1::ServerMessage::kError);
  EXPECT_NE(error.error().message().find("unknown view mode 42"), std::string::npos);
  subscribe.mutable_subscribe()->set_view_mode(v1::VIEW_MODE_HYBRID);
  subscribe.mutable_subscribe()->set_camera_rate_hz(-2);
  sendBinary(ws, subscribe.SerializeAsString());
  error = readUntil(ws, v1::ServerMessage::kError);
  EXPECT_NE(error.error().message().find("camera_rate_hz must be a rate >= 0"), std::string::npos)
      << error.error().message();
  subscribe.mutable_subscribe()->set_camera_rate_hz(0);

  v1::ClientMessage plan;  // no planner on this server
  plan.mutable_header()->set_seq(5);
  plan.mutable_plan_request()->mutable_goal()->set_x(1);
  sendBinary(ws, plan.SerializeAsString());
  error = readUntil(ws, v1::ServerMessage::kError);
  EXPECT_EQ(error.error().code(), v1::Error::CODE_UNAVAILABLE);

  v1::ClientMessage teleop;  // no control token configured: teleop is off
  teleop.mutable_header()->set_seq(6);
  teleop.mutable_teleop()->set_stop(true);
  sendBinary(ws, teleop.SerializeAsString());
  error = readUntil(ws, v1::ServerMessage::kError);
  EXPECT_EQ(error.error().code(), v1::Error::CODE_PERMISSION_DENIED);
  EXPECT_NE(error.error().message().find("teleop is disabled"), std::string::npos);

  // Still serving: a valid subscription gets the (empty) full snapshot.
  subscribe.mutable_subscribe()->set_view_mode(v1::VIEW_MODE_HYBRID);
  sendBinary(ws, subscribe.SerializeAsString());
  const auto delta = readUntil(ws, v1::ServerMessage::kMapDelta);
  EXPECT_TRUE(delta.map_delta().full_snapshot());
}

TEST_F(WsBadInputTest, OversizedMessageClosesThatSessionOnly) {
  websocket::stream<beast::tcp_stream> big(io_), other(io_);
  ASSERT_EQ(open(big, "flatland.v1"), "");
  ASSERT_EQ(open(other, "flatland.v1"), "");
  readUntil(big, v1::ServerMessage::kHello);
  readUntil(other, v1::ServerMessage::kHello);
  sendBinary(big, std::string(10000, 'x'));  // over max_message_bytes (4096)
  beast::flat_buffer buffer;
  beast::error_code ec;
  for (int i = 0; i < 50 && !ec; ++i) big.read(buffer, ec);
  EXPECT_TRUE(ec) << "the oversized sender is disconnected";
  EXPECT_EQ(big.reason().code, websocket::close_code::too_big);
  // The other client keeps its session.
  v1::ClientMessage subscribe;
  subscribe.mutable_subscribe()->set_view_mode(v1::VIEW_MODE_HYBRID);
  sendBinary(other, subscribe.SerializeAsString());
  EXPECT_TRUE(readUntil(other, v1::ServerMessage::kMapDelta).has_map_delta());
  const std::string metrics =
      testing::httpRequest(server_->port(), beast::http::verb::get, "/metrics").body();
  EXPECT_NE(metrics.find("flatland_ws_bad_messages_total 1"), std::string::npos);
}

}  // namespace
}  // namespace flatland::service

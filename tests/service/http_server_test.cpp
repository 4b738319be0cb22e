#include "service/http_server.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "http_test_client.h"

namespace flatland::service {
namespace {
namespace beast = boost::beast;
namespace http = beast::http;

http::response<http::string_body> request(int port, http::verb verb, const std::string& target,
                                          const std::string& body = {}) {
  return flatland::testing::httpRequest(port, verb, target, body);
}

class HttpServerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    // One folder per test: CTest runs the tests of this file in parallel processes.
    root_ = std::filesystem::temp_directory_path() /
            ("flatland_http_" + std::to_string(::getpid()) + "_" +
             ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::create_directories(root_ / "assets");
    std::ofstream(root_ / "index.html") << "<html>flatland</html>";
    std::ofstream(root_ / "assets" / "app.js") << "console.log(1)";
    ServiceConfig config;
    config.port = 0;
    config.static_dir = root_.string();
    config.max_http_body_bytes = 1024;
    Backend backend;
    backend.status = [] { return nlohmann::json{{"map_version", 7}}; };
    server_ = std::make_unique<HttpServer>(config, registry_, std::move(backend));
    ASSERT_TRUE(server_->start().ok());
  }
  void TearDown() override {
    server_->stop();
    std::filesystem::remove_all(root_);
  }

  std::filesystem::path root_;
  metrics::Registry registry_;
  std::unique_ptr<HttpServer> server_;
};

TEST_F(HttpServerTest, StatusIsJson) {
  const auto res = request(server_->port(), http::verb::get, "/api/v1/status");
  EXPECT_EQ(res.result(), http::status::ok);
  const auto json = nlohmann::json::parse(res.body());
  EXPECT_EQ(json["map_version"], 7);
  EXPECT_GE(json["uptime_s"].get<double>(), 0.0);
}

TEST_F(HttpServerTest, MetricsArePrometheusText) {
  request(server_->port(), http::verb::get, "/nope");
  const auto res = request(server_->port(), http::verb::get, "/metrics");
  EXPECT_EQ(res.result(), http::status::ok);
  EXPECT_NE(res.body().find("flatland_http_requests_total 2"), std::string::npos) << res.body();
  EXPECT_NE(res.body().find("flatland_http_errors_total 1"), std::string::npos) << res.body();
}

TEST_F(HttpServerTest, ServesStaticFilesAndRejectsTraversal) {
  const auto index = request(server_->port(), http::verb::get, "/");
  EXPECT_EQ(index.result(), http::status::ok);
  EXPECT_EQ(index.body(), "<html>flatland</html>");
  EXPECT_EQ(index[http::field::content_type], "text/html; charset=utf-8");
  const auto js = request(server_->port(), http::verb::get, "/assets/app.js?v=1");
  EXPECT_EQ(js.result(), http::status::ok);
  EXPECT_EQ(js[http::field::content_type], "text/javascript");
  EXPECT_EQ(request(server_->port(), http::verb::get, "/../../etc/passwd").result(),
            http::status::bad_request);
  EXPECT_EQ(request(server_->port(), http::verb::get, "/missing.js").result(),
            http::status::not_found);
}

// This server has no planner: the plan API answers, and says so.
TEST_F(HttpServerTest, PlanApiWithoutAPlanner) {
  auto res = request(server_->port(), http::verb::get, "/api/v1/plan");
  EXPECT_EQ(res.result(), http::status::method_not_allowed);
  EXPECT_NE(res.body().find("POST"), std::string::npos);
  res = request(server_->port(), http::verb::post, "/api/v1/plan", "{\"goal\": [1,");
  EXPECT_EQ(res.result(), http::status::bad_request);
  EXPECT_NE(res.body().find("not valid JSON"), std::string::npos);
  res = request(server_->port(), http::verb::post, "/api/v1/plan", R"({"goal": [1, 2, 0]})");
  EXPECT_EQ(res.result(), http::status::service_unavailable);
  EXPECT_NE(res.body().find("planning is not available"), std::string::npos);
}

TEST_F(HttpServerTest, WrongMethodAndOversizedBody) {
  EXPECT_EQ(request(server_->port(), http::verb::delete_, "/api/v1/status").result(),
            http::status::method_not_allowed);
  EXPECT_EQ(
      request(server_->port(), http::verb::post, "/api/v1/status", std::string(4096, 'x')).result(),
      http::status::payload_too_large);
  // The server is still up afterwards.
  EXPECT_EQ(request(server_->port(), http::verb::get, "/api/v1/status").result(), http::status::ok);
}

// Slow-loris clients that never finish their request headers are closed after
// service.request_timeout_ms and counted; an idle connection is closed but not counted.
TEST(HttpServerTimeoutTest, UnfinishedRequestsAreClosedAndCounted) {
  namespace net = boost::asio;
  metrics::Registry registry;
  ServiceConfig config;
  config.port = 0;
  config.request_timeout_ms = 200;
  Backend backend;
  backend.status = [] { return nlohmann::json{}; };
  HttpServer server(config, registry, std::move(backend));
  ASSERT_TRUE(server.start().ok());
  net::io_context io;
  constexpr int kSlowClients = 20;
  std::vector<beast::tcp_stream> streams;
  for (int i = 0; i <= kSlowClients; ++i) {
    streams.emplace_back(io);
    streams.back().connect(
        {net::ip::make_address("127.0.0.1"), static_cast<uint16_t>(server.port())});
    // The last one sends nothing at all.
    if (i < kSlowClients)
      net::write(streams.back(), net::buffer(std::string("GET / HTTP/1.1\r\nHo")));
  }
  // Each read completes when the server closes its connection; the stream's own deadline
  // fails the test instead of hanging if it never does.
  std::vector<beast::error_code> results(streams.size());
  std::vector<char> bytes(streams.size());
  for (size_t i = 0; i < streams.size(); ++i) {
    streams[i].expires_after(std::chrono::seconds(30));
    streams[i].async_read_some(net::buffer(&bytes[i], 1),
                               [&results, i](beast::error_code ec, size_t) { results[i] = ec; });
  }
  io.run();
  for (const beast::error_code& ec : results) EXPECT_EQ(ec, net::error::eof) << ec.message();
  const auto metrics = request(server.port(), http::verb::get, "/metrics");
  EXPECT_NE(
      metrics.body().find("flatland_http_request_timeouts_total " + std::to_string(kSlowClients)),
      std::string::npos)
      << metrics.body();
  server.stop();
}

TEST(StaticPathTest, Resolution) {
  EXPECT_EQ(resolveStaticPath("/srv", "relative").status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(resolveStaticPath("/srv", "/a/../b").status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(resolveStaticPath("/srv", std::string_view("/a\0b", 4)).status().code(),
            StatusCode::kInvalidArgument);
  EXPECT_EQ(resolveStaticPath("/nonexistent-root", "/").status().code(), StatusCode::kNotFound);
}

TEST(HttpServerStartTest, PortInUseIsAnError) {
  metrics::Registry registry;
  ServiceConfig config;
  config.port = 0;
  HttpServer first(config, registry);
  ASSERT_TRUE(first.start().ok());
  config.port = first.port();
  HttpServer second(config, registry);
  EXPECT_EQ(second.start().code(), StatusCode::kUnavailable);
}

TEST(HttpServerStartTest, TheFoxglovePortIsOffByDefaultAndSpeaksOnlyFoxglove) {
  metrics::Registry registry;
  ServiceConfig config;
  config.port = 0;
  HttpServer off(config, registry);
  ASSERT_TRUE(off.start().ok());
  EXPECT_EQ(off.foxglovePort(), -1);

  config.foxglove_enabled = true;
  config.foxglove_port = off.port();  // taken
  EXPECT_EQ(HttpServer(config, registry).start().code(), StatusCode::kUnavailable);
  config.foxglove_port = 0;
  HttpServer on(config, registry);
  ASSERT_TRUE(on.start().ok());
  ASSERT_GT(on.foxglovePort(), 0);
  EXPECT_NE(on.foxglovePort(), on.port());
  const auto res = request(on.foxglovePort(), http::verb::get, "/api/v1/status");
  EXPECT_EQ(res.result(), http::status::not_found);
  EXPECT_NE(res.body().find("foxglove.websocket.v1"), std::string::npos) << res.body();

  config.port = 8080;
  config.foxglove_port = 8080;
  const Status same = config.validate();
  EXPECT_NE(same.message().find("foxglove_port"), std::string::npos) << same.toString();
}

TEST(HttpServerStartTest, TlsFilesThatDoNotLoadAreErrorsNamingTheKey) {
  metrics::Registry registry;
  const std::string tls = std::string(FLATLAND_SOURCE_DIR) + "/tests/data/tls/";
  ServiceConfig config;
  config.port = 0;
  auto startError = [&] { return HttpServer(config, registry).start(); };
  config.tls_cert_file = tls + "missing.crt";
  config.tls_key_file = tls + "localhost.key";
  Status error = startError();
  EXPECT_EQ(error.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(error.message().find("service.tls_cert_file '" + tls + "missing.crt'"),
            std::string::npos)
      << error.toString();
  config.tls_cert_file = tls + "other.crt";  // not the certificate of localhost.key
  error = startError();
  EXPECT_NE(error.message().find("service.tls_key_file '" + tls + "localhost.key'"),
            std::string::npos)
      << error.toString();
  config.tls_key_file = tls + "other.crt";  // a certificate, not a key
  error = startError();
  EXPECT_NE(error.message().find("service.tls_key_file"), std::string::npos) << error.toString();

  config.tls_key_file.clear();
  error = config.validate();
  EXPECT_NE(error.message().find("tls_key_file"), std::string::npos) << error.toString();
  config.tls_key_file = tls + "localhost.key";
  config.tls_cert_file = tls + "localhost.crt";
  HttpServer server(config, registry);
  EXPECT_TRUE(server.start().ok());
}

}  // namespace
}  // namespace flatland::service

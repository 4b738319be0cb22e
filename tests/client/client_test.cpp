// The client library against the real flatland-server over loopback: the streamed map
// equals the server's own (its saved map) cell by cell and resumes from a version, the byte
// budget holds, a plan over WebSocket equals the plan over REST, and teleop obeys the token,
// the lease and the deadman.
#include "flatland/client/client.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "core/text_file.h"
#include "mapping/map_file.h"
#include "replica_compare.h"
#include "server_process.h"

namespace flatland::client {
namespace {

using flatland::testing::ServerProcess;
using namespace std::chrono_literals;
namespace http = boost::beast::http;

nlohmann::json status(const ServerProcess& server) {
  return nlohmann::json::parse(server.get("/api/v1/status"));
}

std::unique_ptr<Client> connectTo(const ServerProcess& server, const std::string& token = "") {
  auto client = Client::connect({server.wsUrl(), token, 10s, ""});
  EXPECT_TRUE(client.ok()) << client.status().toString();
  return client.ok() ? std::move(*client) : nullptr;
}

TEST(ClientTest, StreamedMapEqualsTheServersMapAndResumesFromAVersion) {
  const std::string saved = std::string(FLATLAND_BINARY_DIR) + "/client_test_two_level.flmap";
  ServerProcess server("two_level", 150, {"--set", "source.realtime=false", "--save-map", saved});
  ASSERT_GT(server.port(), 0) << "the server did not start";
  auto full = connectTo(server);
  auto resumed = connectTo(server);
  ASSERT_TRUE(full && resumed);
  ASSERT_TRUE(full->subscribe(0, v1::VIEW_MODE_SCHEMATIC).ok());
  ASSERT_TRUE(resumed->subscribe(0, v1::VIEW_MODE_SCHEMATIC).ok());
  ASSERT_TRUE(resumed->syncMap(5, 60s).ok());
  const uint64_t resume_from = resumed->map().version();
  resumed->close();

  ASSERT_EQ(server.waitForFrames(150), 150);
  const uint64_t final_version = status(server)["map"]["version"].get<uint64_t>();
  ASSERT_GT(final_version, resume_from);
  const Status synced = full->syncMap(final_version, 60s);
  ASSERT_TRUE(synced.ok()) << synced.toString();

  // Stats (1 Hz) describe the server's map and pipeline.
  ASSERT_TRUE(full->stats().has_value());
  EXPECT_GT(full->stats()->polygons(), 500u);
  EXPECT_GT(full->stats()->points(), 10000u);
  EXPECT_FALSE(full->stats()->stages().empty());

  ASSERT_TRUE(resumed->reconnect().ok());
  const uint64_t before = resumed->bytesReceived();
  ASSERT_TRUE(resumed->subscribe(0, v1::VIEW_MODE_SCHEMATIC).ok());  // from resume_from
  ASSERT_TRUE(resumed->syncMap(final_version, 60s).ok());
  const uint64_t resume_bytes = resumed->bytesReceived() - before;
  std::printf("full stream %lu bytes to version %lu; resuming from version %lu: %lu bytes\n",
              full->bytesReceived(), final_version, resume_from, resume_bytes);
  EXPECT_LT(resume_bytes, full->bytesReceived());

  // GET /api/v1/map exports the same map.
  const std::string http = "http://127.0.0.1:" + std::to_string(server.port());
  auto flmap = httpGet(http + "/api/v1/map?format=flmap", 10s);
  ASSERT_TRUE(flmap.ok()) << flmap.status().toString();
  auto glb = httpGet(http + "/api/v1/map?format=glb", 10s);
  ASSERT_TRUE(glb.ok()) << glb.status().toString();
  EXPECT_EQ(glb->substr(0, 4), "glTF");
  auto ply = httpGet(http + "/api/v1/map?format=ply", 10s);
  ASSERT_TRUE(ply.ok()) << ply.status().toString();
  EXPECT_EQ(ply->substr(0, 4), "ply\n");
  auto bad = httpGet(http + "/api/v1/map?format=obj", 10s);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("format=flmap, ply or glb"), std::string::npos);

  ASSERT_EQ(server.stop(), 0);
  const std::string exported = saved + ".exported";
  ASSERT_TRUE(writeFileAtomically(exported, *flmap).ok());
  auto exported_map = mapping::loadMap(exported, mapping::MappingConfig{});
  ASSERT_TRUE(exported_map.ok()) << exported_map.status().toString();
  EXPECT_EQ(exported_map->version(), final_version);
  flatland::testing::expectReplicaEqualsMap(full->map(), *exported_map, 0.01);  // the step
  std::filesystem::remove(exported);
  auto map = mapping::loadMap(saved, mapping::MappingConfig{});
  ASSERT_TRUE(map.ok()) << map.status().toString();
  ASSERT_EQ(map->version(), final_version);
  ASSERT_GT(map->polygonCount(), 500u);
  constexpr double kStep = 0.01;  // streaming.position_quantisation_m
  flatland::testing::expectReplicaEqualsMap(full->map(), *map, kStep);
  flatland::testing::expectReplicaEqualsMap(resumed->map(), *map, kStep);
  std::filesystem::remove(saved);
}

TEST(ClientTest, ByteBudgetIsHonouredWithinTenPercentOverTenSeconds) {
  ServerProcess server("two_level", 200, {"--set", "source.realtime=false"});
  ASSERT_GT(server.port(), 0) << "the server did not start";
  ASSERT_EQ(server.waitForFrames(200), 200);
  auto client = connectTo(server);
  ASSERT_TRUE(client);
  constexpr uint64_t kBudget = 8000;
  // The camera's view counts against the budget with everything else.
  ASSERT_TRUE(client->subscribe(kBudget, v1::VIEW_MODE_HYBRID, std::nullopt, 5).ok());
  const uint64_t before = client->bytesReceived();
  const auto start = std::chrono::steady_clock::now();
  while (std::chrono::steady_clock::now() - start < 10s) (void)client->poll(100ms);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const double rate = static_cast<double>(client->bytesReceived() - before) / seconds;
  std::printf("budget %lu B/s: received %.0f B/s over %.1f s, map %s at version %lu\n", kBudget,
              rate, seconds, client->map().complete() ? "complete" : "still arriving",
              client->map().version());
  EXPECT_FALSE(client->map().complete()) << "the map must outlast the measurement";
  ASSERT_TRUE(client->cameraImage().has_value());
  std::printf("camera image: %zu bytes\n", client->cameraImage()->jpeg().size());
  EXPECT_EQ(client->cameraImage()->width(), 320u);  // streaming.camera_width_px
  // The budget lets one message overdraw it (a camera image is larger than a second's
  // budget), so over the window the bytes may exceed it by that image.
  const double image_bytes = static_cast<double>(client->cameraImage()->jpeg().size());
  EXPECT_LE(rate, 1.1 * kBudget + image_bytes / seconds);
  EXPECT_GE(rate, 0.9 * kBudget);
}

TEST(ClientTest, PlansTeleopLeaseAndDeadman) {
  ServerProcess server("flat", 120,
                       {"--set", "source.realtime=false", "--set", "service.view_token=viewer",
                        "--set", "service.control_token=driver"});
  ASSERT_GT(server.port(), 0) << "the server did not start";
  ASSERT_EQ(server.waitForFrames(120), 120);

  auto refused = Client::connect({server.wsUrl(), "", 10s, ""});
  ASSERT_FALSE(refused.ok());
  EXPECT_EQ(refused.status().code(), StatusCode::kPermissionDenied);
  EXPECT_NE(refused.status().message().find("view token"), std::string::npos);

  auto driver = connectTo(server, "viewer");
  auto viewer = connectTo(server, "viewer");
  ASSERT_TRUE(driver && viewer);

  // The same question over REST and WebSocket gets the same plan.
  const auto rest =
      flatland::testing::httpRequest(server.port(), http::verb::post, "/api/v1/plan?token=viewer",
                                     R"({"goal": [4, 0, 0], "aggressiveness": 0.5})");
  ASSERT_EQ(rest.result_int(), 200) << rest.body();
  const auto rest_plan = nlohmann::json::parse(rest.body());
  auto ws_plan = driver->requestPlan({4, 0, 0}, 0.5, 30s);
  ASSERT_TRUE(ws_plan.ok()) << ws_plan.status().toString();
  ASSERT_EQ(ws_plan->status(), v1::PLAN_STATUS_SOLVED);
  ASSERT_EQ(static_cast<size_t>(ws_plan->segments_size()), rest_plan["segments"].size());
  for (int i = 0; i < ws_plan->segments_size(); ++i) {
    const auto& ws = ws_plan->segments(i);
    const auto& json = rest_plan["segments"][i];
    EXPECT_NEAR(ws.cost(), json["cost"].get<double>(), 1e-9);
    ASSERT_EQ(static_cast<size_t>(ws.waypoints_size()), json["waypoints"].size());
    for (int k = 0; k < ws.waypoints_size(); ++k) {
      EXPECT_NEAR(ws.waypoints(k).x(), json["waypoints"][k][0].get<double>(), 1e-9);
      EXPECT_NEAR(ws.waypoints(k).y(), json["waypoints"][k][1].get<double>(), 1e-9);
    }
  }

  // Teleop needs the control token, then the lease is the driver's alone.
  v1::TeleopCommand command;
  command.set_aggressiveness(0.5);
  command.set_direction_rad(0);
  command.set_control_token("wrong");
  auto no_token = driver->teleop(command, 10s);
  ASSERT_FALSE(no_token.ok());
  EXPECT_EQ(no_token.status().code(), StatusCode::kPermissionDenied);
  command.set_control_token("driver");
  auto driven = driver->teleop(command, 30s);
  ASSERT_TRUE(driven.ok()) << driven.status().toString();
  ASSERT_TRUE(driven->has_value());
  EXPECT_FALSE((*driven)->segments().empty());
  std::printf("teleop plan: %d segments in %.1f ms\n", (*driven)->segments_size(),
              (*driven)->planning_time_ms());
  ASSERT_TRUE(driver->sendTeleop(command).ok());  // the joystick keeps commanding
  auto second = viewer->teleop(command, 10s);
  ASSERT_FALSE(second.ok());
  EXPECT_EQ(second.status().code(), StatusCode::kFailedPrecondition);
  EXPECT_NE(second.status().message().find("another client holds the control lease"),
            std::string::npos);
  EXPECT_TRUE(viewer->lastPlan().has_value()) << "every plan is broadcast to every viewer";

  // The driver falls silent: the deadman (500 ms) stops the robot, and viewers see why.
  const auto start = std::chrono::steady_clock::now();
  bool stopped = false;
  while (!stopped && std::chrono::steady_clock::now() - start < 5s) {
    (void)viewer->poll(100ms);
    const auto& robot = viewer->robotState();
    stopped = robot && robot->stopped() && robot->stop_reason().find("deadman") == 0;
  }
  EXPECT_TRUE(stopped);
  const std::string text = server.get("/metrics");
  EXPECT_NE(text.find("flatland_teleop_commands_total 2"), std::string::npos);
  EXPECT_NE(text.find("flatland_teleop_refused_total 2"), std::string::npos);
  EXPECT_NE(text.find("flatland_deadman_stops_total 1"), std::string::npos);
  EXPECT_EQ(server.stop(), 0);
}

// With a certificate the server speaks TLS only: wss:// and https:// work for a client that
// trusts the certificate (by address or by host name), and are refused, with the certificate
// check's reason, by one that does not; a plain client fails without harming the server.
TEST(ClientTest, TlsServesWssAndHttpsOnlyToClientsThatTrustItsCertificate) {
  const std::string tls = std::string(FLATLAND_SOURCE_DIR) + "/tests/data/tls/";
  ServerProcess server(
      "two_level", 40,
      {"--set", "source.realtime=false", "--set", "service.tls_cert_file=" + tls + "localhost.crt",
       "--set", "service.tls_key_file=" + tls + "localhost.key"});
  ASSERT_GT(server.port(), 0) << "the server did not start";
  const std::string port = std::to_string(server.port());

  auto plain = Client::connect({"ws://127.0.0.1:" + port + "/ws", "", 5s, ""});
  ASSERT_FALSE(plain.ok());
  EXPECT_EQ(plain.status().code(), StatusCode::kUnavailable) << plain.status().toString();
  EXPECT_FALSE(httpGet("http://127.0.0.1:" + port + "/api/v1/status", 5s).ok());

  auto untrusting = Client::connect({server.wsUrl(), "", 5s, tls + "other.crt"});
  ASSERT_FALSE(untrusting.ok());
  EXPECT_NE(untrusting.status().message().find("certificate"), std::string::npos)
      << untrusting.status().toString();
  auto no_ca = Client::connect({server.wsUrl(), "", 5s, tls + "missing.crt"});
  ASSERT_FALSE(no_ca.ok());
  EXPECT_EQ(no_ca.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(no_ca.status().message().find("missing.crt"), std::string::npos);

  for (const std::string host : {"127.0.0.1", "localhost"}) {
    SCOPED_TRACE(host);
    auto client =
        Client::connect({"wss://" + host + ":" + port + "/ws", "", 10s, tls + "localhost.crt"});
    ASSERT_TRUE(client.ok()) << client.status().toString();
    for (int i = 0; i < 600; ++i) {       // the 40 frames mapped
      auto status = (*client)->status();  // over https://
      ASSERT_TRUE(status.ok()) << status.status().toString();
      if (nlohmann::json::parse(*status)["frames_processed"].get<int>() == 40) break;
      std::this_thread::sleep_for(100ms);
    }
    ASSERT_TRUE((*client)->syncMap(v1::VIEW_MODE_SCHEMATIC, 60s).ok());
    EXPECT_GT((*client)->map().cellCount(), 100u);
  }
  auto metrics = httpGet("https://localhost:" + port + "/metrics", 5s, tls + "localhost.crt");
  ASSERT_TRUE(metrics.ok()) << metrics.status().toString();
  // The plain WebSocket and HTTP clients and the untrusting one.
  EXPECT_NE(metrics->find("flatland_tls_handshake_failures_total 3"), std::string::npos)
      << *metrics;
  // The https:// clients hang up without close_notify after their answer: no HTTP error.
  EXPECT_NE(metrics->find("flatland_http_errors_total 0"), std::string::npos) << *metrics;
  EXPECT_EQ(server.stop(), 0);
}

}  // namespace
}  // namespace flatland::client

// The relay tier on a real NATS server (Debian's nats-server with JetStream, on loopback): a
// flatland-server publishes its map, flatland-relay processes serve it, and viewers of a
// relay get what viewers of the server get.
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <algorithm>
#include <chrono>
#include <csignal>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <regex>
#include <thread>

#include "flatland/client/client.h"
#include "http_test_client.h"
#include "relay_processes.h"
#include "server_process.h"
#include "teleop_commands.h"
#include "viewer_swarm.h"

namespace flatland::relay {
namespace {

using flatland::testing::NatsServer;
using flatland::testing::RelayProcess;
using flatland::testing::ServerProcess;
using flatland::testing::ViewerSwarm;
using namespace std::chrono_literals;

std::string scratchDir(const std::string& name) {
  const std::string dir = std::string(FLATLAND_BINARY_DIR) + "/relay_test_" + name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

std::unique_ptr<client::Client> connectTo(const std::string& url) {
  auto connected = client::Client::connect({url, "", 10s, ""});
  EXPECT_TRUE(connected.ok()) << url << ": " << connected.status();
  return connected.ok() ? std::move(*connected) : nullptr;
}

// Two replicas of one map version: the same polygons (id, label, vertices) and points.
void expectSameMap(const protocol::MapReplica& got, const protocol::MapReplica& want) {
  EXPECT_EQ(got.version(), want.version());
  std::map<uint32_t, const protocol::WirePolygon*> by_id;
  for (const auto* polygon : got.polygons()) by_id[polygon->id] = polygon;
  ASSERT_EQ(by_id.size(), want.polygons().size());
  for (const auto* polygon : want.polygons()) {
    const auto it = by_id.find(polygon->id);
    ASSERT_NE(it, by_id.end()) << "polygon " << polygon->id << " missing";
    EXPECT_EQ(it->second->label, polygon->label);
    EXPECT_EQ(it->second->vertices_W, polygon->vertices_W) << "polygon " << polygon->id;
  }
  EXPECT_EQ(got.points().size(), want.points().size());
  EXPECT_EQ(got.cellCount(), want.cellCount());
}

int64_t frames(const ServerProcess& server) {
  return nlohmann::json::parse(server.get("/api/v1/status"))["frames_processed"].get<int64_t>();
}

// Viewers of two relays get the server's map, polygon for polygon, its robot state and camera
// view; their plans are the server's; a viewer whose relay goes away resumes on the other from the
// version it has, with nothing resent.
TEST(RelayTest, RelaysServeTheServersMapAndPlansAndAViewerResumesOnAnother) {
  NatsServer nats(scratchDir("two_relays"), 0, "two_relays");
  ASSERT_GT(nats.port(), 0) << "nats-server did not start (is it installed? ./flatland deps)";
  ServerProcess server("two_level", 200,
                       {"--set", "source.realtime=false", "--set", "relay.nats_url=" + nats.url(),
                        "--set", "relay.robot_id=alpha"});
  ASSERT_GT(server.port(), 0) << "the server did not start";
  RelayProcess first(nats.url(), "alpha", "first"), second(nats.url(), "alpha", "second");
  ASSERT_GT(first.port(), 0);
  ASSERT_GT(second.port(), 0);
  ASSERT_EQ(server.waitForFrames(200), 200);

  auto direct = connectTo(server.wsUrl());
  ASSERT_TRUE(direct);
  for (const v1::ViewMode mode : {v1::VIEW_MODE_SCHEMATIC, v1::VIEW_MODE_HYBRID}) {
    SCOPED_TRACE(v1::ViewMode_Name(mode));
    ASSERT_TRUE(direct->syncMap(mode, 60s).ok());
    const uint64_t version = direct->map().version();
    ASSERT_GT(direct->map().polygons().size(), 100u);
    ASSERT_EQ(first.waitForVersion(version), version);
    auto viewer = connectTo(first.wsUrl());
    ASSERT_TRUE(viewer);
    EXPECT_EQ(viewer->hello().map_version(), version);
    ASSERT_TRUE(viewer->syncMap(mode, 60s).ok());
    expectSameMap(viewer->map(), direct->map());
  }

  // The robot's state comes through as the server reports it.
  const auto stateOf = [](client::Client& client) {
    for (int i = 0; i < 100; ++i) {
      auto message = client.poll(200ms);
      if (message.ok() && message->has_robot_state()) return message->robot_state();
    }
    return v1::RobotState();
  };
  auto viewer = connectTo(first.wsUrl());
  ASSERT_TRUE(viewer);
  ASSERT_TRUE(viewer->subscribe(0, v1::VIEW_MODE_SCHEMATIC).ok());
  const v1::RobotState relayed = stateOf(*viewer), own = stateOf(*direct);
  EXPECT_EQ(relayed.tracking(), "ok");
  EXPECT_NEAR(relayed.t_w_b().translation().x(), own.t_w_b().translation().x(), 1e-9);
  EXPECT_NEAR(relayed.t_w_b().translation().z(), own.t_w_b().translation().z(), 1e-9);

  // The robot camera's view comes through as a JPEG.
  auto watcher = connectTo(first.wsUrl());
  ASSERT_TRUE(watcher);
  const auto& capabilities = watcher->hello().capabilities();
  EXPECT_NE(std::find(capabilities.begin(), capabilities.end(), "camera"), capabilities.end());
  ASSERT_TRUE(watcher->subscribe(0, v1::VIEW_MODE_SCHEMATIC, std::nullopt, 2).ok());
  std::optional<v1::CameraImage> image;
  for (int i = 0; i < 100 && !image; ++i) {
    auto message = watcher->poll(200ms);
    if (message.ok() && message->has_camera_image()) image = message->camera_image();
  }
  ASSERT_TRUE(image) << "no camera image through the relay";
  ASSERT_GT(image->jpeg().size(), 2u);
  EXPECT_EQ(static_cast<unsigned char>(image->jpeg()[0]), 0xFF);
  EXPECT_EQ(static_cast<unsigned char>(image->jpeg()[1]), 0xD8);
  EXPECT_GT(image->width(), 0u);

  // A viewer that names another robot is refused with the one the relay serves.
  auto other = client::Client::connect({first.wsUrl() + "?robot=beta", "", 10s, ""});
  ASSERT_FALSE(other.ok());
  EXPECT_NE(other.status().message().find("serves robot 'alpha', not 'beta'"), std::string::npos)
      << other.status();
  EXPECT_TRUE(client::Client::connect({first.wsUrl() + "?robot=alpha", "", 10s, ""}).ok());

  // A plan asked of a relay is planned by the robot's server, from the robot's own pose: the
  // plan the server gives its own client, over WebSocket and over REST.
  const Eigen::Vector3d goal_W(2, 0, 0);
  auto relayed_plan = viewer->requestPlan(goal_W, 0.5, 30s);
  ASSERT_TRUE(relayed_plan.ok()) << relayed_plan.status();
  auto own_plan = direct->requestPlan(goal_W, 0.5, 30s);
  ASSERT_TRUE(own_plan.ok()) << own_plan.status();
  ASSERT_EQ(own_plan->status(), v1::PLAN_STATUS_SOLVED);
  EXPECT_EQ(relayed_plan->status(), own_plan->status());
  ASSERT_EQ(relayed_plan->segments_size(), own_plan->segments_size());
  const v1::Waypoint& relayed_start = relayed_plan->segments(0).waypoints(0);
  const v1::Waypoint& own_start = own_plan->segments(0).waypoints(0);
  EXPECT_NEAR(relayed_start.x(), own_start.x(), 1e-9);
  EXPECT_NEAR(relayed_start.y(), own_start.y(), 1e-9);
  const auto rest =
      flatland::testing::httpRequest(first.port(), boost::beast::http::verb::post, "/api/v1/plan",
                                     R"({"goal": [2, 0, 0], "aggressiveness": 0.5})");
  ASSERT_EQ(rest.result_int(), 200) << rest.body();
  EXPECT_EQ(nlohmann::json::parse(rest.body())["segments"].size(),
            static_cast<size_t>(own_plan->segments_size()));
  const auto bad =
      flatland::testing::httpRequest(first.port(), boost::beast::http::verb::post, "/api/v1/plan",
                                     R"({"goal": [2, 0, 0], "aggressiveness": 7})");
  EXPECT_EQ(bad.result_int(), 400) << bad.body();

  // Resume: the first relay goes away; its viewer asks the second from the version it holds.
  ASSERT_TRUE(viewer->syncMap(v1::VIEW_MODE_SCHEMATIC, 60s).ok());
  const uint64_t held = viewer->map().version();
  first.stop();
  ASSERT_EQ(second.waitForVersion(held), held);
  auto resumed = connectTo(second.wsUrl());
  ASSERT_TRUE(resumed);
  ASSERT_TRUE(resumed->subscribe(0, v1::VIEW_MODE_SCHEMATIC, held).ok());
  // Up to date, it gets robot states and no map: a resend would come first, on subscribing.
  int states = 0;
  for (int i = 0; i < 200 && states < 10; ++i) {
    auto message = resumed->poll(200ms);
    if (!message.ok()) continue;
    states += message->has_robot_state();
    if (message->has_map_delta()) {
      EXPECT_FALSE(message->map_delta().full_snapshot());
      EXPECT_EQ(message->map_delta().chunks_size(), 0)
          << "the second relay resent blocks the viewer holds";
    }
  }
  EXPECT_EQ(states, 10);
}

// NATS goes away mid-run and comes back empty (a new store): the server keeps mapping, then
// puts the whole map again, and a relay that watched throughout converges to the server's map.
TEST(RelayTest, AfterNatsComesBackEmptyTheRelayConvergesToTheServersMap) {
  auto nats = std::make_unique<NatsServer>(scratchDir("restart_a"), 0, "restart_a");
  ASSERT_GT(nats->port(), 0) << "nats-server did not start (is it installed? ./flatland deps)";
  const int port = nats->port();
  const std::string url = nats->url();
  ServerProcess server("two_level", 300,
                       {"--set", "source.realtime=true", "--set", "relay.nats_url=" + url, "--set",
                        "relay.robot_id=beta"});
  ASSERT_GT(server.port(), 0) << "the server did not start";
  RelayProcess relay(url, "beta", "restart");
  ASSERT_GT(relay.port(), 0);
  // Played at the recorded rate (so that NATS goes away mid-run), a loaded machine drops some.
  ASSERT_GE(server.waitForFrames(60, true), 60);

  nats->stop();
  const int64_t frames_at_stop = frames(server);
  ASSERT_GE(server.waitForFrames(frames_at_stop + 60), frames_at_stop + 60)
      << "the server stopped mapping without NATS";
  nats = std::make_unique<NatsServer>(scratchDir("restart_b"), port, "restart_b");
  ASSERT_EQ(nats->port(), port);
  ASSERT_EQ(server.waitForFrames(300, true), 300);

  auto direct = connectTo(server.wsUrl());
  ASSERT_TRUE(direct);
  ASSERT_TRUE(direct->syncMap(v1::VIEW_MODE_SCHEMATIC, 60s).ok());
  const uint64_t version = direct->map().version();
  ASSERT_EQ(relay.waitForVersion(version), version);
  auto viewer = connectTo(relay.wsUrl());
  ASSERT_TRUE(viewer);
  ASSERT_TRUE(viewer->syncMap(v1::VIEW_MODE_SCHEMATIC, 60s).ok());
  expectSameMap(viewer->map(), direct->map());
  const auto status = nlohmann::json::parse(server.get("/api/v1/status"));
  EXPECT_TRUE(status["relay"]["connected"].get<bool>());
  EXPECT_EQ(status["relay"]["published_version"].get<uint64_t>(), version);
}

Eigen::Vector2d simPosition(const ServerProcess& server) {
  const auto pose = nlohmann::json::parse(server.get("/api/v1/status"))["sim_robot"]["pose"];
  return {pose[0].get<double>(), pose[1].get<double>()};
}

// Polls `viewer` until `done()` or `timeout`; done() at the end.
template <typename Done>
bool pollUntil(client::Client& viewer, std::chrono::seconds timeout, Done done) {
  for (const auto deadline = std::chrono::steady_clock::now() + timeout;
       !done() && std::chrono::steady_clock::now() < deadline;)
    (void)viewer.poll(50ms);
  return done();
}

// Holds `driver`'s joystick straight ahead, 5 commands a second, until `server`'s simulated
// robot has moved 1 m or a minute has passed, calling `between()` after each command; the
// distance moved.
template <typename Between>
double driveAhead(client::Client& driver, const ServerProcess& server, Between between) {
  const Eigen::Vector2d start = simPosition(server);
  const auto deadline = std::chrono::steady_clock::now() + 60s;
  while ((simPosition(server) - start).norm() < 1.0 &&
         std::chrono::steady_clock::now() < deadline) {
    EXPECT_TRUE(driver.sendTeleop(testing::joystick("driver", 0, 0.5)).ok());
    const auto until = std::chrono::steady_clock::now() + 200ms;
    while (std::chrono::steady_clock::now() < until) (void)driver.poll(50ms);
    between();
  }
  return (simPosition(server) - start).norm();
}

// A relay viewer drives the simulated robot under the server's control lease and token: a
// wrong token is refused, the lease held through the relay refuses the server's own viewers,
// every viewer sees the plans, and when the relay vanishes the deadman stops the robot and the
// lease lapses to a viewer of the server.
TEST(RelayTest, TeleopThroughARelayHoldsTheServersLeaseAndTheDeadmanStopsTheRobot) {
  NatsServer nats(scratchDir("teleop"), 0, "teleop");
  ASSERT_GT(nats.port(), 0) << "nats-server did not start (is it installed? ./flatland deps)";
  ServerProcess server("flat", 0,
                       {"--set", "source.uri=sim:flat", "--set", "service.control_token=driver",
                        "--set", "relay.nats_url=" + nats.url(), "--set", "relay.robot_id=gamma"});
  ASSERT_GT(server.port(), 0) << "the server did not start";
  RelayProcess relay(nats.url(), "gamma", "teleop");
  ASSERT_GT(relay.port(), 0);
  auto driver = connectTo(relay.wsUrl());
  auto watcher = connectTo(relay.wsUrl());
  auto local = connectTo(server.wsUrl());
  ASSERT_TRUE(driver && watcher && local);
  // The robot's frames are mapped, and its state comes through the relay.
  const auto mapped = [&] {
    const auto status = nlohmann::json::parse(server.get("/api/v1/status"));
    return status["robot_link"]["state"] == "online" && status["map"]["polygons"].get<int>() > 0;
  };
  ASSERT_TRUE(pollUntil(*local, 60s, mapped)) << server.get("/api/v1/status");
  ASSERT_TRUE(pollUntil(*driver, 60s, [&] {
    return driver->robotState() && driver->robotState()->tracking() == "ok";
  })) << "no robot state through the relay";

  auto refused = driver->teleop(testing::joystick("wrong", 0, 0.5), 20s);
  EXPECT_EQ(refused.status().code(), StatusCode::kPermissionDenied) << refused.status();

  // Straight ahead through the relay: planned on the server, answered to the driver.
  auto planned = driver->teleop(testing::joystick("driver", 0, 0.5), 20s);
  ASSERT_TRUE(planned.ok()) << planned.status();
  ASSERT_TRUE(planned->has_value());
  EXPECT_GT((*planned)->segments_size(), 0) << (*planned)->DebugString();
  // The lease is the server's: its own viewers are refused while the relay viewer drives.
  const double moved_m = driveAhead(*driver, server, [&] {
    auto other = local->teleop(testing::joystick("driver", 0, 0.5), 20s);
    EXPECT_EQ(other.status().code(), StatusCode::kFailedPrecondition) << other.status();
  });
  EXPECT_GE(moved_m, 1.0) << "the robot did not move";
  EXPECT_TRUE(pollUntil(*watcher, 10s, [&] { return watcher->lastPlan().has_value(); }))
      << "a relay viewer did not get the plans";
  EXPECT_TRUE(local->lastPlan().has_value()) << "a viewer of the server did not get the plans";

  // The relay vanishes mid-drive: the deadman stops the robot.
  relay.stop(SIGKILL);
  ASSERT_TRUE(pollUntil(*local, 20s, [&] {
    return local->robotState() && local->robotState()->stopped() &&
           local->robotState()->stop_reason().starts_with("deadman");
  })) << (local->robotState() ? local->robotState()->stop_reason() : "no robot state");
  // The lease lapses (service.lease_timeout_ms): the server's own viewer may drive.
  StatusOr<std::optional<v1::Plan>> taken = failedPrecondition("not tried");
  for (int i = 0; i < 100 && taken.status().code() == StatusCode::kFailedPrecondition; ++i) {
    taken = local->teleop(testing::joystick("driver", 0, 0.5), 20s);
    if (taken.status().code() == StatusCode::kFailedPrecondition) (void)local->poll(100ms);
  }
  EXPECT_TRUE(taken.ok()) << taken.status();
}

// The bytes the server put into NATS while `viewers` (split over two relays) watched `frames`
// of two_level, each viewer of its budget and view mode; every viewer kept its connection and
// got map deltas, and a viewer of each relay syncs to the server's map. At the recorded rate,
// as the server puts what changed every relay.publish_interval_ms: played faster, fewer puts
// carry more changes each.
struct Watched {
  int64_t uplink_bytes = -1;
  int64_t frames_dropped = 0;
};
Watched watchThroughTwoRelays(const std::string& name, int frames,
                              const std::vector<ViewerSwarm::Spec>& viewers) {
  Watched watched;
  NatsServer nats(scratchDir(name), 0, name);
  EXPECT_GT(nats.port(), 0) << "nats-server did not start (is it installed? ./flatland deps)";
  ServerProcess server("two_level", frames,
                       {"--set", "source.realtime=true", "--set", "relay.nats_url=" + nats.url(),
                        "--set", "relay.robot_id=alpha"},
                       name);
  EXPECT_GT(server.port(), 0) << "the server did not start";
  RelayProcess first(nats.url(), "alpha", name + "_first"),
      second(nats.url(), "alpha", name + "_second");
  if (nats.port() <= 0 || server.port() <= 0 || first.port() <= 0 || second.port() <= 0) {
    ADD_FAILURE() << "the relay tier did not start";
    return watched;
  }
  const size_t half = (viewers.size() + 1) / 2;
  ViewerSwarm on_first(first.port(), {viewers.begin(), viewers.begin() + half});
  ViewerSwarm on_second(second.port(), {viewers.begin() + half, viewers.end()});
  on_first.start();
  on_second.start();
  EXPECT_EQ(server.waitForFrames(frames, /*count_dropped=*/true), frames);
  auto direct = connectTo(server.wsUrl());
  auto on_first_viewer = connectTo(first.wsUrl()), on_second_viewer = connectTo(second.wsUrl());
  if (!direct || !on_first_viewer || !on_second_viewer) return watched;
  // The mapper may still integrate the last keyframes, and loop closure re-pose the map:
  // the server's map and each relay's, synced until they hold one version.
  const std::vector<std::pair<const RelayProcess*, client::Client*>> relayed = {
      {&first, on_first_viewer.get()}, {&second, on_second_viewer.get()}};
  bool synced = false;
  for (int attempt = 0; attempt < 20 && !synced; ++attempt) {
    EXPECT_TRUE(direct->syncMap(v1::VIEW_MODE_HYBRID, 60s).ok());
    const uint64_t version = direct->map().version();
    synced = true;
    for (const auto& [relay, viewer] : relayed) {
      synced &= relay->waitForVersion(version) == version;
      EXPECT_TRUE(viewer->syncMap(v1::VIEW_MODE_HYBRID, 60s).ok());
      synced &= viewer->map().version() == version;
    }
  }
  EXPECT_TRUE(synced) << "the map kept changing";
  for (const auto& [relay, viewer] : relayed) expectSameMap(viewer->map(), direct->map());
  on_first.stop();
  on_second.stop();
  for (const ViewerSwarm* swarm : {&on_first, &on_second}) {
    for (size_t i = 0; i < swarm->size(); ++i) {
      EXPECT_FALSE(swarm->counters(i).closed) << "viewer " << i << " lost its connection";
      EXPECT_GT(swarm->counters(i).map_deltas, 0u) << "viewer " << i << " got no map";
    }
  }
  const std::string metrics = server.get("/metrics");
  std::smatch m;
  if (std::regex_search(metrics, m, std::regex("\\nflatland_relay_bytes_put_total (\\d+)")))
    watched.uplink_bytes = std::stoll(m[1]);
  watched.frames_dropped =
      nlohmann::json::parse(server.get("/api/v1/status"))["frames_dropped"].get<int64_t>();
  return watched;
}

// 200 viewers over two relays, budgets and view modes mixed, cost the robot's uplink no more
// than one viewer does: each map block goes into NATS once, whoever watches. Each side is a
// fresh run of the same frames, none dropped (a dropped frame maps something else). A busier
// machine may put less: the publisher puts the changes since its last version, so map
// versions that come while it works go in as one.
TEST(RelayTest, TwoHundredViewersOverTwoRelaysCostTheServersUplinkWhatOneDoes) {
  constexpr int kFrames = 450;  // 15 s of two_level: the ground floor, the flight's foot
  const Watched one =
      watchThroughTwoRelays("one_viewer", kFrames, {{64000, v1::VIEW_MODE_HYBRID, true}});
  std::vector<ViewerSwarm::Spec> many;
  for (int i = 0; i < 200; ++i) {
    const uint64_t budgets[] = {16000, 64000, 250000};
    many.push_back({i % 25 == 0 ? 0 : budgets[i % 3],
                    i % 2 ? v1::VIEW_MODE_SCHEMATIC : v1::VIEW_MODE_HYBRID, true});
  }
  const Watched two_hundred = watchThroughTwoRelays("two_hundred_viewers", kFrames, many);
  std::printf(
      "server uplink into NATS: %lld bytes with 1 viewer, %lld with 200 (frames dropped: "
      "%lld, %lld)\n",
      static_cast<long long>(one.uplink_bytes), static_cast<long long>(two_hundred.uplink_bytes),
      static_cast<long long>(one.frames_dropped),
      static_cast<long long>(two_hundred.frames_dropped));
  ASSERT_GT(one.uplink_bytes, 0);
  EXPECT_EQ(one.frames_dropped, 0);
  EXPECT_EQ(two_hundred.frames_dropped, 0);
  EXPECT_GT(two_hundred.uplink_bytes, 0);
  EXPECT_LE(static_cast<double>(two_hundred.uplink_bytes),
            1.1 * static_cast<double>(one.uplink_bytes));
}

// Two robots' servers in one NATS, each with the same control token, and a relay for each: a
// relay's viewers get their own robot's map and state, and teleop through one relay drives
// only its robot.
TEST(RelayTest, OneRelayServesTwoRobotsOfOneNatsApart) {
  NatsServer nats(scratchDir("two_robots"), 0, "two_robots");
  ASSERT_GT(nats.port(), 0) << "nats-server did not start (is it installed? ./flatland deps)";
  const auto robotArgs = [&](const std::string& world, const std::string& name) {
    return std::vector<std::string>{
        "--set", "source.uri=sim:" + world,      "--set", "service.control_token=driver",
        "--set", "relay.nats_url=" + nats.url(), "--set", "relay.robot_id=" + name};
  };
  ServerProcess flat("flat", 0, robotArgs("flat", "delta"), "two_robots_delta");
  ServerProcess loop("loop", 0, robotArgs("loop", "epsilon"), "two_robots_epsilon");
  ASSERT_GT(flat.port(), 0);
  ASSERT_GT(loop.port(), 0);
  RelayProcess relay(nats.url(), "delta", "two_robots", {"--robot", "epsilon"});
  ASSERT_GT(relay.port(), 0);
  EXPECT_EQ(relay.status()["robots"], nlohmann::json::parse(R"(["delta", "epsilon"])"));
  // A robot the relay does not serve: refused, naming those it does.
  const auto unknown = testing::httpRequest(relay.port(), boost::beast::http::verb::get,
                                            "/api/v1/status?robot=zeta");
  EXPECT_EQ(unknown.result_int(), 404);
  EXPECT_NE(unknown.body().find("'delta', 'epsilon', not 'zeta'"), std::string::npos)
      << unknown.body();
  EXPECT_FALSE(client::Client::connect({relay.wsUrl("zeta"), "", 10s, ""}).ok());

  // Each robot's viewers get its own map, as that robot's server serves it.
  std::vector<std::unique_ptr<client::Client>> viewers;
  for (const auto& side :
       {std::pair<const ServerProcess*, std::string>{&flat, "delta"}, {&loop, "epsilon"}}) {
    const ServerProcess* server = side.first;
    auto direct = connectTo(server->wsUrl());
    ASSERT_TRUE(direct);
    ASSERT_TRUE(pollUntil(*direct, 60s, [&] {
      const auto status = nlohmann::json::parse(server->get("/api/v1/status"));
      return status["robot_link"]["state"] == "online" && status["map"]["polygons"].get<int>() > 0;
    })) << server->get("/api/v1/status");
    ASSERT_TRUE(direct->syncMap(v1::VIEW_MODE_SCHEMATIC, 60s).ok());
    const uint64_t version = direct->map().version();
    ASSERT_EQ(relay.waitForVersion(version, side.second), version);
    auto viewer = connectTo(relay.wsUrl(side.second));
    ASSERT_TRUE(viewer);
    ASSERT_TRUE(viewer->syncMap(v1::VIEW_MODE_SCHEMATIC, 60s).ok());
    expectSameMap(viewer->map(), direct->map());
    viewers.push_back(std::move(viewer));
  }
  EXPECT_NE(viewers[0]->map().cellCount(), viewers[1]->map().cellCount());

  // Driving the flat robot through the relay moves the flat robot alone.
  const Eigen::Vector2d loop_start = simPosition(loop);
  const auto relayedPosition = [](client::Client& viewer) {
    (void)viewer.poll(50ms);
    const auto& t = viewer.robotState()->t_w_b().translation();
    return Eigen::Vector2d(t.x(), t.y());
  };
  ASSERT_TRUE(pollUntil(*viewers[1], 10s, [&] { return viewers[1]->robotState().has_value(); }));
  const Eigen::Vector2d loop_relayed_start = relayedPosition(*viewers[1]);
  client::Client& driver = *viewers[0];
  auto planned = driver.teleop(testing::joystick("driver", 0, 0.5), 20s);
  ASSERT_TRUE(planned.ok()) << planned.status();
  EXPECT_GE(driveAhead(driver, flat, [] {}), 1.0) << "the flat robot did not move";
  EXPECT_LT((simPosition(loop) - loop_start).norm(), 0.01) << "the other robot moved";
  // The loop robot's viewer sees its own robot's state, which has stayed put.
  EXPECT_LT((relayedPosition(*viewers[1]) - loop_relayed_start).norm(), 0.05);
  const auto loop_status = nlohmann::json::parse(loop.get("/api/v1/status"));
  EXPECT_EQ(loop_status["relay"]["remote_sessions"].get<int>(), 0) << loop_status.dump();
}

}  // namespace
}  // namespace flatland::relay

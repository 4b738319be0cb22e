// One contract, two implementations: protocol::MapService in process (app::LocalMapService)
// and over the network (flatland::client::Client through a real HttpServer on loopback), on
// the same streamer and planner fed by the mapper on the flat world.
#include <gtest/gtest.h>

#include <cmath>

#include "app/local_map_service.h"
#include "app/terrain_snapshot.h"
#include "flatland/client/client.h"
#include "replica_compare.h"
#include "sensors/synthetic_source.h"
#include "service/http_server.h"
#include "stereo/stereo_matcher.h"
#include "test_data.h"

namespace flatland {
namespace {

using namespace std::chrono_literals;

// The flat world mapped with true poses, served in process and on loopback.
struct Served {
  metrics::Registry registry;
  mapping::PolygonMap map{mapping::MappingConfig{}};
  streaming::MapStreamer streamer{
      streaming::StreamingConfig{}, 0.1, {Label::kGround, Label::kLevel}};
  std::unique_ptr<app::PlannerService> planner;
  std::unique_ptr<service::HttpServer> server;

  Served() {
    auto source =
        sensors::SyntheticSource::open(flatland::testing::sourcePath("config/worlds/flat.yaml"),
                                       sensors::SyntheticNoiseConfig{}, 0);
    FLATLAND_CHECK(source.ok(), source.status().toString());
    sensors::Frame frame;
    for (int64_t k = 0; k < 120 && (*source)->next(frame).value(); k += 6) {
      (*source)->seek(k + 6);
      const auto cloud = stereo::depthToCloud(frame.depth, (*source)->info().camera, frame.color);
      map.integrate({static_cast<uint64_t>(frame.index), *frame.T_W_C_true, cloud.points_C,
                     cloud.colors, cloud.width});
    }
    streamer.publish(map.version(), streaming::changedCells(map, 0));
    auto robot =
        planning::loadRobotProfile(flatland::testing::sourcePath("config/robots/rhex.yaml"));
    FLATLAND_CHECK(robot.ok(), robot.status().toString());
    planner = std::make_unique<app::PlannerService>(*robot, planning::PlanningConfig{}, registry);
    planner->setTerrain(
        std::make_shared<const std::vector<planning::TerrainPolygon>>(app::terrainOf(map)),
        map.version());
    planner->setRobotPose(Pose(Eigen::Quaterniond::Identity(), Eigen::Vector3d(1.0, 0, 0)), 0);
    planner->start();
    service::ServiceConfig config;
    config.port = 0;
    service::Backend backend;
    backend.status = [this] { return status(); };
    backend.plan = [this](const planning::PlanRequest& r, service::Backend::PlanDone done) {
      return planner->submit(r, std::move(done));
    };
    backend.robot = [this] { return planner->robot(); };
    backend.streamer = &streamer;
    server = std::make_unique<service::HttpServer>(config, registry, std::move(backend));
    FLATLAND_CHECK(server->start().ok(), "server start");
  }
  ~Served() {
    planner->stop();
    server->stop();
  }
  nlohmann::json status() const { return {{"map", {{"polygons", map.polygonCount()}}}}; }
};

Served& served() {
  static Served instance;
  return instance;
}

std::unique_ptr<protocol::MapService> open(const std::string& kind) {
  Served& s = served();
  if (kind == "local")
    return std::make_unique<app::LocalMapService>(s.streamer, *s.planner,
                                                  [&s] { return s.status(); });
  auto client = client::Client::connect(
      {"ws://127.0.0.1:" + std::to_string(s.server->port()) + "/ws", "", 10s, ""});
  FLATLAND_CHECK(client.ok(), client.status().toString());
  return std::move(*client);
}

class MapServiceContractTest : public ::testing::TestWithParam<std::string> {};

TEST_P(MapServiceContractTest, SyncedMapEqualsTheServersMap) {
  auto service = open(GetParam());
  const Status synced = service->syncMap(v1::VIEW_MODE_SCHEMATIC, 30s);
  ASSERT_TRUE(synced.ok()) << synced.toString();
  ASSERT_GT(served().map.polygonCount(), 100u);
  flatland::testing::expectReplicaEqualsMap(service->map(), served().map, 0.01);
  // Another mode replaces the replica's content.
  ASSERT_TRUE(service->syncMap(v1::VIEW_MODE_ACTUAL, 30s).ok());
  EXPECT_TRUE(service->map().polygons().empty());
  EXPECT_GT(service->map().points().size(), 1000u);
}

TEST_P(MapServiceContractTest, PlansAndRefusals) {
  auto service = open(GetParam());
  auto plan = service->requestPlan({3, 0, 0}, 0.5, 30s);
  ASSERT_TRUE(plan.ok()) << plan.status().toString();
  ASSERT_EQ(plan->status(), v1::PLAN_STATUS_SOLVED) << plan->message();
  const auto& end = plan->segments().rbegin()->waypoints().rbegin();
  EXPECT_NEAR(end->x(), 3, 0.2);
  EXPECT_NEAR(end->y(), 0, 0.2);

  // Just past the mapped terrain (about x = 5 m): the best partial plan; far outside it:
  // refused at once, naming the goal.
  auto past = service->requestPlan({8.5, 0, 0}, 0.5, 30s);
  ASSERT_TRUE(past.ok()) << past.status().toString();
  EXPECT_EQ(past->status(), v1::PLAN_STATUS_PARTIAL);
  auto far = service->requestPlan({60, 0, 0}, 0.5, 30s);
  ASSERT_TRUE(far.ok()) << far.status().toString();
  EXPECT_EQ(far->status(), v1::PLAN_STATUS_NO_PATH);
  EXPECT_NE(far->message().find("outside the mapped terrain"), std::string::npos) << far->message();

  auto nan_goal = service->requestPlan({NAN, 0, 0}, 0.5, 10s);
  ASSERT_FALSE(nan_goal.ok());
  EXPECT_EQ(nan_goal.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(nan_goal.status().message().find("goal"), std::string::npos);
  auto bad_aggressiveness = service->requestPlan({3, 0, 0}, 2.0, 10s);
  ASSERT_FALSE(bad_aggressiveness.ok());
  EXPECT_NE(bad_aggressiveness.status().message().find("aggressiveness"), std::string::npos);

  auto status = service->status();
  ASSERT_TRUE(status.ok()) << status.status().toString();
  EXPECT_NE(status->find("\"polygons\""), std::string::npos);
}

INSTANTIATE_TEST_SUITE_P(InProcessAndRemote, MapServiceContractTest,
                         ::testing::Values("local", "remote"));

// Both ways to ask give the same plan.
TEST(MapServiceTest, LocalAndRemotePlansAgree) {
  auto local = open("local");
  auto remote = open("remote");
  auto a = local->requestPlan({2.5, 0.3, 0}, 0.4, 30s);
  auto b = remote->requestPlan({2.5, 0.3, 0}, 0.4, 30s);
  ASSERT_TRUE(a.ok() && b.ok());
  ASSERT_EQ(a->segments_size(), b->segments_size());
  for (int i = 0; i < a->segments_size(); ++i) {
    ASSERT_EQ(a->segments(i).waypoints_size(), b->segments(i).waypoints_size());
    for (int k = 0; k < a->segments(i).waypoints_size(); ++k) {
      EXPECT_DOUBLE_EQ(a->segments(i).waypoints(k).x(), b->segments(i).waypoints(k).x());
      EXPECT_DOUBLE_EQ(a->segments(i).waypoints(k).y(), b->segments(i).waypoints(k).y());
    }
  }
}

}  // namespace
}  // namespace flatland

// The whole headless pipeline on a synthetic world, in process.
#include "app/pipeline.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <future>
#include <map>
#include <optional>
#include <thread>

#include "evaluation/label_evaluation.h"
#include "mapping/map_file.h"
#include "odometry/trajectory_evaluation.h"
#include "test_data.h"

namespace flatland::app {
namespace {

struct Replay {
  double ate_m = 0;
  size_t duplicate_surfaces = 0;     // parallel pairs 1 to 5 cm apart
  size_t duplicates_within_3cm = 0;  // ... 1 to 3 cm apart
  size_t polygons = 0;
  nlohmann::json status;
};

Replay replay(const std::vector<std::string>& overrides) {
  auto config = loadAppConfig(flatland::testing::sourcePath("config/default.yaml"), overrides);
  EXPECT_TRUE(config.ok()) << config.status().message();
  config->source.worlds_dir = flatland::testing::sourcePath("config/worlds");
  metrics::Registry registry;
  Pipeline pipeline(*config, registry);
  EXPECT_TRUE(pipeline.open().ok());
  pipeline.start(/*realtime=*/false);
  pipeline.waitUntilDone();
  odometry::Trajectory estimate, truth;
  for (const auto& p : pipeline.trajectory()) estimate.push_back({p.timestamp_s, p.T_W_C});
  for (const auto& p : pipeline.groundTruth()) truth.push_back({p.timestamp_s, p.T_W_C});
  Replay r;
  r.ate_m = odometry::computeAte(estimate, truth, 0.001, odometry::Alignment::kSe3)->rmse_m;
  r.status = pipeline.statusJson();
  const std::string path = ::testing::TempDir() + "pipeline_test_" +
                           std::to_string(reinterpret_cast<uintptr_t>(&r)) + ".flmap";
  EXPECT_TRUE(pipeline.saveMap(path).ok());
  auto map = mapping::loadMap(path, config->mapping);
  EXPECT_TRUE(map.ok()) << map.status().message();
  r.duplicate_surfaces = evaluation::countDuplicateSurfaces(*map, 0.01, 0.05, 15 * M_PI / 180);
  r.duplicates_within_3cm = evaluation::countDuplicateSurfaces(*map, 0.01, 0.03, 15 * M_PI / 180);
  r.polygons = map->polygonCount();
  std::filesystem::remove(path);
  return r;
}

// The final map of a replay as fast as possible with these overrides, through the .flmap
// file --save-map writes; nullopt (and a test failure) if any step fails.
std::optional<mapping::PolygonMap> replayedMap(const std::vector<std::string>& overrides) {
  auto config = loadAppConfig(flatland::testing::sourcePath("config/default.yaml"), overrides);
  EXPECT_TRUE(config.ok()) << config.status().message();
  if (!config.ok()) return std::nullopt;
  metrics::Registry registry;
  Pipeline pipeline(*config, registry);
  EXPECT_TRUE(pipeline.open().ok());
  pipeline.start(/*realtime=*/false);
  pipeline.waitUntilDone();
  const std::string path = ::testing::TempDir() + "pipeline_test_replayed.flmap";
  EXPECT_TRUE(pipeline.saveMap(path).ok());
  auto map = mapping::loadMap(path, config->mapping);
  std::filesystem::remove(path);
  EXPECT_TRUE(map.ok()) << map.status().message();
  if (!map.ok()) return std::nullopt;
  return std::move(map).value();
}

// Odometry that drifts on synthetic:loop (RANSAC alone on 150 features, frame to frame).
// Measured: ATE 0.345 m without loop closure, 0.192 m with it (the correction can only spread
// the drift over the loop; most of it comes from two corners); the map re-posed after each
// closure has 37 duplicate surfaces (when corrections land varies) against 363 without.
TEST(PipelineTest, LoopClosureCorrectsTheTrajectoryAndTheMap) {
  const std::vector<std::string> drifting = {"source.uri=synthetic:loop", "odometry.icp_alpha=1",
                                             "odometry.max_features=150",
                                             "odometry.keyframe_min_inlier_fraction=1"};
  std::vector<std::string> without = drifting;
  without.push_back("loop_closure.enabled=false");
  auto closed = std::async(std::launch::async, [&] { return replay(drifting); });
  const Replay open = replay(without);
  const Replay with = closed.get();
  std::printf(
      "synthetic:loop ATE %.4f m without loop closure, %.4f m with; duplicate surfaces %zu "
      "without, %zu with (%s)\n",
      open.ate_m, with.ate_m, open.duplicate_surfaces, with.duplicate_surfaces,
      with.status["loop_closure"].dump().c_str());
  EXPECT_EQ(open.status["loop_closure"]["closures"], 0);
  EXPECT_GT(with.status["loop_closure"]["closures"].get<int>(), 0);
  EXPECT_LT(with.ate_m, 0.75 * open.ate_m);
  EXPECT_LE(with.duplicate_surfaces, 0.2 * open.duplicate_surfaces);
  EXPECT_EQ(with.status["loop_closure"]["keyframes"], with.status["map"]["keyframes"]);
}

// With the default visual odometry (and loop closure), the surfaces around synthetic:loop's
// start, seen again after its 32 m, merge into their first polygons: under 0.15 % of the map's
// polygons have a parallel twin 1 to 3 cm away, fewer than in the map from true poses (29 of
// 11533, 0.25 %, from the depth noise). Measured: 7 or 8 of about 10700 (when corrections land
// varies); the drifting odometry above, without loop closure, has 363 pairs 1 to 5 cm apart.
TEST(PipelineTest, WithVisualOdometryASurfaceSeenAgainAfterTheLoopMergesIntoItsFirst) {
  const Replay r = replay({"source.uri=synthetic:loop"});
  std::printf(
      "synthetic:loop, visual odometry: ATE %.4f m, %zu of %zu polygons with a twin 1-3 "
      "cm away (%s)\n",
      r.ate_m, r.duplicates_within_3cm, r.polygons, r.status["loop_closure"].dump().c_str());
  ASSERT_GT(r.polygons, 5000u);
  EXPECT_LT(static_cast<double>(r.duplicates_within_3cm), 0.0015 * static_cast<double>(r.polygons));
}

// 7-Scenes' ground truth lives in KinectFusion's frame, where gravity points along +0.90 y: the
// pipeline levels it with the recording's gravity-direction.txt and puts the floor under the
// first camera at z = 0, so that the kitchen's floor comes out as ground and its table tops as
// level (JFR 2009 section 5.4 on real data). Measured (500 frames, true poses, 36 keyframes): of
// the horizontal polygons within 5 cm of z = 0, 98 % of 1.48 m2 are ground; of those between
// 0.5 and 1.2 m, 100 % of 2.08 m2 are level (95 % with a 5 cm minimum stair rise: the rest
// were stairs). In KinectFusion's frame neither band held a horizontal polygon.
TEST(PipelineTest, SevenScenesFloorIsGroundAndItsTableTopsAreLevel) {
  FLATLAND_REQUIRE_DATA();
  const auto map = replayedMap(
      {"source.uri=7scenes:" + flatland::testing::dataPath("rgbd/7scenes-redkitchen-dev"),
       "odometry.pose_source=ground_truth", "loop_closure.enabled=false"});
  ASSERT_TRUE(map);
  // Horizontal polygons' area by label, on the floor and at table height.
  std::map<Label, double> floor_m2, tops_m2;
  double floor_total_m2 = 0, tops_total_m2 = 0;
  for (const auto& [key, cell] : map->cells()) {
    for (const auto& p : cell.polygons) {
      if (std::abs(p.polygon.plane().normal().z()) < std::cos(15 * M_PI / 180)) continue;
      const double z_m = p.polygon.centroid().z();
      if (std::abs(z_m) < 0.05) {
        floor_m2[p.label] += p.polygon.area();
        floor_total_m2 += p.polygon.area();
      } else if (z_m > 0.5 && z_m < 1.2) {
        tops_m2[p.label] += p.polygon.area();
        tops_total_m2 += p.polygon.area();
      }
    }
  }
  std::printf("7-Scenes: floor %.2f m2, %.1f %% ground; table tops %.2f m2, %.1f %% level\n",
              floor_total_m2, 100 * floor_m2[Label::kGround] / floor_total_m2, tops_total_m2,
              100 * tops_m2[Label::kLevel] / tops_total_m2);
  EXPECT_GE(floor_m2[Label::kGround], 1.0);
  EXPECT_GE(floor_m2[Label::kGround], 0.95 * floor_total_m2);
  EXPECT_GE(tops_m2[Label::kLevel], 1.5);
  EXPECT_GE(tops_m2[Label::kLevel], 0.9 * tops_total_m2);
}

// PCL's five Kinect views of an open-riser staircase (about 20 cm rise): a point cloud
// without images is mapped in the frame of its floor. From the tripod (0.85 m up) the two
// lowest treads show their tops, the ones above are seen edge-on, so each view holds one
// flight of two steps. Measured: rise 0.158-0.175 m, run 0.15-0.36 m; with 5 cm as the
// minimum rise, floor patches lifted by noise counted as steps (3-4, rise 0.09-0.12 m). A
// directory of clouds maps its first only (the others have no pose).
TEST(PipelineTest, PclStaircaseViewsAreOneFlightOfTwoSteps) {
  FLATLAND_REQUIRE_DATA();
  auto mapOf = [](const std::string& uri) { return replayedMap({"source.uri=pcd:" + uri}); };
  const std::string dir = flatland::testing::dataPath("clouds/pcl-stairs-pairwise");
  size_t first_polygons = 0;
  for (int capture = 1; capture <= 5; ++capture) {
    const auto map = mapOf(dir + "/capture000" + std::to_string(capture) + ".pcd");
    ASSERT_TRUE(map);
    if (capture == 1) first_polygons = map->polygonCount();
    ASSERT_EQ(map->stairs().size(), 1u) << "capture " << capture;
    const mapping::StairsFlight& flight = map->stairs()[0];
    std::printf("capture %d: %d steps, rise %.3f m, run %.3f m\n", capture, flight.steps,
                flight.rise_m, flight.run_m);
    EXPECT_EQ(flight.steps, 2) << "capture " << capture;
    EXPECT_GT(flight.rise_m, 0.14);
    EXPECT_LT(flight.rise_m, 0.22);
    EXPECT_GT(flight.run_m, 0.1);
    EXPECT_LT(flight.run_m, 0.45);
  }
  const auto all = mapOf(dir);
  ASSERT_TRUE(all);
  EXPECT_EQ(all->polygonCount(), first_polygons);
}

// Live pacing follows the recorded rate times source.playback_speed: a quarter speed takes at
// least four times the recording's 0.3 s (a lower bound no slow machine can break; ignoring
// the speed, the 10 frames take about 0.4 s).
TEST(PipelineTest, LivePacingFollowsThePlaybackSpeed) {
  auto config = loadAppConfig(flatland::testing::sourcePath("config/default.yaml"),
                              {"source.uri=synthetic:flat", "source.max_frames=10",
                               "source.playback_speed=0.25", "loop_closure.enabled=false"});
  ASSERT_TRUE(config.ok()) << config.status().message();
  config->source.worlds_dir = flatland::testing::sourcePath("config/worlds");
  metrics::Registry registry;
  Pipeline pipeline(*config, registry);
  ASSERT_TRUE(pipeline.open().ok());
  const auto start = std::chrono::steady_clock::now();
  pipeline.start(/*realtime=*/true);
  pipeline.waitUntilDone();
  const double elapsed_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_EQ(pipeline.statusJson()["source"]["playback_speed"], 0.25);
  EXPECT_GE(elapsed_s, 4 * 9 / 30.0);  // 9 frame intervals at 30 Hz, at a quarter speed
}

// Loop closure runs beside the mapper, never on its critical path: live, three laps of
// synthetic:loop, the first loop closure holds the loop-closure thread until the frontend has
// gated 15 more keyframes (seconds, where an optimisation takes 10 ms in bench_odometry), and
// the mapper must map them meanwhile. Were the mapper waiting for loop closure, it would map
// none of them; were the frontend waiting, the hold would never end.
TEST(PipelineTest, TheMapperKeepsItsKeyframeRateWhileLoopClosureIsBusy) {
  // Three laps, so that the first closure leaves time for the hold before the source ends,
  // even on a busy machine.
  const std::filesystem::path worlds = ::testing::TempDir() + "pipeline_test_worlds";
  std::filesystem::create_directories(worlds);
  {
    std::ifstream in(flatland::testing::sourcePath("config/worlds/loop.yaml"));
    std::string yaml((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const std::string closed = "  closed: true\n";
    ASSERT_NE(yaml.find(closed), std::string::npos);
    yaml.replace(yaml.find(closed), closed.size(), closed + "  laps: 3\n");
    std::ofstream(worlds / "loop.yaml") << yaml;
  }
  // At the mapper's priority: tests running beside this one would otherwise starve the loop
  // closer until the source ends, and no loop would close.
  auto config = loadAppConfig(flatland::testing::sourcePath("config/default.yaml"),
                              {"source.uri=synthetic:loop", "loop_closure.thread_nice=0"});
  ASSERT_TRUE(config.ok()) << config.status().message();
  config->source.worlds_dir = worlds.string();
  metrics::Registry registry;
  Pipeline pipeline(*config, registry);
  ASSERT_TRUE(pipeline.open().ok());
  struct Counts {
    int64_t gated, mapped;
  };
  auto counts = [&pipeline] {
    const nlohmann::json status = pipeline.statusJson();
    return Counts{status["map"]["keyframes_gated"].get<int64_t>(),
                  status["map"]["keyframes"].get<int64_t>()};
  };
  std::optional<Counts> before, after;
  constexpr int64_t kHeldKeyframes = 15;
  std::promise<void> held;
  Pipeline::Listeners listeners;
  listeners.loop_closure = [&](const std::vector<odometry::LoopClosure>&) {
    if (before) return;
    before = counts();
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
    while (counts().gated < before->gated + kHeldKeyframes &&
           std::chrono::steady_clock::now() < deadline)
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    after = counts();
    held.set_value();
  };
  pipeline.setListeners(std::move(listeners));
  pipeline.start(/*realtime=*/true);
  held.get_future().wait_for(std::chrono::seconds(120));
  pipeline.stop();
  ASSERT_TRUE(before && after) << "no loop closed";
  const int64_t gated = after->gated - before->gated, mapped = after->mapped - before->mapped;
  std::printf(
      "before the first loop closure: %lld keyframes gated, %lld mapped; while it held loop "
      "closure: %lld gated, %lld mapped\n",
      static_cast<long long>(before->gated), static_cast<long long>(before->mapped),
      static_cast<long long>(gated), static_cast<long long>(mapped));
  // The frontend goes on gating (the loop-closure queue drops its oldest keyframe), and the
  // mapper maps what it gates (but the one it may be mapping as the hold ends).
  EXPECT_GE(gated, kHeldKeyframes) << "the frontend waits for loop closure";
  EXPECT_GE(mapped + 1, 0.9 * static_cast<double>(gated));
  EXPECT_GT(registry.counter("map_reposes", "").value(), 0)
      << "the correction never reached the map";
  std::filesystem::remove_all(worlds);
}

}  // namespace
}  // namespace flatland::app

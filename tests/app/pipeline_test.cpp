// The whole headless pipeline on a synthetic world, in process.
#include "app/pipeline.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <future>

#include "mapping/label_evaluation.h"
#include "mapping/map_file.h"
#include "odometry/trajectory_evaluation.h"
#include "test_data.h"

namespace flatland::app {
namespace {

struct Replay {
  double ate_m = 0;
  size_t duplicate_surfaces = 0;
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
  r.duplicate_surfaces = mapping::countDuplicateSurfaces(*map, 0.01, 0.05, 15 * M_PI / 180);
  std::filesystem::remove(path);
  return r;
}

// Odometry that drifts on synthetic:loop (RANSAC alone on 150 features: 0.36 m ATE over the
// 32 m loop). Measured: ATE 0.355 m without loop closure, 0.218 m with it (the correction can
// only spread the drift over the loop; most of it comes from two corners); the map re-posed
// after each closure has 34 to 39 duplicate surfaces (when corrections land varies) against
// 533 without.
TEST(PipelineTest, LoopClosureCorrectsTheTrajectoryAndTheMap) {
  const std::vector<std::string> drifting = {"source.uri=synthetic:loop", "odometry.icp_alpha=1",
                                             "odometry.max_features=150"};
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

}  // namespace
}  // namespace flatland::app

// Crash-safe persistence end to end: a real flatland-server replaying synthetic:two_level with
// a state folder is killed with SIGKILL at random moments, several times, and restarted with
// the same folder. Each restart must restore at least the map version the killed process had
// acknowledged (logged once its record was fsynced) and resume the replay; the map of the run
// that finishes must equal the map of a replay that was never interrupted.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <regex>
#include <thread>

#include "map_compare.h"
#include "mapping/map_file.h"
#include "server_process.h"

namespace flatland {
namespace {

namespace fs = std::filesystem;

// flatland-server --headless on the first 300 frames of two_level, with true poses unless
// `pose_source` says otherwise.
pid_t startServer(std::vector<std::string> extra, const fs::path& log,
                  const std::string& pose_source = "ground_truth") {
  std::vector<std::string> args = {"--headless",
                                   "--max-frames",
                                   "300",
                                   "--set",
                                   "source.uri=synthetic:two_level",
                                   "--set",
                                   "odometry.pose_source=" + pose_source,
                                   "--set",
                                   "logging.level=debug",
                                   "--set",
                                   "persistence.snapshot_every_keyframes=4"};
  args.insert(args.end(), extra.begin(), extra.end());
  return flatland::testing::spawnServer(args, log.string());
}

int waitExit(pid_t pid) {
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::string readAll(const fs::path& path) {
  std::ifstream in(path);
  return std::string((std::istreambuf_iterator<char>(in)), {});
}

// The last number that `pattern`'s group 1 matched in the log, or -1.
int64_t lastMatch(const std::string& log, const std::regex& pattern) {
  int64_t last = -1;
  for (auto it = std::sregex_iterator(log.begin(), log.end(), pattern);
       it != std::sregex_iterator(); ++it)
    last = std::stoll((*it)[1]);
  return last;
}

TEST(PersistenceTest, KillNineAtRandomMomentsLosesNothingAndTheReplayResumes) {
  const fs::path dir = fs::path(FLATLAND_BINARY_DIR) / "persistence_test";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const fs::path state = dir / "state", reference = dir / "reference.flmap",
                 resumed = dir / "resumed.flmap";
  ASSERT_EQ(waitExit(startServer({"--save-map", reference.string()}, dir / "reference.log")), 0);

  const std::regex acknowledged(R"(map version (\d+) persisted)");
  const std::regex restored(R"(state folder .*: map version (\d+) restored)");
  // The kill moments are random; FLATLAND_TEST_SEED replays a run's.
  const char* seed_text = std::getenv("FLATLAND_TEST_SEED");
  const unsigned seed =
      seed_text ? static_cast<unsigned>(std::stoul(seed_text)) : std::random_device{}();
  std::printf("seed %u (FLATLAND_TEST_SEED=%u replays these kill moments)\n", seed, seed);
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> delay_ms(300, 3000);
  int64_t acked = 0;
  int kills = 0;
  for (int run = 0; run < 4; ++run) {
    const fs::path log = dir / ("run" + std::to_string(run) + ".log");
    const pid_t pid = startServer({"--state-dir", state.string()}, log);
    const int delay = delay_ms(rng);
    std::this_thread::sleep_for(std::chrono::milliseconds(delay));
    kills += kill(pid, SIGKILL) == 0 ? 1 : 0;
    waitExit(pid);
    const std::string text = readAll(log);
    const int64_t restored_version = lastMatch(text, restored);
    std::printf("run %d: killed after %d ms, restored map version %lld, acknowledged %lld\n", run,
                delay, static_cast<long long>(restored_version),
                static_cast<long long>(lastMatch(text, acknowledged)));
    if (restored_version >= 0) {
      EXPECT_GE(restored_version, acked) << "a restart lost acknowledged keyframes";
    }
    acked = std::max(acked, lastMatch(text, acknowledged));
  }
  EXPECT_GE(kills, 3) << "the replays ended before they could be killed";
  const fs::path last_log = dir / "last.log";
  ASSERT_EQ(waitExit(startServer({"--state-dir", state.string(), "--save-map", resumed.string()},
                                 last_log)),
            0);
  const std::string text = readAll(last_log);
  EXPECT_GE(lastMatch(text, restored), acked);
  EXPECT_NE(text.find("resuming the replay at frame"), std::string::npos);

  const mapping::MappingConfig config;
  auto expected = mapping::loadMap(reference.string(), config);
  auto actual = mapping::loadMap(resumed.string(), config);
  ASSERT_TRUE(expected.ok() && actual.ok());
  EXPECT_GT(expected->polygonCount(), 500u);
  flatland::testing::expectSameMap(*expected, *actual);
  fs::remove_all(dir);
}

// With visual odometry, what a resume guarantees (docs/development.md, "The state folder"):
// no acknowledged version is lost, and tracking restarts from the last persisted keyframe's
// pose without the frames before it, so the finished map is close to an unbroken run's (within
// 1 % of its cells and polygons), not equal to it. Killed once after 10 persisted versions.
TEST(PersistenceTest, WithVisualOdometryAResumedMapIsWithinOnePercentOfAnUnbrokenOne) {
  const fs::path dir = fs::path(FLATLAND_BINARY_DIR) / "persistence_vo_test";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const fs::path state = dir / "state", reference = dir / "reference.flmap",
                 resumed = dir / "resumed.flmap", killed_log = dir / "killed.log";
  ASSERT_EQ(
      waitExit(startServer({"--save-map", reference.string()}, dir / "reference.log", "visual")),
      0);
  const std::regex acknowledged(R"(map version (\d+) persisted)");
  const pid_t pid = startServer({"--state-dir", state.string()}, killed_log, "visual");
  int64_t acked = -1;
  for (const auto deadline = std::chrono::steady_clock::now() + std::chrono::minutes(5);
       acked < 10 && std::chrono::steady_clock::now() < deadline;) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    acked = lastMatch(readAll(killed_log), acknowledged);
  }
  ASSERT_GE(acked, 10) << readAll(killed_log);
  ASSERT_EQ(kill(pid, SIGKILL), 0);
  waitExit(pid);
  acked = lastMatch(readAll(killed_log), acknowledged);
  const fs::path last_log = dir / "last.log";
  ASSERT_EQ(waitExit(startServer({"--state-dir", state.string(), "--save-map", resumed.string()},
                                 last_log, "visual")),
            0);
  const std::regex restored(R"(state folder .*: map version (\d+) restored)");
  EXPECT_GE(lastMatch(readAll(last_log), restored), acked) << "an acknowledged version was lost";

  const mapping::MappingConfig config;
  auto expected = mapping::loadMap(reference.string(), config);
  auto actual = mapping::loadMap(resumed.string(), config);
  ASSERT_TRUE(expected.ok() && actual.ok());
  const auto near = [](double a, double b) { return std::abs(a - b) <= 0.01 * b; };
  std::printf("unbroken: %zu cells, %zu polygons; resumed: %zu cells, %zu polygons\n",
              expected->cells().size(), expected->polygonCount(), actual->cells().size(),
              actual->polygonCount());
  EXPECT_GT(expected->polygonCount(), 500u);
  EXPECT_TRUE(near(actual->cells().size(), expected->cells().size()));
  EXPECT_TRUE(near(actual->polygonCount(), expected->polygonCount()));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace flatland

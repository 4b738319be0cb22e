// Runs the real flatland-server as a process (as ./flatland demo does), talks to it over
// loopback, and stops it with SIGTERM.
#include "server_process.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <string>

#include "http_test_client.h"

namespace {
using flatland::testing::ServerProcess;
namespace beast = boost::beast;
namespace http = beast::http;

std::string get(int port, const std::string& target) {
  return flatland::testing::httpRequest(port, http::verb::get, target).body();
}

std::pair<int, std::string> post(int port, const std::string& target, const std::string& body) {
  const auto res = flatland::testing::httpRequest(port, http::verb::post, target, body);
  return {res.result_int(), res.body()};
}

TEST(ServerProcessTest, ServesStatusWhileReplayingAndStopsOnSigterm) {
  ServerProcess server("two_level", 40);
  ASSERT_GT(server.port(), 0) << "the server did not start";
  // 40 frames at the world's 30 Hz: within a few seconds all are processed, and the server
  // keeps serving after its source has ended.
  EXPECT_EQ(server.waitForFrames(40, /*count_dropped=*/true), 40);
  EXPECT_NE(get(server.port(), "/metrics").find("flatland_frames_read_total 40"),
            std::string::npos);
  // The threads that serve are named (top -H, gdb; bench_load adds up CPU time by name).
  std::set<std::string> names;
  const std::string tasks = "/proc/" + std::to_string(server.pid()) + "/task";
  for (const auto& task : std::filesystem::directory_iterator(tasks)) {
    std::ifstream comm(task.path() / "comm");
    std::string name;
    if (std::getline(comm, name)) names.insert(name);
  }
  EXPECT_TRUE(names.count("fl-network")) << "the network thread is not named";
  EXPECT_TRUE(names.count("fl-planner")) << "the planner thread is not named";
  EXPECT_EQ(server.stop(), 0);
}

// POST /api/v1/plan on the map of the flat world, from the robot's own pose.
TEST(ServerProcessTest, PlansThroughTheRestApi) {
  ServerProcess server("flat", 120);
  ASSERT_GT(server.port(), 0) << "the server did not start";
  ASSERT_EQ(server.waitForFrames(120, /*count_dropped=*/true), 120);
  // The robot ended its 120 frames near x = 1.9 m, facing +x.
  auto [code, body] = post(server.port(), "/api/v1/plan", R"({"goal": [4, 0, 0]})");
  ASSERT_EQ(code, 200) << body;
  const auto plan = nlohmann::json::parse(body);
  EXPECT_TRUE(plan["reached_goal"].get<bool>());
  ASSERT_FALSE(plan["segments"].empty());
  const auto& last = plan["segments"].back()["waypoints"].back();
  EXPECT_NEAR(last[0].get<double>(), 4, 0.2);
  EXPECT_NEAR(last[1].get<double>(), 0, 0.2);
  for (const auto& segment : plan["segments"]) EXPECT_EQ(segment["terrain"], "ground");
  // Bad requests are named and answered; the server keeps serving.
  std::tie(code, body) = post(server.port(), "/api/v1/plan", "{not json");
  EXPECT_EQ(code, 400);
  EXPECT_NE(body.find("not valid JSON"), std::string::npos);
  std::tie(code, body) = post(server.port(), "/api/v1/plan", R"({"goal": [4, 0]})");
  EXPECT_EQ(code, 400);
  EXPECT_NE(body.find("'goal'"), std::string::npos);
  std::tie(code, body) =
      post(server.port(), "/api/v1/plan", R"({"goal": [4, 0, 0], "aggressiveness": 3})");
  EXPECT_EQ(code, 400);
  EXPECT_NE(body.find("aggressiveness"), std::string::npos);
  std::tie(code, body) =
      post(server.port(), "/api/v1/plan",
           R"({"goal": [4, 0, 0], "start": {"x": 90, "y": 0, "z": 0, "theta": 0}})");
  EXPECT_EQ(code, 422);
  EXPECT_NE(body.find("start"), std::string::npos);
  // A goal a few metres past the mapped terrain (about x = 5 m after 120 frames): the best
  // partial plan towards it; one far outside: refused at once, named.
  std::tie(code, body) = post(server.port(), "/api/v1/plan", R"({"goal": [8.5, 0, 0]})");
  ASSERT_EQ(code, 200) << body;
  EXPECT_FALSE(nlohmann::json::parse(body)["reached_goal"].get<bool>());
  std::tie(code, body) = post(server.port(), "/api/v1/plan", R"({"goal": [60, 0, 0]})");
  EXPECT_EQ(code, 422) << body;
  EXPECT_NE(body.find("(60, 0, 0) is"), std::string::npos) << body;
  EXPECT_NE(get(server.port(), "/metrics").find("flatland_plans_total"), std::string::npos);
  EXPECT_EQ(server.stop(), 0);
}

// Output files that cannot be written are refused before the replay starts, naming the flag.
TEST(ServerProcessTest, UnwritableOutputsAreRefusedAtStart) {
  const std::string log = std::string(FLATLAND_BINARY_DIR) + "/server_unwritable_outputs.log";
  for (const char* flag : {"--save-map", "--trajectory", "--report"}) {
    const pid_t pid = flatland::testing::spawnServer(
        {"--headless", "--source", "synthetic:two_level", flag, "/nonexistent-folder/out"}, log);
    int status = 0;
    waitpid(pid, &status, 0);
    ASSERT_TRUE(WIFEXITED(status));
    EXPECT_EQ(WEXITSTATUS(status), 2) << flag;
    std::ifstream in(log);
    const std::string text((std::istreambuf_iterator<char>(in)), {});
    EXPECT_NE(text.find(std::string(flag) + " /nonexistent-folder/out: cannot create"),
              std::string::npos)
        << text;
    EXPECT_EQ(text.find("frames"), std::string::npos) << "nothing was replayed: " << text;
  }
}

// --source none serves a stored map alone: nothing is replayed on top of it.
TEST(ServerProcessTest, SourceNoneServesAStoredMapAlone) {
  const std::string map = std::string(FLATLAND_BINARY_DIR) + "/source_none.flmap";
  std::filesystem::remove(map);
  {
    const std::string log = std::string(FLATLAND_BINARY_DIR) + "/server_source_none_save.log";
    const pid_t pid = flatland::testing::spawnServer(
        {"--headless", "--source", "synthetic:flat", "--max-frames", "30", "--set",
         "odometry.pose_source=ground_truth", "--save-map", map},
        log);
    int status = 0;
    waitpid(pid, &status, 0);
    ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0);
  }
  ServerProcess server("flat", 0, {"--source", "none", "--load-map", map});
  ASSERT_GT(server.port(), 0) << "the server did not start";
  const auto status = nlohmann::json::parse(get(server.port(), "/api/v1/status"));
  EXPECT_EQ(status["frames_processed"].get<int64_t>(), 0) << status.dump();
  EXPECT_GT(status["map"]["polygons"].get<int64_t>(), 0) << status.dump();
  // No robot pose: a plan gives its start.
  auto [code, body] =
      post(server.port(), "/api/v1/plan",
           R"({"goal": [2.5, 0, 0], "start": {"x": 1, "y": 0, "z": 0, "theta": 0}})");
  EXPECT_EQ(code, 200) << body;
  EXPECT_EQ(server.stop(), 0);
  std::filesystem::remove(map);
}

// A state folder made from one source is refused under another, before anything is mapped.
TEST(ServerProcessTest, AStateFolderOfAnotherSourceIsRefused) {
  const std::string dir = std::string(FLATLAND_BINARY_DIR) + "/state_of_another_source";
  std::filesystem::remove_all(dir);
  auto run = [&](const std::string& world, const std::string& log) {
    const pid_t pid = flatland::testing::spawnServer(
        {"--headless", "--source", "synthetic:" + world, "--max-frames", "5", "--state-dir", dir},
        log);
    int status = 0;
    waitpid(pid, &status, 0);
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  };
  const std::string log = std::string(FLATLAND_BINARY_DIR) + "/server_state_other_source.log";
  ASSERT_EQ(run("two_level", log), 0);
  EXPECT_EQ(run("flat", log), 1);
  std::ifstream in(log);
  const std::string text((std::istreambuf_iterator<char>(in)), {});
  EXPECT_NE(text.find("holds a map made from source synthetic:two_level"), std::string::npos)
      << text;
  EXPECT_EQ(text.find("resuming"), std::string::npos) << text;
  std::filesystem::remove_all(dir);
}

}  // namespace

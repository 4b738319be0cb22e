// Runs the real flatland-server as a process (as ./flatland demo does), talks to it over
// loopback, and stops it with SIGTERM.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <thread>

#include "http_test_client.h"

namespace {
namespace beast = boost::beast;
namespace http = beast::http;

std::string get(int port, const std::string& target) {
  return flatland::testing::httpRequest(port, http::verb::get, target).body();
}

std::pair<int, std::string> post(int port, const std::string& target, const std::string& body) {
  const auto res = flatland::testing::httpRequest(port, http::verb::post, target, body);
  return {res.result_int(), res.body()};
}

// flatland-server on a synthetic world, serving on a free port; stopped with SIGTERM.
class ServerProcess {
 public:
  ServerProcess(const std::string& world, int max_frames) {
    log_ = std::string(FLATLAND_BINARY_DIR) + "/server_process_test_" + world + ".log";
    pid_ = fork();
    if (pid_ == 0) {
      const int fd = ::open(log_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      dup2(fd, 2);
      const std::string server = std::string(FLATLAND_BINARY_DIR) + "/bin/flatland-server";
      const std::string root = FLATLAND_SOURCE_DIR;
      const std::string config = root + "/config/default.yaml";
      const std::string worlds = "source.worlds_dir=" + root + "/config/worlds";
      const std::string robot = "planning.robot_profile=" + root + "/config/robots/rhex.yaml";
      const std::string source = "source.uri=synthetic:" + world;
      const std::string frames = std::to_string(max_frames);
      execl(server.c_str(), server.c_str(), "--config", config.c_str(), "--set", "service.port=0",
            "--set", worlds.c_str(), "--set", robot.c_str(), "--set", source.c_str(),
            "--max-frames", frames.c_str(), nullptr);
      _exit(127);
    }
    // The port is in the log line "serving on http://127.0.0.1:PORT/".
    const std::regex serving(R"(serving on http://127\.0\.0\.1:(\d+)/)");
    for (int i = 0; i < 200 && port_ == 0; ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
      std::ifstream in(log_);
      std::string text((std::istreambuf_iterator<char>(in)), {});
      std::smatch m;
      if (std::regex_search(text, m, serving)) port_ = std::stoi(m[1]);
    }
  }
  ~ServerProcess() {
    if (pid_ > 0 && !stopped_) stop();
  }
  int port() const { return port_; }
  // Waits (generously: sanitizer builds are slow) until `frames` frames are processed, or
  // processed and dropped when `count_dropped` (a live source drops under load).
  int64_t waitForFrames(int64_t frames, bool count_dropped = false) const {
    int64_t done = 0;
    for (int i = 0; i < 300 && done < frames; ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
      const auto status = nlohmann::json::parse(get(port_, "/api/v1/status"));
      done = status["frames_processed"].get<int64_t>() +
             (count_dropped ? status["frames_dropped"].get<int64_t>() : 0);
    }
    return done;
  }
  // SIGTERM; the exit status.
  int stop() {
    stopped_ = true;
    kill(pid_, SIGTERM);
    int status = 0;
    waitpid(pid_, &status, 0);
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }

 private:
  std::string log_;
  pid_t pid_ = -1;
  int port_ = 0;
  bool stopped_ = false;
};

TEST(ServerProcessTest, ServesStatusWhileReplayingAndStopsOnSigterm) {
  ServerProcess server("two_level", 40);
  ASSERT_GT(server.port(), 0) << "the server did not start";
  // 40 frames at the world's 30 Hz: within a few seconds all are processed, and the server
  // keeps serving after its source has ended.
  EXPECT_EQ(server.waitForFrames(40, /*count_dropped=*/true), 40);
  EXPECT_NE(get(server.port(), "/metrics").find("flatland_frames_read_total 40"),
            std::string::npos);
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
  // A goal far off the map: the best partial plan towards it.
  std::tie(code, body) = post(server.port(), "/api/v1/plan", R"({"goal": [60, 0, 0]})");
  ASSERT_EQ(code, 200) << body;
  EXPECT_FALSE(nlohmann::json::parse(body)["reached_goal"].get<bool>());
  EXPECT_NE(get(server.port(), "/metrics").find("flatland_plans_total"), std::string::npos);
  EXPECT_EQ(server.stop(), 0);
}

}  // namespace

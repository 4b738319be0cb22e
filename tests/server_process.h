// The real flatland-server as a child process, for tests that talk to it over loopback (as a
// browser or flatland-cli would) and stop it with SIGTERM.
#pragma once

#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <string>
#include <thread>
#include <vector>

#include "http_test_client.h"

namespace flatland::testing {

// Starts this build's flatland-server with config/default.yaml, the source tree's worlds and
// `args`, its stderr into `log`; the child's pid.
inline pid_t spawnServer(std::vector<std::string> args, const std::string& log) {
  const pid_t pid = fork();
  if (pid != 0) return pid;
  // The server dies with the test: a test that aborts (a failed check, a sanitizer report)
  // leaves no server behind holding ctest's output pipe open.
  prctl(PR_SET_PDEATHSIG, SIGKILL);
  const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  dup2(fd, 2);
  const std::string server = std::string(FLATLAND_BINARY_DIR) + "/bin/flatland-server";
  const std::string root = FLATLAND_SOURCE_DIR;
  args.insert(args.begin(), {server, "--config", root + "/config/default.yaml", "--set",
                             "source.worlds_dir=" + root + "/config/worlds"});
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  execv(server.c_str(), argv.data());
  _exit(127);
}

// flatland-server on a synthetic world, serving on a free port; stopped with SIGTERM.
class ServerProcess {
 public:
  // `extra`: more command-line arguments ("--set", "key=value", "--save-map", FILE, ...);
  // the log is server_NAME.log, NAME the running test's unless given.
  ServerProcess(const std::string& world, int max_frames, std::vector<std::string> extra = {},
                std::string name = "") {
    if (name.empty()) name = ::testing::UnitTest::GetInstance()->current_test_info()->name();
    log_ = std::string(FLATLAND_BINARY_DIR) + "/server_" + name + ".log";
    for (const std::string& arg : extra) {
      if (arg.starts_with("service.view_token=")) token_ = arg.substr(19);
      if (arg.starts_with("service.tls_cert_file=")) secure_ = true;
    }
    const std::string root = FLATLAND_SOURCE_DIR;
    std::vector<std::string> args = {
        "--set",        "service.port=0",
        "--set",        "planning.robot_profile=" + root + "/config/robots/rhex.yaml",
        "--set",        "source.uri=synthetic:" + world,
        "--max-frames", std::to_string(max_frames)};
    args.insert(args.end(), extra.begin(), extra.end());
    pid_ = spawnServer(args, log_);
    // The port is in the log line "serving on http://127.0.0.1:PORT/" (https with TLS).
    const std::regex serving(R"(serving on https?://127\.0\.0\.1:(\d+)/)");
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
  pid_t pid() const { return pid_; }
  std::string wsUrl() const {
    return (secure_ ? "wss" : "ws") + std::string("://127.0.0.1:") + std::to_string(port_) + "/ws";
  }
  // GET `path` with the server's view token, if it has one; the body (plain HTTP only).
  std::string get(const std::string& path) const {
    const std::string target = token_.empty() ? path : path + "?token=" + token_;
    return httpRequest(port_, boost::beast::http::verb::get, target).body();
  }
  // Waits (up to 2 minutes: sanitizer builds are slow) until `frames` frames are processed, or
  // processed and dropped when `count_dropped` (a live source drops under load).
  int64_t waitForFrames(int64_t frames, bool count_dropped = false) const {
    int64_t done = 0;
    for (int i = 0; i < 1200 && done < frames; ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
      const auto status = nlohmann::json::parse(get("/api/v1/status"));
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
  std::string token_;
  bool secure_ = false;  // it serves TLS
  pid_t pid_ = -1;
  int port_ = 0;
  bool stopped_ = false;
};

}  // namespace flatland::testing

// The relay tier's processes for tests and benchmarks: Debian's nats-server with JetStream,
// and this build's flatland-relay, each on a free loopback port.
#pragma once

#include <chrono>
#include <nlohmann/json.hpp>
#include <regex>
#include <string>
#include <thread>
#include <vector>

#include "child_process.h"
#include "http_test_client.h"

namespace flatland::testing {

// nats-server with JetStream on loopback, storing under `store_dir`; port 0: a free one.
class NatsServer {
 public:
  NatsServer(const std::string& store_dir, int port, const std::string& name)
      : process_({"nats-server", "-js", "-a", "127.0.0.1", "-p", port ? std::to_string(port) : "-1",
                  "-sd", store_dir},
                 std::string(FLATLAND_BINARY_DIR) + "/nats_" + name + ".log") {
    const auto found =
        process_.waitForLog(std::regex(R"(Listening for client connections on 127\.0\.0\.1:(\d+))"),
                            std::chrono::seconds(20));
    port_ = found ? std::stoi(*found) : 0;
  }
  int port() const { return port_; }
  std::string url() const { return "nats://127.0.0.1:" + std::to_string(port_); }
  void stop() { process_.stop(); }

 private:
  ChildProcess process_;
  int port_ = 0;
};

// flatland-relay serving robot `robot` from `nats_url` on a free loopback port.
class RelayProcess {
 public:
  // `extra`: more arguments ("--set", "key=value", ...).
  RelayProcess(const std::string& nats_url, const std::string& robot, const std::string& name,
               std::vector<std::string> extra = {})
      : process_(arguments(nats_url, robot, std::move(extra)),
                 std::string(FLATLAND_BINARY_DIR) + "/relay_" + name + ".log") {
    const auto found = process_.waitForLog(std::regex(R"(serving on http://127\.0\.0\.1:(\d+)/)"),
                                           std::chrono::seconds(60));
    port_ = found ? std::stoi(*found) : 0;
  }
  int port() const { return port_; }
  // `robot`: which of the relay's robots (empty: its first).
  std::string wsUrl(const std::string& robot = "") const {
    return "ws://127.0.0.1:" + std::to_string(port_) + "/ws" + query(robot);
  }
  nlohmann::json status(const std::string& robot = "") const {
    return nlohmann::json::parse(
        httpRequest(port_, boost::beast::http::verb::get, "/api/v1/status" + query(robot)).body());
  }
  // Waits until the relay holds map version `version` (or a newer one) of `robot`; the version
  // it holds.
  uint64_t waitForVersion(uint64_t version, const std::string& robot = "") const {
    uint64_t held = 0;
    for (const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
         held < version && std::chrono::steady_clock::now() < deadline;) {
      held = status(robot)["robot"]["map_version"].get<uint64_t>();
      if (held < version) std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    return held;
  }
  void stop(int signal = SIGTERM) { process_.stop(signal); }
  pid_t pid() const { return process_.pid(); }

 private:
  static std::string query(const std::string& robot) {
    return robot.empty() ? "" : "?robot=" + robot;
  }
  static std::vector<std::string> arguments(const std::string& nats_url, const std::string& robot,
                                            std::vector<std::string> extra) {
    std::vector<std::string> args = {std::string(FLATLAND_BINARY_DIR) + "/bin/flatland-relay",
                                     "--config",
                                     std::string(FLATLAND_SOURCE_DIR) + "/config/default.yaml",
                                     "--nats",
                                     nats_url,
                                     "--robot",
                                     robot,
                                     "--listen",
                                     "127.0.0.1:0"};
    args.insert(args.end(), extra.begin(), extra.end());
    return args;
  }

  ChildProcess process_;
  int port_ = 0;
};

}  // namespace flatland::testing

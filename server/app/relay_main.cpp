// flatland-relay: serves robots' maps to browsers and clients from NATS JetStream, not from
// the robots (docs/protocol.md, "Relay"): the same /ws protocol (flatland.v1), budgets,
// nearest-first order and resume from a version, plan requests and teleop commands (passed on
// to the robot's server, whose control lease decides), and the UI; as many relays as wanted,
// none holding state of its own. Each robot's flatland-server publishes with relay.nats_url
// and relay.robot_id; a viewer picks a robot with ?robot=NAME (none: the first --robot).
//   flatland-relay [--nats nats://127.0.0.1:4222] [--robot NAME]... [--listen ADDR:PORT]
//                  [--config FILE] [--set section.key=value ...]

#include <signal.h>

// clang-format off
#include <utility>  // before Boost.Asio: its awaitable.hpp uses std::exchange without it
// clang-format on
#include <algorithm>
#include <boost/asio/post.hpp>
#include <boost/asio/thread_pool.hpp>
#include <boost/program_options.hpp>
#include <cmath>
#include <iostream>
#include <memory>
#include <vector>

#include "app/app_config.h"
#include "app/flatland_home.h"
#include "app/version.h"
#include "core/log.h"
#include "core/metrics.h"
#include "core/random_hex.h"
#include "relay/nats_client.h"
#include "relay/plan_job.h"
#include "relay/relayed_robot.h"
#include "relay/teleop_forwarder.h"
#include "service/http_server.h"

namespace {

namespace po = boost::program_options;
using namespace flatland;
constexpr int kExitUsage = 2, kExitRuntime = 1;
constexpr int64_t kPlanTimeoutMs = 10000;  // the robot's server queues and plans meanwhile

struct Options {
  std::string nats_url, listen;
  std::vector<std::string> robots;
  std::string config_path = "config/default.yaml";
  std::vector<std::string> overrides;
};

// "ADDR:PORT" into the service's address and port; InvalidArgument when it is not one.
Status applyListen(const std::string& listen, service::ServiceConfig& service) {
  const size_t colon = listen.rfind(':');
  int port = -1;
  if (colon != std::string::npos && colon > 0) {
    try {
      size_t used = 0;
      port = std::stoi(listen.substr(colon + 1), &used);
      if (used != listen.size() - colon - 1) port = -1;
    } catch (const std::exception&) {
      port = -1;
    }
  }
  if (port < 0 || port > 65535)
    return invalidArgument("--listen " + listen + ": expected ADDR:PORT, such as 0.0.0.0:8081");
  service.bind_address = listen.substr(0, colon);
  service.port = port;
  return okStatus();
}

// The robot state's pose as the planner's estimate (for nearest-first streaming).
std::optional<planning::RobotEstimate> estimateOf(const std::optional<v1::RobotState>& state) {
  if (!state || state->tracking() != "ok") return std::nullopt;
  const v1::PoseMsg& pose = state->t_w_b();
  planning::RobotEstimate estimate;
  estimate.state.position_W = {pose.translation().x(), pose.translation().y(),
                               pose.translation().z()};
  estimate.state.theta_rad = 2 * std::atan2(pose.rotation().z(), pose.rotation().w());
  estimate.stamp_s = state->stamp_s();
  return estimate;
}

// What the relay's service serves of `robot`: its map, state and camera from NATS, plans
// and teleop commands passed on to its server.
service::Backend relayBackend(relay::RelayedRobot& robot, relay::NatsClient& client,
                              const app::AppConfig& config, boost::asio::thread_pool& plan_workers,
                              relay::TeleopForwarder& teleop) {
  service::Backend backend;
  backend.server_version = app::kVersion;
  backend.status = [&robot, &client, &config] {
    return nlohmann::json{
        {"relay", {{"nats_url", config.relay.nats_url}, {"connected", client.connected()}}},
        {"robot", robot.statusJson()}};
  };
  backend.robot = [&robot] { return estimateOf(robot.state()); };
  backend.plan = [&plan_workers, &client, &robot](const planning::PlanRequest& request,
                                                  service::Backend::PlanDone done) {
    boost::asio::post(
        plan_workers, [&client, &robot, job = relay::planJobOf(request), done = std::move(done)] {
          auto reply = client.request(relay::planSubject(robot.id()), job.SerializeAsString(),
                                      kPlanTimeoutMs);
          if (!reply.ok())
            return done(unavailable("the robot's server did not answer the plan request: " +
                                    reply.status().message()));
          nats::v1::PlanReply parsed;
          if (!parsed.ParseFromString(*reply))
            return done(internalError("the robot's server answered the plan with no PlanReply"));
          done(relay::planOutcomeOf(parsed));
        });
    return okStatus();
  };
  backend.default_aggressiveness = config.planning.default_aggressiveness;
  backend.streamer = &robot.map();
  backend.relayed_state = [&robot] { return robot.state(); };
  backend.camera = [&robot] { return robot.camera(); };
  backend.robot_id = robot.id();
  backend.teleop_forward = teleop.hooks();
  return backend;
}

}  // namespace

int main(int argc, char** argv) {
  Options options;
  po::options_description described("flatland-relay options");
  described.add_options()("help,h", "this help")(
      "nats", po::value(&options.nats_url)->value_name("URL"),
      "the NATS server (default: relay.nats_url, else nats://127.0.0.1:4222)")(
      "robot", po::value(&options.robots)->value_name("NAME")->composing(),
      "a robot whose map to serve (repeatable; default: relay.robot_id)")(
      "listen", po::value(&options.listen)->value_name("ADDR:PORT"),
      "where to serve (default: service.bind_address and service.port)")(
      "config", po::value(&options.config_path)->value_name("FILE"),
      "the configuration (its service and streaming sections apply)")(
      "set", po::value(&options.overrides)->value_name("KEY=VALUE")->composing(),
      "override a configuration value (repeatable)");
  po::variables_map vm;
  try {
    po::store(po::parse_command_line(argc, argv, described), vm);
    po::notify(vm);
  } catch (const po::error& e) {
    std::cerr << "flatland-relay: " << e.what() << "\n" << described;
    return kExitUsage;
  }
  if (vm.count("help")) {
    std::cout << described;
    return 0;
  }
  if (!options.nats_url.empty()) options.overrides.push_back("relay.nats_url=" + options.nats_url);
  const std::string config_path =
      vm.count("config") ? options.config_path : app::resolveDataPath(options.config_path);
  auto config = app::loadAppConfig(config_path, options.overrides);
  if (!config.ok()) {
    std::cerr << "flatland-relay: invalid configuration:\n" << config.status().message() << "\n";
    return kExitUsage;
  }
  if (options.robots.empty()) options.robots.push_back(config->relay.robot_id);
  for (size_t i = 0; i < options.robots.size(); ++i) {
    const std::string& robot = options.robots[i];
    Status named = relay::checkRobotId(robot);
    if (named.ok() && std::find(options.robots.begin(), options.robots.begin() + i, robot) !=
                          options.robots.begin() + i)
      named = invalidArgument("robot '" + robot + "' is named twice");
    if (!named.ok()) {
      std::cerr << "flatland-relay: --robot: " << named.message() << "\n";
      return kExitUsage;
    }
  }
  app::resolveDataPaths(*config);
  if (config->relay.nats_url.empty()) config->relay.nats_url = "nats://127.0.0.1:4222";
  service::ServiceConfig service = app::withTokensFromEnvironment(config->service);
  if (!options.listen.empty()) {
    if (Status status = applyListen(options.listen, service); !status.ok()) {
      std::cerr << "flatland-relay: " << status.message() << "\n";
      return kExitUsage;
    }
  }
  // The control lease and the robot link belong to the robot's own server: a relay passes
  // teleop commands on with their tokens and has no robot endpoint.
  service.control_token.clear();
  service.robot_token.clear();
  if (service.foxglove_enabled) {
    std::cerr << "flatland-relay: service.foxglove_enabled: a relay has no Foxglove endpoint "
                 "(enable it on flatland-server)\n";
    return kExitUsage;
  }
  log::initStderr(*log::parseLevel(config->logging.level));
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGINT);
  sigaddset(&signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);

  // A connection per robot: each follows its robot's keys on a watch of its own.
  std::vector<std::unique_ptr<relay::NatsClient>> connections;
  std::vector<std::unique_ptr<relay::RelayedRobot>> robots;
  for (const std::string& name : options.robots) {
    auto nats = relay::NatsClient::connect(config->relay.nats_url, "flatland-relay " + name);
    if (!nats.ok()) {
      std::cerr << "flatland-relay: " << nats.status().message() << "\n";
      return kExitUsage;
    }
    connections.push_back(std::move(*nats));
    robots.push_back(std::make_unique<relay::RelayedRobot>(name, config->streaming));
    if (Status status = robots.back()->follow(*connections.back()); !status.ok()) {
      log::error("{}", status.message());
      return kExitRuntime;
    }
  }
  log::info("flatland-relay {}: waiting for {} robot(s) on {}", app::kVersion, robots.size(),
            config->relay.nats_url);
  // Clients need a map's cell size from its first head before they can be served.
  const timespec poll{0, 50'000'000};
  // The robots that `pick` holds for, as 'a', 'b'.
  const auto names = [&robots](auto pick) {
    std::string out;
    for (const auto& robot : robots)
      if (pick(*robot)) out += (out.empty() ? "'" : ", '") + robot->id() + "'";
    return out;
  };
  for (int waited = 0;; ++waited) {
    const std::string missing =
        names([](relay::RelayedRobot& robot) { return !robot.map().hasHead(); });
    if (missing.empty()) break;
    if (sigtimedwait(&signals, nullptr, &poll) > 0) return 0;
    if (waited > 0 && waited % 200 == 0)
      log::info("still waiting for robot {} (is its server running with relay.nats_url?)", missing);
  }
  // Plans go to the robots' servers (request-reply), off the network thread.
  boost::asio::thread_pool plan_workers(2);
  const std::string relay_id = randomHex(16);
  std::vector<std::unique_ptr<relay::TeleopForwarder>> forwarders;
  std::vector<service::Backend> backends;
  for (size_t i = 0; i < robots.size(); ++i) {
    relay::NatsClient& nats = *connections[i];
    forwarders.push_back(std::make_unique<relay::TeleopForwarder>(nats, robots[i]->id(), relay_id));
    backends.push_back(relayBackend(*robots[i], nats, *config, plan_workers, *forwarders.back()));
  }
  service::HttpServer server(service, metrics::Registry::global(), std::move(backends));
  for (const auto& forwarder : forwarders) {
    if (Status status = forwarder->deliverTo(server); !status.ok()) {
      log::error("{}", status.message());
      return kExitRuntime;
    }
  }
  if (Status status = server.start(); !status.ok()) {
    log::error("{}", status.message());
    return kExitRuntime;
  }
  log::info("serving on {}://{}:{}/ (robot {} from {}; Ctrl-C to stop)",
            service.tls_cert_file.empty() ? "http" : "https", service.bind_address, server.port(),
            names([](const relay::RelayedRobot&) { return true; }), config->relay.nats_url);
  int received = 0;
  sigwait(&signals, &received);
  log::info("signal {} received, shutting down", received);
  server.stop();
  plan_workers.join();
  return 0;
}

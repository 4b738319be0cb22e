// flatland-server: loads the configuration, builds every component from its section and
// runs until SIGINT/SIGTERM (or, with --headless, until the source ends). When the source
// ends, the server keeps serving.
#include <pthread.h>

#include <csignal>
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>

#include "app/app_config.h"
#include "app/command_line.h"
#include "app/flatland_home.h"
#include "app/internal/camera_preview.h"
#include "app/pipeline.h"
#include "app/planner_service.h"
#include "app/sim_robot.h"
#include "app/version.h"
#include "core/allocator.h"
#include "core/config.h"
#include "core/log.h"
#include "core/metrics.h"
#include "core/random_hex.h"
#include "core/text_file.h"
#include "mapping/map_file.h"
#include "relay/server_relay.h"
#include "service/http_server.h"
#include "streaming/map_streamer.h"

namespace {

constexpr int kExitUsage = 2;
constexpr int kExitRuntime = 1;

flatland::Status writeReport(const std::string& path, const flatland::app::AppConfig& config,
                             nlohmann::json status) {
  nlohmann::json report = nlohmann::json::parse(flatland::metrics::Registry::global().renderJson());
  report["peak_rss_bytes"] = flatland::metrics::peakRssBytes();
  report["server_version"] = flatland::app::kVersion;
  report["source"] = config.source.uri;
  report["status"] = std::move(status);
  return flatland::writeFileAtomically(path, report.dump(2) + "\n");
}

// The map as the streamer holds it (the mapper's latest published version) as a file.
flatland::StatusOr<std::string> exportMap(const flatland::streaming::MapStreamer& streamer,
                                          const flatland::mapping::MappingConfig& config,
                                          const std::string& format) {
  using namespace flatland;
  auto [version, cells] = streamer.snapshot();
  std::unordered_map<CellKey, mapping::MapCell, CellKeyHash> copy;
  for (auto& [key, cell] : cells) copy.emplace(key, *cell);
  mapping::PolygonMap map(config);
  map.restore(std::move(copy), version);
  return mapping::mapBytes(map, format);
}

// Every output file of the run can be written: checked at start, not after a whole replay.
flatland::Status checkOutputPaths(const flatland::app::ServerOptions& options) {
  const std::pair<const char*, const std::optional<std::string>*> outputs[] = {
      {"--save-map", &options.save_map_path},
      {"--trajectory", &options.trajectory_path},
      {"--ground-truth", &options.ground_truth_path},
      {"--report", &options.report_path},
      {"--trace", &options.trace_path}};
  for (const auto& [flag, path] : outputs) {
    if (!*path) continue;
    if (flatland::Status status = flatland::checkWritableFile(**path); !status.ok())
      return flatland::invalidArgument(std::string(flag) + " " + **path + ": " + status.message());
  }
  return flatland::okStatus();
}

}  // namespace

int main(int argc, char** argv) {
  using namespace flatland;
  retainFreedMemory();
  const auto parsed = app::parseServerCommandLine(argc, argv);
  if (!parsed.ok()) {
    std::cerr << "flatland-server: " << parsed.status().message() << "\n\n" << app::serverUsage();
    return kExitUsage;
  }
  const app::ServerOptions& options = *parsed;
  if (options.help) {
    std::cout << app::serverUsage();
    return 0;
  }
  if (options.version) {
    std::cout << "flatland-server " << app::kVersion << "\n";
    return 0;
  }

  const std::vector<std::string> overrides = app::effectiveOverrides(options);
  // The default configuration comes from the Flatland home when it is not in this folder.
  std::string config_path =
      options.config_given ? options.config_path : app::resolveDataPath(options.config_path);
  auto config = app::loadAppConfig(config_path, overrides);
  // Without --config, a source kind with a profile of its own (a street seen in stereo) gets it.
  if (config.ok() && !options.config_given) {
    if (auto profile = app::sourceProfile(config->source.uri, config_path)) {
      config_path = *profile;
      config = app::loadAppConfig(config_path, overrides);
    }
  }
  if (!config.ok()) {
    std::cerr << "flatland-server: invalid configuration:\n" << config.status().message() << "\n";
    return kExitUsage;
  }
  app::resolveDataPaths(*config);
  if (options.print_config) {
    std::cout << config::toYaml(*config) << "\n";
    return 0;
  }
  if (Status status = checkOutputPaths(options); !status.ok()) {
    std::cerr << "flatland-server: " << status.message() << "\n";
    return kExitUsage;
  }
  log::initStderr(*log::parseLevel(config->logging.level));
  log::info("flatland-server {} starting, config {}, source {}", app::kVersion, config_path,
            config->source.uri);

  // Block the stop signals before any thread starts, so only sigwait() below receives them.
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGINT);
  sigaddset(&signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);

  app::Pipeline pipeline(*config, metrics::Registry::global());
  if (Status status = pipeline.open(); !status.ok()) {
    log::error("{}", status.message());
    return kExitRuntime;
  }
  if (options.load_map_path) {
    if (Status status = pipeline.loadMap(*options.load_map_path); !status.ok()) {
      log::error("{}", status.message());
      return kExitRuntime;
    }
  }
  app::FrameTrace trace;
  if (options.trace_path) pipeline.setTrace(&trace);
  int exit_code = 0;
  if (options.headless) {
    pipeline.start(config->source.realtime);
    pipeline.waitUntilDone();
    if (!pipeline.sourceStatus().ok()) exit_code = kExitRuntime;
    log::info("replay finished: {}", pipeline.statusJson().dump());
  } else {
    auto robot = planning::loadRobotProfile(config->planning.robot_profile);
    if (!robot.ok()) {
      log::error("planning.robot_profile: {}", robot.status().message());
      return kExitUsage;
    }
    app::PlannerService planner(*robot, config->planning, metrics::Registry::global());
    std::vector<Label> polygon_labels;
    for (const std::string& name : config->mapping.hybrid.polygon_labels)
      polygon_labels.push_back(*parseLabel(name));
    streaming::MapStreamer streamer(config->streaming, config->mapping.cell_size_m,
                                    std::move(polygon_labels));
    app::internal::CameraPreview camera(config->streaming);
    std::unique_ptr<relay::ServerRelay> relay;  // with relay.nats_url
    pipeline.setListeners({
        .mapper =
            {
                .terrain =
                    [&planner](auto terrain, uint64_t version) {
                      planner.setTerrain(std::move(terrain), version);
                    },
                .map =
                    [&streamer, &relay](uint64_t version, auto changed) {
                      streamer.publish(version, std::move(changed));
                      if (relay) relay->mapChanged();
                    },
            },
        .robot = [&planner](const Pose& T_W_B,
                            double stamp_s) { planner.setRobotPose(T_W_B, stamp_s); },
        .frame = [&camera](const sensors::Frame& frame) { camera.offer(frame); },
        .sensors =
            [&planner](const sensors::SourceInfo& info) {
              if (!info.T_B_C) return;
              if (const auto unseen_m = sensors::nearestGroundSeenM(info.camera, *info.T_B_C))
                planner.setUnseenStartRadius(*unseen_m);
            },
        .loop_closure = {},  // the pipeline logs and counts them
    });
    planner.start();
    std::unique_ptr<app::SimRobot> sim;  // with --source sim:WORLD
    if (config->source.uri.starts_with("sim:")) {
      auto opened =
          app::SimRobot::open(sensors::worldFile(config->source, config->source.uri.substr(4)),
                              config->synthetic_noise, *robot);
      if (!opened.ok()) {
        log::error("{}", opened.status().message());
        planner.stop();
        return kExitUsage;
      }
      sim = std::move(*opened);
    }
    service::Backend backend{
        .server_version = app::kVersion,
        .status =
            [&pipeline, &sim, &relay] {
              nlohmann::json status = pipeline.statusJson();
              if (sim) status["sim_robot"] = sim->statusJson();
              if (relay) status["relay"] = relay->statusJson();
              return status;
            },
        .plan =
            [&planner](const planning::PlanRequest& request, service::Backend::PlanDone done) {
              return planner.submit(request, std::move(done));
            },
        .robot = [&planner] { return planner.robot(); },
        .default_aggressiveness = config->planning.default_aggressiveness,
        .streamer = &streamer,
        .scene = &streamer,
        .export_map =
            [&streamer, &config](const std::string& format) {
              return exportMap(streamer, config->mapping, format);
            },
        .robot_link = pipeline.robotLink(),
        .robot_profile = &*robot,
        .carrot_lookahead_m = config->planning.carrot_lookahead_m,
        .held_replan_remaining_m = config->planning.held_replan_remaining_m,
        .camera = [&camera] { return camera.latest(); },
        .robot_id = {},
        .relayed_state = {},
        .teleop_forward = {},
    };
    service::ServiceConfig service_config = app::withTokensFromEnvironment(config->service);
    // The simulated robot's token, when none is configured.
    if (sim && service_config.robot_token.empty()) service_config.robot_token = randomHex(32);
    service::HttpServer server(service_config, metrics::Registry::global(), std::move(backend));
    if (!config->relay.nats_url.empty()) {
      relay = std::make_unique<relay::ServerRelay>(
          config->relay, streamer,
          relay::ServerRelay::Sources{
              .server_version = app::kVersion,
              .robot_state = [&server] { return server.robotState(); },
              .status = [&pipeline] { return pipeline.statusJson(); },
              .plan = [&planner](const planning::PlanRequest& request,
                                 auto done) { return planner.submit(request, std::move(done)); },
              .robot = [&planner]() -> std::optional<planning::RobotState> {
                if (const auto estimate = planner.robot()) return estimate->state;
                return std::nullopt;
              },
              .camera = [&camera] { return camera.latest(); },
              .teleop_server = service_config.control_token.empty() ? nullptr : &server,
          },
          metrics::Registry::global());
      if (Status status = relay->start(); !status.ok()) {
        log::error("relay.nats_url: {}", status.message());
        relay->stop();
        return kExitUsage;
      }
      log::info("publishing the map to {} as robot '{}' (relay tier)", config->relay.nats_url,
                config->relay.robot_id);
    }
    if (Status status = server.start(); !status.ok()) {
      log::error("{}", status.message());
      if (relay) relay->stop();  // before the server it takes teleop commands for goes
      return kExitRuntime;
    }
    log::info("serving on {}://{}:{}/ (Ctrl-C to stop)",
              config->service.tls_cert_file.empty() ? "http" : "https",
              config->service.bind_address, server.port());
    if (config->service.foxglove_enabled)
      log::info("Foxglove on {}://{}:{}/ (foxglove.websocket.v1)",
                config->service.tls_cert_file.empty() ? "ws" : "wss", config->service.bind_address,
                server.foxglovePort());
    pipeline.start(config->source.realtime);
    if (sim) {
      const bool tls = !service_config.tls_cert_file.empty();
      const std::string host =
          service_config.bind_address == "0.0.0.0" ? "127.0.0.1" : service_config.bind_address;
      sim->start(std::string(tls ? "wss://" : "ws://") + host + ":" +
                     std::to_string(server.port()) + "/robot",
                 service_config.robot_token, tls ? service_config.tls_cert_file : "");
    }
    int received = 0;
    sigwait(&signals, &received);
    log::info("signal {} received, shutting down", received);
    if (sim) sim->stop();
    pipeline.stop();
    planner.stop();
    if (relay) relay->stop();
    server.stop();
  }
  if (options.save_map_path) {
    if (Status status = pipeline.saveMap(*options.save_map_path); !status.ok()) {
      log::error("{}", status.message());
      exit_code = kExitRuntime;
    } else {
      log::info("map written to {}", *options.save_map_path);
    }
  }
  if (options.trajectory_path) {
    if (Status status = app::writeTumTrajectory(*options.trajectory_path, pipeline.trajectory());
        !status.ok()) {
      log::error("{}", status.message());
      exit_code = kExitRuntime;
    }
  }
  if (options.ground_truth_path) {
    if (Status status = app::writeTumTrajectory(*options.ground_truth_path, pipeline.groundTruth());
        !status.ok()) {
      log::error("{}", status.message());
      exit_code = kExitRuntime;
    }
  }
  if (options.report_path) {
    if (Status status = writeReport(*options.report_path, *config, pipeline.statusJson());
        !status.ok()) {
      log::error("{}", status.message());
      exit_code = kExitRuntime;
    }
  }
  if (options.trace_path) {
    if (Status status = trace.writeCsv(*options.trace_path); !status.ok()) {
      log::error("{}", status.message());
      exit_code = kExitRuntime;
    }
  }
  return exit_code;
}

// flatland-server: loads the configuration, builds every component from its section and
// runs until SIGINT/SIGTERM (or, with --headless, until the source ends).
#include <pthread.h>

#include <csignal>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>

#include "app/app_config.h"
#include "app/command_line.h"
#include "app/version.h"
#include "core/config.h"
#include "core/log.h"
#include "core/metrics.h"
#include "service/http_server.h"

namespace {

constexpr int kExitUsage = 2;
constexpr int kExitRuntime = 1;

flatland::Status writeReport(const std::string& path, const flatland::app::AppConfig& config) {
  nlohmann::json report = nlohmann::json::parse(flatland::metrics::Registry::global().renderJson());
  report["peak_rss_bytes"] = flatland::metrics::peakRssBytes();
  report["server_version"] = flatland::app::kVersion;
  report["source"] = config.source.uri;
  std::ofstream out(path);
  if (!out) return flatland::notFound("cannot write report '" + path + "'");
  out << report.dump(2) << "\n";
  return out ? flatland::okStatus() : flatland::dataLoss("writing report '" + path + "' failed");
}

}  // namespace

int main(int argc, char** argv) {
  using namespace flatland;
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

  const auto config = app::loadAppConfig(options.config_path, app::effectiveOverrides(options));
  if (!config.ok()) {
    std::cerr << "flatland-server: invalid configuration:\n" << config.status().message() << "\n";
    return kExitUsage;
  }
  if (options.print_config) {
    std::cout << config::toYaml(*config) << "\n";
    return 0;
  }
  log::initStderr(*log::parseLevel(config->logging.level));
  log::info("flatland-server {} starting, config {}, source {}", app::kVersion, options.config_path,
            config->source.uri);

  int exit_code = 0;
  if (!options.headless) {
    // Block the stop signals before any thread starts, so only sigwait() below receives them.
    sigset_t signals;
    sigemptyset(&signals);
    sigaddset(&signals, SIGINT);
    sigaddset(&signals, SIGTERM);
    pthread_sigmask(SIG_BLOCK, &signals, nullptr);
    service::HttpServer server(config->service, metrics::Registry::global());
    if (Status status = server.start(); !status.ok()) {
      log::error("{}", status.message());
      return kExitRuntime;
    }
    log::info("serving on http://{}:{}/ (Ctrl-C to stop)", config->service.bind_address,
              server.port());
    int received = 0;
    sigwait(&signals, &received);
    log::info("signal {} received, shutting down", received);
    server.stop();
  }
  if (options.report_path) {
    if (Status status = writeReport(*options.report_path, *config); !status.ok()) {
      log::error("{}", status.message());
      exit_code = kExitRuntime;
    }
  }
  return exit_code;
}

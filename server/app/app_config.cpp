#include "app/app_config.h"

#include <cmath>
#include <cstdlib>
#include <filesystem>

#include "core/config.h"
#include "core/log.h"
#include "protocol/lattice_point_code.h"

namespace flatland::app {

Status LoggingConfig::validate() const {
  return config::requireOneOf("level", level, {"trace", "debug", "info", "warn", "error", "off"});
}

Status ThreadsConfig::validate() const { return config::requireInRange("opencv", opencv, 0, 256); }

Status PersistenceConfig::validate() const {
  return config::firstError(
      {config::requirePositive("snapshot_every_keyframes", snapshot_every_keyframes),
       config::requirePositive("snapshot_every_journal_mb",
                               static_cast<double>(snapshot_every_journal_mb))});
}

StatusOr<AppConfig> loadAppConfig(const std::string& path,
                                  const std::vector<std::string>& overrides) {
  AppConfig config;
  RETURN_IF_ERROR(config::loadConfig(path, overrides, config));
  // The one rule across sections: the lattice point code's cells span at most
  // kMaxPointCellSteps lattice steps.
  const double cell_steps =
      std::round(config.mapping.cell_size_m / config.streaming.position_quantisation_m);
  if (config.streaming.point_codec == "lattice" && cell_steps > protocol::kMaxPointCellSteps)
    return invalidArgument(
        path + ": streaming.point_codec: lattice takes at most " +
        std::to_string(protocol::kMaxPointCellSteps) +
        " steps of streaming.position_quantisation_m per mapping.cell_size_m, got " +
        std::to_string(static_cast<int64_t>(cell_steps)) +
        " (use point_codec: draco, or a coarser quantisation)");
  return config;
}

std::optional<std::string> sourceProfile(const std::string& source_uri,
                                         const std::string& default_path) {
  if (!source_uri.starts_with("kitti:")) return std::nullopt;
  return (std::filesystem::path(default_path).parent_path() / "street.yaml").string();
}

service::ServiceConfig withTokensFromEnvironment(service::ServiceConfig service) {
  auto fill = [](std::string& token, const char* variable) {
    const char* value = std::getenv(variable);
    if (token.empty() && value != nullptr) token = value;
  };
  fill(service.view_token, "FLATLAND_VIEW_TOKEN");
  fill(service.control_token, "FLATLAND_CONTROL_TOKEN");
  fill(service.robot_token, "FLATLAND_ROBOT_TOKEN");
  return service;
}

}  // namespace flatland::app

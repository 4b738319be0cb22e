#include "app/app_config.h"

#include <cstdlib>

#include "core/config.h"
#include "core/log.h"

namespace flatland::app {

Status LoggingConfig::validate() const {
  return config::requireOneOf("level", level, {"trace", "debug", "info", "warn", "error", "off"});
}

Status ThreadsConfig::validate() const { return config::requireInRange("opencv", opencv, 0, 256); }

Status PersistenceConfig::validate() const {
  return config::requirePositive("snapshot_every_keyframes", snapshot_every_keyframes);
}

StatusOr<AppConfig> loadAppConfig(const std::string& path,
                                  const std::vector<std::string>& overrides) {
  AppConfig config;
  RETURN_IF_ERROR(config::loadConfig(path, overrides, config));
  return config;
}

service::ServiceConfig withTokensFromEnvironment(service::ServiceConfig service) {
  auto fill = [](std::string& token, const char* variable) {
    const char* value = std::getenv(variable);
    if (token.empty() && value != nullptr) token = value;
  };
  fill(service.view_token, "FLATLAND_VIEW_TOKEN");
  fill(service.control_token, "FLATLAND_CONTROL_TOKEN");
  return service;
}

}  // namespace flatland::app

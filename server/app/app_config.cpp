#include "app/app_config.h"

#include "core/config.h"
#include "core/log.h"

namespace flatland::app {

Status LoggingConfig::validate() const {
  return config::requireOneOf("level", level, {"trace", "debug", "info", "warn", "error", "off"});
}

StatusOr<AppConfig> loadAppConfig(const std::string& path,
                                  const std::vector<std::string>& overrides) {
  AppConfig config;
  RETURN_IF_ERROR(config::loadConfig(path, overrides, config));
  return config;
}

}  // namespace flatland::app

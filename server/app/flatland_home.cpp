#include "app/flatland_home.h"

#include <unistd.h>

#include <array>
#include <cstdlib>
#include <filesystem>

#include "app/version.h"

namespace flatland::app {
namespace fs = std::filesystem;

namespace {

fs::path executableDir() {
  std::array<char, 4096> buffer{};
  const ssize_t n = ::readlink("/proc/self/exe", buffer.data(), buffer.size() - 1);
  if (n <= 0) return {};
  return fs::path(std::string(buffer.data(), static_cast<size_t>(n))).parent_path();
}

}  // namespace

std::string flatlandHome() {
  if (const char* home = std::getenv("FLATLAND_HOME"); home != nullptr && *home != '\0')
    return home;
  std::error_code ec;
  const fs::path installed = executableDir().parent_path() / "share" / "flatland";
  if (fs::exists(installed / "config" / "default.yaml", ec)) return installed.string();
  return kSourceDir;
}

std::string resolveDataPath(const std::string& path) {
  std::error_code ec;
  if (path.empty() || fs::path(path).is_absolute() || fs::exists(path, ec)) return path;
  return (fs::path(flatlandHome()) / path).string();
}

void resolveDataPaths(AppConfig& config) {
  config.source.worlds_dir = resolveDataPath(config.source.worlds_dir);
  config.planning.robot_profile = resolveDataPath(config.planning.robot_profile);
  config.service.static_dir = resolveDataPath(config.service.static_dir);
}

}  // namespace flatland::app

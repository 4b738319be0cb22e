// Logging front end. Every module logs through these functions (never spdlog or std::cerr
// directly), so third-party output (PCL, OMPL) can be routed into the same sink.
//   log::info("keyframe {} accepted, {} cells changed", id, n);
#pragma once

#include <spdlog/spdlog.h>

#include <string_view>

#include "core/status.h"

namespace flatland::log {

enum class Level { kTrace, kDebug, kInfo, kWarn, kError, kOff };

// Parses "trace|debug|info|warn|error|off".
StatusOr<Level> parseLevel(std::string_view name);
void setLevel(Level level);
// Sends log lines to stderr with a compact "[time] [level] message" pattern.
void initStderr(Level level);

template <typename... Args>
void trace(spdlog::format_string_t<Args...> fmt, Args&&... args) {
  spdlog::trace(fmt, std::forward<Args>(args)...);
}
template <typename... Args>
void debug(spdlog::format_string_t<Args...> fmt, Args&&... args) {
  spdlog::debug(fmt, std::forward<Args>(args)...);
}
template <typename... Args>
void info(spdlog::format_string_t<Args...> fmt, Args&&... args) {
  spdlog::info(fmt, std::forward<Args>(args)...);
}
template <typename... Args>
void warn(spdlog::format_string_t<Args...> fmt, Args&&... args) {
  spdlog::warn(fmt, std::forward<Args>(args)...);
}
template <typename... Args>
void error(spdlog::format_string_t<Args...> fmt, Args&&... args) {
  spdlog::error(fmt, std::forward<Args>(args)...);
}

}  // namespace flatland::log

// FLATLAND_CHECK: invariants that must hold; a failure is a bug, so it aborts with a message.
//   FLATLAND_CHECK(n > 0);
//   FLATLAND_CHECK(ok(), "value() on an error: " + status.toString());
#pragma once

#include <string_view>

namespace flatland::detail {
[[noreturn]] void checkFailed(const char* file, int line, const char* condition,
                              std::string_view message);
inline std::string_view checkMessage() { return {}; }
inline std::string_view checkMessage(std::string_view message) { return message; }
}  // namespace flatland::detail

#define FLATLAND_CHECK(condition, ...)                                                \
  do {                                                                                \
    if (!(condition)) [[unlikely]] {                                                  \
      ::flatland::detail::checkFailed(__FILE__, __LINE__, #condition,                 \
                                      ::flatland::detail::checkMessage(__VA_ARGS__)); \
    }                                                                                 \
  } while (false)

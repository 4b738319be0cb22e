// Where tests find the real recordings: $FLATLAND_DATA, else ../shared/data beside the
// project. Tests that need them skip with a message only when the folder is absent.
#pragma once

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <string>

namespace flatland::testing {

inline std::string dataRoot() {
  if (const char* env = std::getenv("FLATLAND_DATA")) return env;
  return (std::filesystem::path(FLATLAND_SOURCE_DIR) / ".." / "shared" / "data")
      .lexically_normal()
      .string();
}

inline std::string dataPath(const std::string& relative) {
  return (std::filesystem::path(dataRoot()) / relative).string();
}

inline std::string sourcePath(const std::string& relative) {
  return (std::filesystem::path(FLATLAND_SOURCE_DIR) / relative).string();
}

// An empty folder of this test process's own for files it writes.
inline std::filesystem::path scratchDir(const std::string& name) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() /
                                    ("flatland_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

}  // namespace flatland::testing

// Skips the test when the shared data folder is absent (and only then).
#define FLATLAND_REQUIRE_DATA()                                              \
  do {                                                                       \
    if (!std::filesystem::is_directory(::flatland::testing::dataRoot())) {   \
      GTEST_SKIP() << "real data folder " << ::flatland::testing::dataRoot() \
                   << " is absent (set FLATLAND_DATA)";                      \
    }                                                                        \
  } while (false)

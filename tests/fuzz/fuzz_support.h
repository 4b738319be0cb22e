// What the libFuzzer targets share: a scratch folder of this process for the files a loader
// reads, and quiet logs (a loader's warning per input would drown the fuzzer's output).
#pragma once

#include <unistd.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>

#include "core/log.h"

namespace flatland::fuzz {

inline const std::filesystem::path& scratchDir() {
  static const std::filesystem::path dir = [] {
    auto d =
        std::filesystem::temp_directory_path() / ("flatland_fuzz_" + std::to_string(::getpid()));
    std::filesystem::create_directories(d);
    log::setLevel(log::Level::kOff);
    return d;
  }();
  return dir;
}

// Writes the fuzzer's input to `relative` under the scratch folder; returns its path.
inline std::string writeInput(const std::filesystem::path& relative, const uint8_t* data,
                              size_t size) {
  const std::filesystem::path path = scratchDir() / relative;
  std::filesystem::create_directories(path.parent_path());
  std::ofstream(path, std::ios::binary | std::ios::trunc)
      .write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  return path.string();
}

}  // namespace flatland::fuzz

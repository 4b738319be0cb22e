// libFuzzer target: the YAML configuration loader (flatland-server --config) on any bytes.
// Every input must load or fail with a Status; nothing may throw, crash or hang.
#include "app/app_config.h"
#include "fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = flatland::fuzz::writeInput("config.yaml", data, size);
  (void)flatland::app::loadAppConfig(path, {});
  return 0;
}

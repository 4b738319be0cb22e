// libFuzzer target: the .flmap loader (--load-map, crash recovery) on any bytes. A file that
// loads must also export (flmap, PLY, glTF) and load again with the same cells and polygons.
#include "fuzz_support.h"
#include "mapping/map_file.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace flatland::mapping;
  const MappingConfig config;
  const std::string path = flatland::fuzz::writeInput("map.flmap", data, size);
  auto map = loadMap(path, config);
  if (!map.ok()) return 0;
  for (const char* format : {"ply", "glb"}) {
    if (!mapBytes(*map, format).ok()) __builtin_trap();
  }
  if (!saveMap(*map, path).ok()) __builtin_trap();
  auto again = loadMap(path, config);
  if (!again.ok() || again->cells().size() != map->cells().size() ||
      again->polygonCount() != map->polygonCount() || again->surfelCount() != map->surfelCount()) {
    __builtin_trap();
  }
  return 0;
}
